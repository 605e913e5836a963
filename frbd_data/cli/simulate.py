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
    "--speed-profile",
    type=click.Path(dir_okay=False),
    default=None,
    help="CSV with columns time_s,speed_rpm: the speed, piecewise linear in time from the start of the "
    "signal (replaces --rpm; the output gets tachometer and speed channels).",
)
@click.option(
    "--load-profile",
    type=click.Path(dir_okay=False),
    default=None,
    help="CSV with columns time_s,load_n: the radial load, piecewise linear in time (replaces --load-n).",
)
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
    speed_profile,
    load_profile,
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
    v1); --physics turns on the simulator v2 options. The signal is simulated and written in
    chunks, so an hour-long signal needs no more memory than a second (the plot shows its first
    10 seconds).
    """

    from frbd_data.bearings import load_bearing
    from frbd_data.datasets.io import SUFFIXES
    from frbd_data.errors import check_output_path
    from frbd_data.physics.defects import Spall
    from frbd_data.physics.profiles import LoadProfile, SpeedProfile
    from frbd_data.physics.simulator import Operating, Sensor, model_for, simulate_stream

    if out is not None:
        check_output_path(out, overwrite, "output", SUFFIXES)
    plot_simulation = None
    if plot is not None:
        check_output_path(plot, overwrite, "plot", (".png",))
        plot_simulation = plugin("frbd.plots", "simulation")  # before simulating: fail early
    b = load_bearing(bearing_name)
    d = None if defect == "none" else Spall(defect, depth_mm, length_mm, edge_radius_mm, angle_deg)
    speed = SpeedProfile.from_csv(speed_profile) if speed_profile is not None else None
    load = LoadProfile.from_csv(load_profile) if load_profile is not None else None
    stream = simulate_stream(
        b,
        Operating(speed_rpm, load_n, axial_load_n, slip=slip, speed_profile=speed, load_profile=load),
        d,
        model_for(physics, races, lubrication),
        duration_s,
        fs_hz,
        seed,
        sensor=Sensor(noise_std_m_s2=noise_m_s2, unit=unit),
    )
    stats = _Stats(stream, keep=int(PLOT_MAX_S * fs_hz) if plot_simulation is not None else 0)
    if out is not None:
        from frbd_data.datasets.io import save_stream

        save_stream(stats, out, overwrite=overwrite)
    else:
        for _ in stats:
            pass
    if plot_simulation is not None:
        plot_simulation(stats.head(), plot, overwrite=overwrite)
    md = stream.metadata
    summary = {
        "bearing": b.name,
        "speed_rpm": md["speed_rpm"],
        "load_n": md["load_n"],
        "speed_profile": speed_profile,
        "load_profile": load_profile,
        "defect": defect,
        "variant": md["variant"],
        "physics": physics,
        "fs_hz": fs_hz,
        "duration_s": duration_s,
        "seed": seed,
        "unit": unit,
        "rms": stats.rms,
        "max": stats.max,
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
        f"{b.name} {md['variant']} {defect} at {md['speed_rpm']:g} rpm{' (mean)' if speed else ''}, "
        f"{md['load_n']:g} N{' (mean)' if load else ''}: {stream.n_samples} samples at "
        f"{fs_hz:g} Hz; RMS {summary['rms']:.4g} {unit}, MAX {summary['max']:.4g} {unit} "
        f"(dt {md['dt_s']:.3g} s)"
    )
    for label, p in (("signal", out), ("plot", plot)):
        if p:
            click.echo(f"{label}: {p}")


#: the plot of ``frbd simulate`` shows (and diagnoses) at most this many seconds of the signal
PLOT_MAX_S = 10.0


class _Stats:
    """A pass-through of a SimulationStream's chunks that sums the squares and tracks the
    largest magnitude of the samples, and keeps the first ``keep`` samples for the plot."""

    def __init__(self, stream, keep: int = 0):
        self._stream = stream
        self._keep = keep
        self._head: list[np.ndarray] = []
        self._sum2 = 0.0
        self._max = 0.0

    def __getattr__(self, name):
        return getattr(self._stream, name)

    def __iter__(self):
        self._head, self._sum2, self._max, kept = [], 0.0, 0.0, 0
        for chunk in self._stream:
            x = chunk.acceleration
            self._sum2 += float(np.dot(x, x))
            self._max = max(self._max, float(np.max(np.abs(x), initial=0.0)))
            if kept < self._keep:
                self._head.append(x[: self._keep - kept])
                kept += self._head[-1].shape[0]
            yield chunk

    @property
    def rms(self) -> float:
        return float(np.sqrt(self._sum2 / max(self._stream.n_samples, 1)))

    @property
    def max(self) -> float:
        return self._max

    def head(self):
        """The first ``keep`` samples as a SimulationResult (for the plot)."""
        from frbd_data.physics.simulator import SimulationResult

        x = np.concatenate(self._head)
        md = {**self._stream.metadata, "duration_s": x.shape[0] / self._stream.fs_hz}
        return SimulationResult(acceleration=x, fs_hz=self._stream.fs_hz, unit=self._stream.unit, metadata=md)
