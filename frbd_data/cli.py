"""The ``frbd`` command line.

Only this module prints or exits. Every user error (bad value, unknown name, unreadable file)
is reported as one line ``frbd: error: ...`` on stderr with exit code 2, never a traceback.
Subcommands of the ``classify`` package are registered at the bottom of this module.
"""

from __future__ import annotations

import json
import sys

import click
import numpy as np

from . import __version__
from .errors import FrbdError, UnknownNameError

USER_ERRORS = (FrbdError, UnknownNameError, ValueError, TypeError, KeyError, OSError)


def fail(message: str) -> None:
    """Print one error line and exit 2."""
    click.echo(f"frbd: error: {message}", err=True)
    sys.exit(2)


class FrbdGroup(click.Group):
    """A click group that turns user errors into one line and exit code 2."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise
        except KeyboardInterrupt:
            click.echo("frbd: interrupted", err=True)
            sys.exit(130)
        except BrokenPipeError:
            # the reader went away (frbd ... | head): stop quietly, as Unix tools do
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            sys.exit(141)
        except USER_ERRORS as exc:
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            if isinstance(exc, KeyError) and not isinstance(exc, UnknownNameError):
                msg = f"missing key {msg}"
            fail(msg)


@click.group(cls=FrbdGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="frbd")
def main() -> None:
    """frbd: rolling-bearing physics into labelled vibration data and diagnoses.

    SI units throughout; speeds in rpm. Run ``frbd COMMAND --help`` for each command.
    """


def echo_json(obj) -> None:
    click.echo(json.dumps(obj, indent=2, sort_keys=False, default=_json_default))


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# ---- frbd bearing ----------------------------------------------------------------------
@main.group(cls=FrbdGroup)
def bearing() -> None:
    """Bearing catalogue and kinematic fault frequencies."""


@bearing.command("list")
def bearing_list() -> None:
    """List the built-in bearings."""
    from .bearings import catalogue, catalogue_names

    for name in catalogue_names():
        b = catalogue(name)
        click.echo(
            f"{name:12s} Z={b.n_balls:<3d} d_b={b.ball_diameter_m * 1e3:.3f} mm "
            f"d_m={b.pitch_diameter_m * 1e3:.3f} mm"
        )


@bearing.command("info")
@click.argument("name")
@click.option("--rpm", "speed_rpm", type=float, required=True, help="Shaft speed in rpm.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def bearing_info(name: str, speed_rpm: float, as_json: bool) -> None:
    """Fault frequencies of bearing NAME (catalogue name or YAML file) at --rpm.

    JSON keys: fr_hz, ftf_hz, bpfo_hz, bpfi_hz, bsf_hz, two_bsf_hz and the same in shaft
    orders (ftf, bpfo, bpfi, bsf).
    """
    from .bearings import load_bearing

    b = load_bearing(name)
    f = b.frequencies(speed_rpm)
    d = {"bearing": b.name, **f.to_dict()}
    if as_json:
        echo_json(d)
        return
    click.echo(f"{b.name} at {f.speed_rpm:g} rpm (Z={b.n_balls}, d_b/d_m={b.gamma:.5f})")
    rows = [
        ("shaft fr", f.fr_hz, 1.0),
        ("FTF (cage)", f.ftf_hz, d["ftf"]),
        ("BPFO", f.bpfo_hz, d["bpfo"]),
        ("BPFI", f.bpfi_hz, d["bpfi"]),
        ("BSF", f.bsf_hz, d["bsf"]),
        ("2xBSF", f.two_bsf_hz, 2 * d["bsf"]),
    ]
    click.echo(f"{'':12s} {'Hz':>10s} {'orders':>9s}")
    for label, hz, order in rows:
        click.echo(f"{label:12s} {hz:10.3f} {order:9.4f}")


# ---- frbd simulate ----------------------------------------------------------------------------
@main.command("simulate")
@click.option(
    "--bearing", "bearing_name", default="6203-2RS", show_default=True, help="Catalogue name or YAML file."
)
@click.option("--rpm", "speed_rpm", type=float, default=1797.0, show_default=True, help="Shaft speed, rpm.")
@click.option(
    "--load-n", type=float, default=50.0, show_default=True, help="Radial load, N (plus the shaft weight)."
)
@click.option("--axial-load-n", type=float, default=0.0, show_default=True, help="Axial load, N.")
@click.option(
    "--defect",
    type=click.Choice(["none", "outer", "inner", "ball"]),
    default="outer",
    show_default=True,
    help="Defect location.",
)
@click.option("--depth-mm", type=float, default=0.3, show_default=True, help="Spall depth H, mm.")
@click.option("--length-mm", type=float, default=0.4, show_default=True, help="Spall length L, mm.")
@click.option(
    "--edge-radius-mm", type=float, default=0.15, show_default=True, help="Spall edge radius r, mm."
)
@click.option(
    "--angle-deg",
    type=float,
    default=0.0,
    show_default=True,
    help="Outer-race defect position from the load-zone centre (0 = 6 o'clock, 90 = 3 o'clock, "
    "180 = 12 o'clock); inner/ball: initial angle.",
)
@click.option("--races", type=click.Choice(["flexible", "rigid"]), default="flexible", show_default=True)
@click.option("--lubrication", type=click.Choice(["grease", "dry"]), default="grease", show_default=True)
@click.option("--slip", type=float, default=0.01, show_default=True, help="Random ball slip (fraction).")
@click.option("--noise-m-s2", type=float, default=0.5, show_default=True, help="Sensor noise std, m/s^2.")
@click.option("--unit", type=click.Choice(["m/s2", "g"]), default="m/s2", show_default=True)
@click.option("--duration-s", type=float, default=1.0, show_default=True, help="Signal length, s.")
@click.option("--fs-hz", type=float, default=12_000.0, show_default=True, help="Output sampling rate, Hz.")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed (same seed, same bits).")
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the signal: FILE.npy (1-D array), FILE.csv (one column), FILE.parquet (with metadata).",
)
@click.option(
    "--plot",
    "plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="PNG of the time history and the squared envelope spectrum.",
)
@click.option("--overwrite", is_flag=True, help="Replace existing output files.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON object.")
def simulate_cmd(
    bearing_name,
    speed_rpm,
    load_n,
    axial_load_n,
    defect,
    depth_mm,
    length_mm,
    edge_radius_mm,
    angle_deg,
    races,
    lubrication,
    slip,
    noise_m_s2,
    unit,
    duration_s,
    fs_hz,
    seed,
    out,
    plot,
    overwrite,
    as_json,
):
    """Simulate a ball bearing with the FRBD model and write the sensor acceleration.

    Defaults are the paper's: SKF 6203-2RS at 1797 rpm and 50 N, flexible races with grease,
    outer-race spall H 0.3, L 0.4, r 0.15 mm at the load-zone centre.
    """

    from .bearings import load_bearing
    from .defects import Spall
    from .errors import check_output_path
    from .io import SUFFIXES
    from .simulator import ModelOptions, Operating, Sensor, simulate

    if out is not None:
        check_output_path(out, overwrite, "output", SUFFIXES)
    if plot is not None:
        check_output_path(plot, overwrite, "plot", (".png",))
    b = load_bearing(bearing_name)
    d = None if defect == "none" else Spall(defect, depth_mm, length_mm, edge_radius_mm, angle_deg)
    result = simulate(
        b,
        Operating(speed_rpm, load_n, axial_load_n, slip=slip),
        d,
        ModelOptions(races, lubrication),
        duration_s,
        fs_hz,
        seed,
        sensor=Sensor(noise_std_m_s2=noise_m_s2, unit=unit),
    )
    if out is not None:
        from .io import save_simulation

        save_simulation(result, out, overwrite=overwrite)
    if plot is not None:
        from classify.sim_plots import plot_simulation

        plot_simulation(result, plot, overwrite=overwrite)
    x = result.acceleration
    md = result.metadata
    summary = {
        "bearing": b.name,
        "speed_rpm": speed_rpm,
        "load_n": load_n,
        "defect": defect,
        "variant": md["variant"],
        "fs_hz": fs_hz,
        "duration_s": duration_s,
        "seed": seed,
        "unit": unit,
        "rms": float(np.sqrt(np.mean(x * x))),
        "max": float(np.max(np.abs(x))),
        "dt_s": md["dt_s"],
        "bpfo_hz": md["bpfo_hz"],
        "bpfi_hz": md["bpfi_hz"],
        "bsf_hz": md["bsf_hz"],
        "ftf_hz": md["ftf_hz"],
        "out": out,
        "plot": plot,
    }
    if as_json:
        echo_json(summary)
        return
    click.echo(
        f"{b.name} {md['variant']} {defect} at {speed_rpm:g} rpm, {load_n:g} N: {x.size} samples at "
        f"{fs_hz:g} Hz; RMS {summary['rms']:.4g} {unit}, MAX {summary['max']:.4g} {unit} "
        f"(dt {md['dt_s']:.3g} s)"
    )
    for label, p in (("signal", out), ("plot", plot)):
        if p:
            click.echo(f"{label}: {p}")


# ---- commands from other modules (diagnose, evaluate, quickstart, sweep, dataset) ----------
def _register_commands() -> None:
    from classify import cli as classify_cli
    from classify import cli_benchmark, cli_reproduce, quickstart

    from . import cli_calibrate, cli_sweep

    cli_calibrate.register(main)
    classify_cli.register(main)
    cli_benchmark.register(main)
    quickstart.register(main)
    cli_reproduce.register(main)
    cli_sweep.register(main)


_register_commands()
