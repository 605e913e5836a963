"""``frbd calibrate``: fit the simulator's transfer path and background to recordings of a machine.

A file that cannot be loaded or used is skipped with its reason (on stderr and in the fragment's
``calibration.skipped`` and notes) and the calibration proceeds on the others. Exit codes: 0 every
file used; 1 some skipped (the fragment is written), or the first bad file with ``--fail-fast``;
2 bad usage, or no file usable.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import click

__all__ = ["calibrate"]


@click.command("calibrate")
@click.argument("recordings", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--out", required=True, type=click.Path(path_type=Path, dir_okay=False), help="Fragment file (.yaml)."
)
@click.option("--dataset", default="auto", show_default=True, help="auto, cwru, mfpt or generic.")
@click.option(
    "--channel", default="auto", show_default=True, help="CWRU channel (DE, FE, BA) or generic column."
)
@click.option("--bearing", default=None, help="Bearing name or YAML file (generic files).")
@click.option("--rpm", "speed_rpm", type=float, default=None, help="Shaft speed in rpm (generic files).")
@click.option("--fs", "fs_hz", type=float, default=None, help="Sampling rate in Hz of generic files.")
@click.option(
    "--target-fs",
    "target_fs_hz",
    type=float,
    default=None,
    help="Sampling rate in Hz of the corpus to generate [the first recording's].",
)
@click.option(
    "--resonances",
    "n_resonances",
    type=click.IntRange(0, 8),
    default=3,
    show_default=True,
    help="Transfer-path resonances to estimate (0: keep the sensor's).",
)
@click.option(
    "--min-resonance-hz",
    type=float,
    default=1000.0,
    show_default=True,
    help="Lowest transfer-path resonance.",
)
@click.option(
    "--fault-db",
    nargs=2,
    type=float,
    default=(-6.0, 20.0),
    show_default=True,
    metavar="LOW HIGH",
    help="Range of the simulated fault response RMS re the background RMS (dB), as the gain axis.",
)
@click.option(
    "--noise-spread",
    type=click.FloatRange(min=1.0),
    default=1.2,
    show_default=True,
    help="The noise_std_m_s2 axis spans level/SPREAD .. level*SPREAD (1: fixed level).",
)
@click.option(
    "--part",
    nargs=2,
    type=click.FloatRange(0.0, 1.0),
    default=(0.0, 1.0),
    show_default=True,
    metavar="START END",
    help="Use only this part of every recording, as fractions of its length (0 0.5: the first half).",
)
@click.option(
    "--randomise",
    is_flag=True,
    help="Domain randomisation: write the fitted resonances, damping ratios and weights as axes "
    "around the fit (frequency x/1.25..x1.25, damping and weight x/2..x2) and the background "
    "shape's tilt (+-1.5 dB/octave above 1 kHz) and ripple (+-3 dB per octave knot).",
)
@click.option(
    "--background",
    "with_background",
    is_flag=True,
    help="Also write the recording itself (one healthy recording, its --part) as the corpus's "
    "recorded background: the sweep adds segments of it instead of Gaussian noise of its spectrum.",
)
@click.option("--plot", type=click.Path(path_type=Path, dir_okay=False), default=None, help="PNG of the fit.")
@click.option("--overwrite", is_flag=True, help="Replace an existing --out / --plot file.")
@click.option("--json", "as_json", is_flag=True, help="Print the fragment as one JSON object.")
@click.option(
    "--fail-fast",
    is_flag=True,
    help="Stop at the first file that cannot be loaded or used (exit 1) instead of skipping it.",
)
def calibrate(
    recordings,
    out,
    dataset,
    channel,
    bearing,
    speed_rpm,
    fs_hz,
    target_fs_hz,
    n_resonances,
    min_resonance_hz,
    fault_db,
    noise_spread,
    part,
    randomise,
    with_background,
    plot,
    overwrite,
    as_json,
    fail_fast,
):
    """Estimate transfer-path resonances, damping and background of a machine from RECORDINGS
    (a healthy one is enough) and write a sweep-config fragment to --out.

    Use it with `frbd sweep CONFIG --calibration FRAGMENT --out DIR` (or `calibration:
    FRAGMENT` in CONFIG) to simulate a corpus that looks like that machine.

    A file that cannot be loaded (unreadable, truncated, unsupported, no such channel) or used
    (not an acceleration, shorter than 0.25 s) is skipped: its reason goes to stderr and into the
    fragment (calibration.skipped, notes), and the calibration proceeds on the other files.

    Exit codes: 0 every file used; 1 some files skipped (the fragment is written), or with
    --fail-fast the first bad file stops the run; 2 bad usage or no file usable, one line
    'frbd: error: ...'.
    """
    from frbd_data.calibration import calibrate as fit_calibration
    from frbd_data.calibration import write_fragment
    from frbd_data.cli.inputs import load_one
    from frbd_data.errors import UnknownNameError, check_output_path
    from frbd_data.recordings.loaders import DATASETS, LoadFailure, RecordingFailedError, load_each

    check_output_path(out, overwrite, "calibration fragment", (".yaml", ".yml"))
    if plot is not None:
        check_output_path(plot, overwrite, "plot", (".png",))
    if dataset.strip().lower() not in DATASETS:
        raise UnknownNameError("dataset", dataset, list(DATASETS))
    try:
        loaded = load_each(
            recordings,
            lambda f: load_one(f, dataset, channel, bearing, speed_rpm, fs_hz),
            errors="raise" if fail_fast else "keep",
        )
        recs = [r for r in loaded if not isinstance(r, LoadFailure)]
        failed = [r for r in loaded if isinstance(r, LoadFailure)]
        cal = fit_calibration(
            recs,
            fs_hz=target_fs_hz,
            n_resonances=n_resonances,
            min_resonance_hz=min_resonance_hz,
            fault_to_background_db=tuple(fault_db),
            noise_spread=noise_spread,
            part=tuple(part),
            randomise=randomise,
            on_error="raise" if fail_fast else "skip",
            skipped=failed,
        )
    except RecordingFailedError as exc:  # --fail-fast: a file failed, not the usage
        click.echo(f"frbd: error: {exc}", err=True)
        sys.exit(1)
    for s in cal.skipped:
        click.echo(f"frbd: skipped {s['file'] or s['recording_id']}: {s['error']}", err=True)
    extra = {}
    if with_background:
        from frbd_data.calibration import background_section

        used = [r for r in recs if r.recording_id in {s["recording_id"] for s in cal.sources}]
        extra["background"] = background_section(used, part, channel, out)
    command = "frbd calibrate " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    write_fragment(cal, out, overwrite=overwrite, command=command, extra=extra)
    if plot is not None:
        from frbd_data.calibration import plot_calibration

        used_ids = {s["recording_id"] for s in cal.sources}
        plot_calibration(cal, [r for r in recs if r.recording_id in used_ids], plot, overwrite=overwrite)
    if as_json:
        click.echo(json.dumps(cal.to_fragment()))
    else:
        click.echo(cal.summary())
        click.echo(f"wrote {out}" + (f" and {plot}" if plot is not None else ""))
        n = len(cal.skipped) + len(cal.sources)
        click.echo(
            f"{len(cal.sources)}/{n} recordings used; {len(cal.skipped)} skipped"
            + (" (listed above)" if cal.skipped else "")
        )
    if cal.skipped:
        sys.exit(1)
