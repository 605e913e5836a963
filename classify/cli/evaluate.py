"""``frbd evaluate``: diagnose every recording of a dataset and score the diagnoses.

A recording that cannot be loaded or diagnosed is a row of the table (and of the JSON and the
report) with its one-line reason, and the run goes on; the exit code says how it went:

* 0: every recording was diagnosed;
* 1: some recordings failed (listed); with ``--fail-fast``, the first one stops the run;
* 2: bad usage (unknown dataset or classifier, missing folder, a folder without recordings, bad
  option values): one line ``frbd: error: ...`` through the ``frbd`` group's error handling.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import click

from classify.cli import method_option
from frbd_data.cli import echo_json
from frbd_data.errors import FrbdError, UnknownNameError, check_output_path
from frbd_data.recordings.loaders import RecordingFailedError

EVAL_DATASETS = ("cwru", "mfpt", "sim", "generic", "datasets")
#: Datasets whose recordings have several sensors: with ``--channel auto`` each is a machine.
MACHINE_DATASETS = ("cwru", "datasets")

#: Exit codes of the batch commands (``frbd evaluate``, ``frbd calibrate``, ``frbd benchmark``).
EXIT_OK, EXIT_SOME_FAILED, EXIT_USAGE = 0, 1, 2


@click.command("evaluate")
@click.argument("dataset")
@click.argument("root", metavar="SOURCE", type=click.Path(path_type=Path))
@click.option(
    "--classifier",
    default="rules",
    show_default=True,
    help="rules, or a model file written by frbd train.",
)
@click.option(
    "--channel",
    default="auto",
    show_default=True,
    help="auto: diagnose each machine from all its sensors (which bearing is faulty, and how); or one "
    "CWRU channel DE, FE or BA, diagnosed alone; datasets: each = every signal alone, scored for the "
    "bearing its sensor measures.",
)
@click.option(
    "--root",
    "datasets_root",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="datasets: the folder of bearing-datasets builds SOURCE is named in [$BEARING_DATASETS_ROOT, "
    "or bearing-datasets' saved root].",
)
@click.option(
    "--where",
    "where",
    multiple=True,
    metavar="COLUMN=VALUE",
    help="datasets: keep the signals whose metadata COLUMN equals VALUE (COLUMN!=VALUE excludes; "
    "VALUE may be a,b); repeatable, all must hold. E.g. --where fs=12000 --where channel=DE.",
)
@click.option(
    "--window-s", type=float, default=None, help="Analysis window in s [default: 1, or the model's]."
)
@click.option(
    "--resample",
    "resample",
    default="auto",
    show_default=True,
    help="auto (mixed rates -> the most common one), none, or a rate in Hz.",
)
@click.option(
    "--trust-pickle",
    is_flag=True,
    help="Load a --classifier pickle (joblib) file; unpickling runs any code the file holds, so only for "
    "files you made. .skops and .safetensors files need no trust.",
)
@method_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option(
    "--report",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="Write a Markdown report (an existing file is kept unless --overwrite).",
)
@click.option("--overwrite", is_flag=True, help="Let --report replace an existing file.")
@click.option(
    "--fail-fast",
    is_flag=True,
    help="Stop at the first recording that cannot be loaded or diagnosed (exit 1) instead of listing it.",
)
def evaluate(
    dataset,
    root,
    classifier,
    channel,
    datasets_root,
    where,
    window_s,
    resample,
    trust_pickle,
    method,
    as_json,
    report,
    overwrite,
    fail_fast,
):
    """Diagnose every recording of DATASET in SOURCE and score the diagnoses.

    DATASET: cwru, mfpt (SOURCE: the folder of their .mat files), sim (a ``frbd sweep`` folder),
    generic (every self-describing .parquet file under SOURCE, e.g. from ``frbd simulate``) or
    datasets (SOURCE: a dataset built by bearing-datasets, by name in --root or by folder; each
    signal is diagnosed with its own rate, speed and fault orders, selected with --where).

    With --channel auto (the default) each recording is a machine: every sensor is analysed with
    the fault orders of every bearing of the machine (CWRU: DE at the 6205-2RS, FE at the 6203-2RS,
    BA a witness; a build's recording: its signals, each at the bearing its sensor location names),
    and the verdict names the faulty bearing and the fault, or says every bearing is healthy. The
    scores: machine level (right bearing and right fault), per bearing, and false alarms (healthy
    bearings called faulty, on every record). With --channel DE, FE or BA one CWRU channel is
    diagnosed alone and scored against the file's label; with --channel each every signal of a
    build is diagnosed alone and scored against the bearing its sensor measures (a sensor at a
    healthy bearing must say normal; the groups report it apart, with its false alarms).
    --classifier is ``rules`` or a
    model file from ``frbd train``: each recording's decision is then the class of the
    highest mean window probability, and --window-s defaults to the model's training window.

    Prints a per-recording table (file, truth, prediction, evidence), the accuracy and the
    confusion matrix (rows: truth, columns: prediction). A progress bar goes to stderr when it
    is a terminal.

    A recording that cannot be loaded (unreadable, truncated, unsupported, no such channel) or
    diagnosed (too short to resolve the cage frequency, a rate too low ...) does not stop the
    run: it is a row with prediction FAILED and its reason (in --json: ``prediction`` null and
    ``error``), and it is not counted in the accuracy, which is over the diagnosed recordings.
    Recordings labelled 'unknown' or 'bearing' (a fault whose element the dataset does not name)
    are diagnosed and listed, not scored.

    MFPT: the test-rig files are the NICE bearing; of the three real-world examples only
    IntermediateSpeedBearing.mat carries its bearing rates (its own fault frequencies, label
    'bearing'), OilPumpBearing.mat and PlanetBearing.mat are listed as not diagnosable (MFPT
    publishes neither their geometry nor their fault frequencies). The '5 - Analyses' folder is
    skipped.

    Exit codes: 0 every recording diagnosed; 1 some recordings failed (listed; with --fail-fast,
    the first one stops the run); 2 bad usage (unknown dataset or classifier, missing folder, a
    folder without recordings, bad option values), one line 'frbd: error: ...'.
    """
    from classify.evaluation.evaluate import evaluate_recordings

    ds = str(dataset).strip().lower()
    if ds not in EVAL_DATASETS:
        raise UnknownNameError("dataset", dataset, list(EVAL_DATASETS))
    if ds != "datasets":
        for opt, v in (("--root", datasets_root), ("--where", where)):
            if v:
                raise FrbdError(f"{opt} applies to 'frbd evaluate datasets' only")
    from classify.models.machine import METHODS, parse_methods

    methods = parse_methods(method)
    clf = _resolve_classifier(classifier, trust_pickle=trust_pickle)
    if not isinstance(clf, str) and methods != ("cpw",):
        raise FrbdError("--method applies to the rules, not to a trained --classifier")
    if window_s is None:
        trained = getattr(clf, "training_", None) or {}
        window_s = float(trained.get("window_s", 1.0)) if not isinstance(clf, str) else 1.0
    if report is not None:
        check_output_path(report, overwrite, "report")
    rs = str(resample).strip().lower()
    if rs == "auto":
        resample_hz = "auto"
    elif rs == "none":
        resample_hz = None
    else:
        try:
            resample_hz = float(rs)
        except ValueError:
            raise FrbdError(f"--resample must be auto, none or a rate in Hz, got {resample!r}") from None
        if not math.isfinite(resample_hz) or resample_hz <= 0:
            raise FrbdError(f"--resample must be a rate > 0 Hz, got {resample!r}")
    progress = sys.stderr.isatty()
    t0 = time.perf_counter()
    if str(channel).strip().lower() == "auto" and ds in MACHINE_DATASETS:
        _evaluate_machines(ds, root, datasets_root, where, clf, window_s, resample_hz, progress, fail_fast,
                           as_json, report, overwrite, t0, methods)  # fmt: skip
        return
    try:
        if ds == "datasets":
            recs, resample_hz = _built_signals(root, datasets_root, where, channel, resample_hz)
        else:
            recs = _load_dataset(ds, root, channel, progress, errors="raise" if fail_fast else "keep")
        if clf == "rules" and methods != ("cpw",):
            from classify.models.rules import EnvelopeRuleClassifier

            clf = EnvelopeRuleClassifier(**METHODS[methods[0]])  # one channel: the first method
        ev = evaluate_recordings(
            recs,
            classifier=clf,
            window_s=window_s,
            resample_hz=resample_hz,
            progress=progress,
            fail_fast=fail_fast,
            keep_signals=False,
        )
    except RecordingFailedError as exc:  # --fail-fast: a recording failed, not the usage
        click.echo(f"frbd: error: {exc}", err=True)
        sys.exit(EXIT_SOME_FAILED)
    wall = time.perf_counter() - t0
    if report is not None:
        _write_report(report, ev, ds, root, wall, overwrite)
    _emit(ev, ds, root, wall, as_json, report, _print_evaluation)


def _emit(ev, ds: str, root, wall: float, as_json: bool, report, print_table) -> None:
    """The JSON object (``--json``) or the printed table, then exit 1 when some recordings failed."""
    if as_json:
        d = ev.to_dict()
        d.update(dataset=ds, root=str(root), wall_time_s_total=wall)
        d["exit_code"] = EXIT_SOME_FAILED if ev.n_failed else EXIT_OK
        if report is not None:
            d["report"] = str(report)
        echo_json(d)
    else:
        print_table(ev, wall)
        if report is not None:
            click.echo(f"report: {report}")
    if ev.n_failed:
        sys.exit(EXIT_SOME_FAILED)


def _resolve_classifier(value: str, *, trust_pickle: bool = False):
    """'rules', or the model in file ``value`` (a pickle only with ``trust_pickle``); other names give
    a one-line error."""
    from classify.models.classifiers import CLASSIFIER_NAMES, load_model

    name = str(value).strip()
    if name.lower() == "rules":
        return "rules"
    p = Path(name)
    if p.is_file():
        return load_model(p, trust_pickle=trust_pickle)
    if name.lower() in CLASSIFIER_NAMES:
        raise FrbdError(
            f"classifier {name!r} must be trained first: frbd train {name.lower()} DATASET --out MODEL, "
            "then pass --classifier MODEL"
        )
    if p.suffix or os.sep in name or "/" in name or p.exists():
        raise FrbdError(f"model file '{p}' does not exist or is not a file")
    raise UnknownNameError("classifier", name, ["rules", "<model file>", *CLASSIFIER_NAMES[1:]])


def _load_dataset(ds: str, root: Path, channel: str, progress: bool, errors: str = "keep"):
    """The recordings of dataset ``ds`` under ``root``: Recording objects and, with ``errors="keep"``,
    :class:`~frbd_data.recordings.loaders.LoadFailure` rows for the files that cannot be loaded.

    Raises FrbdError for bad usage (missing folder, no file of the dataset, a channel that does not
    apply); with ``errors="raise"``, RecordingFailedError at the first file that cannot be loaded.
    """
    from frbd_data.recordings.loaders import (
        LoadFailure,
        load_cwru_dir,
        load_each,
        load_mfpt_dir,
        load_recording,
    )

    if ds == "sim":
        from classify.features.windowing import dataset_recordings

        if str(channel).lower() != "auto":
            raise FrbdError(f"--channel {channel!r} does not apply to simulated datasets")
        return dataset_recordings(root)
    if ds == "generic":
        if not root.is_dir():
            raise FrbdError(f"folder '{root}' does not exist or is not a folder")
        files = sorted(p for p in root.rglob("*") if p.suffix.lower() in (".parquet", ".pq") and p.is_file())
        if not files:
            raise FrbdError(f"no .parquet file under '{root}' (generic evaluation needs labelled Parquet)")
        return load_each(
            files,
            lambda p: load_recording(p, "generic", channel),
            errors=errors,
            failure=lambda p, reason: LoadFailure(
                str(p), reason, "generic", recording_id=f"generic/{p.stem}", label=p.stem
            ),
            progress=progress,
            desc="loading",
        )
    if ds == "cwru":
        # an explicit channel: a file without it (no BA in the normal records, no FE in 3001-3008) is
        # a failed recording with that reason
        return load_cwru_dir(root, channel=channel, progress=progress, errors=errors)
    if str(channel).lower() != "auto":
        if not root.is_dir():
            raise FrbdError(f"MFPT folder '{root}' does not exist or is not a folder")
        raise FrbdError(f"--channel {channel!r} does not apply to MFPT files (one channel each)")
    return load_mfpt_dir(root, errors=errors, progress=progress)


class _Counted:
    """An iterable with a known length (so that the progress bar knows its total)."""

    def __init__(self, iterable, n: int) -> None:
        self._iterable, self._n = iterable, n

    def __iter__(self):
        return iter(self._iterable)

    def __len__(self) -> int:
        return self._n


def _built_signals(source: Path, datasets_root, where, channel: str, resample_hz):
    """The signals of a bearing-datasets build, read one at a time: Recording objects, and
    LoadFailure rows (with their truth and scoring group) for those that cannot be diagnosed; and
    the rate to resample to ('auto': the most common rate of the selected signals, from the
    metadata)."""
    from frbd_data.recordings.built import open_built
    from frbd_data.recordings.loaders import LoadFailure

    if str(channel).lower() != "each":
        raise FrbdError(
            f"--channel {channel!r} does not apply to builds (auto: each recording a machine; each: every "
            f"signal alone); select one channel with --where channel={channel} --channel each"
        )
    built = open_built(source, root=datasets_root, where=list(where))
    if built.excluded:
        left = ", ".join(f"{n} {q}" for q, n in built.excluded.items())
        click.echo(
            f"frbd: note: left out {left} signal(s), not vibration (select with --where quantity=...)",
            err=True,
        )
    if resample_hz == "auto":
        fs = built.metadata["fs"].astype(float)
        resample_hz = float(fs.mode().iloc[0]) if fs.nunique() > 1 else None

    def items():
        for s in built.iter_signals():
            if s.ok:
                yield s.recording
            else:
                yield LoadFailure(
                    s.file, f"{s.signal_id}: {s.error}", built.name, recording_id=s.recording_id,
                    label=s.label, fault_type=s.truth, extra=dict(s.extra),
                )  # fmt: skip

    return _Counted(items(), len(built)), resample_hz


def _print_evaluation(ev, wall: float) -> None:
    rows = ev.rows()
    files = [str(r["file"]) for r in rows]
    if len(set(files)) < len(files):  # several signals of one file (a build): name them by id
        for r in rows:
            r["file"] = str(r["recording_id"] or r["file"])
    w = max(8, *(len(str(r["file"])) for r in rows))
    click.echo(f"{'file':{w}s} {'truth':16s} {'prediction':16s} {'ok':2s}  evidence")
    for r in rows:
        if r["prediction"] is None:
            pred, ok, text = "FAILED", "--", f"{r['stage']} error: {r['error']}"
        else:
            pred, text = r["prediction"], r["evidence"]
            ok = ("ok" if r["correct"] else "--") if r["scored"] else "  "
            if not r["scored"]:
                text = f"not scored (label {r['truth']}); {text}"
        click.echo(f"{r['file']:{w}s} {r['truth']:16s} {pred:16s} {ok:2s}  {text}")
    _print_failures(ev)
    click.echo(f"{ev.summary().replace('accuracy ', 'accuracy: ', 1)}")
    cm = ev.confusion
    if len(ev.scored_table):
        click.echo("confusion matrix (rows: truth, columns: prediction):")
        cw = max(len(c) for c in cm.columns) + 1
        click.echo(" " * 17 + "".join(f"{c:>{cw}s}" for c in cm.columns))
        for c, row in cm.iterrows():
            click.echo(f"{c:16s} " + "".join(f"{int(v):>{cw}d}" for v in row.values))
        click.echo("groups (correct/n, accuracy, false alarms: normal truth diagnosed faulty):")
        for _, g in ev.groups().iterrows():
            click.echo(
                f"  {g['group']:52s} {int(g['correct']):3d}/{int(g['n']):<3d} {g['accuracy']:.3f}"
                f"  false alarms {int(g['false_alarms'])}"
            )
    click.echo(f"time: {wall:.1f} s ({ev.wall_time_s:.1f} s diagnosing)")


def _write_report(path: Path, ev, ds: str, root: Path, wall: float, overwrite: bool) -> None:
    t = ev.scored_table
    lines = [
        f"# frbd evaluate {ds}: "
        + ("rule-based diagnoser" if ev.settings.get("classifier") == "rules" else ev.settings["classifier"]),
        "",
        f"- root: `{root}`",
        f"- recordings: {ev.n_recordings}; {ev.summary()}",
        f"- wall time: {wall:.1f} s",
        "- settings: " + ", ".join(f"{k}={v}" for k, v in ev.settings.items()),
    ]
    if ev.failures:
        lines += [
            "",
            f"## Failed recordings ({ev.n_failed})",
            "",
            "Not diagnosed, not counted in the accuracy.",
            "",
            "| file | truth | stage | reason |",
            "|---|---|---|---|",
        ]
        for f in ev.failures:
            lines.append(f"| {f.file} | {f.truth} | {f.stage} | {_md(f.error)} |")
    lines += [
        "",
        "## Groups",
        "",
        "| group | correct | n | accuracy | false alarms | missed |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    if len(t):
        for _, g in ev.groups().iterrows():
            lines.append(
                f"| {g['group']} | {int(g['correct'])} | {int(g['n'])} | {g['accuracy']:.3f} | "
                f"{int(g['false_alarms'])} | {int(g['missed'])} |"
            )
    cm = ev.confusion
    lines += [
        "",
        "## Confusion matrix (rows: truth, columns: prediction)",
        "",
        "| truth \\ prediction | " + " | ".join(cm.columns) + " |",
        "|---|" + "---:|" * len(cm.columns),
    ]
    for c, row in cm.iterrows():
        lines.append(f"| {c} | " + " | ".join(str(int(v)) for v in row.values) + " |")
    lines += [
        "",
        "## Per recording",
        "",
        "| file | label | truth | prediction | ok | rule | evidence |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in ev.rows():
        if r["prediction"] is None:
            lines.append(
                f"| {r['file']} | {r['label']} | {r['truth']} | FAILED | - | - | "
                f"{r['stage']} error: {_md(r['error'])} |"
            )
            continue
        ok = ("yes" if r["correct"] else "no") if r["scored"] else "not scored"
        lines.append(
            f"| {r['file']} | {r['label']} | {r['truth']} | {r['prediction']} | {ok} | {r['rule']} | "
            f"{_md(r['evidence'])} |"
        )
    text = "\n".join(lines) + "\n"
    # write next to the target, then rename: a failed write never leaves a half report
    check_output_path(path, overwrite, "report")  # again: the file may have appeared meanwhile
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _md(text) -> str:
    """A table cell: no '|' and no line break."""
    return str(text).replace("|", "/").replace("\n", " ")


def _evaluate_machines(ds, root, datasets_root, where, clf, window_s, resample_hz, progress, fail_fast,
                       as_json, report, overwrite, t0, methods=("cpw",)) -> None:  # fmt: skip
    """``--channel auto``: every recording a machine; prints or writes the machine-level scores."""
    from classify.evaluation.machines import evaluate_machines

    try:
        machines, rate = _machines(ds, root, datasets_root, where, progress, fail_fast, resample_hz)
        ev = evaluate_machines(
            machines,
            classifier=None if isinstance(clf, str) else clf,
            window_s=window_s,
            resample_hz=rate,
            methods=methods,
            progress=progress,
            fail_fast=fail_fast,
        )
    except RecordingFailedError as exc:
        click.echo(f"frbd: error: {exc}", err=True)
        sys.exit(EXIT_SOME_FAILED)
    wall = time.perf_counter() - t0
    if report is not None:
        _write_machine_report(report, ev, ds, root, wall, overwrite)
    _emit(ev, ds, root, wall, as_json, report, _print_machine_evaluation)


def _mode_rate(rates) -> float | None:
    import numpy as np

    values, counts = np.unique([float(r) for r in rates], return_counts=True)
    return float(values[np.argmax(counts)]) if len(values) > 1 else None


def _machines(ds, root, datasets_root, where, progress, fail_fast, resample_hz):
    """The machines of the dataset, read one at a time, and the rate to resample them to."""
    from frbd_data.recordings.loaders import LoadFailure
    from frbd_data.recordings.machine import iter_cwru_machines, machines_of_built

    errors = "raise" if fail_fast else "keep"
    if ds == "cwru":
        from frbd_data.recordings.loaders import cwru_files, cwru_table

        paths = cwru_files(root)
        table = cwru_table().set_index("file_number")
        rate = resample_hz
        if resample_hz == "auto":
            rate = _mode_rate(table.loc[[int(p.stem) for p in paths], "fs_hz"])
        return _Counted(iter_cwru_machines(paths, errors=errors), len(paths)), rate
    if ds == "datasets":
        from frbd_data.recordings.built import open_built

        built = open_built(root, root=datasets_root, where=list(where))
        if built.excluded:
            left = ", ".join(f"{n} {q}" for q, n in built.excluded.items())
            click.echo(
                f"frbd: note: left out {left} signal(s), not vibration (select with --where quantity=...)",
                err=True,
            )
        rate = resample_hz
        if resample_hz == "auto":
            rate = _mode_rate(built.metadata["fs"].astype(float))
        n = int(built.metadata["recording_id"].nunique()) if "recording_id" in built.metadata else len(built)

        def items():
            from frbd_data.recordings.machine import _built_recording_id

            for item in machines_of_built(built.iter_recordings()):
                if getattr(item, "ok", True):
                    yield item
                else:  # a recording with a signal that cannot be diagnosed: one failed row
                    rid = _built_recording_id(item)
                    yield LoadFailure(
                        item.file, f"{item.signal_id}: {item.error}", built.name,
                        recording_id=f"{built.name}/{rid}", label=item.label,
                        fault_type=item.machine_fault_type, extra=dict(item.extra),
                    )  # fmt: skip

        return _Counted(items(), n), rate
    raise FrbdError(f"dataset {ds!r} has one sensor per recording: it is evaluated channel by channel")


def _print_failures(ev) -> None:
    click.echo("")
    if ev.failures:
        click.echo(f"failed recordings ({ev.n_failed}):")
        for f in ev.failures:
            click.echo(f"  {f.file}: {f.error}")
        click.echo("")


def _print_machine_evaluation(ev, wall: float) -> None:
    rows = ev.rows()
    w = max(8, *(len(str(r["file"])) for r in rows))
    click.echo(f"{'file':{w}s} {'truth':22s} {'prediction':22s} {'ok':2s}  bearings (verdict)  evidence")
    for r in rows:
        truth = r["truth"] + (f"@{r['truth_bearing']}" if r.get("truth_bearing") else "")
        if r["prediction"] is None:
            click.echo(f"{r['file']:{w}s} {truth:22s} {'FAILED':22s} --  {r['stage']} error: {r['error']}")
            continue
        pred = r["prediction"] + (f"@{r['faulty_bearing']}" if r["faulty_bearing"] else "")
        ok = ("ok" if r["correct"] else "--") if r["scored"] else "  "
        bs = " ".join(f"{b['channel']}:{b['verdict'][:5]}" for b in r["bearings"])
        click.echo(f"{r['file']:{w}s} {truth:22s} {pred:22s} {ok:2s}  {bs}  {r['evidence'][:100]}")
    _print_failures(ev)
    click.echo(ev.summary())
    if len(ev.scored_table):
        cm = ev.confusion
        click.echo("confusion matrix of the machine verdict (rows: truth, columns: prediction):")
        cw = max(len(c) for c in cm.columns) + 1
        click.echo(" " * 17 + "".join(f"{c:>{cw}s}" for c in cm.columns))
        for c, row in cm.iterrows():
            click.echo(f"{c:16s} " + "".join(f"{int(v):>{cw}d}" for v in row.values))
    click.echo("groups (correct/n, accuracy; bearings: false alarms = healthy bearings called faulty):")
    for _, g in ev.groups().iterrows():
        fa = (
            ""
            if g["false_alarms"] is None or g["false_alarms"] != g["false_alarms"]
            else f"  false alarms {int(g['false_alarms'])}"
        )
        click.echo(f"  {g['group']:52s} {int(g['correct']):3d}/{int(g['n']):<3d} {g['accuracy']:.3f}{fa}")
    click.echo(f"time: {wall:.1f} s ({ev.wall_time_s:.1f} s diagnosing)")


def _write_machine_report(path: Path, ev, ds: str, root: Path, wall: float, overwrite: bool) -> None:
    lines = [
        f"# frbd evaluate {ds}: machine-level diagnosis ({ev.settings.get('classifier')})",
        "",
        f"- root: `{root}`",
        f"- recordings: {ev.n_recordings}; {ev.summary()}",
        f"- wall time: {wall:.1f} s",
        "- settings: " + ", ".join(f"{k}={v}" for k, v in ev.settings.items()),
        "",
        "## Groups",
        "",
        "| group | correct | n | accuracy | false alarms |",
        "|---|---:|---:|---:|---:|",
    ]
    for _, g in ev.groups().iterrows():
        fa = (
            ""
            if g["false_alarms"] is None or g["false_alarms"] != g["false_alarms"]
            else int(g["false_alarms"])
        )
        lines.append(f"| {g['group']} | {int(g['correct'])} | {int(g['n'])} | {g['accuracy']:.3f} | {fa} |")
    if ev.failures:
        lines += [
            "",
            f"## Failed recordings ({ev.n_failed})",
            "",
            "| file | truth | stage | reason |",
            "|---|---|---|---|",
        ]
        lines += [f"| {f.file} | {f.truth} | {f.stage} | {_md(f.error)} |" for f in ev.failures]
    lines += ["", "## Per recording", "",
              "| file | truth | prediction | faulty bearing | ok | bearings | evidence |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in ev.rows():
        if r["prediction"] is None:
            lines.append(
                f"| {r['file']} | {r['truth']} | FAILED | - | - | - | {r['stage']} error: {_md(r['error'])} |"
            )
            continue
        ok = ("yes" if r["correct"] else "no") if r["scored"] else "not scored"
        bs = ", ".join(f"{b['channel']} {b['verdict']} ({b['confidence']})" for b in r["bearings"])
        lines.append(
            f"| {r['file']} | {r['truth']}@{r['truth_bearing']} | {r['prediction']} | "
            f"{r['faulty_bearing']} | {ok} | "
            f"{bs} | {_md(r['evidence'])} |"
        )
    text = "\n".join(lines) + "\n"
    check_output_path(path, overwrite, "report")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
