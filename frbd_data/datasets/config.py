"""Sweep configs: YAML -> validated pydantic models -> frozen frbd dataclasses.

A sweep config names the bearing, the fixed parameters of every signal (sections ``operating``,
``defect``, ``model``, ``rig``, ``sensor``: the fields and defaults of :class:`Operating`,
:class:`~frbd_data.physics.defects.Spall`, :class:`ModelOptions`, :class:`Rig`, :class:`Sensor`), the
axes to vary and how to sample them::

    name: my_sweep               # dataset name (the `dataset` column); letters, digits, _ . -
    bearing: 6205-2RS            # catalogue name or a bearing YAML file (relative to this file)
    duration_s: 1.0              # simulated signal, s (after model.settle_s of discarded run-in)
    fs_hz: 12000                 # output sampling rate, Hz
    segment_s: null              # cut each signal into segments of this length (s), one row each
    seed: 0                      # change it for new random realisations of the same sweep
    replicates: 1                # signals per case, each with its own seed
    part_size: null              # simulations per signals/part-*.parquet (null: about 8 MB,
                                 # at most 1/32 of the sweep)
    operating: {load_n: 50}      # fixed values (defaults: the simulator's)
    defect: {location: outer, depth_mm: 0.3, length_mm: 0.4, edge_radius_mm: 0.15}
    axes:                        # crossed with every block below (lists only)
      variant: [flexible_grease, rigid_dry]
    sweep:                       # one block, or a list of blocks whose signals are concatenated
      - name: speeds
        method: grid             # grid (default) | random | lhs (Latin hypercube)
        axes:
          speed_rpm: [1397, 1797, 2197]                     # a list: one grid dimension
          load_n: {low: 50, high: 200, num: 4}              # grid: num points, linear or log
          depth_mm,length_mm: [[0.3, 0.4], [0.5, 0.8]]      # zipped lists ("lists")
      - name: random
        method: lhs
        samples: 50              # draws per combination of the listed values
        axes:
          location: [inner, outer]                          # listed: crossed (grid)
          length_mm: {low: 0.18, high: 0.71}                # sampled uniformly ...
          base_viscosity_pa_s: {low: 0.005, high: 0.05, scale: log}   # ... or log-uniformly
          angle_deg: {choices: [0, 90, 180]}                # sampled from a list

A recorded background (optional) replaces the sensor's synthetic Gaussian noise by a healthy
recording of the machine (:func:`frbd_data.physics.simulator.recorded_noise`: a random offset and
polarity per signal, the sensor's randomised tilt and ripple, scaled to ``noise_std_m_s2``)::

    background:
      file: ../data/healthy.mat  # any recording frbd reads (CWRU/MFPT .mat, CSV, NPY, WAV, Parquet),
                                 # relative to this file
      channel: DE                # CWRU channel or generic column (auto: the only one)
      part: [0.0, 0.5]           # the part of it used, fractions of its length
      fs_hz: null                # sampling rate of a generic file (CSV, NPY); unit: its unit (g)
      sha256: null               # the file's checksum: checked when given, filled in otherwise

The recording is converted to m/s^2, cut to ``part``, resampled to ``fs_hz`` and its mean removed.
Its checksum, channel and part enter ``config_sha256``; its path does not, so a corpus does not
change with where the file lies.

Speed and load profiles (optional; ``operating.speed_profile``/``load_profile``, or axes of those
names) are each one of ``{ramp: {start_rpm, end_rpm, duration_s[, start_s]}}`` (``start_n``,
``end_n`` for a load), ``{sinusoidal: {mean_rpm, amplitude_fraction, frequency_hz[, duration_s]}}``
(``mean_n``), ``{table: {time_s: [...], speed_rpm: [...]}}`` (``load_n``) or ``{csv: FILE}``
(columns ``time_s,speed_rpm`` / ``time_s,load_n``, relative to this file; its sha256, not its
path, enters ``config_sha256``). A run-to-failure series (optional) makes every case a run of
snapshots while the spall grows (:mod:`frbd_data.physics.growth`)::

    run_to_failure:
      snapshots: 100             # signals of duration_s per run
      interval_s: 600            # machine time between snapshots, s
      life_s: null               # end of life, s (null: the last snapshot's time)
      growth: {law: exponential, initial_length_mm: 0.18, final_length_mm: 2.0, final_depth_mm: 0.3}

Both stay out of ``config_sha256`` when absent, so older configs keep their hashes.

An axis is named by a dotted path into the sections (``operating.speed_rpm``,
``model.lubricant.grease_film_factor``, ``sensor.resonances_hz.0``) or by a field name that is
unique across them (``speed_rpm``, ``grease_film_factor``; ``angle_deg`` is the defect's, the
sensor's is ``sensor.angle_deg``). ``variant`` sets ``model.races`` and ``model.lubrication``
together (``flexible_grease``, ``flexible_dry``, ``rigid_grease``, ``rigid_dry``);
``resonance_hz`` is ``sensor.resonances_hz.0``; ``location: none`` is a healthy bearing.

Every problem is reported as one line naming the field: ``configs/x.yaml:
sweep.axes.speed_rpm.low: Input should be greater than 0``. Values are checked by pydantic (types,
bounds of single fields) and by the frbd dataclasses themselves (their :class:`FrbdError`
messages, e.g. an edge radius larger than half the defect length), every case of the sweep before
the first simulation starts (:func:`frbd_data.datasets.sweep.expand`).

``config_sha256`` hashes the whole config (all defaults filled in, ``description`` left out) and
the bearing's geometry; the signals' seeds and the random blocks' draws are derived from
``seeds_sha256``, the same hash without the ``background`` section (:mod:`frbd_data.datasets.sweep`):
a sweep with a recorded background simulates the same cases with the same seeds as the sweep
without it, so the two differ by their noise alone.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import functools
import hashlib
import json
import math
import types
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    TypeAdapter,
    ValidationError,
    field_validator,
    model_validator,
)

from frbd_data.bearings import Bearing, load_bearing
from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.physics.defects import Spall
from frbd_data.physics.growth import SpallGrowth
from frbd_data.physics.simulator import Lubricant, ModelOptions, Operating, Rig, Sensor

__all__ = [
    "Axis",
    "Block",
    "Case",
    "SweepConfig",
    "SweepSpec",
    "apply_overrides",
    "axis_paths",
    "load_config",
    "parse_config",
]

#: Model variants: ``<races>_<lubrication>``.
VARIANTS = ("flexible_grease", "flexible_dry", "rigid_grease", "rigid_dry")
#: Bytes of float32 samples per row group (and per part by default), as bearing-datasets.
ROW_GROUP_BYTES = 8 << 20
#: Default part size: about ROW_GROUP_BYTES of samples, but small enough for this many parts
#: (tasks to share among workers).
MIN_PARTS = 32


def _default(cls, name: str):
    """The default of a field of an frbd dataclass (one source of truth for the defaults)."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()


# ---- pydantic models of the YAML --------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


_SHA256 = r"^[0-9a-f]{64}$"
#: knots per period of a tabulated sinusoidal profile (SpeedProfile.sinusoidal's default)
SINE_POINTS_PER_PERIOD = 64


class _Ramp(_Strict):
    duration_s: float = Field(gt=0, description="length of the ramp, s")
    start_s: float = Field(0.0, ge=0, description="start of the ramp from the start of the signal, s")


class SpeedRampConfig(_Ramp):
    """A run-up or run-down: ``start_rpm`` to ``end_rpm`` over ``duration_s`` from ``start_s``."""

    start_rpm: float = Field(ge=0)
    end_rpm: float = Field(ge=0)


class LoadRampConfig(_Ramp):
    """A load ramp: ``start_n`` to ``end_n`` over ``duration_s`` from ``start_s``."""

    start_n: float = Field(ge=0)
    end_n: float = Field(ge=0)


class _Sine(_Strict):
    amplitude_fraction: float = Field(ge=0, lt=1, description="amplitude / mean")
    frequency_hz: float = Field(gt=0)
    duration_s: float | None = Field(None, gt=0, description="tabulated span, s (null: the signal's)")


class SpeedSineConfig(_Sine):
    """``mean_rpm (1 + amplitude_fraction sin(2 pi frequency_hz t))``."""

    mean_rpm: float = Field(gt=0)


class LoadSineConfig(_Sine):
    """``mean_n (1 + amplitude_fraction sin(2 pi frequency_hz t))``."""

    mean_n: float = Field(ge=0)


class SpeedTableConfig(_Strict):
    time_s: list[float] = Field(min_length=1)
    speed_rpm: list[float] = Field(min_length=1)


class LoadTableConfig(_Strict):
    time_s: list[float] = Field(min_length=1)
    load_n: list[float] = Field(min_length=1)


class _ProfileConfig(_Strict):
    """A profile given in one of four forms (exactly one key): ``ramp``, ``sinusoidal``,
    ``table`` or ``csv`` (a file, relative to the config; its ``sha256`` is filled in and enters
    the config hash in place of its path)."""

    csv: str | None = None
    sha256: str | None = Field(None, pattern=_SHA256)

    @model_validator(mode="after")
    def _one_form(self):
        given = [k for k in ("ramp", "sinusoidal", "table", "csv") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "a profile is exactly one of ramp, sinusoidal, table or csv"
                + (f", got {', '.join(given)}" if given else "")
            )
        if self.sha256 is not None and self.csv is None:
            raise ValueError("sha256 is the checksum of a csv profile")
        return self

    def jsonable(self) -> dict:
        """The compact form (the config's canonical JSON)."""
        return self.model_dump(mode="json", exclude_none=True)

    def __str__(self) -> str:
        form = next(k for k in ("ramp", "sinusoidal", "table", "csv") if getattr(self, k) is not None)
        if form == "csv":
            return f"csv:{Path(self.csv).name}"
        v = getattr(self, form)
        if form == "table":
            return f"table:{len(v.time_s)}_knots"
        d = v.model_dump()
        unit = "rpm" if "mean_rpm" in d or "start_rpm" in d else "N"
        if form == "ramp":
            a, b = (d["start_rpm"], d["end_rpm"]) if unit == "rpm" else (d["start_n"], d["end_n"])
            return f"ramp({a:g}-{b:g} {unit} in {d['duration_s']:g} s from {d['start_s']:g} s)"
        mean = d["mean_rpm"] if unit == "rpm" else d["mean_n"]
        return (
            f"sinusoidal({mean:g} {unit} +-{100 * d['amplitude_fraction']:g} % at {d['frequency_hz']:g} Hz)"
        )


def _sine_knots(mean: float, frac: float, f_hz: float, duration_s: float) -> tuple[list, list]:
    import numpy as np

    n = int(math.ceil(duration_s * f_hz * SINE_POINTS_PER_PERIOD)) + 1
    t = np.linspace(0.0, duration_s, n)
    return t.tolist(), (mean * (1.0 + frac * np.sin(2 * math.pi * f_hz * t))).tolist()


def _ramp_knots(a: float, b: float, duration_s: float, start_s: float) -> tuple[list, list]:
    if start_s > 0:
        return [0.0, start_s, start_s + duration_s], [a, a, b]
    return [0.0, duration_s], [a, b]


class SpeedProfileConfig(_ProfileConfig):
    """A speed profile (:class:`frbd_data.physics.profiles.SpeedProfile`)."""

    ramp: SpeedRampConfig | None = None
    sinusoidal: SpeedSineConfig | None = None
    table: SpeedTableConfig | None = None

    def build(self, duration_s: float):
        from frbd_data.physics.profiles import SpeedProfile

        if self.ramp is not None:
            r = self.ramp
            return SpeedProfile.ramp(r.start_rpm, r.end_rpm, r.duration_s, r.start_s)
        if self.sinusoidal is not None:
            s = self.sinusoidal
            return SpeedProfile.sinusoidal(
                s.mean_rpm, s.amplitude_fraction, s.frequency_hz, s.duration_s or duration_s
            )
        if self.table is not None:
            return SpeedProfile(tuple(self.table.time_s), tuple(self.table.speed_rpm), "table")
        return _csv_profile("speed", self.csv, self.sha256)


class LoadProfileConfig(_ProfileConfig):
    """A radial load profile (:class:`frbd_data.physics.profiles.LoadProfile`)."""

    ramp: LoadRampConfig | None = None
    sinusoidal: LoadSineConfig | None = None
    table: LoadTableConfig | None = None

    def build(self, duration_s: float):
        from frbd_data.physics.profiles import LoadProfile

        if self.ramp is not None:
            r = self.ramp
            return LoadProfile(*_ramp_knots(r.start_n, r.end_n, r.duration_s, r.start_s))
        if self.sinusoidal is not None:
            s = self.sinusoidal
            return LoadProfile(
                *_sine_knots(s.mean_n, s.amplitude_fraction, s.frequency_hz, s.duration_s or duration_s)
            )
        if self.table is not None:
            return LoadProfile(tuple(self.table.time_s), tuple(self.table.load_n))
        return _csv_profile("load", self.csv, self.sha256)


@functools.lru_cache(maxsize=32)
def _csv_profile(kind: str, path: str, sha256: str | None):
    """A CSV profile, read once per process (its checksum was checked when the spec was built)."""
    from frbd_data.physics.profiles import LoadProfile, SpeedProfile

    return (SpeedProfile if kind == "speed" else LoadProfile).from_csv(path)


PROFILE_PATHS = {"operating.speed_profile": SpeedProfileConfig, "operating.load_profile": LoadProfileConfig}


def _resolve_profile(value, base_dir, loc: tuple) -> tuple[Any, list]:
    """A profile config with its CSV file (if any) resolved: absolute path, checksum checked or
    filled in, content read and checked. Returns (profile, problems)."""
    if not isinstance(value, _ProfileConfig) or value.csv is None:
        return value, []
    from frbd_data.recordings.loaders import file_sha256

    p = Path(value.csv).expanduser()
    if not p.is_absolute() and base_dir is not None and (Path(base_dir) / p).exists():
        p = Path(base_dir) / p
    if not p.is_file():
        return None, [((*loc, "csv"), f"profile '{value.csv}' does not exist")]
    sha = file_sha256(p)
    if value.sha256 is not None and value.sha256 != sha:
        return None, [((*loc, "sha256"), f"'{p.name}' has sha256 {sha[:12]}..., not {value.sha256[:12]}...")]
    out = value.model_copy(update={"csv": str(p.resolve()), "sha256": sha})
    try:
        out.build(1.0)
    except FrbdError as exc:
        return None, [(loc, str(exc))]
    return out, []


class OperatingConfig(_Strict):
    """Operating condition (:class:`frbd_data.Operating`)."""

    speed_rpm: float = Field(_default(Operating, "speed_rpm"), gt=0, description="shaft speed, rpm")
    load_n: float = Field(
        _default(Operating, "load_n"), ge=0, description="radial load, N (added to the shaft weight)"
    )
    axial_load_n: float = Field(_default(Operating, "axial_load_n"), ge=0, description="axial load, N")
    ramp_s: float = Field(_default(Operating, "ramp_s"), ge=0, description="run-up from rest, s")
    slip: float = Field(_default(Operating, "slip"), ge=0, le=0.1, description="ball slip, fraction")
    gravity: bool = _default(Operating, "gravity")
    speed_profile: SpeedProfileConfig | None = Field(
        None, description="speed varying with time (ramp, sinusoidal, table or csv); speed_rpm unused"
    )
    load_profile: LoadProfileConfig | None = Field(
        None, description="radial load varying with time (ramp, sinusoidal, table or csv); load_n unused"
    )


class DefectConfig(_Strict):
    """One arc-edged spall (:class:`frbd_data.Spall`); ``location: none`` is a healthy bearing."""

    location: Literal["outer", "inner", "ball", "none"] = _default(Spall, "location")
    depth_mm: float = Field(_default(Spall, "depth_mm"), gt=0)
    length_mm: float = Field(_default(Spall, "length_mm"), gt=0)
    edge_radius_mm: float = Field(_default(Spall, "edge_radius_mm"), ge=0)
    angle_deg: float = _default(Spall, "angle_deg")
    ball_index: int = Field(_default(Spall, "ball_index"), ge=0)


class LubricantConfig(_Strict):
    """Grease and base oil (:class:`frbd_data.Lubricant`)."""

    base_viscosity_pa_s: float = Field(_default(Lubricant, "base_viscosity_pa_s"), gt=0)
    pressure_viscosity_pa_inv: float = Field(_default(Lubricant, "pressure_viscosity_pa_inv"), gt=0)
    grease_film_factor: float = Field(_default(Lubricant, "grease_film_factor"), ge=0.5, le=3.0)


class ModelConfig(_Strict):
    """Model variant and numerics (:class:`frbd_data.ModelOptions`)."""

    races: Literal["flexible", "rigid"] = _default(ModelOptions, "races")
    lubrication: Literal["grease", "dry"] = _default(ModelOptions, "lubrication")
    max_mode_order: int = Field(_default(ModelOptions, "max_mode_order"), ge=2, le=12)
    max_mode_hz: float = Field(_default(ModelOptions, "max_mode_hz"), gt=0)
    ring_damping_ratio: float = Field(_default(ModelOptions, "ring_damping_ratio"), ge=0, le=0.99)
    structural_loss_factor: float = Field(_default(ModelOptions, "structural_loss_factor"), ge=0, le=2)
    lubricant: LubricantConfig = Field(default_factory=LubricantConfig)
    settle_s: float = Field(_default(ModelOptions, "settle_s"), ge=0)
    step_safety: float = Field(_default(ModelOptions, "step_safety"), gt=0, le=1.5)
    dt_s: float | None = Field(_default(ModelOptions, "dt_s"), gt=0)
    defect_profile_radius: Literal["ball", "relative"] = _default(ModelOptions, "defect_profile_radius")
    ball_wander: float = Field(_default(ModelOptions, "ball_wander"), ge=0, le=1)
    ball_spin_slip: float = Field(_default(ModelOptions, "ball_spin_slip"), ge=0, le=1)
    # the simulator v2 options (docs/physics.md, "Simulator v2 options"), all off by default
    multirate: bool = _default(ModelOptions, "multirate")
    unbalance_grade_mm_s: float = Field(_default(ModelOptions, "unbalance_grade_mm_s"), ge=0, le=4000)
    unbalance_mass_kg: float | None = Field(_default(ModelOptions, "unbalance_mass_kg"), gt=0)
    runout_um: float = Field(_default(ModelOptions, "runout_um"), ge=0, le=100)
    cage: Literal["kinematic", "traction"] = _default(ModelOptions, "cage")
    traction_limit: float | None = Field(_default(ModelOptions, "traction_limit"), gt=0, le=1)
    traction_slip_scale: float | None = Field(_default(ModelOptions, "traction_slip_scale"), gt=0, le=0.5)
    ball_mass: bool = _default(ModelOptions, "ball_mass")
    ball_damping: Literal["contact", "own_mode"] = _default(ModelOptions, "ball_damping")


class RigConfig(_Strict):
    """Shaft, housing and ring supports (:class:`frbd_data.Rig`)."""

    shaft_mass_kg: float = Field(_default(Rig, "shaft_mass_kg"), gt=0)
    housing_mass_kg: float = Field(_default(Rig, "housing_mass_kg"), gt=0)
    housing_stiffness_n_m: float = Field(_default(Rig, "housing_stiffness_n_m"), gt=0)
    housing_damping_ratio: float = Field(_default(Rig, "housing_damping_ratio"), ge=0, le=0.99)
    outer_foundation_n_m2: float = Field(_default(Rig, "outer_foundation_n_m2"), ge=0)
    inner_foundation_n_m2: float = Field(_default(Rig, "inner_foundation_n_m2"), ge=0)
    shaft_support_stiffness_n_m: float = Field(_default(Rig, "shaft_support_stiffness_n_m"), ge=0)


class SensorConfig(_Strict):
    """Accelerometer and its transfer path (:class:`frbd_data.Sensor`)."""

    angle_deg: float = _default(Sensor, "angle_deg")
    resonances_hz: tuple[Annotated[float, Field(gt=0)], ...] = _default(Sensor, "resonances_hz")
    damping_ratios: tuple[Annotated[float, Field(gt=0, le=0.99)], ...] = _default(Sensor, "damping_ratios")
    weights: tuple[float, ...] = _default(Sensor, "weights")
    noise_std_m_s2: float = Field(_default(Sensor, "noise_std_m_s2"), ge=0)
    unit: Literal["m/s2", "g"] = _default(Sensor, "unit")
    gain: float = Field(_default(Sensor, "gain"), ge=0)
    noise_shape_hz: tuple[Annotated[float, Field(ge=0)], ...] = _default(Sensor, "noise_shape_hz")
    noise_shape_db: tuple[float, ...] = _default(Sensor, "noise_shape_db")
    noise_tilt_db_per_octave: float = _default(Sensor, "noise_tilt_db_per_octave")
    noise_tilt_from_hz: float = Field(_default(Sensor, "noise_tilt_from_hz"), gt=0)
    noise_ripple_db: tuple[float, ...] = _default(Sensor, "noise_ripple_db")


#: Fields added after corpora were built; left out of the config hash while at their default so
#: that a config which does not use them keeps its hash, its signals' seeds and its output.
_HASH_OMITTED_DEFAULTS = {
    "sensor": {
        "noise_tilt_db_per_octave": _default(Sensor, "noise_tilt_db_per_octave"),
        "noise_tilt_from_hz": _default(Sensor, "noise_tilt_from_hz"),
        "noise_ripple_db": list(_default(Sensor, "noise_ripple_db")),
    },
    # the simulator v2 options (issue 13)
    "model": {
        k: _default(ModelOptions, k)
        for k in (
            "multirate",
            "unbalance_grade_mm_s",
            "unbalance_mass_kg",
            "runout_um",
            "cage",
            "traction_limit",
            "traction_slip_scale",
            "ball_mass",
            "ball_damping",
        )
    },
    "rig": {"shaft_support_stiffness_n_m": _default(Rig, "shaft_support_stiffness_n_m")},
    # speed and load profiles (issue 14)
    "operating": {"speed_profile": None, "load_profile": None},
}


SECTIONS: dict[str, type[_Strict]] = {
    "operating": OperatingConfig,
    "defect": DefectConfig,
    "model": ModelConfig,
    "rig": RigConfig,
    "sensor": SensorConfig,
}


class RangeAxis(_Strict):
    """Values from ``low`` to ``high``: ``num`` evenly spaced points in a grid block, uniform
    (``scale: linear``) or log-uniform (``scale: log``) draws in a random or lhs block."""

    low: float
    high: float
    scale: Literal["linear", "log"] = "linear"
    num: int | None = Field(None, ge=1)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.high > self.low:
            raise ValueError(f"high ({self.high:g}) must be greater than low ({self.low:g})")
        if self.scale == "log" and self.low <= 0:
            raise ValueError(f"scale log needs low > 0, got {self.low:g}")
        return self


class ChoicesAxis(_Strict):
    """Values drawn from a list in a random or lhs block (a Latin hypercube balances them)."""

    choices: list[Any] = Field(min_length=1)


class ValuesAxis(_Strict):
    """Listed values: one dimension of the grid (zipped for a comma-joined axis name)."""

    values: list[Any] = Field(min_length=1)


def _axis_kind(v) -> str | None:
    if isinstance(v, BaseModel):
        return {RangeAxis: "range", ChoicesAxis: "choices", ValuesAxis: "values"}.get(type(v))
    if isinstance(v, dict):
        return "choices" if "choices" in v else "values" if "values" in v else "range"
    return None


AxisValue = Annotated[
    Annotated[RangeAxis, Tag("range")]
    | Annotated[ChoicesAxis, Tag("choices")]
    | Annotated[ValuesAxis, Tag("values")],
    Discriminator(
        _axis_kind,
        custom_error_type="axis",
        custom_error_message="an axis is a list of values, {low, high[, scale, num]} or {choices: [...]}",
    ),
]
_AXIS_TAGS = ("range", "choices", "values")


def _lists_to_values(axes):
    """A list (or a single value) is shorthand for ``{values: [...]}``."""
    if not isinstance(axes, dict):
        return axes
    return {
        k: v if isinstance(v, (dict, BaseModel)) else {"values": list(v) if isinstance(v, list) else [v]}
        for k, v in axes.items()
    }


class BlockConfig(_Strict):
    """One block of the sweep: its axes and how they are combined."""

    name: str | None = Field(None, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    method: Literal["grid", "random", "lhs"] = "grid"
    samples: int | None = Field(None, ge=1, description="random/lhs: draws per combination of the lists")
    replicates: int | None = Field(None, ge=1, description="default: the config's replicates")
    axes: dict[str, AxisValue] = Field(default_factory=dict)

    _lists = field_validator("axes", mode="before")(_lists_to_values)


class BackgroundConfig(_Strict):
    """A recorded background (see the module docstring)."""

    file: str
    channel: str = "auto"
    part: tuple[float, float] = (0.0, 1.0)
    fs_hz: float | None = Field(None, gt=0)
    unit: str | None = None
    sha256: str | None = Field(None, pattern=r"^[0-9a-f]{64}$")


class GrowthConfig(_Strict):
    """How the spall grows (:class:`frbd_data.physics.growth.SpallGrowth`)."""

    law: Literal["exponential", "power"] = "exponential"
    initial_length_mm: float = Field(gt=0, description="spall length at time 0, mm")
    final_length_mm: float = Field(gt=0, description="spall length at the end of life, mm")
    exponent: float | None = Field(None, gt=0, description="power law: n of dL/dt = C L^n (not 1)")
    initial_depth_mm: float | None = Field(None, gt=0, description="depth at time 0 (null: defect.depth_mm)")
    final_depth_mm: float | None = Field(None, gt=0, description="depth at the end of life (null: initial)")


class RunToFailureConfig(_Strict):
    """A run-to-failure series: every case (and replicate) of the sweep is one run of ``snapshots``
    signals of ``duration_s``, one every ``interval_s`` of machine time, while the spall grows."""

    snapshots: int = Field(ge=2, description="signals per run")
    interval_s: float = Field(gt=0, description="machine time between two snapshots, s")
    life_s: float | None = Field(
        None, gt=0, description="end of life, s from the start of the run (null: the last snapshot's time)"
    )
    growth: GrowthConfig


@dataclass(frozen=True)
class RunToFailure:
    """A validated run-to-failure series: snapshot times and the growth law."""

    snapshots: int
    interval_s: float
    growth: SpallGrowth

    @property
    def life_s(self) -> float:
        return self.growth.life_s

    @property
    def times_s(self) -> tuple[float, ...]:
        """Machine time of each snapshot (s from the start of the run)."""
        return tuple(k * self.interval_s for k in range(self.snapshots))


@dataclass(frozen=True)
class BackgroundSpec:
    """A validated recorded background: the resolved file and how it is read."""

    path: str
    sha256: str
    channel: str = "auto"
    part: tuple[float, float] = (0.0, 1.0)
    fs_hz: float | None = None
    unit: str | None = None

    def signal(self, fs_hz: float):
        """The background at ``fs_hz`` in m/s^2, mean removed (read once per process)."""
        return _background_signal(self, float(fs_hz))


@functools.lru_cache(maxsize=4)
def _background_signal(bg: BackgroundSpec, fs_hz: float):
    """The samples of ``bg`` (its checksum was checked when the spec was built, in every worker)."""
    import numpy as np

    from frbd_data.recordings.loaders import dataset_of, load_recording

    # a generic file needs a shaft speed and a bearing for its metadata only: the samples are used
    generic = {"speed_rpm": 1.0, "bearing": "6205-2RS"} if dataset_of(Path(bg.path)) == "generic" else {}
    rec = load_recording(bg.path, channel=bg.channel, fs_hz=bg.fs_hz, unit=bg.unit, **generic)
    if rec.unit not in ("g", "m/s^2"):
        raise FrbdError(
            f"background '{Path(bg.path).name}': unit {rec.unit!r} is not an acceleration (g or m/s^2)"
        )
    rec = rec.in_unit("m/s^2")
    n = len(rec.signal)
    a, b = int(round(bg.part[0] * n)), int(round(bg.part[1] * n))
    rec = dataclasses.replace(rec, signal=np.asarray(rec.signal)[a:b])
    if rec.fs_hz != fs_hz:
        rec = rec.resample(fs_hz)
    x = np.asarray(rec.signal, dtype=np.float64)
    if len(x) < int(fs_hz / 4):
        raise FrbdError(
            f"background '{Path(bg.path).name}': {len(x)} samples of part {list(bg.part)} at {fs_hz:g} Hz "
            "are too short (>= 0.25 s)"
        )
    x = x - float(np.mean(x))
    x.setflags(write=False)
    return x


class SweepConfig(_Strict):
    """A whole sweep config (see the module docstring for the YAML)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, coerce_numbers_to_str=True)

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    bearing: str
    duration_s: float = Field(1.0, gt=0)
    fs_hz: float = Field(12_000.0, gt=0)
    segment_s: float | None = Field(None, gt=0)
    seed: int = Field(0, ge=0)
    replicates: int = Field(1, ge=1)
    part_size: int | None = Field(None, ge=1, description="simulations per part file; null: about 8 MB")
    operating: OperatingConfig = Field(default_factory=OperatingConfig)
    defect: DefectConfig = Field(default_factory=DefectConfig)
    model: ModelConfig = Field(default_factory=ModelConfig)
    rig: RigConfig = Field(default_factory=RigConfig)
    sensor: SensorConfig = Field(default_factory=SensorConfig)
    background: BackgroundConfig | None = None
    run_to_failure: RunToFailureConfig | None = None
    axes: dict[str, AxisValue] = Field(default_factory=dict)
    sweep: list[BlockConfig] = Field(min_length=1)

    _lists = field_validator("axes", mode="before")(_lists_to_values)
    _single_block: bool = PrivateAttr(False)

    @field_validator("sweep", mode="before")
    @classmethod
    def _one_block(cls, v):
        return [v] if isinstance(v, dict) else v

    def build(self, *, bearing: Bearing | None = None, source: str = "config", base_dir=None) -> SweepSpec:
        """The validated sweep as frozen dataclasses (raises a one-line :class:`FrbdError`).

        ``bearing`` replaces the config's ``bearing`` (workers get the resolved geometry);
        ``base_dir``: folder a relative bearing file is looked up in first.
        """
        return _build(self, bearing=bearing, source=source, base_dir=base_dir)


# ---- frozen results of build() ----------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """Everything :func:`frbd_data.simulate` needs for one signal, except the seed."""

    bearing: Bearing
    operating: Operating
    defects: tuple[Spall, ...]
    model: ModelOptions
    rig: Rig
    sensor: Sensor


@dataclass(frozen=True)
class Axis:
    """One axis: ``paths`` it sets (several for a zipped axis or ``variant``) and its values,
    each a tuple with one entry per path (already validated and converted, e.g. int -> float)."""

    name: str
    paths: tuple[str, ...]
    kind: str  # "values" | "range" | "choices"
    values: tuple[tuple, ...] = ()  # values or choices
    low: float = math.nan
    high: float = math.nan
    scale: str = "linear"
    num: int | None = None

    @property
    def listed(self) -> bool:
        """True when the axis is a grid dimension (values, or a range with ``num``)."""
        return self.kind == "values" or (self.kind == "range" and self.num is not None)

    def grid(self) -> tuple[tuple, ...]:
        """The values of a listed axis."""
        if self.kind == "values":
            return self.values
        if self.num == 1:
            return ((self.low,),)
        import numpy as np

        pts = (
            np.geomspace(self.low, self.high, self.num)
            if self.scale == "log"
            else np.linspace(self.low, self.high, self.num)
        )
        return tuple((float(p),) for p in pts)

    def draw(self, u: float, strata: int | None = None) -> tuple:
        """The value at the quantile ``u`` in [0, 1) of a sampled axis. With ``strata`` (the n of
        a Latin hypercube), choices are taken by stratum, so that their counts differ by 1 at most."""
        if self.kind == "choices":
            k = len(self.values)
            if strata:
                return self.values[min(int(u * strata), strata - 1) * k // strata]
            return self.values[min(int(u * k), k - 1)]
        if self.scale == "log":
            return (float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))),)
        return (float(self.low + u * (self.high - self.low)),)


@dataclass(frozen=True)
class Block:
    """One block of the sweep; ``axes`` starts with the config's common axes."""

    index: int
    name: str
    method: str
    samples: int | None
    replicates: int
    axes: tuple[Axis, ...]


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (the result of :meth:`SweepConfig.build`)."""

    name: str
    description: str
    bearing: Bearing
    duration_s: float
    fs_hz: float
    segment_s: float | None
    seed: int
    part_size: int
    base: Case
    blocks: tuple[Block, ...]
    config_sha256: str
    seeds_sha256: str  # the hash the seeds derive from: config_sha256 without the background section
    config: Mapping = field(compare=False, repr=False)  # canonical JSON form of the config
    source: str = field(default="config", compare=False)
    _sections: Mapping = field(default=None, compare=False, repr=False)
    background: BackgroundSpec | None = None
    #: channels of every simulation: ``acc``, and ``tacho`` and ``speed`` when a speed profile is used
    channels: tuple[str, ...] = ("acc",)
    run_to_failure: RunToFailure | None = None

    @property
    def n_samples(self) -> int:
        """Samples of one simulated signal."""
        return int(round(self.duration_s * self.fs_hz))

    @property
    def n_segments(self) -> int:
        """Rows (signals in the dataset) per simulation."""
        if self.segment_s is None:
            return 1
        return int(math.floor(self.duration_s / self.segment_s + 1e-9))

    @property
    def signals_per_simulation(self) -> int:
        """Rows of the dataset per simulation: segments x channels."""
        return self.n_segments * len(self.channels)

    @property
    def segment_samples(self) -> int:
        """Samples of one row of the dataset."""
        return self.n_samples if self.segment_s is None else int(round(self.segment_s * self.fs_hz))

    @property
    def rows_per_row_group(self) -> int:
        """Rows per Parquet row group: about 8 MB of float32 samples."""
        return max(1, ROW_GROUP_BYTES // (4 * self.segment_samples))

    def case(self, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> Case:
        """The fixed parameters with some paths replaced (raises :class:`FrbdError`)."""
        sec = copy.deepcopy(dict(self._sections))
        items = overrides.items() if isinstance(overrides, Mapping) else overrides
        for path, value in items:
            _set_in(sec, path.split("."), value)
        return _case(self.bearing, sec, self.duration_s)


# ---- axis names -------------------------------------------------------------------------
def _leaf_paths() -> dict[str, Any]:
    """Every settable path of the sections -> its annotation (with constraints)."""
    out: dict[str, Any] = {}

    def walk(prefix: str, model: type[BaseModel]):
        for name, f in model.model_fields.items():
            ann = f.annotation
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(f"{prefix}{name}.", ann)
            else:
                out[f"{prefix}{name}"] = Annotated[(ann, *f.metadata)] if f.metadata else ann

    for sec, model in SECTIONS.items():
        walk(f"{sec}.", model)
    return out


LEAF_PATHS = _leaf_paths()


def _aliases() -> dict[str, tuple[str, ...]]:
    leaves: dict[str, list[str]] = {}
    for p in LEAF_PATHS:
        leaves.setdefault(p.rsplit(".", 1)[1], []).append(p)
    out = {leaf: (ps[0],) for leaf, ps in leaves.items() if len(ps) == 1}
    out["angle_deg"] = ("defect.angle_deg",)
    out["resonance_hz"] = ("sensor.resonances_hz.0",)
    out["variant"] = ("model.races", "model.lubrication")
    return out


ALIASES = _aliases()


def axis_paths(name: str) -> tuple[str, ...]:
    """The section paths an axis name sets (raises :class:`UnknownNameError` with close matches).

    >>> axis_paths("speed_rpm")
    ('operating.speed_rpm',)
    >>> axis_paths("variant")
    ('model.races', 'model.lubrication')
    """
    out: list[str] = []
    for part in (p.strip() for p in name.split(",")):
        if part in ALIASES:
            out += ALIASES[part]
        elif part in LEAF_PATHS or _indexed(part) is not None:
            out.append(part)
        else:
            raise UnknownNameError("axis", part, sorted(ALIASES))
    if len(set(out)) != len(out):
        raise FrbdError(f"axis {name!r} sets a parameter twice")
    return tuple(out)


def _indexed(path: str):
    """The element annotation of ``sensor.resonances_hz.0``-like paths, else None."""
    head, _, tail = path.rpartition(".")
    if not tail.isdigit() or head not in LEAF_PATHS:
        return None
    args = typing.get_args(LEAF_PATHS[head])
    return args[0] if len(args) == 2 and args[1] is Ellipsis else None


def _adapter(path: str) -> TypeAdapter:
    if path in LEAF_PATHS:
        return _ADAPTERS.setdefault(path, TypeAdapter(LEAF_PATHS[path]))
    return _ADAPTERS.setdefault(path, TypeAdapter(_indexed(path)))


_ADAPTERS: dict[str, TypeAdapter] = {}
_VARIANT = TypeAdapter(Literal[VARIANTS])  # type: ignore[valid-type]


def _number_kind(path: str) -> str | None:
    """'float' or 'int' for a numeric path, None for anything else (text, flags, tuples)."""
    ann = LEAF_PATHS[path] if path in LEAF_PATHS else _indexed(path)
    if typing.get_origin(ann) is Annotated:
        ann = typing.get_args(ann)[0]
    args = (
        set(typing.get_args(ann)) - {type(None)}
        if typing.get_origin(ann)
        in (
            types.UnionType,
            typing.Union,
        )
        else {ann}
    )
    if args == {float}:
        return "float"
    if args == {int}:
        return "int"
    return None


# ---- loading ----------------------------------------------------------------------------
Problem = tuple[tuple, str]


def _fmt_loc(loc: Iterable, single_block: bool = False) -> str:
    parts = [str(p) for p in loc]
    out: list[str] = []
    for i, p in enumerate(parts):
        if single_block and i == 1 and parts[0] == "sweep" and p == "0":
            continue
        if p in _AXIS_TAGS and i >= 2 and parts[i - 2] == "axes":
            continue  # pydantic's union tags
        out.append(p)
    return ".".join(out)


def _one_line(source: str, problems: list[Problem], single_block: bool = False) -> str:
    items = [f"{_fmt_loc(loc, single_block)}: {msg}" if loc else msg for loc, msg in problems]
    return f"{source}: " + "; ".join(items)


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The pydantic model a location of SweepConfig points into (for close matches)."""
    model: Any = SweepConfig
    for p in loc:
        if isinstance(p, int) or p in _AXIS_TAGS:
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or p not in model.model_fields:
            if model is _AXES:
                model = _AnyAxis
                continue
            return None
        ann = model.model_fields[p].annotation
        if p == "axes":
            model = _AXES
            continue
        origin = typing.get_origin(ann)
        if origin is list:
            ann = typing.get_args(ann)[0]
        model = ann
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


_AXES = object()  # marker: inside an axes mapping


class _AnyAxis(_Strict):  # field names of every axis form, for close matches only
    low: float = 0
    high: float = 0
    scale: str = ""
    num: int = 0
    choices: list = []
    values: list = []


def _pydantic_problems(exc: ValidationError) -> list[Problem]:
    out = []
    for e in exc.errors():
        loc, msg = tuple(e["loc"]), e["msg"]
        if e["type"] == "extra_forbidden":
            model = _model_at(loc[:-1])
            known = list(model.model_fields) if model else []
            close = difflib.get_close_matches(str(loc[-1]), known, n=3, cutoff=0.5)
            msg = "unknown key" + (f"; did you mean {', '.join(repr(c) for c in close)}?" if close else "")
            if known:
                msg += f" (allowed: {', '.join(known)})"
        elif e["type"] == "missing":
            msg = "missing field"
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        out.append((loc, msg))
    return out


def _axis_problems(loc: tuple, name: str, axis: BaseModel, method: str | None) -> tuple[Axis | None, list]:
    """Validate one axis against the fields it sets; returns the frozen Axis or the problems."""
    try:
        paths = axis_paths(name)
    except (UnknownNameError, FrbdError) as exc:
        return None, [(loc, str(exc))]
    problems: list[Problem] = []
    is_variant = name.strip() == "variant"
    zipped = len(paths) > 1 and not is_variant

    def check(values: list, sub: str) -> tuple[tuple, ...]:
        out = []
        for i, v in enumerate(values):
            if is_variant:
                try:
                    out.append(tuple(_VARIANT.validate_python(v).split("_")))
                except ValidationError as exc:
                    problems.append(((*loc, sub, i), exc.errors()[0]["msg"]))
                continue
            if zipped:
                if not isinstance(v, (list, tuple)) or len(v) != len(paths):
                    problems.append(((*loc, sub, i), f"should be a list of {len(paths)} values ({name})"))
                    continue
                items = list(v)
            else:
                items = [v]
            row = []
            for j, (p, item) in enumerate(zip(paths, items, strict=True)):
                try:
                    row.append(_adapter(p).validate_python(item))
                except ValidationError as exc:
                    where = (*loc, sub, i, j) if zipped else (*loc, sub, i)
                    problems.append((where, exc.errors()[0]["msg"]))
            out.append(tuple(row))
        return tuple(out)

    if isinstance(axis, ValuesAxis):
        vals = check(axis.values, "values")
        return (Axis(name, paths, "values", vals) if not problems else None), problems
    if isinstance(axis, ChoicesAxis):
        if method == "grid" or method is None:
            what = "a grid block" if method == "grid" else "common axes"
            return None, [
                ((*loc, "choices"), f"choices are drawn in random/lhs blocks, not in {what}: use a list")
            ]
        vals = check(axis.choices, "choices")
        return (Axis(name, paths, "choices", vals) if not problems else None), problems
    # range
    if len(paths) != 1 or is_variant:
        return None, [(loc, f"axis {name!r} sets several parameters: give it a list")]
    path = paths[0]
    kind = _number_kind(path)
    if kind == "int":
        return None, [(loc, f"{path} is an integer: give a list or choices, not a range")]
    if kind is None:
        return None, [(loc, f"{path} is not a number: give a list")]
    for end in ("low", "high"):
        try:
            _adapter(path).validate_python(getattr(axis, end))
        except ValidationError as exc:
            problems.append(((*loc, end), exc.errors()[0]["msg"]))
    if method is None:
        problems.append((loc, "common axes are lists; put ranges in a block"))
    elif method == "grid" and axis.num is None:
        problems.append(((*loc, "num"), "a range in a grid block needs num (number of points)"))
    elif method != "grid" and axis.num is not None:
        problems.append(((*loc, "num"), f"num is for grid blocks; a {method} block draws samples"))
    if problems:
        return None, problems
    return Axis(name, paths, "range", low=axis.low, high=axis.high, scale=axis.scale, num=axis.num), []


def _set_in(tree: dict, parts: list[str], value) -> None:
    """Set a dotted path in nested dicts/tuples (tuples are replaced, not mutated)."""
    key = parts[0]
    if len(parts) == 1:
        if isinstance(tree, dict):
            tree[key] = value
        return
    nxt = tree[key]
    if isinstance(nxt, (tuple, list)) and parts[1].isdigit() and len(parts) == 2:
        items = list(nxt)
        i = int(parts[1])
        if i >= len(items):
            raise FrbdError(f"{'.'.join(parts)}: index {i} out of range ({len(items)} values)")
        items[i] = value
        tree[key] = tuple(items)
        return
    _set_in(nxt, parts[1:], value)


def _case(bearing: Bearing, sec: Mapping, duration_s: float) -> Case:
    d = sec["defect"]
    defects = () if d["location"] == "none" else (Spall(**d),)
    m = dict(sec["model"])
    m["lubricant"] = Lubricant(**m["lubricant"])
    s = {k: tuple(v) if isinstance(v, list) else v for k, v in sec["sensor"].items()}
    op = dict(sec["operating"])
    for path, cls in PROFILE_PATHS.items():
        key = path.split(".")[1]
        if isinstance(op.get(key), dict):
            op[key] = cls.model_validate(op[key])
        if op.get(key) is not None:
            op[key] = op[key].build(duration_s)
    opts = ModelOptions(**m)
    rig = Rig(**sec["rig"])
    if (op.get("speed_profile") or op.get("load_profile")) and (
        opts.uses_v2 or rig.shaft_support_stiffness_n_m > 0
    ):
        raise FrbdError("speed and load profiles run with the v1 physics: turn the v2 model options off")
    return Case(
        bearing=bearing,
        operating=Operating(**op),
        defects=defects,
        model=opts,
        rig=rig,
        sensor=Sensor(**s),
    )


def _resolve_bearing(name: str, base_dir) -> Bearing:
    p = Path(name)
    if p.suffix.lower() in (".yaml", ".yml") and not p.is_absolute() and base_dir is not None:
        candidate = Path(base_dir) / p
        if candidate.is_file():
            return load_bearing(candidate)
    return load_bearing(name)


def _bearing_identity(b: Bearing) -> dict:
    d = b.to_dict()
    for k in ("sources", "assumed", "manufacturer"):
        d.pop(k, None)
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


def _without_csv_paths(obj):
    """``obj`` with the path of every CSV profile left out (its sha256 stands for it)."""
    if isinstance(obj, Mapping):
        if "csv" in obj and "sha256" in obj:
            return {k: _without_csv_paths(v) for k, v in obj.items() if k != "csv"}
        return {k: _without_csv_paths(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_without_csv_paths(v) for v in obj]
    return obj


def config_sha256(config: Mapping, bearing: Bearing) -> str:
    """SHA-256 of the canonical config (without ``description`` and the background's path: its
    checksum stands for it) and the bearing's geometry."""
    material = {k: v for k, v in config.items() if k != "description"}
    if isinstance(material.get("background"), Mapping):
        material["background"] = {k: v for k, v in material["background"].items() if k != "file"}
    material = _without_csv_paths(material)
    text = json.dumps({"config": material, "bearing": _bearing_identity(bearing)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _build(cfg: SweepConfig, *, bearing=None, source="config", base_dir=None) -> SweepSpec:
    problems: list[Problem] = []
    single = getattr(cfg, "_single_block", False)
    if bearing is None:
        try:
            bearing = _resolve_bearing(cfg.bearing, base_dir)
        except (FrbdError, UnknownNameError) as exc:
            problems.append((("bearing",), str(exc)))
    common: list[Axis] = []
    resolved: dict[tuple, Axis] = {}  # canonical location of an axis setting a profile -> the axis
    for name, ax in cfg.axes.items():
        a, p = _axis_problems(("axes", name), name, ax, None)
        problems += p
        if a is not None:
            a, p = _resolve_axis(a, ("axes", name), base_dir, resolved)
            problems += p
            common.append(a)
    blocks: list[Block] = []
    for bi, bc in enumerate(cfg.sweep):
        loc = ("sweep", bi)
        axes = list(common)
        for name, ax in bc.axes.items():
            a, p = _axis_problems((*loc, "axes", name), name, ax, bc.method)
            problems += p
            if a is not None:
                a, p = _resolve_axis(a, (*loc, "axes", name), base_dir, resolved)
                problems += p
                axes.append(a)
        seen: dict[str, str] = {}
        for a in axes:
            for p in a.paths:
                if p in seen:
                    problems.append(((*loc, "axes", a.name), f"sets {p}, already set by axis {seen[p]!r}"))
                seen[p] = a.name
        if bc.method == "grid" and bc.samples is not None:
            problems.append(((*loc, "samples"), "samples is for random/lhs blocks"))
        if bc.method != "grid":
            if bc.samples is None:
                problems.append(((*loc, "samples"), f"a {bc.method} block needs samples"))
            if len(axes) == len(common) + len(bc.axes) and not any(not a.listed for a in axes):
                problems.append(((*loc, "axes"), f"a {bc.method} block needs a range or choices axis"))
        blocks.append(
            Block(
                index=bi,
                name=bc.name or f"block{bi}",
                method=bc.method,
                samples=bc.samples,
                replicates=bc.replicates or cfg.replicates,
                axes=tuple(axes),
            )
        )
    names = [b.name for b in blocks]
    for bi, n in enumerate(names):
        if names.index(n) != bi:
            problems.append((("sweep", bi, "name"), f"block name {n!r} is used twice"))
    if cfg.segment_s is not None and cfg.segment_s > cfg.duration_s + 1e-12:
        problems.append((("segment_s",), f"segment_s {cfg.segment_s:g} s is longer than duration_s"))
    if cfg.duration_s * cfg.fs_hz < 16:
        problems.append((("duration_s",), "duration_s x fs_hz gives fewer than 16 samples"))
    background = None
    if cfg.background is not None:
        background, p = _background_spec(cfg.background, base_dir, cfg.fs_hz)
        problems += p
    sections = {k: getattr(cfg, k).model_dump() for k in SECTIONS}
    for path in PROFILE_PATHS:  # the profile models themselves, their CSV files resolved
        key = path.split(".")[1]
        value, p = _resolve_profile(getattr(cfg.operating, key), base_dir, ("operating", key))
        problems += p
        sections["operating"][key] = value
    rtf, p = _run_to_failure(cfg, blocks)
    problems += p
    if rtf is not None:  # the base case is the run's first snapshot (its edge radius checked against it)
        sections["defect"]["length_mm"] = rtf.growth.initial_length_mm
        sections["defect"]["depth_mm"] = rtf.growth.initial_depth_mm
    base = None
    if bearing is not None:
        try:
            base = _case(bearing, sections, cfg.duration_s)
        except FrbdError as exc:
            problems.append(((_section_of(str(exc)),), str(exc)))
    if problems:
        raise FrbdError(_one_line(source, problems, single))
    canonical = cfg.model_dump(mode="json")
    for key in ("speed_profile", "load_profile"):
        if sections["operating"][key] is not None:
            canonical["operating"][key] = sections["operating"][key].jsonable()
    for where, a in resolved.items():
        node = canonical
        for k in where:
            node = node[k]
        node.clear()
        node.update(_canonical_axis(a))
    for sec, fields in _HASH_OMITTED_DEFAULTS.items():
        for k, v in fields.items():
            if canonical[sec].get(k) == v:
                del canonical[sec][k]
    if background is None:
        del canonical["background"]  # a config without one keeps its hash
    else:
        canonical["background"].update(file=background.path, sha256=background.sha256)
    if rtf is None:
        del canonical["run_to_failure"]  # a config without one keeps its hash
    speed_profiles = sections["operating"]["speed_profile"] is not None or any(
        v is not None
        for b in blocks
        for a in b.axes
        for j, path in enumerate(a.paths)
        if path == "operating.speed_profile"
        for v in (row[j] for row in a.values)
    )
    sha = config_sha256(canonical, bearing)
    # the seeds: the same draws and signal seeds with any background (a recorded noise in place of
    # the synthetic one changes the noise only: the corpus and its twin share every simulation)
    seeds = (
        sha
        if background is None
        else config_sha256({k: v for k, v in canonical.items() if k != "background"}, bearing)
    )
    n_seg_samples = (
        int(round(cfg.duration_s * cfg.fs_hz))
        if cfg.segment_s is None
        else int(round(cfg.segment_s * cfg.fs_hz))
    )
    n_seg = 1 if cfg.segment_s is None else int(math.floor(cfg.duration_s / cfg.segment_s + 1e-9))
    n_sims = sum(
        math.prod(len(a.grid()) for a in b.axes if a.listed) * (b.samples or 1) * b.replicates for b in blocks
    ) * (rtf.snapshots if rtf is not None else 1)
    by_bytes = max(1, (ROW_GROUP_BYTES // (4 * n_seg_samples)) // n_seg)
    part_size = cfg.part_size or max(1, min(by_bytes, math.ceil(n_sims / MIN_PARTS)))
    return SweepSpec(
        name=cfg.name,
        description=cfg.description,
        bearing=bearing,
        duration_s=cfg.duration_s,
        fs_hz=cfg.fs_hz,
        segment_s=cfg.segment_s,
        seed=cfg.seed,
        part_size=part_size,
        base=base,
        blocks=tuple(blocks),
        config_sha256=sha,
        seeds_sha256=seeds,
        config=types.MappingProxyType(canonical),
        source=source,
        _sections=types.MappingProxyType(sections),
        channels=("acc", "tacho", "speed") if speed_profiles else ("acc",),
        run_to_failure=rtf,
        background=background,
    )


def _resolve_axis(a: Axis, loc: tuple, base_dir, resolved: dict) -> tuple[Axis, list[Problem]]:
    """An axis with the CSV files of its profile values resolved; records it in ``resolved``
    under its location in the canonical config (whose values are rewritten from it)."""
    idx = [j for j, path in enumerate(a.paths) if path in PROFILE_PATHS]
    if not idx:
        return a, []
    problems: list[Problem] = []
    values = []
    for i, row in enumerate(a.values):
        row = list(row)
        for j in idx:
            row[j], p = _resolve_profile(row[j], base_dir, (*loc, a.kind, i))
            problems += p
        values.append(tuple(row))
    a = dataclasses.replace(a, values=tuple(values))
    resolved[loc] = a
    return a, problems


def _canonical_axis(a: Axis) -> dict:
    """The canonical JSON of a listed or choices axis of profiles (compact, CSV files resolved)."""

    def js(v):
        return v.jsonable() if isinstance(v, _ProfileConfig) else v

    rows = [js(r[0]) if len(a.paths) == 1 else [js(x) for x in r] for r in a.values]
    return {a.kind: rows}


#: paths a run-to-failure series sets itself (from its growth law)
GROWN_PATHS = ("defect.length_mm", "defect.depth_mm")


def _run_to_failure(cfg: SweepConfig, blocks: list[Block]) -> tuple[RunToFailure | None, list[Problem]]:
    """The validated run_to_failure section (None without one) and its problems."""
    rc = cfg.run_to_failure
    if rc is None:
        return None, []
    problems: list[Problem] = []
    last = (rc.snapshots - 1) * rc.interval_s
    life = rc.life_s if rc.life_s is not None else last
    if life < last * (1 - 1e-12):
        problems.append(
            (
                ("run_to_failure", "life_s"),
                f"the end of life {life:g} s comes before the last snapshot at {last:g} s "
                f"({rc.snapshots} snapshots every {rc.interval_s:g} s)",
            )
        )
    g = rc.growth
    h0 = g.initial_depth_mm if g.initial_depth_mm is not None else cfg.defect.depth_mm
    hf = g.final_depth_mm if g.final_depth_mm is not None else h0
    growth = None
    try:
        growth = SpallGrowth(g.initial_length_mm, g.final_length_mm, life, h0, hf, g.law, g.exponent)
    except FrbdError as exc:
        problems.append((("run_to_failure", "growth"), str(exc)))
    common = set(cfg.axes)
    for b in blocks:
        for a in b.axes:
            grown = [path for path in a.paths if path in GROWN_PATHS]
            if not grown:
                continue
            if a.name in common and b.index > 0:
                continue  # reported once, at the common axis
            where = ("axes", a.name) if a.name in common else ("sweep", b.index, "axes", a.name)
            problems.append((where, f"run_to_failure grows {grown[0]} itself: remove the axis"))
    if cfg.defect.length_mm != _default(Spall, "length_mm"):  # (the canonical config has the default)
        problems.append(
            (
                ("defect", "length_mm"),
                "run_to_failure grows the spall from growth.initial_length_mm: leave it out",
            )
        )
    location_swept = any("defect.location" in a.paths for b in blocks for a in b.axes)
    if cfg.defect.location == "none" and not location_swept:
        problems.append((("defect", "location"), "run_to_failure grows a spall: give defect.location"))
    if problems or growth is None:
        return None, problems
    return RunToFailure(rc.snapshots, rc.interval_s, growth), []


def _background_spec(
    bc: BackgroundConfig, base_dir, fs_hz: float
) -> tuple[BackgroundSpec | None, list[Problem]]:
    """The resolved background file, checked (exists, checksum, part, readable at the corpus rate)."""
    from frbd_data.recordings.loaders import file_sha256

    p = Path(bc.file).expanduser()
    if not p.is_absolute() and base_dir is not None and (Path(base_dir) / p).exists():
        p = Path(base_dir) / p
    if not p.is_file():
        return None, [(("background", "file"), f"recording '{bc.file}' does not exist")]
    a, b = bc.part
    if not (0.0 <= a < b <= 1.0):
        return None, [
            (("background", "part"), f"(start, end) fractions with 0 <= start < end <= 1, got {[a, b]}")
        ]
    sha = file_sha256(p)
    if bc.sha256 is not None and bc.sha256 != sha:
        return None, [
            (("background", "sha256"), f"'{p.name}' has sha256 {sha[:12]}..., not {bc.sha256[:12]}...")
        ]
    spec = BackgroundSpec(str(p.resolve()), sha, bc.channel, (float(a), float(b)), bc.fs_hz, bc.unit)
    try:
        spec.signal(fs_hz)
    except (FrbdError, UnknownNameError) as exc:
        return None, [(("background",), str(exc))]
    return spec, []


def _section_of(message: str) -> str:
    """Best guess of the section a dataclass error message is about."""
    words = message.replace(",", " ").split()
    for path in LEAF_PATHS:
        sec, _, leaf = path.partition(".")
        if leaf.rsplit(".", 1)[-1] in words:
            return sec
    return "config"


# ---- --set overrides --------------------------------------------------------------------
def _walk_known(parts: list[str], single_block: bool = False) -> None:
    """Check a --set path against the config schema (close matches on a typo); with
    ``single_block`` the config's ``sweep`` is one mapping, not a list."""
    model: Any = SweepConfig
    i = 0
    while i < len(parts):
        p = parts[i]
        if model is None:
            return
        if model == "axes":
            # an axis name may hold dots: the longest prefix that names an axis
            for j in range(len(parts), i, -1):
                cand = ".".join(parts[i:j])
                try:
                    axis_paths(cand)
                except (UnknownNameError, FrbdError):
                    continue
                i, model = j, _AnyAxis
                break
            else:
                axis_paths(parts[i])  # raises with close matches
            continue
        if model == "blocks":
            if not p.isdigit():
                raise FrbdError(f"sweep.{p}: a block is chosen by its index (sweep.0, sweep.1, ...)")
            i, model = i + 1, BlockConfig
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or (
            model is _AnyAxis and p.isdigit()
        ):
            return
        if p not in model.model_fields:
            raise UnknownNameError("config key", ".".join(parts[: i + 1]), list(model.model_fields))
        ann = model.model_fields[p].annotation
        if p == "axes":
            model = "axes"
        elif p == "sweep":
            model = BlockConfig if single_block else "blocks"
        elif isinstance(ann, type) and issubclass(ann, BaseModel):
            model = ann
        elif typing.get_origin(ann) in (types.UnionType, typing.Union):
            model = next(
                (a for a in typing.get_args(ann) if isinstance(a, type) and issubclass(a, BaseModel)), None
            )
        else:
            model = None
        i += 1


def _split_axis_key(tree: dict, parts: list[str]) -> tuple[str, list[str]]:
    for j in range(len(parts), 0, -1):
        cand = ".".join(parts[:j])
        if cand in tree:
            return cand, parts[j:]
    for j in range(len(parts), 0, -1):
        cand = ".".join(parts[:j])
        try:
            axis_paths(cand)
            return cand, parts[j:]
        except (UnknownNameError, FrbdError):
            continue
    return parts[0], parts[1:]


def apply_overrides(raw: dict, overrides: Iterable[str]) -> tuple[dict, list[str]]:
    """Apply ``KEY=VALUE`` strings (dotted paths, YAML values) to a raw config mapping.

    Returns the new mapping and the section paths the overrides set (for the check that an
    override is not also swept by an axis). Raises :class:`UnknownNameError` for an unknown key
    (with close matches) and :class:`FrbdError` for a malformed override.
    """
    data = copy.deepcopy(raw)
    touched: list[str] = []
    for item in overrides:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise FrbdError(f"--set expects KEY=VALUE, got {item!r}")
        try:
            value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError:
            raise FrbdError(f"--set {key}: {text!r} is not a YAML value") from None
        parts = key.split(".")
        _walk_known(parts, isinstance(data.get("sweep"), dict))
        node: Any = data
        i = 0
        while i < len(parts) - 1:
            p = parts[i]
            if isinstance(node, list):
                if not p.isdigit() or int(p) >= len(node):
                    raise FrbdError(f"--set {key}: {p!r} is not an index of the {len(node)} blocks")
                node = node[int(p)]
                i += 1
                continue
            if p == "axes" and isinstance(node, dict):
                axes = node.setdefault("axes", {})
                name, rest = _split_axis_key(axes, parts[i + 1 :])
                if not rest:
                    axes[name] = value
                    node = None
                    break
                axis = axes.get(name)
                if axis is None:
                    raise FrbdError(f"--set {key}: axis {name!r} is not in the config; set it whole")
                if isinstance(axis, list) and len(rest) == 1 and rest[0].isdigit():
                    if int(rest[0]) >= len(axis):
                        raise FrbdError(f"--set {key}: axis {name!r} has {len(axis)} values")
                    axis[int(rest[0])] = value
                    node = None
                    break
                if isinstance(axis, list):
                    axes[name] = axis = {"values": axis}
                node, parts, i = axis, parts[: i + 2] + rest, i + 2
                continue
            if not isinstance(node, dict):
                raise FrbdError(f"--set {key}: {'.'.join(parts[: i + 1])} is not a mapping")
            if p == "sweep" and isinstance(node.get("sweep"), dict) and not parts[i + 1].isdigit():
                node = node["sweep"]
                i += 1
                continue
            node = node.setdefault(p, {})
            i += 1
        if node is None:
            continue
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise FrbdError(f"--set {key}: {last!r} is not an index (0..{len(node) - 1})")
            node[int(last)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise FrbdError(f"--set {key}: {'.'.join(parts[:-1])} is not a mapping")
        if parts[0] in SECTIONS:
            touched.append(key)
    return data, touched


def parse_config(
    data: Mapping, *, source: str = "config", overrides: Iterable[str] = (), base_dir=None
) -> tuple[SweepConfig, SweepSpec]:
    """Validate a raw config mapping (plus ``--set`` overrides) and build it.

    Returns the pydantic model and the frozen :class:`SweepSpec`; raises a one-line
    :class:`FrbdError` naming every problem (``source: loc: message; ...``).
    """
    if not isinstance(data, Mapping):
        raise FrbdError(f"{source}: a sweep config is a mapping, got {type(data).__name__}")
    raw, touched = apply_overrides(dict(data), overrides)
    single = isinstance(raw.get("sweep"), dict)
    try:
        cfg = SweepConfig.model_validate(raw)
    except ValidationError as exc:
        raise FrbdError(_one_line(source, _pydantic_problems(exc), single)) from None
    cfg._single_block = single  # error locations without the list index (sweep.axes..., not sweep.0.axes...)
    spec = cfg.build(source=source, base_dir=base_dir)
    swept = {p: (b.name, a.name) for b in spec.blocks for a in b.axes for p in a.paths}
    for key in touched:
        if key in swept:
            bname, aname = swept[key]
            raise FrbdError(
                f"--set {key} has no effect: {key} is swept by axis {aname!r} (block {bname!r}); "
                f"override the axis instead"
            )
    return cfg, spec


def read_yaml(path, what: str):
    """The content of a YAML file, or a one-line :class:`FrbdError` naming ``what`` and the file
    (missing, unreadable, invalid YAML with its line, empty)."""
    p = Path(path)
    if not p.is_file():
        raise FrbdError(f"{what} {str(p)!r} does not exist")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise FrbdError(f"{p}: not a text file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise FrbdError(f"{p}:{where}: not valid YAML: {problem}") from None
    if data is None:
        raise FrbdError(f"{p}: empty file")
    return data


# ---- calibration fragments (written by frbd_data.calibration, merged here) ------------------
#: Top-level keys of a calibration fragment (see :meth:`frbd_data.calibration.Calibration.to_fragment`).
FRAGMENT_KEYS = ("calibration", "sensor", "rig", "axes", "drop_axes", "background")


def load_fragment(path) -> dict:
    """Read and check a calibration fragment file."""
    return _check_fragment(read_yaml(path, "calibration fragment"), str(path))


def _check_fragment(data, source: str) -> dict:
    if not isinstance(data, Mapping):
        raise FrbdError(f"{source}: a calibration fragment is a mapping, got {type(data).__name__}")
    unknown = [k for k in data if k not in FRAGMENT_KEYS]
    if unknown:
        raise UnknownNameError("calibration fragment key", str(unknown[0]), list(FRAGMENT_KEYS))
    for key in ("sensor", "rig", "axes", "background"):
        if key in data and not isinstance(data[key], Mapping):
            raise FrbdError(f"{source}: {key} must be a mapping")
    if "drop_axes" in data and not isinstance(data["drop_axes"], list):
        raise FrbdError(f"{source}: drop_axes must be a list of axis names")
    return dict(data)


def apply_calibration(raw_config: Mapping, fragment) -> dict:
    """A raw sweep config (dict, as read from YAML) with a calibration fragment merged in.

    The fragment's ``sensor``, ``rig`` and ``background`` (a recorded background, its file relative
    to the fragment) entries replace the config's; in every block, the axes
    named in ``drop_axes`` (and any axis setting a replaced sensor/rig field) are removed and the
    fragment's ``axes`` are added (in a grid block a range axis gets ``num: 3``). The fragment's
    ``calibration`` record is kept under the config's ``description``.

    Parameters
    ----------
    raw_config : mapping
        A sweep config before validation.
    fragment : mapping or path
        A fragment from :meth:`Calibration.to_fragment` or its YAML file.

    Returns
    -------
    dict
        A new config (the input is not modified).
    """
    frag = (
        load_fragment(fragment)
        if isinstance(fragment, (str, Path))
        else _check_fragment(fragment, "fragment")
    )
    cfg = copy.deepcopy(dict(raw_config))
    cfg.pop("calibration", None)
    if frag.get("background"):  # its file relative to the fragment's folder
        bg = copy.deepcopy(dict(frag["background"]))
        if isinstance(fragment, (str, Path)) and "file" in bg and not Path(str(bg["file"])).is_absolute():
            bg["file"] = str(Path(fragment).parent / str(bg["file"]))
        cfg["background"] = bg
    replaced: set[str] = set()
    for sec in ("sensor", "rig"):
        if frag.get(sec):
            base = dict(cfg.get(sec) or {})
            base.update(copy.deepcopy(dict(frag[sec])))
            cfg[sec] = base
            replaced |= {f"{sec}.{k}" for k in frag[sec]}
    drop = set(frag.get("drop_axes") or [])
    add = copy.deepcopy(dict(frag.get("axes") or {}))

    def overridden(name: str) -> bool:
        if name in drop or name in add:
            return True
        try:
            paths = axis_paths(name)
        except (KeyError, FrbdError):
            return False
        return any(p.split(".")[0] + "." + p.split(".")[1] in replaced for p in paths)

    blocks = cfg.get("sweep")
    single = isinstance(blocks, Mapping)
    blocks = [blocks] if single else list(blocks or [])
    new_blocks = []
    for b in blocks:
        b = dict(b)
        axes = {k: v for k, v in dict(b.get("axes") or {}).items() if not overridden(k)}
        grid = b.get("method", "grid") == "grid"
        for k, v in add.items():
            v = dict(v) if isinstance(v, Mapping) else v
            if grid and isinstance(v, dict) and "low" in v and "num" not in v:
                v["num"] = 3
            axes[k] = v
        b["axes"] = axes
        new_blocks.append(b)
    cfg["sweep"] = new_blocks[0] if single else new_blocks
    top_axes = {k: v for k, v in dict(cfg.get("axes") or {}).items() if not overridden(k)}
    if "axes" in cfg:
        cfg["axes"] = top_axes
    rec = frag.get("calibration") or {}
    srcs = ", ".join(str(s.get("file") or s.get("recording_id")) for s in rec.get("sources", []))
    note = f" [calibrated to {srcs}]" if srcs else " [calibrated]"
    cfg["description"] = (str(cfg.get("description", "")) + note).strip()
    return cfg


def load_config(path, overrides: Iterable[str] = (), calibration=None) -> tuple[SweepConfig, SweepSpec]:
    """Read a sweep YAML file, merge a calibration fragment, apply ``--set KEY=VALUE`` overrides,
    validate and build it.

    ``calibration``: a fragment file of ``frbd calibrate`` (or its dict); default the config's own
    ``calibration:`` key (a path relative to the config file), if any. See
    :func:`apply_calibration`.
    """
    p = Path(path)
    data = read_yaml(p, "sweep config")
    if isinstance(data, Mapping) and (calibration is not None or "calibration" in data):
        frag = calibration
        if frag is None:
            frag = data["calibration"]
            if not isinstance(frag, str):
                raise FrbdError(f"{p}: calibration must be the path of a calibration fragment (YAML)")
            frag = p.parent / frag
        data = apply_calibration(data, frag)
    return parse_config(data, source=str(p), overrides=overrides, base_dir=p.parent)
