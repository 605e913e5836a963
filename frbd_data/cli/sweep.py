"""``frbd sweep`` and ``frbd dataset``: simulate sweeps into datasets, inspect and verify them.

Only this module (and :mod:`frbd_data.cli`) prints or exits; user errors are raised as
:class:`~frbd_data.errors.FrbdError` and reported by the ``frbd`` group as one line, exit 2. A
simulation that raises does not stop ``frbd sweep``: it is listed (manifest, summary) and the
command exits 1.
"""

from __future__ import annotations

import sys

import click

from frbd_data.cli import FrbdGroup, echo_json


@click.command("sweep")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Dataset folder.")
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a config field by its dotted path (value parsed as YAML), e.g. --set duration_s=0.25 "
    "--set model.races=rigid --set sweep.0.samples=10. Repeatable.",
)
@click.option(
    "--calibration",
    type=click.Path(dir_okay=False),
    default=None,
    metavar="FRAGMENT",
    help="Merge a calibration fragment of 'frbd calibrate' (YAML) into CONFIG (instead of its "
    "calibration: key).",
)
@click.option(
    "--workers", type=click.IntRange(min=1), default=None, help="Local worker processes [all cores]."
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on a Dask cluster: its scheduler address (tcp://host:8786), or local:N for a local "
    "cluster of N worker processes.",
)
@click.option("--overwrite", is_flag=True, help="Replace a dataset of another config in --out.")
@click.option("--dry-run", is_flag=True, help="Validate and print the plan; simulate nothing.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON object.")
@click.option(
    "--fail-fast",
    is_flag=True,
    help="Stop at the first simulation that raises (exit 1) instead of recording it and going on.",
)
def sweep(config, out, overrides, calibration, workers, scheduler, overwrite, dry_run, as_json, fail_fast):
    """Simulate the sweep of CONFIG (YAML) into the dataset folder --out.

    The dataset has the layout of the bearing-datasets package (manifest.json, metadata.parquet,
    signals/part-*.parquet). Rerunning the same command after an interruption completes it;
    the result is the same, bit for bit, whatever the number of workers or the executor.

    A simulation that raises (e.g. a defect longer than half its race) does not stop the sweep:
    it is listed with its index, case parameters and reason (in the summary and in the manifest,
    frbd.failed_simulations), the others are written. Rerunning the same command retries only
    the failed (and missing) simulations; the others keep their bytes.

    Exit codes: 0 every simulation written; 1 some simulations failed (listed; with --fail-fast
    the first one stops the run; when all fail no dataset is written); 2 bad usage (invalid
    config, another dataset in --out ...), one line 'frbd: error: ...'.
    """
    from frbd_data.datasets.config import load_config
    from frbd_data.datasets.store import SimulationFailedError
    from frbd_data.datasets.sweep import expand, run_sweep

    _, spec = load_config(config, overrides, calibration)
    if dry_run:
        sims = expand(spec)
        n_parts = -(-len(sims) // spec.part_size)
        blocks = {}
        for s in sims:
            blocks[s.block] = blocks.get(s.block, 0) + 1
        plan = {
            "dataset": spec.name,
            "config_sha256": spec.config_sha256,
            "simulations": len(sims),
            "signals": len(sims) * spec.signals_per_simulation,
            "samples_per_signal": spec.segment_samples,
            "parts": n_parts,
            "part_size": spec.part_size,
            "blocks": blocks,
        }
        if as_json:
            echo_json(plan)
        else:
            click.echo(
                f"{spec.name}: {plan['signals']} signals of {spec.segment_samples} samples from "
                f"{len(sims)} simulations in {n_parts} parts (config {spec.config_sha256[:12]})"
            )
            for name, n in blocks.items():
                click.echo(f"  {name}: {n} simulations")
        return
    try:
        report = run_sweep(
            spec, out, workers=workers, scheduler=scheduler, overwrite=overwrite, fail_fast=fail_fast
        )
    except SimulationFailedError as exc:  # --fail-fast, or every simulation failed: not the usage
        click.echo(f"frbd: error: {exc}", err=True)
        sys.exit(1)
    summary = {
        "out": str(report.path),
        "status": report.status,
        "signals": report.n_signals,
        "simulations": report.n_simulations,
        "n_failed": report.n_failed,
        "failed": list(report.failed),
        "parts": report.n_parts,
        "parts_written": report.parts_written,
        "parts_reused": report.parts_reused,
        "wall_s": round(report.wall_s, 3),
        "bytes": report.bytes,
    }
    if as_json:
        echo_json(summary)
    elif report.status == "complete":
        click.echo(f"{out}: already complete ({report.n_signals} signals); nothing to do")
    else:
        for f in report.failed:
            click.echo(f"failed: {f['where']}: {f['error']}")
        rate = report.n_signals / report.wall_s if report.wall_s > 0 else float("inf")
        resumed = f", {report.parts_reused} parts kept from an earlier run" if report.parts_reused else ""
        click.echo(
            f"{out}: {report.n_signals} signals in {report.n_parts} parts, {report.bytes / 1e6:.1f} MB, "
            f"{report.wall_s:.1f} s ({rate:.1f} signals/s){resumed}"
        )
        click.echo(
            f"{report.n_simulations - report.n_failed}/{report.n_simulations} simulations written; "
            f"{report.n_failed} failed" + (" (listed above; rerun to retry them)" if report.n_failed else "")
        )
    if report.n_failed:
        sys.exit(1)


@click.group("dataset", cls=FrbdGroup)
def dataset() -> None:
    """Inspect and check datasets written by frbd sweep."""


@dataset.command("info")
@click.argument("path", type=click.Path(file_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def dataset_info(path, as_json):
    """Summary of the dataset in PATH: signals, parts, config, versions, label counts."""
    from frbd_data.datasets.store import open_dataset

    ds = open_dataset(path)
    man, meta = ds.manifest, ds.metadata
    info = man.get("frbd", {})
    counts = {
        col: {str(k): int(v) for k, v in meta[col].value_counts().sort_index().items()}
        for col in ("fault_type", "sim_variant", "sim_block")
        if col in meta.columns
    }
    summary = {
        "dataset": man["dataset"],
        "path": str(ds.path),
        "signals": int(man["n_signals"]),
        "recordings": int(man["n_recordings"]),
        "parts": len(info.get("parts", [])),
        "bytes": sum(p["bytes"] for p in info.get("parts", [])),
        "samples_per_signal": sorted({int(n) for n in meta["n_samples"]}) if "n_samples" in meta else [],
        "fs_hz": sorted({float(f) for f in meta["fs"]}) if "fs" in meta else [],
        "signal_dtype": info.get("signal_dtype"),
        "config_sha256": info.get("config_sha256"),
        "built_at": man.get("built_at"),
        "provenance": info.get("provenance"),
        "failed_simulations": len(info.get("failed_simulations") or []),
        "counts": counts,
    }
    if as_json:
        echo_json(summary)
        return
    prov = summary["provenance"] or {}
    click.echo(f"{summary['dataset']} ({summary['path']})")
    click.echo(
        f"  {summary['signals']} signals, {summary['parts']} parts, {summary['bytes'] / 1e6:.1f} MB "
        f"({summary['signal_dtype']}), samples per signal {summary['samples_per_signal']}, fs "
        f"{summary['fs_hz']} Hz"
    )
    click.echo(f"  config {str(summary['config_sha256'])[:12]}, built {summary['built_at']}")
    if summary["failed_simulations"]:
        click.echo(
            f"  {summary['failed_simulations']} simulation(s) failed (manifest frbd.failed_simulations); "
            "rerun the sweep to retry them"
        )
    click.echo("  " + ", ".join(f"{k} {v}" for k, v in prov.items()))
    for col, c in counts.items():
        click.echo(f"  {col}: " + ", ".join(f"{k} {v}" for k, v in c.items()))


@dataset.command("verify")
@click.argument("path", type=click.Path(file_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def dataset_verify(path, as_json):
    """Check every part of the dataset in PATH against the checksums in its manifest.

    Exit code 0 when everything matches, 1 when a part or the metadata is missing, changed or
    corrupted (each problem on its own line).
    """
    from frbd_data.datasets.store import verify

    report = verify(path)
    if as_json:
        echo_json(
            {
                "path": str(report.path),
                "ok": report.ok,
                "parts": report.n_parts,
                "signals": report.n_signals,
                "problems": list(report.problems),
            }
        )
    elif report.ok:
        click.echo(f"{path}: ok ({report.n_parts} parts, {report.n_signals} signals)")
    else:
        for p in report.problems:
            click.echo(f"{path}: {p}", err=True)
    if not report.ok:
        sys.exit(1)
