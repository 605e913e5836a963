"""Machine-level diagnosis of the CWRU records against the targets, for each signal-processing method.

    python benchmarks/bench_machine.py [--cwru ../shared/data/cwru] [--methods cpw cpw,drs drs raw]

prints one JSON object: for each method list (``cpw`` the default; ``cpw,drs`` tries discrete/random
separation where pre-whitening finds nothing; ``drs`` and ``raw`` alone, Smith & Randall's other
benchmark chains) the machine-level accuracy on the fault records (right bearing and right fault),
the groups the issue's targets name, the false alarms on the healthy bearings (counted on the
``bearings`` entries of the machine verdicts), and, for comparison, the false alarms of the rules
channel by channel (each healthy bearing's own sensor diagnosed alone, as before machine-level
diagnosis). Also the wall time per machine. Deterministic; the numbers are the README's.

The method that the project uses by default was chosen on the drive-end records (and checked on the
fan-end records): see the README section "Machine-level diagnosis".
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

DEFAULT_CWRU = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cwru"

#: The issue's targets: group -> minimum accuracy (or a count of false alarms at most).
TARGETS = {
    "machine: fan-end fault records": 23 / 25,
    "machine: DE 12 kHz inner+outer 0.007-0.021 in": 39 / 40,
    "machine: DE 12 kHz all fault records": 50 / 60,
    "machine: all fault records (right bearing and fault)": 0.85,
}
MAX_FALSE_ALARMS = 2


def run(root: Path, methods: tuple[str, ...]) -> dict:
    from classify.evaluation.machines import evaluate_machines
    from frbd_data.recordings.machine import load_cwru_machines

    machines = load_cwru_machines(root, errors="keep")
    t0 = time.perf_counter()
    ev = evaluate_machines(machines, resample_hz=12_000.0, methods=methods)
    wall = time.perf_counter() - t0
    groups = {g["group"]: g for g in ev.to_dict()["groups"]}
    bs = ev.bearing_scores()
    # the rules channel by channel: each bearing's own sensor with its own orders, alone
    channel_fa = 0
    for d in ev.results:
        m = d.machine
        for e in d.sensor_evidence:
            if e.sensor == e.bearing_channel and e.method == methods[0] and m.truth_for(e.sensor) == "normal":
                channel_fa += e.diagnosis.prediction != "normal"
    targets = {}
    for name, minimum in TARGETS.items():
        g = groups.get(name)
        if g is not None:
            targets[name] = {
                "correct": g["correct"],
                "n": g["n"],
                "accuracy": g["accuracy"],
                "target": minimum,
                "met": g["accuracy"] >= minimum - 1e-12,
            }
    normal_ok = all(
        all(not b.faulty for b in d.bearings) for d in ev.results if d.machine.fault_type == "normal"
    )
    return {
        "methods": list(methods),
        "machine_accuracy_all_records": ev.accuracy,
        "groups": {k: {q: v[q] for q in ("correct", "n", "accuracy")} for k, v in groups.items()},
        "false_alarms": bs["false_alarms"],
        "healthy_bearings": bs["n_healthy_bearings"],
        "false_alarms_target_met": bs["false_alarms"] <= MAX_FALSE_ALARMS,
        "false_alarms_channel_by_channel": channel_fa,
        "normal_records_healthy_on_every_bearing": normal_ok,
        "per_bearing_accuracy": bs["bearing_accuracy"],
        "targets": targets,
        "n_machines": ev.n_recordings,
        "n_failed": ev.n_failed,
        "failed": [{"file": f.file, "error": f.error} for f in ev.failures],
        "misses": [
            {
                "file": r["file"],
                "truth": f"{r['truth']}@{r['truth_bearing']}",
                "prediction": f"{r['prediction']}@{r['faulty_bearing']}",
            }
            for r in ev.rows()
            if r["prediction"] is not None and r["scored"] and not r["correct"]
        ],
        "wall_time_s": wall,
        "wall_time_per_machine_s": wall / max(len(ev.results), 1),
    }


def ies_ball_evidence(root: Path) -> dict:
    """The improved envelope spectrum of each 12 kHz fault record's own sensor (whole band): how often
    it holds a 2xBSF comb (3 of 5 harmonics 12 dB over the local floor, +/-2 % slip) of the faulty
    bearing, for the ball records and for the others (a false comb)."""
    from classify.features.envelope import family_evidence, improved_envelope_spectrum
    from frbd_data.recordings.loaders import cwru_files, load_cwru

    found = {"rolling_element": [0, 0], "other": [0, 0]}
    files = []
    for p in cwru_files(root):
        rec0 = load_cwru(p, "DE")
        end = rec0.extra["fault_end"]
        if end == "none" or rec0.fs_hz != 12_000.0:
            continue
        rec = rec0 if end == "DE" else load_cwru(p, "FE")
        alpha, ies = improved_envelope_spectrum(rec.signal, rec.fs_hz)
        freqs = rec.bearing.frequencies(rec.speed_rpm)
        ev = family_evidence((ies**2)[None, :], alpha[1], freqs, families=("two_bsf",))
        hit = int(ev["two_bsf"].n_significant[0]) >= 3
        key = "rolling_element" if rec.fault_type == "rolling_element" else "other"
        found[key][0] += hit
        found[key][1] += 1
        if hit:
            files.append(f"{p.name} ({rec.fault_type})")
    return {
        "two_bsf_comb_in_ies": {k: {"found": v[0], "n": v[1]} for k, v in found.items()},
        "files": files,
        "note": "no decision uses this; it shows whether the IES adds ball evidence the rules lack",
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cwru", type=Path, default=DEFAULT_CWRU, help="folder of the CWRU .mat files")
    ap.add_argument("--methods", nargs="+", default=["cpw", "cpw,drs", "drs", "raw"])
    ap.add_argument("--ies", action="store_true", help="also the IES ball-evidence count")
    args = ap.parse_args(argv)
    if not args.cwru.is_dir():
        print(f"bench_machine: no CWRU folder at {args.cwru}", file=sys.stderr)
        return 2
    from classify.models.machine import parse_methods

    out = {"cwru": str(args.cwru), "runs": [run(args.cwru, parse_methods(m)) for m in args.methods]}
    if args.ies:
        out["ies"] = ies_ball_evidence(args.cwru)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
