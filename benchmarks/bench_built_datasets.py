"""The rule-based diagnoser on a bearing-datasets build of the local CWRU files, per scoring group.

    python benchmarks/bench_built_datasets.py [--cwru ../shared/data/cwru] [--root DIR] [--json]

Builds, offline, a private bearing-datasets dataset ``cwru_local`` from the CWRU .mat files found in
``--cwru`` (whichever of bearing-datasets' CWRU files are there: its own CWRU builder runs on the
rows of its file table that name them, through a ``dataset.yaml`` with a ``type: local`` source),
into ``--root`` (default a temporary folder, removed afterwards; the raw files are copied into its
``_raw`` cache), then diagnoses every signal with its own fault orders and scores it against the
truth of the bearing its sensor measures (:mod:`frbd_data.recordings.built`). Prints the signals
per scoring group, the accuracy and the confusion of each group, and the false alarms on healthy
bearings; then the machine-level diagnosis of every recording (its signals together, each at the
bearing its sensor location names: ``frbd evaluate datasets`` with ``--channel auto``), with the
machine-level accuracy and the false alarms on the healthy bearings. ``--json`` prints one object.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_CWRU = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cwru"


def evaluate_by_group(built) -> dict:
    """Diagnose every signal of ``built`` (a BuiltDataset) as ``frbd evaluate datasets`` does;
    accuracy, false alarms and confusion per scoring group."""
    import pandas as pd

    from classify.evaluation.evaluate import evaluate_recordings
    from frbd_data.recordings.built import SCORING_GROUPS

    items = list(built.iter_signals())
    errors = [
        {"signal_id": s.signal_id, "scoring_group": s.scoring_group, "error": s.error}
        for s in items
        if not s.ok
    ]
    ev = evaluate_recordings([s.recording for s in items if s.ok], keep_signals=False)  # 48 kHz -> 12 kHz
    t = ev.table
    groups = {}
    for g in ev.groups().to_dict("records"):
        if g["group"] not in SCORING_GROUPS:
            continue  # the per-class rows
        sub = t[t["scoring_group"] == g["group"]]
        alarms = sub[(sub["truth"] == "normal") & (sub["prediction"] != "normal")]
        groups[g["group"]] = {
            **{k: g[k] for k in ("n", "correct", "accuracy", "false_alarms", "missed")},
            "n_truth_normal": int((sub["truth"] == "normal").sum()),
            "false_alarms_by_prediction": alarms["prediction"].value_counts().to_dict(),
            "confusion": pd.crosstab(sub["truth"], sub["prediction"]).to_dict(orient="index"),
        }
    return {
        "n_signals": len(items),
        "n_errors": len(errors),
        "errors": errors,
        "accuracy_all": ev.accuracy,
        "groups": groups,
        "diagnosis_s": ev.wall_time_s,
    }


def machine_level(built) -> dict:
    """``frbd evaluate datasets`` with ``--channel auto``: each recording a machine."""
    from classify.evaluation.machines import evaluate_machines
    from frbd_data.recordings.machine import machines_of_built

    items = [m for m in machines_of_built(built.iter_recordings()) if getattr(m, "ok", True)]
    ev = evaluate_machines(items, resample_hz=12_000.0)
    d = ev.to_dict()
    return {
        "n_machines": ev.n_recordings,
        "machine_accuracy": ev.accuracy,
        **{k: d[k] for k in ("false_alarms", "n_healthy_bearings", "bearing_accuracy")},
        "groups": {g["group"]: {k: g[k] for k in ("correct", "n", "accuracy")} for g in d["groups"]},
        "diagnosis_s": ev.wall_time_s,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cwru", type=Path, default=DEFAULT_CWRU, help="folder of CWRU .mat files")
    ap.add_argument("--root", type=Path, default=None, help="datasets root to build into (kept)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    import bearing_datasets

    from frbd_data.recordings.built import local_cwru_spec, open_built

    with tempfile.TemporaryDirectory(prefix="frbd-bd-") as tmp:
        root = args.root or Path(tmp) / "root"
        n_files = local_cwru_spec(Path(tmp) / "spec", args.cwru)
        t0 = time.perf_counter()
        out = bearing_datasets.build(Path(tmp) / "spec", root=root, force=True)
        build_s = time.perf_counter() - t0
        built = open_built(out)
        result = {"n_files": n_files, "build_s": build_s, **evaluate_by_group(built)}
        result["machine_level"] = machine_level(built)
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    print(
        f"{n_files} files -> {result['n_signals']} signals ({result['n_errors']} not diagnosable), built in "
        f"{build_s:.1f} s, diagnosed in {result['diagnosis_s']:.1f} s"
    )
    for g, r in result["groups"].items():
        print(
            f"{g:32s} {r['correct']:3d}/{r['n']:<3d} {r['accuracy']:.3f}   false alarms on healthy bearings: "
            f"{r['false_alarms']}/{r['n_truth_normal']} {r['false_alarms_by_prediction'] or ''}"
        )
    for e in result["errors"]:
        print(f"  not diagnosable: {e['signal_id']}: {e['error']}")
    ml = result["machine_level"]
    print(
        f"machine level: {ml['machine_accuracy']:.3f} of {ml['n_machines']} recordings (right bearing and "
        "fault); "
        f"false alarms {ml['false_alarms']}/{ml['n_healthy_bearings']} healthy bearings"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
