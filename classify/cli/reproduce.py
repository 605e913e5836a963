"""``frbd reproduce paper``: regenerate the paper's results (:mod:`classify.reproduce.paper`)."""

from __future__ import annotations

from pathlib import Path

import click

from frbd_data.cli import FrbdGroup, physics_option


@click.group("reproduce", cls=FrbdGroup)
def reproduce() -> None:
    """Regenerate published results from the model."""


@reproduce.command("paper", short_help="Wang et al., Machines 2025: tables and figures beside the paper.")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    required=True,
    help="Output folder for the PNG figures, CSV tables, report.md and claims.json.",
)
@click.option("--quick", is_flag=True, help="1 s signals and one seed (a test run, under 2 minutes).")
@click.option(
    "--cwru",
    "cwru_root",
    type=click.Path(),
    default=None,
    help="CWRU folder (default ../shared/data/cwru when it exists; real-data parts skipped otherwise).",
)
@click.option(
    "--benchmark",
    "benchmark_dir",
    type=click.Path(),
    default=None,
    help="A frbd benchmark report folder (with results.json) for the Sec. 3.3 comparison.",
)
@click.option("--overwrite", is_flag=True, help="Write into a non-empty --out folder.")
@physics_option()
def paper(out_dir, quick, cwru_root, benchmark_dir, overwrite, physics):
    """Wang et al. (Machines 2025): Tables 3-4, Figs. 5-7 and 9-13, Sec. 3.3, each beside the paper.

    Writes figures, tables, report.md and claims.json (claim, paper, frbd, holds, why,
    contradicted_by) to --out.
    """
    from classify.reproduce.paper import reproduce_paper

    res = reproduce_paper(
        Path(out_dir),
        quick=quick,
        cwru_root=cwru_root,
        progress=True,
        benchmark_dir=benchmark_dir,
        overwrite=overwrite,
        physics=physics,
    )
    claims = res["claims"]
    click.echo(
        f"{res['n_holds']} of {len(claims)} claims hold, {res['n_contradicted']} more contradicted by the "
        f"paper's own numbers or the real records ({'quick' if quick else 'full'} run, "
        f"physics {physics}, "
        f"{res['elapsed_s']:.0f} s)"
    )
    for c in claims:
        tag = "holds" if c["holds"] else ("FAILS, contradicted" if c["contradicted_by"] else "FAILS")
        click.echo(f"  [{tag}] {c['claim']}")
    click.echo(f"report: {Path(out_dir) / 'report.md'}")
