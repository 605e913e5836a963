"""``frbd benchmark``: model-based versus neural classifiers (:mod:`classify.evaluation.benchmark`).

A real recording that cannot be loaded or diagnosed is skipped and listed (results.json
``skipped_records`` and ``notes``, report.md) and the benchmark goes on. Exit codes: 0 every real
recording used and diagnosed; 1 some skipped or failed (or the first one with ``--fail-fast``); 2
bad usage (one line ``frbd: error: ...`` through the ``frbd`` group's error handling).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from frbd_data.cli import echo_json, physics_option


def _summary_lines(out: dict) -> list[str]:
    from classify.evaluation.benchmark import _row_label, mean_std

    res = out["results"]
    rows = list(dict.fromkeys(_row_label(r) for r in res))
    clfs = list(dict.fromkeys(r["classifier"] for r in res))
    by = {(_row_label(r), r["classifier"]): r for r in res}
    w = max(len(s) for s in rows)
    cw = max(13, *(len(c) for c in clfs))
    seeds = out.get("seeds") or []
    lines = [
        f"accuracy per recording, mean ± std over seeds {', '.join(map(str, seeds))}",
        f"{'scenario [target]':{w}s} " + " ".join(f"{c:>{cw}s}" for c in clfs),
    ]
    for s in rows:
        cells = []
        for c in clfs:
            r = by.get((s, c))
            cells.append(f"{'':>{cw}s}" if r is None or r["accuracy"] is None else mean_std(r).rjust(cw))
        lines.append(f"{s:{w}s} " + " ".join(cells))
    return lines


@click.command("benchmark")
@click.argument("config", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--report",
    "report_dir",
    type=click.Path(path_type=Path, file_okay=False),
    required=True,
    help="Report folder: results.json, report.md, confusion/*.png, models/, sims/ (the corpora cache).",
)
@click.option("--quick", is_flag=True, help="The config's quick settings: small corpora, few records.")
@click.option(
    "--data",
    "data_root",
    type=click.Path(path_type=Path),
    default=None,
    help="Folder of the real recordings (default: the config's root).",
)
@click.option("--classifiers", default=None, help="Comma-separated classifier names (default: the config's).")
@click.option(
    "--overwrite",
    is_flag=True,
    help="Replace an existing report; re-simulate a cached corpus that is stale or broken.",
)
@click.option("--json", "as_json", is_flag=True, help="Print results.json to stdout.")
@click.option(
    "--fail-fast",
    is_flag=True,
    help="Stop at the first real recording that cannot be loaded or diagnosed (exit 1) instead of "
    "skipping and listing it.",
)
@physics_option(
    default=None,
    extra_help=" Default: the config's physics (v1 unless it says otherwise); corpora of another "
    "physics than v1 are cached apart from the v1 ones.",
)
def benchmark(config, report_dir, quick, data_root, classifiers, overwrite, as_json, fail_fast, physics):
    """Benchmark every classifier of CONFIG: sim->real per target (with and without unsupervised
    domain adaptation), leak-free real->real splits (fault size, load, recording), noise
    robustness and the model-variant ablation; every trained result is a mean ± std over the
    config's seeds.

    Simulated corpora are generated with frbd sweep into REPORT/sims (reused on a rerun);
    the report gives accuracy and macro-F1 per scenario and classifier, per class and per
    recording. Progress bars go to stderr when it is a terminal.

    A real recording that cannot be loaded (unreadable, truncated, no such channel) or cut into
    windows is skipped and listed in results.json (skipped_records, notes) and report.md; one
    whose diagnosis fails in a scenario is listed there with its reason and not counted in the
    accuracy. The benchmark goes on.

    Exit codes: 0 every real recording used and diagnosed; 1 some skipped or failed (listed; with
    --fail-fast the first one stops the run); 2 bad usage, one line 'frbd: error: ...'.
    """
    from classify.evaluation.benchmark import run_benchmark
    from frbd_data.recordings.loaders import RecordingFailedError

    names = None
    if classifiers is not None:
        names = [c.strip().lower() for c in classifiers.split(",") if c.strip()]
    try:
        out = run_benchmark(
            config,
            report_dir,
            quick=quick,
            progress=sys.stderr.isatty(),
            data_root=data_root,
            classifiers=names,
            overwrite=overwrite,
            fail_fast=fail_fast,
            physics=physics,
        )
    except RecordingFailedError as exc:  # --fail-fast: a recording failed, not the usage
        click.echo(f"frbd: error: {exc}", err=True)
        sys.exit(1)
    if as_json:
        echo_json(out)
    else:
        for line in _summary_lines(out):
            click.echo(line)
        for note in out["notes"][:-1]:
            click.echo(f"note: {note}")
        n_skipped = len(out["skipped_records"])
        click.echo(
            f"{len(out['records'])} real recordings used, {n_skipped} skipped; "
            f"{out['n_failed'] - n_skipped} failed diagnoses over all scenarios"
            + (" (listed in the report)" if out["n_failed"] else "")
        )
        click.echo(f"time: {out['timings_s']['total']:.1f} s")
        click.echo(f"report: {report_dir / 'report.md'}")
        click.echo(f"results: {report_dir / 'results.json'}")
    if out["n_failed"]:
        sys.exit(1)
