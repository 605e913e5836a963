"""Sweeps: expand a :class:`~frbd_data.datasets.config.SweepSpec` into simulations and run them in parallel.

Expansion (:func:`expand`) is deterministic. Blocks come in the order of the config; inside a
block, the listed axes (common axes first) form a grid whose last axis varies fastest; a random
or lhs block draws ``samples`` points of its range and choices axes for every grid cell, from a
generator seeded by the config; every case is repeated ``replicates`` times. Simulation ``i``
gets the seed

    SeedSequence(entropy=int(seeds_sha256, 16), spawn_key=(0, i)).generate_state(1, uint64) >> 1

and block ``b`` draws its samples from ``SeedSequence(entropy, spawn_key=(1, b))``: seeds depend
on the config alone, never on the worker that runs a signal or on the time. ``seeds_sha256`` is
the ``config_sha256`` of the config without its ``background`` section (the same as
``config_sha256`` when there is none): a corpus with a recorded background and the corpus without
it simulate the same cases with the same seeds (twins, see :func:`run_sweep`).

Execution (:func:`run_sweep`) splits the simulations into parts of ``part_size`` consecutive
simulations (``signals/part-00000.parquet``, ...); a part is one task. Each worker simulates its
part, writes the part file and a small record of its metadata rows itself
(:func:`frbd_data.datasets.store.write_part`) and returns a few numbers, so the layout and every byte of
the dataset are the same for any worker count or executor, and no signal passes through a
scheduler. Executors:

* a local process pool (default: all cores), with a progress bar (signals, signals/s, ETA) on a
  terminal;
* Dask distributed: ``scheduler="tcp://host:8786"`` (an existing cluster; the workers must see the
  output folder and have the same frbd installed) or ``scheduler="local:N"`` (a LocalCluster of N
  single-threaded worker processes).

Failures: a simulation that raises (a defect longer than half its race, a run-up longer than
the signal, a diverging integration, or any other error of one case) does not stop the sweep.
It is recorded (``sim_index``, block, case, replicate, seed, the case's parameters and the
one-line error) in its part's record and in the manifest (``frbd.failed_simulations``), the
other simulations are written, and :class:`SweepReport` ``failed`` lists it (``frbd sweep``
exits 1). Rerunning the same sweep redoes only the parts with a failed or missing simulation;
every simulation keeps its seed, so what succeeded is bit-identical whatever is retried.
``fail_fast=True`` raises :class:`SimulationFailedError` at the first failure instead. When
every simulation fails no dataset is written (:class:`SimulationFailedError`).

Workers run with OMP/OPENBLAS/MKL_NUM_THREADS=1: one signal is one core's work, and BLAS thread
pools would only spin.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import os
import threading
import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from frbd_data.datasets.config import Case, SweepConfig, SweepSpec, load_config
from frbd_data.datasets.store import SimulationFailedError
from frbd_data.errors import FrbdError

__all__ = ["SimulationFailedError", "SimulationSpec", "SweepReport", "column_notes", "expand", "run_sweep"]

BLAS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
CHANNEL = "acc"


@dataclass(frozen=True)
class SimulationSpec:
    """One simulation of a sweep: ``index`` (0-based, the sort key of the dataset), where it
    comes from (block name, case index in the block, replicate) and what it runs."""

    index: int
    block: str
    case_index: int
    replicate: int
    overrides: tuple[tuple[str, Any], ...]
    seed: int
    case: Case
    #: run-to-failure series: the run (0, 1, ... in sweep order), the snapshot in it and its
    #: machine time (s from the start of the run); None otherwise
    run: int | None = None
    snapshot: int | None = None
    time_s: float | None = None


def signal_seed(seeds_sha256: str, index: int) -> int:
    """Seed of simulation ``index``: a 63-bit integer from the config's ``seeds_sha256`` (see the
    module doc)."""
    ss = np.random.SeedSequence(int(seeds_sha256, 16), spawn_key=(0, int(index)))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _block_cases(spec: SweepSpec, block) -> list[tuple[tuple[str, Any], ...]]:
    listed = [a for a in block.axes if a.listed]
    drawn = [a for a in block.axes if not a.listed]
    cells = list(itertools.product(*[a.grid() for a in listed]))
    out = []
    if block.method == "grid":
        for combo in cells:
            out.append(
                tuple(
                    kv
                    for a, vals in zip(listed, combo, strict=True)
                    for kv in zip(a.paths, vals, strict=True)
                )
            )
        return out
    rng = np.random.default_rng(
        np.random.SeedSequence(int(spec.seeds_sha256, 16), spawn_key=(1, block.index))
    )
    engine = None
    if block.method == "lhs":
        from scipy.stats import qmc

        try:
            engine = qmc.LatinHypercube(d=len(drawn), rng=rng)
        except TypeError:  # scipy < 1.15 names it seed
            engine = qmc.LatinHypercube(d=len(drawn), seed=rng)
    strata = block.samples if engine is not None else None
    for combo in cells:
        fixed = tuple(
            kv for a, vals in zip(listed, combo, strict=True) for kv in zip(a.paths, vals, strict=True)
        )
        u = engine.random(block.samples) if engine is not None else rng.random((block.samples, len(drawn)))
        for row in u:
            drawn_kv = tuple(
                kv
                for a, q in zip(drawn, row, strict=True)
                for kv in zip(a.paths, a.draw(float(q), strata), strict=True)
            )
            out.append(fixed + drawn_kv)
    return out


def _fmt_overrides(overrides) -> str:
    def short(v):
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    return ", ".join(f"{p.split('.', 1)[1]}={short(v)}" for p, v in overrides) or "base values"


def expand(spec: SweepSpec) -> list[SimulationSpec]:
    """Every simulation of the sweep, in dataset order, each case built and validated.

    Raises
    ------
    FrbdError
        Naming the block, the case and its values when the frbd dataclasses reject a case
        (e.g. an edge radius larger than half the sampled defect length).
    """
    sims: list[SimulationSpec] = []
    n_balls = spec.bearing.n_balls
    rtf = spec.run_to_failure
    n_runs = 0

    def checked(where: str, overrides) -> Case:
        try:
            case = spec.case(overrides)
        except FrbdError as exc:
            raise FrbdError(f"{where}: {exc}") from None
        for d in case.defects:
            if d.location == "ball" and d.ball_index >= n_balls:
                raise FrbdError(f"{where}: ball_index {d.ball_index} must be < n_balls {n_balls}")
        swept = {path for path, _ in overrides}
        for value, profile in (("speed_rpm", "speed_profile"), ("load_n", "load_profile")):
            if f"operating.{value}" in swept and getattr(case.operating, profile) is not None:
                raise FrbdError(
                    f"{where}: {value} is swept but the {profile} sets it (a swept {value} would have "
                    f"no effect): sweep one of them"
                )
        return case

    for block in spec.blocks:
        for ci, overrides in enumerate(_block_cases(spec, block)):
            where = (
                f"{spec.source}: sweep.{block.index} ({block.name}) case {ci} ({_fmt_overrides(overrides)})"
            )
            if rtf is None:
                case = checked(where, overrides)
                for rep in range(block.replicates):
                    i = len(sims)
                    sims.append(
                        SimulationSpec(
                            index=i,
                            block=block.name,
                            case_index=ci,
                            replicate=rep,
                            overrides=overrides,
                            seed=signal_seed(spec.seeds_sha256, i),
                            case=case,
                        )
                    )
                continue
            # a run-to-failure series: each replicate is a run of snapshots while the spall grows
            times = np.array(rtf.times_s)
            lengths, depths = rtf.growth.length_mm(times), rtf.growth.depth_mm(times)
            cases = []
            for k, (length, depth) in enumerate(zip(lengths.tolist(), depths.tolist(), strict=True)):
                snap = (*overrides, ("defect.length_mm", length), ("defect.depth_mm", depth))
                case = checked(f"{where} snapshot {k}", snap)
                if not case.defects:
                    raise FrbdError(
                        f"{where}: run_to_failure grows a spall; this case has none (location none)"
                    )
                cases.append((snap, case))
            for rep in range(block.replicates):
                for k, (snap, case) in enumerate(cases):
                    i = len(sims)
                    sims.append(
                        SimulationSpec(
                            index=i,
                            block=block.name,
                            case_index=ci,
                            replicate=rep,
                            overrides=snap,
                            seed=signal_seed(spec.seeds_sha256, i),
                            case=case,
                            run=n_runs,
                            snapshot=k,
                            time_s=float(times[k]),
                        )
                    )
                n_runs += 1
    return sims


# ---- metadata rows ----------------------------------------------------------------------
# paths that have a column of their own (others get sim_<leaf>)
_PATH_COLUMNS = {
    "operating.speed_rpm": "speed_rpm",
    "operating.load_n": "load",
    "operating.axial_load_n": "sim_axial_load_n",
    "operating.slip": "sim_slip",
    "operating.ramp_s": "sim_ramp_s",
    "defect.location": "sim_defect_location",
    "defect.depth_mm": "sim_defect_depth_mm",
    "defect.length_mm": "sim_defect_length_mm",
    "defect.edge_radius_mm": "sim_defect_edge_radius_mm",
    "defect.angle_deg": "sim_defect_angle_deg",
    "defect.ball_index": "sim_defect_ball_index",
    "model.races": "sim_races",
    "model.lubrication": "sim_lubrication",
    "sensor.noise_std_m_s2": "sim_noise_std_m_s2",
    "sensor.angle_deg": "sim_sensor_angle_deg",
    "sensor.resonances_hz.0": "sim_sensor_resonance_hz",
    "operating.speed_profile": "sim_speed_profile",
    "operating.load_profile": "sim_load_profile",
}

#: Descriptions of the columns frbd adds to the bearing-datasets ones (and notes on standard ones).
COLUMN_NOTES: dict[str, str] = {
    "dataset": "the sweep config's name",
    "native_label": "the simulator's fault type",
    "channel": "acc: radial acceleration of the housing at sim_sensor_angle_deg",
    "sensor_location": "the simulated bearing",
    "load": "radial load on the bearing in N, added to the shaft weight (model: gravity)",
    "speed_profile": "increasing when the run-up (sim_ramp_s) lasts past the discarded settling time",
    "sim_speed_profile": "the speed profile of the config (ramp, sinusoidal, table or csv:<file>), or none",
    "sim_load_profile": "the load profile of the config (ramp, sinusoidal, table or csv:<file>), or none",
    "run_id": "run of a run_to_failure series: one per case and replicate of the sweep",
    "time_s": "machine time of the snapshot since the start of its run (plus the segment start), s",
    "rul_s": "remaining useful life: run_to_failure end of life - time_s, s",
    "sim_snapshot": "index of the snapshot in its run-to-failure run",
    "fault_size_mm": "circumferential length L of the spall (0 if healthy)",
    "bearing_id": "simulated defect: location and geometry (H depth, L length, r edge radius, a angle, b "
    "ball); the same id across speeds, loads, model variants and replicates, for grouped splits",
    "repetition": "replicate of the same case (same parameters, another seed)",
    "sim_index": "index of the simulation in the sweep (rows are sorted by it, then by sim_segment)",
    "sim_block": "name of the sweep block the signal comes from",
    "sim_case": "index of the case inside its block (replicates share it)",
    "sim_segment": "index of the segment cut from the simulated signal (0 without segment_s)",
    "sim_segment_start_s": "start of the segment in the simulated signal, s",
    "sim_duration_s": "length of the simulated signal, s (before segmentation)",
    "sim_seed": "seed of the slip and noise random streams (derived from the config hash)",
    "sim_config_sha256": "SHA-256 of the sweep config (manifest frbd.config) and the bearing geometry",
    "sim_variant": "model variant: <races>_<lubrication>",
    "sim_races": "ring model: flexible (ring modes) or rigid",
    "sim_lubrication": "contact model: grease (EHL film) or dry (Hertz)",
    "sim_dt_s": "integration time step, s",
    "sim_axial_load_n": "axial load, N",
    "sim_slip": "random ball-spacing jitter, std as a fraction of the ball spacing",
    "sim_ramp_s": "linear run-up from rest, s (0: constant speed)",
    "sim_noise_std_m_s2": "white measurement noise added to the signal, std in m/s^2",
    "sim_sensor_angle_deg": "sensor angle from the load-zone centre, deg (180: 12 o'clock)",
    "sim_sensor_resonance_hz": "first resonance of the sensor transfer path, Hz",
    "sim_defect_location": "spall location: outer, inner, ball or none",
    "sim_defect_depth_mm": "spall depth H, mm (0 if healthy)",
    "sim_defect_length_mm": "spall length L, mm (0 if healthy)",
    "sim_defect_edge_radius_mm": "spall edge radius r, mm (0 if healthy)",
    "sim_defect_angle_deg": "outer race: spall position from the load-zone centre (0 = 6 o'clock, 90 = "
    "3 o'clock, 180 = 12 o'clock); inner race and ball: initial angle, deg",
    "sim_defect_ball_index": "ball carrying a ball defect (0 otherwise)",
    "sim_n_defects": "number of spalls",
}


def _swept_columns(spec: SweepSpec) -> dict[str, str]:
    """Swept paths without a column of their own -> their column name."""
    out = {}
    for block in spec.blocks:
        for a in block.axes:
            for p in a.paths:
                if p not in _PATH_COLUMNS:
                    out[p] = "sim_" + p.split(".", 1)[1].replace("lubricant.", "").replace(".", "_")
    return dict(sorted(out.items()))


#: Notes that replace COLUMN_NOTES' in a sweep with speed or load profiles (a sweep without them
#: keeps its manifest).
PROFILE_NOTES: dict[str, str] = {
    "channel": "acc: radial acceleration of the housing at sim_sensor_angle_deg; tacho: "
    "once-per-revolution TTL pulse (5 V for 5 % of a revolution); speed: the shaft speed trace, rpm",
    "sensor_location": "the simulated bearing for acc, rig_shaft for tacho and speed",
    "sensor_mounting": "pedestal: the acc sensor is on the simulated housing; shaft: tacho and speed",
    "load": "radial load on the bearing in N, added to the shaft weight (model: gravity); with a load "
    "profile its mean over the signal (segment)",
    "speed_rpm": "the set speed; with a speed profile its mean over the signal (segment)",
    "speed_profile": "with a speed profile its shape over the signal (segment), else increasing when "
    "the run-up (sim_ramp_s) lasts past the discarded settling time",
}


def _profiles_used(spec: SweepSpec) -> dict[str, bool]:
    """{'speed_profile': used anywhere in the sweep, 'load_profile': ...}."""
    out = {}
    for path in ("operating.speed_profile", "operating.load_profile"):
        key = path.split(".")[1]
        out[key] = spec._sections["operating"][key] is not None or any(
            row[j] is not None
            for b in spec.blocks
            for a in b.axes
            for j, p in enumerate(a.paths)
            if p == path
            for row in a.values
        )
    return out


def column_notes(spec: SweepSpec) -> dict[str, str]:
    """Descriptions of the frbd columns of this sweep's metadata (for ``validate(meta, notes)``)."""
    notes = dict(COLUMN_NOTES)
    used = _profiles_used(spec)
    if used["speed_profile"]:
        notes.update({k: v for k, v in PROFILE_NOTES.items() if k != "load"})
    if used["load_profile"]:
        notes["load"] = PROFILE_NOTES["load"]
    for path, col in _swept_columns(spec).items():
        notes[col] = f"swept parameter {path} of the simulation"
    return notes


def _case_value(case: Case, path: str):
    sec, *rest = path.split(".")
    obj: Any = getattr(case, sec)
    for p in rest:
        obj = obj[int(p)] if p.isdigit() else getattr(obj, p)
    if isinstance(obj, tuple):
        return json.dumps(list(obj))
    return obj


def _bearing_id(case: Case) -> str:
    if not case.defects:
        return "sim-healthy"
    ids = []
    for d in case.defects:
        s = f"{d.location}-H{d.depth_mm:.6g}-L{d.length_mm:.6g}-r{d.edge_radius_mm:.6g}-a{d.angle_deg:.6g}"
        ids.append(s + (f"-b{d.ball_index}" if d.location == "ball" else ""))
    return "sim-" + "+".join(ids)


def signal_rows(spec: SweepSpec, sim: SimulationSpec, result, n_simulations: int) -> tuple[list, list]:
    """Metadata rows and float32 samples of one simulation (one row per segment)."""
    from frbd_data.datasets.io import metadata_row

    base = metadata_row(result)
    case = sim.case
    d0 = case.defects[0] if case.defects else None
    width = max(5, len(str(max(n_simulations - 1, 0))))
    n_seg, seg_n = spec.n_segments, spec.segment_samples
    x = np.asarray(result.acceleration, dtype=np.float32)
    ramp = case.operating.ramp_s > case.model.settle_s
    swept = {col: _case_value(case, p) for p, col in _swept_columns(spec).items()}
    used = _profiles_used(spec)
    extra = _extra_columns(spec, sim, used)
    channels = {CHANNEL: x}
    if len(spec.channels) > 1:  # a speed profile in the sweep: the tachometer and the speed trace
        channels["tacho"] = np.asarray(result.tachometer_v, dtype=np.float32)
        channels["speed"] = np.asarray(result.speed_trace_rpm, dtype=np.float32)
    sp, lp = case.operating.speed_profile, case.operating.load_profile
    rows, signals = [], []
    for k in range(n_seg):
        rec = f"sim{sim.index:0{width}d}" + (f"-seg{k:03d}" if spec.segment_s is not None else "")
        faulty = base["fault_type"] != "normal"
        row = {
            "dataset": spec.name,
            "signal_id": f"{rec}/{CHANNEL}",
            "recording_id": rec,
            "native_label": base["fault_type"],
            "channel": CHANNEL,
            "sensor_location": "test_bearing",
            "fs": float(result.fs_hz),
            "n_samples": int(seg_n),
            "fault_type": base["fault_type"],
            "fault_location": base["fault_location"],
            "sensor_at_fault": bool(faulty),
            "quantity": "acceleration",
            "unit": base["unit"],
            "sensitivity": "none",
            "axis": "radial",
            "speed_rpm": base["speed_rpm"],
            "speed_profile": "increasing" if ramp else "constant",
            "load": base["load"],
            "load_unit": "N",
            "fault_size_mm": base["fault_size_mm"],
            "bearing_id": _bearing_id(case),
            "bearing_model": base["bearing_model"],
            "bpfo": base["bpfo"],
            "bpfi": base["bpfi"],
            "bsf": base["bsf"],
            "ftf": base["ftf"],
            "repetition": int(sim.replicate),
            "sim_index": int(sim.index),
            "sim_block": sim.block,
            "sim_case": int(sim.case_index),
            "sim_segment": k,
            "sim_segment_start_s": k * seg_n / float(result.fs_hz),
            "sim_duration_s": float(spec.duration_s),
            "sim_seed": int(sim.seed),
            "sim_config_sha256": spec.config_sha256,
            "sim_variant": case.model.variant,
            "sim_races": base["sim_races"],
            "sim_lubrication": base["sim_lubrication"],
            "sim_dt_s": base["sim_dt_s"],
            "sim_axial_load_n": base["sim_axial_load_n"],
            "sim_slip": float(case.operating.slip),
            "sim_ramp_s": float(case.operating.ramp_s),
            "sim_noise_std_m_s2": float(case.sensor.noise_std_m_s2),
            "sim_sensor_angle_deg": float(case.sensor.angle_deg),
            "sim_sensor_resonance_hz": float(case.sensor.resonances_hz[0])
            if case.sensor.resonances_hz
            else 0.0,
            "sim_defect_location": base["sim_defect_location"],
            "sim_defect_depth_mm": base["sim_defect_depth_mm"],
            "sim_defect_length_mm": base["sim_defect_length_mm"],
            "sim_defect_edge_radius_mm": base["sim_defect_edge_radius_mm"],
            "sim_defect_angle_deg": base["sim_defect_angle_deg"],
            "sim_defect_ball_index": int(d0.ball_index) if d0 is not None and d0.location == "ball" else 0,
            "sim_n_defects": base["sim_n_defects"],
            **swept,
        }
        t0, t1 = k * seg_n / float(result.fs_hz), (k + 1) * seg_n / float(result.fs_hz)
        if sp is not None:
            row["speed_rpm"] = sp.mean_rpm(t0, t1)
            row["speed_profile"] = speed_shape(sp, t0, t1)
        if lp is not None:
            row["load"] = lp.mean_n(t0, t1)
        if extra:
            row.update(extra)
            if "time_s" in extra:
                row["time_s"] = extra["time_s"] + t0
                row["rul_s"] = spec.run_to_failure.life_s - row["time_s"]
        if len(channels) == 1:
            rows.append(row)
            signals.append(x[k * seg_n : (k + 1) * seg_n])
            continue
        for name, samples in channels.items():
            r = {}
            for key, v in row.items():  # sensor_mounting after sensor_location, as bearing-datasets orders
                r[key] = v
                if key == "sensor_location":
                    r["sensor_mounting"] = "pedestal"
            if name != CHANNEL:
                r.update(
                    signal_id=f"{rec}/{name}",
                    channel=name,
                    sensor_location="rig_shaft",
                    sensor_mounting="shaft",
                    sensor_at_fault=False,
                    quantity="tachometer" if name == "tacho" else "speed",
                    unit="V" if name == "tacho" else "rpm",
                    axis="none",
                )
            rows.append(r)
            signals.append(samples[k * seg_n : (k + 1) * seg_n])
    return rows, signals


def _extra_columns(spec: SweepSpec, sim: SimulationSpec, used: Mapping[str, bool]) -> dict:
    """The columns of the profiles and of a run-to-failure series (none without them)."""
    out: dict[str, Any] = {}
    given = dict(sim.overrides)
    for key in ("speed_profile", "load_profile"):
        if used[key]:
            path = f"operating.{key}"
            value = given[path] if path in given else spec._sections["operating"][key]
            out[f"sim_{key}"] = "none" if value is None else str(value)
    if spec.run_to_failure is not None:
        out.update(run_id=f"run{sim.run:03d}", time_s=float(sim.time_s), rul_s=0.0, sim_snapshot=sim.snapshot)
    return out


def speed_shape(profile, t0_s: float, t1_s: float) -> str:
    """The bearing-datasets ``speed_profile`` of a speed profile over [t0_s, t1_s]: constant,
    increasing, decreasing, inc_dec, dec_inc or varying (from the signs of the changes between
    the knots inside the window and its ends)."""
    knots = [t for t in profile.time_s if t0_s < t < t1_s]
    v = profile.speed_rpm_at(np.array([t0_s, *knots, t1_s]))
    tol = 1e-9 * max(float(np.max(np.abs(v))), 1.0)
    signs = [1 if d > 0 else -1 for d in np.diff(v) if abs(d) > tol]
    runs = [x for i, x in enumerate(signs) if i == 0 or x != signs[i - 1]]
    return {
        (): "constant",
        (1,): "increasing",
        (-1,): "decreasing",
        (1, -1): "inc_dec",
        (-1, 1): "dec_inc",
    }.get(tuple(runs), "varying")


# ---- the task a worker runs -------------------------------------------------------------
def _payload(spec: SweepSpec) -> str:
    """What a worker needs to rebuild the sweep: the canonical config, the resolved bearing,
    the expected hash and the client's versions (JSON text, a few kB)."""
    from frbd_data.datasets.store import provenance_info

    b = spec.bearing.to_dict()
    return json.dumps(
        {
            "config": dict(spec.config),
            "bearing": b,
            "config_sha256": spec.config_sha256,
            "source": spec.source,
            "versions": provenance_info(git=False),
        },
        sort_keys=True,
    )


@lru_cache(maxsize=4)
def _plan_from_payload(payload: str) -> tuple[SweepSpec, list[SimulationSpec]]:
    from frbd_data.bearings import Bearing
    from frbd_data.datasets.store import provenance_info

    data = json.loads(payload)
    mine = provenance_info(git=False)
    if mine != data["versions"]:
        diff = {k: (data["versions"].get(k), v) for k, v in mine.items() if data["versions"].get(k) != v}
        raise FrbdError(f"this worker's versions differ from the client's (client, worker): {diff}")
    bearing = Bearing(**data["bearing"])
    spec = SweepConfig.model_validate(data["config"]).build(bearing=bearing, source=data["source"])
    if spec.config_sha256 != data["config_sha256"]:
        raise FrbdError("the worker rebuilt another config hash than the client: different frbd versions?")
    return spec, expand(spec)


_PROGRESS = None  # a multiprocessing queue in pool workers: signals done, one message per simulation


def _report(n: int) -> None:
    if _PROGRESS is not None:
        try:
            _PROGRESS.put_nowait(n)
        except Exception:  # noqa: BLE001 - progress is best effort
            pass


def _where(sim: SimulationSpec) -> str:
    return (
        f"simulation {sim.index} (block {sim.block}, case {sim.case_index}: {_fmt_overrides(sim.overrides)})"
    )


def _reason(exc: BaseException) -> str:
    text = str(exc).strip()
    line = text.splitlines()[0] if text else ""
    if isinstance(exc, FrbdError):
        return line or type(exc).__name__
    return f"{type(exc).__name__}: {line}" if line else type(exc).__name__


def _failure_record(sim: SimulationSpec, reason: str) -> dict:
    """What the part record and the manifest keep of a simulation that raised."""
    return {
        "sim_index": int(sim.index),
        "block": sim.block,
        "case_index": int(sim.case_index),
        "replicate": int(sim.replicate),
        "seed": int(sim.seed),
        "overrides": {path: value for path, value in sim.overrides},
        "where": _where(sim),
        "error": reason,
    }


def simulate_part(
    payload: str, out: str, part: int, fail_fast: bool = False, twins: tuple[tuple[str, str], ...] = ()
) -> dict:
    """Simulate part ``part`` of a sweep and write it into ``out`` (run by a worker).

    A simulation that raises is recorded in the part (see the module doc) and the others are
    written; with ``fail_fast`` it raises :class:`SimulationFailedError` instead. ``twins``:
    (payload, folder) of the sweep's twins (:func:`run_sweep`), whose part is written from the
    same simulations with their own noise. Returns the part's summary (file name, checksum,
    bytes, rows, ``n_failed`` and ``n_failed_signals``): no samples.
    """
    from frbd_data.datasets.store import write_part
    from frbd_data.physics.simulator import simulate

    spec, sims = _plan_from_payload(payload)
    chunk = sims[part * spec.part_size : (part + 1) * spec.part_size]
    if not chunk:
        raise FrbdError(f"part {part} is beyond the sweep's {len(sims)} simulations")
    twin_specs = [_plan_from_payload(p)[0] for p, _ in twins]
    outs = [(spec, Path(out)), *((t, Path(o)) for t, (_, o) in zip(twin_specs, twins, strict=True))]
    rows: list[list] = [[] for _ in outs]
    signals: list[list] = [[] for _ in outs]
    failed = []
    background = None if spec.background is None else spec.background.signal(spec.fs_hz)
    twin_bgs = tuple(None if t.background is None else t.background.signal(t.fs_hz) for t in twin_specs)
    for sim in chunk:
        c = sim.case
        try:
            result = simulate(
                c.bearing,
                c.operating,
                list(c.defects) or None,
                c.model,
                spec.duration_s,
                spec.fs_hz,
                sim.seed,
                rig=c.rig,
                sensor=c.sensor,
                background=background,
                twin_backgrounds=twin_bgs,
            )
            results = [result, *(replace(result, acceleration=x, twins=()) for x in result.twins)]
            made = [signal_rows(sp, sim, res, len(sims)) for (sp, _), res in zip(outs, results, strict=True)]
        except Exception as exc:  # noqa: BLE001 - one case never stops a sweep (recorded with its type)
            if fail_fast:
                raise SimulationFailedError(f"{_where(sim)}: {_reason(exc)}") from None
            failed.append(_failure_record(sim, _reason(exc)))
            _report(spec.signals_per_simulation)
            continue
        for k, (r, s) in enumerate(made):
            rows[k] += r
            signals[k] += s
        _report(len(made[0][0]))
    infos = [
        write_part(o, part, rows[k], signals[k], sp.rows_per_row_group, sp.config_sha256, failed)
        for k, (sp, o) in enumerate(outs)
    ]
    return {**infos[0], "n_failed_signals": len(failed) * spec.signals_per_simulation}


# ---- executors --------------------------------------------------------------------------
def _alive(pid: int) -> bool:
    """True while process ``pid`` exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - another user's process reusing the pid
        return True
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            return fh.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except OSError:  # pragma: no cover - no /proc
        return True


def _init_worker(queue, main_pid: int, limit_threads: bool = True) -> None:
    """Pool worker start: progress queue, one BLAS thread, exit when the main process dies
    (a worker of a forkserver is not its child: it would otherwise wait forever)."""
    global _PROGRESS
    _PROGRESS = queue
    os.environ.update(BLAS_ENV)
    if limit_threads:
        try:
            from threadpoolctl import threadpool_limits

            threadpool_limits(1)
        except ImportError:  # pragma: no cover
            pass

    def watch():
        while True:
            time.sleep(0.5)
            if not _alive(main_pid):
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


# What the fork server imports once, before it forks the workers: every module a worker needs
# (store's and the simulator's lazy imports: pandas, pyarrow, the recordings' checksums) and
# numba's contexts (_warm), which each worker imported again at its first part otherwise (about
# 1 s of each worker's start, measured with py-spy on `frbd benchmark --quick`).
_FORKSERVER_PRELOAD = [
    "frbd_data.datasets.sweep",
    "frbd_data.datasets.store",
    "frbd_data.datasets.io",
    "frbd_data.physics.simulator",
    "frbd_data.recordings.loaders",
    "pandas",
    "pyarrow",
    "pyarrow.parquet",
    "frbd_data.datasets._warm",
]


def _mp_context():
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(_FORKSERVER_PRELOAD)
        return ctx
    return mp.get_context("spawn")


class _BlasEnv:
    """OMP/OPENBLAS/MKL_NUM_THREADS=1 in the environment the worker processes start with."""

    def __enter__(self):
        self.saved = {k: os.environ.get(k) for k in BLAS_ENV}
        os.environ.update(BLAS_ENV)

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _run_local(
    payload: str, out: Path, todo: list[int], workers: int, bar, fail_fast: bool = False, twins: tuple = ()
) -> None:
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = _mp_context()
    queue = ctx.Queue()

    def drain():
        while True:
            try:
                bar.update(queue.get_nowait())
            except Exception:  # noqa: BLE001 - queue.Empty
                return

    with _BlasEnv():  # the worker processes (and the fork server) start with these variables
        ex = ProcessPoolExecutor(
            max_workers=min(workers, len(todo)),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(queue, os.getpid()),
        )
        try:
            pending = {ex.submit(simulate_part, payload, str(out), p, fail_fast, twins) for p in todo}
            while pending:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                drain()
                for f in done:
                    f.result()
            time.sleep(0.05)
            drain()
        except BrokenProcessPool:
            raise FrbdError(
                "a worker process died (out of memory or killed); rerun the same command to resume"
            ) from None
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
            queue.close()


def _local_cluster_size(address: str) -> int | None:
    """N of a ``local:N`` scheduler address, None for the address of a running scheduler; a
    one-line FrbdError for a malformed ``local:`` address (checked before dask is needed)."""
    if not address.startswith("local:"):
        return None
    n = address[len("local:") :]
    if not n.isdigit() or int(n) < 1:
        raise FrbdError(f"--scheduler local:N needs a number of workers N >= 1, got {address!r}")
    return int(n)


def _run_dask(
    address: str, payload: str, out: Path, todo: list[int], bar, fail_fast: bool = False, twins: tuple = ()
) -> None:
    n_local = _local_cluster_size(address)
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise FrbdError("--scheduler needs dask distributed: pip install 'frbd[dist]'") from None
    cluster = None
    if n_local is not None:
        cluster = LocalCluster(
            n_workers=n_local,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port: no clash with another cluster
            env=dict(BLAS_ENV),
        )
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="30s")
        except OSError as exc:
            raise FrbdError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None
    try:
        run = uuid.uuid4().hex[:8]
        futures = [
            client.submit(
                simulate_part,
                payload,
                str(out),
                p,
                fail_fast,
                twins,
                key=f"frbd-part-{p:05d}-{run}",
                pure=False,
            )
            for p in todo
        ]
        try:
            for fut in as_completed(futures):
                info = fut.result()
                bar.update(info["n_rows"] + info.get("n_failed_signals", 0))
                fut.release()
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---- the public entry point -------------------------------------------------------------
@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did."""

    path: Path
    n_signals: int
    n_simulations: int
    n_parts: int
    parts_written: int
    parts_reused: int
    wall_s: float
    bytes: int
    status: str  # "written", "resumed" or "complete" (nothing to do)
    failed: tuple[dict, ...] = ()  # simulations that raised: sim_index, block, case_index, ..., error
    twins: tuple[SweepReport, ...] = ()  # run_sweep(twins=...): what was done for each twin

    @property
    def n_failed(self) -> int:
        """Simulations that raised (their signals are not in the dataset)."""
        return len(self.failed)


def run_sweep(
    config,
    out,
    *,
    overrides=(),
    workers: int | None = None,
    scheduler: str | None = None,
    overwrite: bool = False,
    progress: bool | None = None,
    calibration=None,
    fail_fast: bool = False,
    twins: Sequence[tuple[SweepSpec, Any]] = (),
) -> SweepReport:
    """Run a sweep into the dataset folder ``out`` (resuming an interrupted run).

    Parameters
    ----------
    config : path of a sweep YAML, a :class:`SweepConfig` or a :class:`SweepSpec`
    out : folder of the dataset (created; bearing-datasets layout)
    overrides : ``KEY=VALUE`` strings applied to a YAML config (``--set``)
    calibration : a calibration fragment (path or dict, ``frbd calibrate``) merged into a YAML config
    workers : local worker processes (default: all cores); not with ``scheduler``
    scheduler : Dask scheduler address, or ``local:N`` for a local Dask cluster of N workers
    overwrite : replace a dataset of another config in ``out``
    progress : progress bar on stderr; None: only on a terminal
    fail_fast : stop at the first simulation that raises (:class:`SimulationFailedError`) instead
        of recording it and going on
    twins : (spec, folder) pairs of sweeps that differ from this one only by their ``background``
        section (the same simulations with another noise: a recorded background, or the synthetic
        noise): each simulation is integrated once and written, with each one's noise, into every
        folder. Every dataset is the one its own run_sweep would write, bit for bit; a part missing
        from any of them is simulated for all (rewriting the same bytes in the others).

    Returns
    -------
    SweepReport
        ``failed`` lists the simulations that raised (their parts are redone by a rerun).

    Raises
    ------
    FrbdError
        Invalid config or case, ``out`` holds another dataset (without ``overwrite``), a worker
        process died; :class:`SimulationFailedError` when every simulation raised (or the first
        one with ``fail_fast``).
    """
    from tqdm.auto import tqdm

    from frbd_data.datasets.store import DatasetWriter

    if calibration is not None and isinstance(config, (SweepSpec, SweepConfig)):
        raise FrbdError("calibration applies to a YAML config, not to a built SweepSpec/SweepConfig")
    if isinstance(config, SweepSpec):
        spec = config
        if overrides:
            raise FrbdError("overrides apply to a YAML config, not to a built SweepSpec")
    elif isinstance(config, SweepConfig):
        spec = config.model_copy().build() if not overrides else None
        if spec is None:
            raise FrbdError("overrides apply to a YAML config, not to a SweepConfig")
    else:
        _, spec = load_config(config, overrides, calibration)
    if workers is not None and scheduler is not None:
        raise FrbdError("give either workers (local pool) or scheduler (Dask), not both")
    if scheduler is not None:
        _local_cluster_size(scheduler)  # a malformed address is bad usage, found before any work
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise FrbdError(f"workers must be an integer >= 1, got {workers!r}")
    t0 = time.perf_counter()
    sims = expand(spec)
    n_parts = math.ceil(len(sims) / spec.part_size)
    sizes = {
        p: len(sims[p * spec.part_size : (p + 1) * spec.part_size]) * spec.signals_per_simulation
        for p in range(n_parts)
    }
    out = Path(out)
    twins = [(_twin_spec(spec, t), Path(o)) for t, o in twins]
    if len({out.resolve(), *(o.resolve() for _, o in twins)}) < len(twins) + 1:
        raise FrbdError("a sweep and its twins need one output folder each")
    with contextlib.ExitStack() as stack:
        writer = stack.enter_context(DatasetWriter(out, spec, sims, overwrite=overwrite))
        twin_writers = [stack.enter_context(DatasetWriter(o, t, sims, overwrite=overwrite)) for t, o in twins]
        writers = [writer, *twin_writers]
        if all(w.status == "complete" for w in writers):
            reports = [
                SweepReport(w.out, w.n_signals, len(sims), n_parts, 0, n_parts, 0.0, w.bytes(), "complete")
                for w in writers
            ]
            return replace(reports[0], twins=tuple(reports[1:]))
        # the datasets still to write: the first is simulated with its noise, the others as its twins
        active = [w for w in writers if w.status != "complete"]
        todo = [p for p in range(n_parts) if any(p not in w.done for w in active)]
        total = sum(sizes.values())
        with tqdm(
            total=total,
            initial=total - sum(sizes[p] for p in todo),
            unit="signal",
            desc=spec.name,
            disable=None if progress is None else not progress,
            smoothing=0.1,
        ) as bar:
            if todo:
                first, *rest = active
                payload = _payload(first.spec)
                twin_args = tuple((_payload(w.spec), str(w.out)) for w in rest)
                if scheduler is not None:
                    _run_dask(scheduler, payload, first.out, todo, bar, fail_fast, twin_args)
                else:
                    _run_local(
                        payload, first.out, todo, workers or default_workers(), bar, fail_fast, twin_args
                    )
        reports = []
        for w in writers:
            if w.status == "complete":
                reports.append(
                    SweepReport(
                        w.out, w.n_signals, len(sims), n_parts, 0, n_parts, 0.0, w.bytes(), "complete"
                    )
                )
                continue
            w.finalize(column_notes(w.spec))
            reports.append(
                SweepReport(
                    w.out,
                    w.n_signals,
                    len(sims),
                    n_parts,
                    len(todo),
                    n_parts - len(todo),
                    time.perf_counter() - t0,
                    w.bytes(),
                    "resumed" if w.done else "written",
                    tuple(w.failed),
                )
            )
        return replace(reports[0], twins=tuple(reports[1:]))


def _twin_spec(spec: SweepSpec, twin) -> SweepSpec:
    """``twin`` (a SweepSpec) checked to be ``spec`` but for its ``background`` section."""
    if not isinstance(twin, SweepSpec):
        raise FrbdError(f"a twin is a built SweepSpec, got {type(twin).__name__}")

    def rest(s: SweepSpec) -> dict:
        return {k: v for k, v in dict(s.config).items() if k != "background"}

    if rest(twin) != rest(spec) or twin.bearing.to_dict() != spec.bearing.to_dict():
        diff = sorted(k for k in {*rest(twin), *rest(spec)} if rest(twin).get(k) != rest(spec).get(k))
        raise FrbdError(
            "a twin sweep may differ from its sweep only by its background section; it differs in "
            + (", ".join(diff) or "its bearing")
        )
    return twin
