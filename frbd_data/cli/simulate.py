"""``frbd simulate``: one simulation of the FRBD model to a signal file and a plot."""

from __future__ import annotations

import click
import numpy as np

from frbd_data.cli import echo_json, physics_option, plugin


@click.command("simulate")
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
@physics_option()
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
def simulate(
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
    physics,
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
    outer-race spall H 0.3, L 0.4, r 0.15 mm at the load-zone centre, the default model (physics
    v1); --physics turns on the simulator v2 options.
    """

    from frbd_data.bearings import load_bearing
    from frbd_data.datasets.io import SUFFIXES
    from frbd_data.errors import check_output_path
    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import Operating, Sensor, model_for
    from frbd_data.physics.simulator import simulate as run_simulation

    if out is not None:
        check_output_path(out, overwrite, "output", SUFFIXES)
    plot_simulation = None
    if plot is not None:
        check_output_path(plot, overwrite, "plot", (".png",))
        plot_simulation = plugin("frbd.plots", "simulation")  # before simulating: fail early
    b = load_bearing(bearing_name)
    d = None if defect == "none" else Spall(defect, depth_mm, length_mm, edge_radius_mm, angle_deg)
    result = run_simulation(
        b,
        Operating(speed_rpm, load_n, axial_load_n, slip=slip),
        d,
        model_for(physics, races, lubrication),
        duration_s,
        fs_hz,
        seed,
        sensor=Sensor(noise_std_m_s2=noise_m_s2, unit=unit),
    )
    if out is not None:
        from frbd_data.datasets.io import save_simulation

        save_simulation(result, out, overwrite=overwrite)
    if plot_simulation is not None:
        plot_simulation(result, plot, overwrite=overwrite)
    x = result.acceleration
    md = result.metadata
    summary = {
        "bearing": b.name,
        "speed_rpm": speed_rpm,
        "load_n": load_n,
        "defect": defect,
        "variant": md["variant"],
        "physics": physics,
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
