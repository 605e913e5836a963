"""``frbd diagnose``: diagnose one machine (or one channel) with the rule-based diagnoser, with its evidence.

The recording is a file, or a recording or signal of a dataset built by bearing-datasets (its folder,
or its name in ``--root``), chosen with ``--signal`` and/or ``--where``. With ``--channel auto`` (the
default) every sensor of the recording is used and the verdict names the faulty bearing
(:class:`classify.models.machine.MachineDiagnoser`); ``--channel NAME`` diagnoses that one channel.
"""

from __future__ import annotations

import time
from pathlib import Path

import click

from classify.cli import method_option
from frbd_data.cli import echo_json
from frbd_data.cli.inputs import load_machine, load_one
from frbd_data.errors import check_output_path


def _print_diagnosis(rd, wall_s: float, header: bool = True) -> None:
    rec, d = rd.recording, rd.diagnosis
    if header:
        click.echo(
            f"{Path(rec.source_file).name} ({rec.recording_id}, {rec.fs_hz:g} Hz, {rec.speed_rpm:g} rpm, "
            f"{rec.bearing.name}, {d.n_windows} windows of {rd.window_s:g} s)"
        )
        if "scoring_group" in rec.extra:
            _print_truth(rec, d.prediction)
    click.echo(f"diagnosis: {d.prediction}   [{d.rule}]")
    _print_speed(rd)
    click.echo(f"reason: {d.reason}")
    ff = d.fault_frequencies_hz
    click.echo(
        "fault frequencies (Hz): "
        + ", ".join(f"{k.upper()} {ff[k]:.2f}" for k in ("fr", "ftf", "bpfo", "bpfi", "bsf", "two_bsf"))
    )
    if d.band is not None:
        b = d.band
        click.echo(f"band: {b['f_lo_hz']:.0f}-{b['f_hi_hz']:.0f} Hz (kurtogram tree level {b['level']:g})")
    if d.harmonics:
        click.echo(
            f"{d.family.upper()} harmonics (fundamental found {d.band['fundamental_hz']:.2f} Hz; "
            f"significant at >= {d.band['threshold_db']:.1f} dB above the local median floor):"
        )
        click.echo(
            f"  {'order':>5s} {'expected':>10s} {'found':>10s} {'amplitude':>11s} {'floor':>11s} {'dB':>7s}"
        )
        for h in d.harmonics:
            flag = "*" if h["significant"] else ("masked" if h["masked"] else "")
            click.echo(
                f"  {h['order']:>4d}x {h['expected_hz']:>9.2f}  {h['frequency_hz']:>9.2f}  "
                f"{h['amplitude']:>11.4g} {h['floor']:>11.4g} {h['db']:>+7.1f} {flag}"
            )
        sig_sb = [s for s in d.sidebands if s["significant"]]
        if d.sidebands:
            click.echo(
                f"  sidebands +/-{d.band['spacing_hz']:.2f} Hz: {len(sig_sb)} significant"
                + (
                    ": "
                    + ", ".join(
                        f"{s['order']}x{s['side']} {s['frequency_hz']:.1f} Hz {s['db']:+.0f} dB"
                        for s in sig_sb
                    )
                    if sig_sb
                    else ""
                )
            )
    sk = d.spectral_kurtosis
    click.echo(
        f"spectral kurtosis (pre-whitened): median {sk['median']:.2f}, max {sk['max']:.2f}, threshold "
        f"{sk['threshold']:g}, impulsive windows {sk['impulsive_windows']}/{d.n_windows}"
    )
    click.echo("window labels: " + ", ".join(f"{k} {v}" for k, v in d.votes.items() if v))
    click.echo(
        "families (windows found / harmonics in the averaged SES): "
        + "; ".join(
            f"{k} {v['windows_found']}/{v['averaged_significant_harmonics']}" for k, v in d.families.items()
        )
    )
    click.echo(f"time: {wall_s:.2f} s")


def _print_speed(rd) -> None:
    sp = rd.speed
    if sp["order_tracked"]:
        click.echo(
            f"speed: order-tracked from the {sp['source'].replace('_', ' ')}, "
            f"{sp['min_speed_rpm']:.0f}-{sp['max_speed_rpm']:.0f} rpm; frequencies are orders x the mean "
            f"shaft speed {sp['mean_speed_rpm']:.1f} rpm"
        )
    else:
        note = f" ({sp['note']})" if sp.get("note") else ""
        click.echo(f"speed: constant {sp['mean_speed_rpm']:g} rpm{note}")


def _print_machine(md, rd, wall_s: float) -> None:
    m = md.machine
    where = ", ".join(
        f"{s.channel} at {s.bearing.name}" if a else f"{s.channel} (witness)"
        for s, a in zip(m.sensors, m.at_bearing, strict=True)
    )
    s0 = m.sensors[0]
    click.echo(
        f"{Path(m.source_file).name if m.source_file else m.machine_id} ({m.machine_id}, {s0.fs_hz:g} Hz, "
        f"{s0.speed_rpm:g} rpm; sensors: {where}; {md.n_windows} windows of {md.window_s:g} s)"
    )
    fb = "" if md.faulty_bearing is None else f" at {md.faulty_bearing}"
    click.echo(f"machine: {md.prediction}{fb}   [{md.confidence}]")
    click.echo(f"reason: {md.reason}")
    for b in md.bearings:
        click.echo(
            f"  bearing {b.channel} ({b.bearing_model}): {b.verdict:16s} [{b.confidence}] {b.evidence}"
        )
    click.echo(
        "sensor evidence (sensor x bearing orders: verdict, harmonics in the averaged SES, median SK):"
    )
    for e in md.sensor_evidence:
        st = e.strength
        click.echo(
            f"  {e.sensor:>4s} x {e.bearing_channel:<4s} {e.diagnosis.prediction:16s} "
            f"{(e.family or '-'):8s} {st[0]} harmonics {st[1]:6.1f} dB  "
            f"SK {e.diagnosis.spectral_kurtosis['median']:.2f}"
        )
    if rd is not None:
        click.echo(
            f"-- details: sensor {rd.recording.channel} with the orders of {rd.recording.bearing.name} --"
        )
        _print_diagnosis(rd, wall_s, header=False)
    else:
        click.echo(f"time: {wall_s:.2f} s")


def _rules(methods: tuple[str, ...]):
    """The rules with one signal-processing method (a single channel takes the first of a list)."""
    from classify.models.machine import METHODS
    from classify.models.rules import EnvelopeRuleClassifier

    return EnvelopeRuleClassifier(**METHODS[methods[0]])


def _built_keys(rec) -> dict:
    """The labels of a bearing-datasets signal (empty for a file)."""
    keys = ("signal_id", "scoring_group", "machine_fault_type", "machine_fault_location", "sensor_at_fault")
    if "scoring_group" not in rec.extra:
        return {}
    return {"dataset": rec.dataset, **{k: rec.extra[k] for k in keys}}


def _print_truth(rec, prediction: str) -> None:
    e = rec.extra
    machine = e["machine_fault_type"]
    if machine != "normal":
        machine = f"{machine} at {e['machine_fault_location']}"
    click.echo(
        f"truth: {rec.fault_type} for {rec.bearing.name} at {rec.sensor_location} ({e['scoring_group']}; "
        f"machine: {machine})   {'correct' if prediction == rec.fault_type else 'WRONG'}"
    )


@click.command("diagnose")
@click.argument("file", metavar="RECORDING", type=click.Path(path_type=Path, dir_okay=True))
@click.option(
    "--dataset",
    default="auto",
    show_default=True,
    help="auto, cwru, mfpt, generic, or datasets: RECORDING is a bearing-datasets build (its folder, "
    "or its name in --root); auto takes a folder holding manifest.json as a build.",
)
@click.option(
    "--channel",
    default="auto",
    show_default=True,
    help="auto: every sensor of the machine (CWRU: DE, FE, BA; a build's recording: all its signals), "
    "and the verdict names the faulty bearing; or one channel: CWRU DE, FE or BA, a generic file's "
    "column, a build recording's channel.",
)
@click.option(
    "--signal",
    "signal_id",
    default=None,
    help="Build: the signal id ('<recording_id>/<channel>'), or a recording id (see --channel).",
)
@click.option(
    "--where",
    multiple=True,
    metavar="COLUMN=VALUE",
    help="Build: select by metadata (repeatable, AND-ed; COLUMN!=VALUE, VALUE may be a,b); must leave "
    "one signal unless --signal names it.",
)
@click.option(
    "--root",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Build: folder of the builds (default $BEARING_DATASETS_ROOT or bearing-datasets' saved root).",
)
@click.option("--bearing", default=None, help="Bearing name or YAML file (generic files; overrides others).")
@click.option(
    "--rpm", "speed_rpm", type=float, default=None, help="Shaft speed in rpm (overrides the file's)."
)
@click.option("--fs", "fs_hz", type=float, default=None, help="Sampling rate in Hz of a generic file.")
@click.option("--window-s", type=float, default=1.0, show_default=True, help="Analysis window in s.")
@method_option
@click.option(
    "--order-tracking",
    type=click.Choice(["auto", "off", "tacho", "trace", "estimate"], case_sensitive=False),
    default="auto",
    show_default=True,
    help="Varying speed: auto resamples the squared envelope to the shaft angle from the file's "
    "tachometer (column tachometer/tacho/tach) or speed trace (column speed_rpm/speed_trace_rpm) when "
    "it has one, else keeps the constant --rpm; off: constant speed; tacho/trace: that channel (an "
    "error without it); estimate: also estimates the speed from the signal's shaft-order line when "
    "there is no channel (constant speed when the estimate is not reliable). See docs/order-tracking.md.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option(
    "--plot",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="Write a PNG of the squared envelope spectrum with the harmonics marked.",
)
@click.option("--overwrite", is_flag=True, help="Let --plot replace an existing file.")
def diagnose(
    file,
    dataset,
    channel,
    signal_id,
    where,
    root,
    bearing,
    speed_rpm,
    fs_hz,
    window_s,
    method,
    order_tracking,
    as_json,
    plot,
    overwrite,
):
    """Diagnose one RECORDING: which bearing is faulty (normal, inner, outer or rolling_element), and why.

    RECORDING is a file (CWRU or MFPT .mat, CSV/NPY/WAV/Parquet), or a bearing-datasets build with
    the recording or signal to diagnose, e.g. ``frbd diagnose cwru --root DIR --signal 12k_DE_IR007_0``
    (every sensor of that recording) or ``--signal 12k_DE_IR007_0/DE`` (one signal).

    With --channel auto every sensor is analysed with the fault orders of every bearing of the
    machine (CWRU: DE at the 6205-2RS, FE at the 6203-2RS, BA a witness): a comb is blamed on the
    bearing whose geometry it matches best, impulsiveness without a comb only on the bearing whose
    sensor sees it most strongly (rolling_element by exclusion, lower confidence). The verdict
    names the faulty bearing, or says every bearing is healthy; no label is read.

    Each sensor is cut into windows of --window-s seconds; the rules search the squared envelope
    spectrum of every band of the kurtogram tree for BPFO, BPFI (+/-fr) and 2xBSF (+/-FTF)
    harmonics and report the band, the harmonics found and their dB above the local floor.
    """
    from classify.evaluation.evaluate import diagnose_recording

    t0 = time.perf_counter()
    if plot is not None:
        check_output_path(plot, overwrite, "plot")
    from classify.models.machine import parse_methods

    methods = parse_methods(method)
    m = None
    if str(channel).strip().lower() == "auto":
        m = load_machine(
            file, dataset, channel, bearing, speed_rpm, fs_hz, signal=signal_id, where=where, root=root
        )
    if m is None or len(m.sensors) == 1:  # one channel: the rules alone (a machine of one sensor)
        rec = (
            m.sensors[0]
            if m is not None
            else load_one(
                file, dataset, channel, bearing, speed_rpm, fs_hz, signal=signal_id, where=where, root=root
            )
        )
        rd = diagnose_recording(
            rec, window_s=window_s, classifier=_rules(methods), order_tracking=order_tracking
        )
        if plot is not None:
            from classify.plotting import plot_ses

            plot_ses(rd, plot, overwrite=overwrite)
        wall = time.perf_counter() - t0
        if as_json:
            d = {**rd.to_dict(), **_built_keys(rec)}
            d["wall_time_s"] = wall
            if plot is not None:
                d["plot"] = str(plot)
            echo_json(d)
        else:
            _print_diagnosis(rd, wall)
            if plot is not None:
                click.echo(f"plot: {plot}")
        return
    from classify.models.machine import MachineDiagnoser

    md = MachineDiagnoser(window_s=window_s, methods=methods, order_tracking=order_tracking).diagnose(m)
    # the details shown (and plotted) are those of the deciding sensor with its bearing's orders
    sensor, bch = (md.faulty_bearing, md.faulty_bearing)
    if md.faulty_bearing is not None:
        b = md.bearing(md.faulty_bearing)
        sensor = b.sensor or b.channel
    else:
        sensor = bch = m.bearing_sensors[0].channel
    from dataclasses import replace

    rec = replace(m.sensor(sensor), bearing=m.sensor(bch).bearing)
    ev = [e for e in md.sensor_evidence if e.sensor == sensor and e.bearing_channel == bch][-1]
    if plot is not None:  # the plot needs the analysis' spectra: run the rules on that pair again
        rd = diagnose_recording(
            rec, window_s=window_s, classifier=_rules((ev.method,)), order_tracking=order_tracking
        )
    else:
        from classify.evaluation.evaluate import RecordingDiagnosis

        rd = RecordingDiagnosis(rec, ev.diagnosis, None, float(window_s))
    if plot is not None:
        from classify.plotting import plot_ses

        plot_ses(rd, plot, overwrite=overwrite)
    wall = time.perf_counter() - t0
    if as_json:
        # the deciding sensor's single-channel fields, then the machine's (which win where both say)
        fam = None if md.faulty_bearing is None else md.bearing(md.faulty_bearing).family
        d = {
            **rd.to_dict(),
            **_built_keys(rec),
            "file": Path(m.source_file).name if m.source_file else m.machine_id,
            "recording_id": m.machine_id,
            "label": m.label,
            "truth": m.fault_type,
            "truth_bearing": m.fault_channel,
            **md.to_dict(),
            "family": fam,
            "channels": list(m.channels),
            "details_sensor": rec.channel,
            "details_bearing": rec.bearing.name,
            "wall_time_s": wall,
        }
        if plot is not None:
            d["plot"] = str(plot)
        echo_json(d)
    else:
        _print_machine(md, rd, wall)
        if plot is not None:
            click.echo(f"plot: {plot}")
