"""The FRBD simulator: validated, typed configuration around the numba kernel.

``simulate(bearing, operating, defects, model, duration_s, fs_hz, seed)`` returns a
:class:`SimulationResult` with the sensor acceleration in m/s^2 (or g), its metadata and, on
request, the ball loads, cage speed and film thickness.

The lumped model (model-notes §1-6):

* shaft + inner ring: a rigid mass (x, y) carrying the radial load and its weight;
* outer ring + housing: a rigid mass on the housing stiffness and damping;
* flexible races: in-plane flexural modes n = 2..N of the outer and inner ring (thin rings on
  an elastic foundation: housing for the outer, shaft for the inner ring); modes above
  ``max_mode_hz`` are left out (they respond quasi-statically far above the measured band).
  ``races='rigid'`` switches all ring modes off;
* balls: massless nonlinear springs between the rings (paper: ball centres stay on the pitch
  circle), Hertz Q = K delta^1.5 with the Jones-Harris geometry (axial load through a static
  axial offset, clearance), structural damping eta_b K_tangent / omega_ext;
* grease EHL (``lubrication='grease'``): per contact, the film stiffness dQ/dh in series with the
  Hertz tangent stiffness, the film thickness closing the clearance, and EHL squeeze damping C*,
  all evaluated at the quasi-static load of a ball at each angle (paper: "the static load per
  ball, from which film thickness and film stiffness are evaluated");
* defects: arc-edged spalls (:mod:`frbd_data.physics.defects`) as extra clearance;
* kinematics: cage at the kinematic speed with random per-ball slip (a smooth random offset of
  each ball, std ``slip`` x ball spacing, re-drawn once per ball passage);
* sensor: radial acceleration of the outer ring/housing at the sensor angle (rigid motion plus
  ring modes), through the transfer-path resonances, anti-alias decimated to ``fs_hz``, plus
  white measurement noise.

Step-size rule: dt = 1/(m fs_hz) with m >= 6 the smallest integer for which
omega_c dt <= s, omega_n dt <= 2.8 s for the stiffest included ring mode (its own stiffness plus
that of the loaded balls), and dt <= 1/10 of the
time a ball needs to roll over the rounded edge of the smallest defect (s = ``step_safety``,
default 0.5; omega_c = sqrt(2 k_bearing / m_light), the contact loop against the lighter of shaft
and housing). The scheme is second order (see ``_kernels``); halving dt changes RMS and the
fault-peak amplitude by well under 2 % (tests/test_simulator.py), and
``benchmarks/bench_simulator.py`` reports the measured change.
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import scipy.signal

from frbd_data.bearings import Bearing, KinematicBearing, catalogue
from frbd_data.errors import FrbdError
from frbd_data.physics import contact, profiles
from frbd_data.physics._kernels import (
    BALL,
    INNER,
    OUTER,
    decimate_fir,
    decimate_fir_span,
    init_state,
    integrate,
    integrate_span,
    lfilter_biquad,
    polyphase_split,
    transfer_polyphase,
    transfer_span,
)
from frbd_data.physics._kernels_v2 import integrate_v2
from frbd_data.physics.defects import Spall
from frbd_data.physics.presets import PHYSICS

G = contact.G_M_S2
#: the integration rate is at least this multiple of the output rate
MIN_OVERSAMPLING = 6


def _finite(name: str, value, *, lo=None, hi=None, lo_open=False, unit=""):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FrbdError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise FrbdError(f"{name} must be finite, got {value!r}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        op = ">" if lo_open else ">="
        raise FrbdError(f"{name} must be {op} {lo:g}{unit}, got {v:g}{unit}")
    if hi is not None and v > hi:
        raise FrbdError(f"{name} must be <= {hi:g}{unit}, got {v:g}{unit}")
    return v


@dataclass(frozen=True)
class Operating:
    """Operating condition. ``load_n``: radial load on this bearing, downward (N), added to the
    shaft weight; ``slip``: std of the random ball-spacing jitter as a fraction of the ball
    spacing (0.01-0.02 typical, 0 allowed); ``ramp_s``: linear run-up from rest (0: constant).

    ``speed_profile`` (:class:`~frbd_data.physics.profiles.SpeedProfile`) and ``load_profile``
    (:class:`~frbd_data.physics.profiles.LoadProfile`) make the speed and the radial load vary
    with time (s from the start of the signal; the run-in ``settle_s`` runs at their values at
    t = 0). With a speed profile ``speed_rpm`` is not used: the signal's ``speed_rpm`` is the
    profile's mean over the signal; with a load profile ``load_n`` is not used either. Both are
    given as dataclasses or as their dicts (``{"time_s": [...], "speed_rpm": [...]}``)."""

    speed_rpm: float = 1797.0
    load_n: float = 50.0
    axial_load_n: float = 0.0
    ramp_s: float = 0.0
    slip: float = 0.01
    gravity: bool = True
    speed_profile: profiles.SpeedProfile | None = None
    load_profile: profiles.LoadProfile | None = None

    def __post_init__(self):
        _finite("speed_rpm", self.speed_rpm, lo=0.0, lo_open=True, unit=" rpm")
        _finite("load_n", self.load_n, lo=0.0, unit=" N")
        _finite("axial_load_n", self.axial_load_n, lo=0.0, unit=" N")
        _finite("ramp_s", self.ramp_s, lo=0.0, unit=" s")
        _finite("slip", self.slip, lo=0.0, hi=0.1)
        for name, cls in (("speed_profile", profiles.SpeedProfile), ("load_profile", profiles.LoadProfile)):
            value = getattr(self, name)
            if isinstance(value, dict):
                try:
                    object.__setattr__(self, name, cls(**value))
                except TypeError as e:
                    raise FrbdError(f"{name}: {e}") from None
            elif value is not None and not isinstance(value, cls):
                raise FrbdError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
        if self.speed_profile is not None and self.ramp_s > 0:
            raise FrbdError("give either ramp_s or a speed_profile, not both (a ramp is a speed profile)")

    def speed_rpm_over(self, duration_s: float) -> float:
        """Mean shaft speed over the signal (rpm): ``speed_rpm``, or the speed profile's mean."""
        if self.speed_profile is None:
            return float(self.speed_rpm)
        return self.speed_profile.mean_rpm(0.0, duration_s)

    def load_n_over(self, duration_s: float) -> float:
        """Mean radial load over the signal (N): ``load_n``, or the load profile's mean."""
        if self.load_profile is None:
            return float(self.load_n)
        return self.load_profile.mean_n(0.0, duration_s)


@dataclass(frozen=True)
class Lubricant:
    """Grease and its base oil (paper values). ``grease_film_factor`` is the ratio of the grease
    film to the base-oil film, h_grease = factor x h_oil (paper Eq. 13). Read literally in SI
    units, the paper's Bingham ratio K_B/mu_oil gives thousands; measured fully flooded grease
    films are 0.5-3x the base-oil film, so the factor is a bounded parameter (default 1.5)."""

    base_viscosity_pa_s: float = 0.009
    pressure_viscosity_pa_inv: float = 2.0e-8
    grease_film_factor: float = 1.5

    def __post_init__(self):
        _finite("base_viscosity_pa_s", self.base_viscosity_pa_s, lo=0.0, lo_open=True, unit=" Pa s")
        _finite("pressure_viscosity_pa_inv", self.pressure_viscosity_pa_inv, lo=0.0, lo_open=True)
        _finite("grease_film_factor", self.grease_film_factor, lo=0.5, hi=3.0)


@dataclass(frozen=True)
class Rig:
    """Mechanical surroundings of the bearing.

    ``shaft_mass_kg``: mass of shaft and inner ring carried by this bearing;
    ``housing_mass_kg``/``housing_stiffness_n_m``/``housing_damping_ratio``: outer ring with its
    housing as one rigid mass on its mount; ``outer_foundation_n_m2``/``inner_foundation_n_m2``:
    radial stiffness per unit circumference supporting the outer ring (housing bore) and the
    inner ring (shaft seat) for their flexural modes; ``shaft_support_stiffness_n_m``: the rest of
    the rotor (its other bearing, the coupling) holding the shaft at its static position (v2 kernel
    only; 0, the default, is the free shaft mass of the paper's model). An inner-ring runout
    (``ModelOptions.runout_um``) acts through it: on a free shaft it only shifts the shaft.
    """

    shaft_mass_kg: float = 1.0
    housing_mass_kg: float = 0.5
    housing_stiffness_n_m: float = 2.0e8
    housing_damping_ratio: float = 0.05
    outer_foundation_n_m2: float = 2.0e9
    inner_foundation_n_m2: float = 3.0e11
    shaft_support_stiffness_n_m: float = 0.0

    def __post_init__(self):
        _finite("shaft_support_stiffness_n_m", self.shaft_support_stiffness_n_m, lo=0.0, hi=1e10)
        for name in ("shaft_mass_kg", "housing_mass_kg", "housing_stiffness_n_m"):
            _finite(name, getattr(self, name), lo=0.0, lo_open=True)
        _finite("housing_damping_ratio", self.housing_damping_ratio, lo=0.0, hi=0.99)
        _finite("outer_foundation_n_m2", self.outer_foundation_n_m2, lo=0.0)
        _finite("inner_foundation_n_m2", self.inner_foundation_n_m2, lo=0.0)


@dataclass(frozen=True)
class Sensor:
    """Accelerometer on the housing. ``angle_deg`` from the load-zone centre like a defect:
    180 = 12 o'clock (vertical, top: the CWRU position), 90 = 3 o'clock. The transfer path is a
    sum of resonances, each the absolute-acceleration transmissibility of a mount of natural
    frequency f and damping ratio zeta (unit gain at low frequency), weighted by ``weights``
    (empty: direct reading). ``gain`` scales the bearing's response at the sensor (not the
    noise): a transfer-path loss the model cannot know, set by calibration or swept.
    ``noise_std_m_s2``: RMS of the measurement/background noise at the output rate, white, or
    shaped when ``noise_shape_hz`` and ``noise_shape_db`` are given: the noise amplitude spectrum
    follows that curve (dB, linear interpolation in frequency, flat beyond its ends), e.g. the
    background spectrum of a healthy machine measured by :func:`frbd_data.calibration.calibrate`.
    Domain randomisation of that shape (all off by default): ``noise_tilt_db_per_octave`` adds a
    tilt of that many dB per octave above ``noise_tilt_from_hz`` (flat below it), and
    ``noise_ripple_db`` a smooth perturbation, its values (dB) at knots evenly spaced in
    log-frequency from the lowest non-zero to the highest ``noise_shape_hz``, linearly
    interpolated in log-frequency; the noise is rescaled to ``noise_std_m_s2`` afterwards, so
    only the shape changes.
    """

    angle_deg: float = 180.0
    resonances_hz: tuple = (3000.0,)
    damping_ratios: tuple = (0.05,)
    weights: tuple = (1.0,)
    noise_std_m_s2: float = 0.5
    unit: str = "m/s2"
    gain: float = 1.0
    noise_shape_hz: tuple = ()
    noise_shape_db: tuple = ()
    noise_tilt_db_per_octave: float = 0.0
    noise_tilt_from_hz: float = 1000.0
    noise_ripple_db: tuple = ()

    def __post_init__(self):
        _finite("sensor angle_deg", self.angle_deg)
        _finite("noise_std_m_s2", self.noise_std_m_s2, lo=0.0, unit=" m/s^2")
        if not (len(self.resonances_hz) == len(self.damping_ratios) == len(self.weights)):
            raise FrbdError("sensor resonances_hz, damping_ratios and weights must have the same length")
        for f in self.resonances_hz:
            _finite("sensor resonance", f, lo=0.0, lo_open=True, unit=" Hz")
        for z in self.damping_ratios:
            _finite("sensor damping ratio", z, lo=0.0, lo_open=True, hi=0.99)
        if self.unit not in ("m/s2", "g"):
            raise FrbdError(f"sensor unit must be 'm/s2' or 'g', got {self.unit!r}")
        _finite("sensor gain", self.gain, lo=0.0, unit="")
        if len(self.noise_shape_hz) != len(self.noise_shape_db):
            raise FrbdError("sensor noise_shape_hz and noise_shape_db must have the same length")
        if self.noise_shape_hz:
            f = np.asarray(self.noise_shape_hz, dtype=float)
            if not np.all(np.isfinite(f)) or np.any(f < 0) or np.any(np.diff(f) <= 0):
                raise FrbdError("sensor noise_shape_hz must be increasing frequencies >= 0 Hz")
            if len(f) < 2:
                raise FrbdError("sensor noise_shape_hz needs at least 2 frequencies")
            for v in self.noise_shape_db:
                _finite("sensor noise_shape_db value", v, unit=" dB")
        _finite("sensor noise_tilt_db_per_octave", self.noise_tilt_db_per_octave, unit=" dB/octave")
        _finite("sensor noise_tilt_from_hz", self.noise_tilt_from_hz, lo=0.0, lo_open=True, unit=" Hz")
        for v in self.noise_ripple_db:
            _finite("sensor noise_ripple_db value", v, unit=" dB")
        if len(self.noise_ripple_db) == 1:
            raise FrbdError("sensor noise_ripple_db needs at least 2 knot values (or none)")
        if (self.noise_tilt_db_per_octave or self.noise_ripple_db) and not self.noise_shape_hz:
            raise FrbdError(
                "sensor noise_tilt_db_per_octave and noise_ripple_db perturb the noise shape: "
                "give a noise shape"
            )
        if self.noise_ripple_db and not any(f > 0 for f in self.noise_shape_hz[:-1]):
            raise FrbdError("sensor noise_ripple_db needs two noise_shape_hz frequencies > 0 Hz")


@dataclass(frozen=True)
class ModelOptions:
    """Model variant and numerics. ``races``: 'flexible' | 'rigid'; ``lubrication``:
    'grease' | 'dry'. ``structural_loss_factor``: eta_b of C_s = eta_b K / omega_ext (paper
    Eq. 5), with omega_ext the shaft-on-bearing natural frequency (hysteretic damping equal to
    viscous damping at that frequency). ``defect_profile_radius``: 'ball' (default) rolls the
    ball over a flattened race, as in the paper's arc-edge profile (Liu et al.); 'relative' uses
    the equivalent radius Rx of each contact, so the concave outer race bridges a pit more and the
    convex inner race less (inner-race impulses then grow by about 20 %).
    ``ball_wander``: spin-axis wander of a ball defect, the probability (0-1) that in one
    ball-pass interval the defect is off the contact track (it meets the races only on some
    turns; the gate changes smoothly between intervals). 0 (default) is the fixed spin axis of
    the paper, where a ball defect strikes at every 2xBSF; real ball faults are often far less
    periodic (Smith & Randall 2015, the CWRU ball records). ``ball_spin_slip``: relative
    random fluctuation of the defective ball's spin speed (std per ball-pass interval, a random
    walk of its spin phase like the cage slip): balls slip, so a ball defect's impacts drift off
    the kinematic 2xBSF; 0 (default) is the kinematic spin of the paper.

    Simulator v2 (all off by default, which keeps the default model's output bit for bit;
    :meth:`ModelOptions.v2` turns them on; docs/physics.md, "Simulator v2 options"):
    ``multirate``: coarse steps from the step rule without its defect-edge limit, fine steps only
    near a defect, a contact opening or closing and while an impact rings down;
    ``unbalance_grade_mm_s``: shaft unbalance of balance grade G (ISO 21940-11: e omega = G), a force
    m e omega^2 rotating with the shaft, ``unbalance_mass_kg`` the unbalanced rotor mass (None: the
    mass whose weight the bearing carries, (load_n + shaft weight) / g); ``runout_um``: inner-raceway
    runout (eccentricity to the shaft axis), which loads the contacts only where the rest of the
    rotor holds the shaft (``Rig.shaft_support_stiffness_n_m``); ``cage``: 'kinematic' (default) or
    'traction', the cage and ball set driven by the traction of the loaded balls against
    Palmgren's friction moments, with the traction curve ``traction_limit`` (None: 0.04 grease, 0.1
    dry) and ``traction_slip_scale`` (None: 0.02 grease, 0.005 dry); ``ball_mass``: each ball a body
    with mass and a radial degree of freedom between its two contacts (Kelvin-Voigt Hertz contacts,
    centrifugal force m_b (d_m/2) omega_cage^2 on it) while it is on or near a defect, where the
    multirate kernel refines the step; elsewhere it follows its contacts (quasi-static, with the
    centrifugal force split between them); under an axial load the ball moves along its contact
    line (the contact angle of the massless ball's geometry); ``ball_damping``: the structural
    loss factor of a ball body's contacts over omega_ext as in the massless model ('contact',
    default) or over the ball's own radial mode ('own_mode': eta_b k / omega_b, a loss factor's
    viscous equivalent at the frequency it damps)."""

    races: str = "flexible"
    lubrication: str = "grease"
    max_mode_order: int = 4
    max_mode_hz: float = 20_000.0
    ring_damping_ratio: float = 0.02
    structural_loss_factor: float = 0.05
    lubricant: Lubricant = field(default_factory=Lubricant)
    settle_s: float = 0.05
    step_safety: float = 0.5
    dt_s: float | None = None
    defect_profile_radius: str = "ball"
    ball_wander: float = 0.0
    ball_spin_slip: float = 0.0
    multirate: bool = False
    unbalance_grade_mm_s: float = 0.0
    unbalance_mass_kg: float | None = None
    runout_um: float = 0.0
    cage: str = "kinematic"
    traction_limit: float | None = None
    traction_slip_scale: float | None = None
    ball_mass: bool = False
    ball_damping: str = "contact"

    def __post_init__(self):
        if not isinstance(self.multirate, bool):
            raise FrbdError(f"multirate must be true or false, got {self.multirate!r}")
        if not isinstance(self.ball_mass, bool):
            raise FrbdError(f"ball_mass must be true or false, got {self.ball_mass!r}")
        if self.ball_damping not in ("contact", "own_mode"):
            raise FrbdError(f"ball_damping must be 'contact' or 'own_mode', got {self.ball_damping!r}")
        _finite("unbalance_grade_mm_s", self.unbalance_grade_mm_s, lo=0.0, hi=4000.0, unit=" mm/s")
        if self.unbalance_mass_kg is not None:
            _finite("unbalance_mass_kg", self.unbalance_mass_kg, lo=0.0, lo_open=True, unit=" kg")
        _finite("runout_um", self.runout_um, lo=0.0, hi=100.0, unit=" um")
        if self.cage not in ("kinematic", "traction"):
            raise FrbdError(f"cage must be 'kinematic' or 'traction', got {self.cage!r}")
        if self.traction_limit is not None:
            _finite("traction_limit", self.traction_limit, lo=0.0, lo_open=True, hi=1.0)
        if self.traction_slip_scale is not None:
            _finite("traction_slip_scale", self.traction_slip_scale, lo=0.0, lo_open=True, hi=0.5)
        _finite("ball_wander", self.ball_wander, lo=0.0, hi=1.0)
        _finite("ball_spin_slip", self.ball_spin_slip, lo=0.0, hi=1.0)
        if self.defect_profile_radius not in ("ball", "relative"):
            raise FrbdError(
                f"defect_profile_radius must be 'ball' or 'relative', got {self.defect_profile_radius!r}"
            )
        if self.races not in ("flexible", "rigid"):
            raise FrbdError(f"races must be 'flexible' or 'rigid', got {self.races!r}")
        if self.lubrication not in ("grease", "dry"):
            raise FrbdError(f"lubrication must be 'grease' or 'dry', got {self.lubrication!r}")
        if not isinstance(self.max_mode_order, int) or not 2 <= self.max_mode_order <= 12:
            raise FrbdError(f"max_mode_order must be an integer in 2..12, got {self.max_mode_order!r}")
        _finite("max_mode_hz", self.max_mode_hz, lo=0.0, lo_open=True, unit=" Hz")
        _finite("ring_damping_ratio", self.ring_damping_ratio, lo=0.0, hi=0.99)
        _finite("structural_loss_factor", self.structural_loss_factor, lo=0.0, hi=2.0)
        _finite("settle_s", self.settle_s, lo=0.0, unit=" s")
        _finite("step_safety", self.step_safety, lo=0.0, lo_open=True, hi=1.5)
        if self.dt_s is not None:
            _finite("dt_s", self.dt_s, lo=0.0, lo_open=True, unit=" s")

    @property
    def variant(self) -> str:
        return f"{self.races}_{self.lubrication}"

    @classmethod
    def v2(cls, races: str = "flexible", lubrication: str = "grease", **kw) -> ModelOptions:
        """Every option of the simulator's v2 physics on (``physics="v2"`` of ``frbd reproduce
        paper``): multirate stepping, shaft unbalance of balance grade G 6.3 (ISO 21940-11, electric
        motors) and the traction-driven cage. ``kw`` overrides any field."""
        opts = dict(multirate=True, unbalance_grade_mm_s=6.3, cage="traction")
        opts.update(kw)
        return cls(races, lubrication, **opts)

    @property
    def uses_v2(self) -> bool:
        """True when an option of the v2 kernel is on (the default model runs the v1 kernel)."""
        return (
            self.multirate
            or self.unbalance_grade_mm_s > 0
            or self.runout_um > 0
            or self.cage != "kinematic"
            or self.ball_mass
        )


def model_for(physics: str, races: str = "flexible", lubrication: str = "grease", **kw) -> ModelOptions:
    """The ModelOptions of a named physics preset (:data:`frbd_data.physics.presets.PHYSICS`):
    ``v1`` today's default model; ``v2`` :meth:`ModelOptions.v2`; ``v2-kinematic-cage`` v2 with
    the kinematic cage; ``v2-ball-mass`` v2 with balls with mass (``ball_mass``). ``kw`` overrides
    any field."""
    if physics == "v1":
        return ModelOptions(races, lubrication, **kw)
    if physics == "v2":
        return ModelOptions.v2(races, lubrication, **kw)
    if physics == "v2-kinematic-cage":
        return ModelOptions.v2(races, lubrication, **{"cage": "kinematic", **kw})
    if physics == "v2-ball-mass":
        return ModelOptions.v2(races, lubrication, **{"ball_mass": True, **kw})
    raise FrbdError(f"physics must be one of {', '.join(PHYSICS)}, got {physics!r}")


#: fraction of a revolution the simulated once-per-revolution tachometer is high (a reflective
#: tape of 18 degrees)
TACHO_DUTY = 0.05


@dataclass(frozen=True)
class SimulationResult:
    """A simulated signal with its metadata. ``acceleration`` is in ``unit`` at ``fs_hz``."""

    acceleration: np.ndarray
    fs_hz: float
    unit: str
    metadata: dict
    ball_load_n: np.ndarray | None = None  # (n, Z) at fs_hz
    cage_speed_rad_s: np.ndarray | None = None  # (n,)
    film_profile: dict | None = None  # grease only: angle_deg from the load-zone centre, inner_m, outer_m
    shaft_displacement_m: np.ndarray | None = None  # (n, 2)
    #: with ``twin_backgrounds``: the same signal with each twin's noise in place of this one's
    twins: tuple[np.ndarray, ...] = ()

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.acceleration.shape[0]) / self.fs_hz

    @property
    def speed_trace_rpm(self) -> np.ndarray:
        """Shaft speed (rpm) at each output sample, the speed trace a tachometer would give."""
        return speed_trace_rpm(self.metadata, self.time_s)

    @property
    def shaft_revolutions(self) -> np.ndarray:
        """Shaft revolutions from the start of the integration at each output sample."""
        return shaft_revolutions(self.metadata, self.time_s)

    @property
    def tachometer_v(self) -> np.ndarray:
        """The once-per-revolution tachometer (V) at each output sample (:func:`tachometer_v`)."""
        return tachometer_v(self.metadata, self.time_s)

    def to_recording(self, recording_id: str | None = None):
        """The signal as a :class:`frbd_data.recordings.Recording` (dataset 'frbd_sim'), so that
        simulated and measured data share one code path (features, diagnosis, evaluation); at a
        varying speed (a speed profile or a run-up) with its tachometer and speed trace, so that
        the diagnosis tracks the shaft angle."""
        from frbd_data.recordings.recording import Recording

        md = self.metadata
        defects = md["defects"]
        size = max((d["length_mm"] for d in defects), default=0.0)
        rid = recording_id or f"frbd_sim/{md['variant']}/{md['fault_type']}/seed{md['seed']}"
        outer = [d for d in defects if d["location"] == "outer"]
        return Recording(
            signal=self.acceleration,
            fs_hz=self.fs_hz,
            speed_rpm=md["speed_rpm"],
            bearing=md["bearing"],
            fault_type=md["fault_type"],
            fault_size_mm=size,
            fault_location="none" if not defects else "test_bearing",
            or_position=_clock(outer[0]["angle_deg"]) if outer and md["fault_type"] == "outer" else "",
            channel="sim",
            sensor_location="test_bearing",
            unit="g" if self.unit == "g" else "m/s^2",
            dataset="frbd_sim",
            recording_id=rid,
            bearing_id=rid,
            label=md["fault_type"],
            extra={"simulation": {k: v for k, v in md.items() if k != "bearing"}},
            **(
                {"tachometer": self.tachometer_v, "speed_trace_rpm": self.speed_trace_rpm}
                if profiles.varying_speed(md)
                else {}
            ),
        )


@dataclass(frozen=True)
class SignalChunk:
    """A span of a streamed signal: samples ``start`` to ``start + len(acceleration) - 1`` of the
    output (in the stream's unit at its rate), with the ball loads, cage speed and shaft
    displacement at the same samples when the stream records ``outputs``."""

    start: int
    acceleration: np.ndarray
    ball_load_n: np.ndarray | None = None
    cage_speed_rad_s: np.ndarray | None = None
    shaft_displacement_m: np.ndarray | None = None


class SimulationStream:
    """A simulation run chunk by chunk (:func:`simulate_stream`). ``metadata``, ``fs_hz``,
    ``unit`` and ``n_samples`` are known before it runs; iterating it simulates and yields the
    :class:`SignalChunk` objects in order (each iteration runs the simulation again, with the same
    bits). :meth:`speed_trace_rpm` and :meth:`tachometer_v` give those channels for any span."""

    def __init__(
        self, metadata, fs_hz, sensor, n_steps, m, i0, n_out, chunk_samples, kernel_args, sections,
        noise_seed, background, outputs,
    ):  # fmt: skip
        self.metadata = metadata
        self.fs_hz = float(fs_hz)
        self.unit = sensor.unit
        self.n_samples = int(n_out)
        self.chunk_samples = int(chunk_samples)
        self._sensor = sensor
        self._plan = (n_steps, m, i0, kernel_args, sections, noise_seed, background, outputs)
        self._result = None

    @classmethod
    def of_result(cls, result: SimulationResult, chunk_samples: int) -> SimulationStream:
        """A stream that hands out a simulated result in chunks (the v2 physics, twins)."""
        self = cls.__new__(cls)
        self.metadata = result.metadata
        self.fs_hz = result.fs_hz
        self.unit = result.unit
        self.n_samples = int(result.acceleration.shape[0])
        self.chunk_samples = int(chunk_samples)
        self._result = result
        return self

    def speed_trace_rpm(self, start: int = 0, n: int | None = None) -> np.ndarray:
        """Shaft speed (rpm) at output samples ``start`` .. ``start + n - 1``."""
        return speed_trace_rpm(self.metadata, _span_times(self, start, n))

    def tachometer_v(self, start: int = 0, n: int | None = None) -> np.ndarray:
        """The once-per-revolution tachometer (V) at output samples ``start`` .. ``start + n - 1``."""
        return tachometer_v(self.metadata, _span_times(self, start, n))

    def __iter__(self):
        if self._result is not None:
            r = self._result
            for j in range(0, self.n_samples, self.chunk_samples):
                sl = slice(j, j + self.chunk_samples)
                rec = [
                    None if a is None else a[sl]
                    for a in (r.ball_load_n, r.cage_speed_rad_s, r.shaft_displacement_m)
                ]
                yield SignalChunk(j, r.acceleration[sl], *rec)
            return
        yield from _stream_chunks(self)


def _span_times(stream, start: int, n: int | None) -> np.ndarray:
    if n is None:
        n = stream.n_samples - start
    return (start + np.arange(max(int(n), 0))) / stream.fs_hz


def _stream_chunks(stream: SimulationStream):
    """The chunks of a v1 stream: the kernel integrates the steps each chunk needs
    (:func:`_kernels.integrate_span`), the transfer path filters them with its carried state
    (:func:`_kernels.transfer_span`) and the decimator computes the chunk's outputs from them and
    the tail of the last chunk, each output the same sum as in :func:`_transfer_decimate`."""
    n_steps, m, i0, kargs, sections, noise_seed, background, outputs = stream._plan
    sensor = stream._sensor
    rec_every = kargs[1]
    n_rec = n_steps // rec_every
    nb = kargs[17].shape[0]  # beta_cos
    state, lin_state = init_state(kargs[5], kargs[6], kargs[10], kargs[9], rec_every)
    sec_b = np.array([b for b, _ in sections], dtype=np.float64).reshape(len(sections), 3)
    sec_a = np.array([a for _, a in sections], dtype=np.float64).reshape(len(sections), 3)
    z = np.zeros((len(sections), 2))
    taps = _decimation_taps(m)
    c0 = 10 * m  # resample_poly's alignment for (1, m): output j sums x[m j + c0 - t] (see _decimate)
    n_dec = n_steps // m + bool(n_steps % m)
    j_end = min(i0 + stream.n_samples, n_dec)
    rng = np.random.default_rng(noise_seed)
    noise = None
    std = sensor.noise_std_m_s2
    if std > 0 and (background is not None or sensor.noise_shape_hz):
        noise = (
            _noise(rng, sensor, stream.n_samples, stream.fs_hz)
            if background is None
            else recorded_noise(rng, sensor, stream.n_samples, stream.fs_hz, background)
        )
    tail = np.zeros(0)
    tail_base = 0  # full-rate index of tail[0]
    recs = (np.zeros((0, nb)), np.zeros(0), np.zeros((0, 2)))
    rec_base = 0  # record index of recs[.][0]
    step = 0  # the next step of the kernel's loop
    done = 0  # full-rate samples computed
    j = i0
    while j < j_end:
        j_last = min(j + stream.chunk_samples, j_end) - 1
        need = min(n_steps, m * (j_last + 10) + 1)
        acc = np.empty(need - done)
        rec_start = int(state[12])
        n_new = max(0, min(n_rec, need // rec_every) - rec_start)
        new = (np.empty((n_new, nb)), np.empty(n_new), np.empty((n_new, 2)))
        integrate_span(step, need + 1, state, lin_state, acc, done, *new, rec_start, n_rec, n_steps, *kargs)
        if not np.all(np.isfinite(acc)):
            raise FrbdError(
                "the integration diverged (non-finite acceleration); reduce dt_s or check parameters"
            )
        step, done = need + 1, need
        buf = np.concatenate([tail, transfer_span(acc, sec_b, sec_a, z)])
        lo = max(0, m * (j - 10))  # the first input of output j
        win = np.ascontiguousarray(buf[lo - tail_base :])
        xp = polyphase_split(win, m)
        sig = decimate_fir_span(xp, xp.shape[0] // m, taps, c0, win.shape[0], j - lo // m, j_last - j + 1, m)
        keep = max(0, m * (j_last + 1 - 10))
        tail, tail_base = buf[keep - tail_base :], keep
        if sensor.gain != 1.0:
            sig = sig * sensor.gain
        k0 = j - i0
        if std > 0:
            sig = sig + (
                rng.normal(0.0, std, size=sig.shape[0]) if noise is None else noise[k0 : k0 + sig.shape[0]]
            )
        if sensor.unit == "g":
            sig = sig / G
        chunk = SignalChunk(k0, sig)
        if outputs:
            recs = tuple(np.concatenate([a, b]) for a, b in zip(recs, new, strict=True))
            sl = slice(j - rec_base, j_last + 1 - rec_base)
            chunk = SignalChunk(k0, sig, recs[0][sl], recs[1][sl], recs[2][sl])
            recs = tuple(a[j_last + 1 - rec_base :] for a in recs)
            rec_base = j_last + 1
        yield chunk
        j = j_last + 1


def _speed_table(metadata: dict) -> np.ndarray:
    """The kernel's speed table of a simulation (time from the start of the integration, rad/s,
    rad), from its metadata: the speed profile, the run-up ``ramp_s`` or the constant speed."""
    op = metadata["operating"]
    prof = op.get("speed_profile")
    if prof:
        tk, wk = profiles.SpeedProfile(**prof).knot_table(metadata["output_start_s"])
    elif op["ramp_s"] > 0:
        tk = np.array([0.0, op["ramp_s"]])
        wk = np.array([0.0, op["speed_rpm"] * 2 * math.pi / 60.0])
    else:
        tk, wk = np.array([0.0]), np.array([op["speed_rpm"] * 2 * math.pi / 60.0])
    return np.column_stack([tk, wk, profiles.cumulative_angle(tk, wk)])


def speed_trace_rpm(metadata: dict, time_s) -> np.ndarray:
    """Shaft speed (rpm) of a simulation at output times ``time_s`` (s from its first sample)."""
    tab = _speed_table(metadata)
    t = np.asarray(time_s, dtype=float) + metadata["output_start_s"]
    return np.interp(t, tab[:, 0], tab[:, 1]) * (60.0 / (2 * math.pi))


def shaft_revolutions(metadata: dict, time_s) -> np.ndarray:
    """Shaft revolutions of a simulation from the start of its integration at output times
    ``time_s``: the angle the kernel turns the inner race by, so a tachometer pulse marks a fixed
    inner-race angle."""
    tab = _speed_table(metadata)
    t = np.asarray(time_s, dtype=float) + metadata["output_start_s"]
    return profiles.angle_from_table(t, tab[:, 0], tab[:, 1], tab[:, 2]) / (2 * math.pi)


def tachometer_v(metadata: dict, time_s) -> np.ndarray:
    """A once-per-revolution tachometer (TTL, volts) at output times ``time_s``: 5 V over the first
    TACHO_DUTY of every shaft revolution, 0 V otherwise; its rising edges mark whole revolutions."""
    return np.where(np.mod(shaft_revolutions(metadata, time_s), 1.0) < TACHO_DUTY, 5.0, 0.0)


def _clock(angle_deg: float) -> str:
    """CWRU's name of an outer-race defect position (load zone at 6:00): '6:00', '3:00' or '12:00'
    for 0, 90 and 180 degrees from the load-zone centre, '' for any other angle (the exact angle is
    in the recording's ``extra['simulation']``)."""
    return {0.0: "6:00", 90.0: "3:00", 180.0: "12:00"}.get(float(angle_deg) % 360.0, "")


# ---- assembly ----------------------------------------------------------------------------
def _ring_modes(bearing: Bearing, which: str, foundation: float, opts: ModelOptions):
    """(orders, omega, modal mass) of the included flexural modes of one ring."""
    if opts.races == "rigid":
        return np.zeros(0, int), np.zeros(0), np.zeros(0)
    if which == "outer":
        h = bearing.outer_ring_thickness_m
        r = bearing.outer_raceway_radius_m + 0.5 * h
    else:
        h = bearing.inner_ring_thickness_m
        r = bearing.inner_raceway_radius_m - 0.5 * h
    b = bearing.width_m
    if not (math.isfinite(h) and math.isfinite(b)):
        raise FrbdError(
            f"bearing {bearing.name!r} lacks ring sections (width_m, {which}_ring_thickness_m) "
            "needed for races='flexible'"
        )
    area, inertia = b * h, b * h**3 / 12.0
    rho, e = bearing.density_kg_m3, bearing.youngs_modulus_pa
    orders, omegas, masses = [], [], []
    for n in range(2, opts.max_mode_order + 1):
        m_n = rho * area * r * math.pi * (1.0 + 1.0 / n**2)
        k_n = e * inertia / r**3 * math.pi * n**2 * (n**2 - 1) ** 2 / n**2 + foundation * r * math.pi
        # free ring: omega^2 = EI/(rho A R^4) n^2 (n^2-1)^2/(n^2+1) (the bending term above / m_n)
        w = math.sqrt(k_n / m_n)
        if w / (2 * math.pi) > opts.max_mode_hz:
            break
        orders.append(n)
        omegas.append(w)
        masses.append(m_n)
    return np.array(orders, int), np.array(omegas), np.array(masses)


def _transition(omega: float, zeta: float, dt: float) -> np.ndarray:
    """Exact state transition [[p11, p12], [p21, p22]] (flattened) of the free damped oscillator
    q'' + 2 zeta omega q' + omega^2 q = 0 over dt, for 0 <= zeta < 1 (closed form of expm)."""
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-zeta * omega * dt)
    c, s = math.cos(wd * dt), math.sin(wd * dt)
    zw = zeta * omega / wd
    return np.array([e * (c + zw * s), e * s / wd, -e * omega * omega / wd * s, e * (c - zw * s)])


def _film_tables(bearing, qs: contact.QuasiStatic, op: Operating, opts: ModelOptions, n_tab: int = 257):
    """kappa (stiffness scale), film thickness (m) and EHL damping (N s/m) on a uniform grid of
    x = cos(angle from the load-zone centre) in [-1, 1], from the quasi-static load of a ball at
    that angle (floored at 1 % of the largest, for the balls outside the load zone). Returns
    also (angle_deg, inner film, outer film) for the result."""
    x = np.linspace(-1.0, 1.0, n_tab)
    kappa = np.ones(n_tab)
    film = np.zeros(n_tab)
    cehl = np.zeros(n_tab)
    if opts.lubrication == "dry":
        return kappa, film, cehl, None
    # static load of a ball at each angle psi from the load direction, at the equilibrium
    # displacement of the real ball set
    psi = np.arccos(x)
    _, _, _, defl = contact._ball_geometry(bearing, qs.radial_displacement_m, qs.axial_displacement_m, psi)
    bs = contact.ball_stiffness(bearing)
    q = bs.k_total * defl**1.5
    q_floor = 0.01 * max(q.max(), 1.0)
    q = np.maximum(q, q_floor)
    lub = opts.lubricant
    e = contact.effective_modulus_pa(bearing)
    radii = contact.contact_radii(bearing)
    u = contact.entrainment_speed_m_s(bearing, op.speed_rpm)
    k_eff = []
    hs, cs = [], []
    for kh_c, rx, ry in (
        (bs.k_inner, radii.rx_inner_m, radii.ry_inner_m),
        (bs.k_outer, radii.rx_outer_m, radii.ry_outer_m),
    ):
        h = lub.grease_film_factor * contact.hamrock_dowson_film_m(
            q, u, rx, ry, e, lub.base_viscosity_pa_s, lub.pressure_viscosity_pa_inv
        )
        k_film = contact.film_stiffness_n_m(q, h)
        k_tan = 1.5 * kh_c ** (2.0 / 3.0) * q ** (1.0 / 3.0)
        scale = contact.series(k_tan, k_film) / k_tan
        k_eff.append(kh_c * scale**1.5)  # same tangent stiffness at the static load
        hs.append(h)
        cs.append(contact.ehl_damping_n_s_m(q, h, rx, ry, e, lub.base_viscosity_pa_s))
    k_tot = contact.series_hertz(k_eff[0], k_eff[1])
    kappa = k_tot / bs.k_total
    film = hs[0] + hs[1]
    cehl = contact.series(cs[0], cs[1])  # the two films of a massless ball act in series
    return kappa, film, cehl, {"angle_deg": np.degrees(psi), "inner_m": hs[0], "outer_m": hs[1]}


@functools.lru_cache(maxsize=64)
def _quasi_static(bearing: Bearing, radial_load_n: float, axial_load_n: float) -> contact.QuasiStatic:
    """:func:`contact.quasi_static`, solved once per bearing and load (its arrays read-only)."""
    qs = contact.quasi_static(bearing, radial_load_n, axial_load_n)
    for a in (qs.ball_angle_rad, qs.ball_load_n, qs.ball_deflection_m, qs.contact_angle_rad):
        a.setflags(write=False)
    return qs


def _slip_knots(rng, n_balls, slip, n_knots):
    sigma = slip * 2.0 * math.pi / n_balls
    if sigma == 0:
        return np.zeros((n_knots, n_balls))
    return rng.normal(0.0, sigma, size=(n_knots, n_balls))


def _transfer_sos(sensor: Sensor, f_int: float, compensate: bool = False):
    """Second-order sections of the transfer path at the integration rate (bilinear, prewarped),
    a tuple of (b, a) pairs of read-only arrays, designed once per set of parameters.

    ``compensate`` (the multirate v2 kernel, which records at the coarse rate, 6x the output rate
    by default): the exact zero-order-hold discretisation of each resonance instead (the sensor
    value of a step is its mean acceleration, a piecewise-constant input), with the boxcar's
    sinc(f / f_int) at the resonance undone. At 6x the bilinear map narrows a 3 kHz resonance
    and with the boxcar loses about 1.2 % of an impulsive signal's RMS against the analog path,
    this about 0.1 % (docs/physics.md)."""
    s = sensor
    return _transfer_sections(
        tuple(s.resonances_hz), tuple(s.damping_ratios), tuple(s.weights), f_int, bool(compensate)
    )


@functools.lru_cache(maxsize=64)
def _transfer_sections(resonances_hz, damping_ratios, weights, f_int, compensate):
    """The design of :func:`_transfer_sos` (cached: it depends only on these parameters)."""
    sections = []
    for f, z, w in zip(resonances_hz, damping_ratios, weights, strict=True):
        if compensate:
            wn = 2.0 * math.pi * f
            g = w / float(np.sinc(f / f_int))
            bd, ad, _ = scipy.signal.cont2discrete(
                ([2 * z * wn * g, wn * wn * g], [1.0, 2 * z * wn, wn * wn]), 1.0 / f_int, method="zoh"
            )
            sections.append((np.ravel(bd), np.asarray(ad)))
            continue
        wn = 2.0 * f_int * math.tan(math.pi * f / f_int)  # prewarped: exact at the resonance
        b, a = scipy.signal.bilinear([2 * z * wn * w, wn * wn * w], [1.0, 2 * z * wn, wn * wn], fs=f_int)
        sections.append((b, a))
    for b, a in sections:
        b.setflags(write=False)
        a.setflags(write=False)
    return tuple(sections)


def noise_shape_perturbation_db(sensor: Sensor, f_hz) -> np.ndarray:
    """The randomised change of the noise shape at ``f_hz`` (dB): the tilt above
    ``noise_tilt_from_hz`` plus the ripple interpolated between its log-spaced knots."""
    f = np.asarray(f_hz, dtype=float)
    out = np.zeros_like(f)
    if sensor.noise_tilt_db_per_octave:
        octaves = np.log2(np.maximum(f, sensor.noise_tilt_from_hz) / sensor.noise_tilt_from_hz)
        out = out + sensor.noise_tilt_db_per_octave * octaves
    if sensor.noise_ripple_db:
        hz = np.asarray(sensor.noise_shape_hz, dtype=float)
        lo, hi = float(hz[hz > 0][0]), float(hz[-1])
        x = np.log2(np.clip(f, lo, hi) / lo)
        knots = np.linspace(0.0, math.log2(hi / lo), len(sensor.noise_ripple_db))
        out = out + np.interp(x, knots, np.asarray(sensor.noise_ripple_db, dtype=float))
    return out


def _noise(rng, sensor: Sensor, n: int, fs_hz: float) -> np.ndarray:
    """Background noise of RMS ``noise_std_m_s2``: white, or with the amplitude spectrum of the
    sensor's noise shape (white Gaussian noise filtered in the frequency domain, rescaled)."""
    white = rng.normal(0.0, sensor.noise_std_m_s2, size=n)
    if not sensor.noise_shape_hz:
        return white
    spec = np.fft.rfft(white)
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    amp_db = np.interp(f, sensor.noise_shape_hz, sensor.noise_shape_db)
    if sensor.noise_tilt_db_per_octave or sensor.noise_ripple_db:
        amp_db = amp_db + noise_shape_perturbation_db(sensor, f)
    amp = 10.0 ** (amp_db / 20.0)
    amp[0] = 0.0  # no DC offset
    shaped = np.fft.irfft(spec * amp, n)
    rms = float(np.sqrt(np.mean(shaped**2)))
    return shaped * (sensor.noise_std_m_s2 / rms) if rms > 0 else shaped


def recorded_noise(rng, sensor: Sensor, n: int, fs_hz: float, background) -> np.ndarray:
    """``n`` samples of a recorded background in place of :func:`_noise`'s Gaussian noise: the
    recording from a random offset (wrapping round to its start when shorter than ``n``), with a
    random polarity, the sensor's randomised tilt and ripple applied to its spectrum, mean removed
    and scaled to RMS ``noise_std_m_s2``. The draws come from ``rng`` (the offset, then the sign),
    so the same seed gives the same bits.

    Raises
    ------
    FrbdError
        ``background`` is not a 1-D finite array of at least 2 samples with some variation.
    """
    bg = np.asarray(background, dtype=np.float64)
    if bg.ndim != 1 or bg.shape[0] < 2:
        raise FrbdError(f"background must be a 1-D array of at least 2 samples, got shape {bg.shape}")
    if not np.all(np.isfinite(bg)):
        raise FrbdError("background has NaN or infinite samples")
    off = int(rng.integers(0, bg.shape[0]))
    x = bg[(off + np.arange(n)) % bg.shape[0]] * (1.0 if rng.random() < 0.5 else -1.0)
    if sensor.noise_tilt_db_per_octave or sensor.noise_ripple_db:
        f = np.fft.rfftfreq(n, 1.0 / fs_hz)
        x = np.fft.irfft(np.fft.rfft(x) * 10.0 ** (noise_shape_perturbation_db(sensor, f) / 20.0), n)
    x = x - x.mean()
    rms = float(np.sqrt(np.mean(x**2)))
    if not rms > 0:
        raise FrbdError("background is constant: it has no vibration to add")
    return x * (sensor.noise_std_m_s2 / rms)


def _apply_transfer(signal, sections):
    """The sum of the sections' responses to ``signal`` (0.0 + the first one, as a sum from zeros)."""
    if not sections:
        return signal
    out = None
    for b, a in sections:
        if b.shape == a.shape == (3,) and signal.dtype == np.float64:
            y = lfilter_biquad(b, a, signal)  # scipy's lfilter, the same bits, 1.7x faster
        else:
            y = scipy.signal.lfilter(b, a, signal)
        if out is None:
            out = np.add(y, 0.0, out=y)  # 0.0 + y: -0.0 becomes +0.0, as in a sum started at zeros
        else:
            out += y
    return out


@functools.lru_cache(maxsize=16)
def _decimation_taps(m: int) -> np.ndarray:
    """The anti-alias FIR filter :func:`scipy.signal.resample_poly` designs for (up, down) = (1, m)
    (its default Kaiser window, beta 5), designed once per m."""
    h = scipy.signal.firwin(2 * 10 * m + 1, 1.0 / m, window=("kaiser", 5.0))
    h = np.asarray(h, dtype=np.float64)
    h.setflags(write=False)
    return h


def _decimate(sig: np.ndarray, m: int) -> np.ndarray:
    """``scipy.signal.resample_poly(sig, 1, m)``, bit for bit (its filter, its padding and its order
    of summation), with the filter designed once and the FIR run by the numba kernel
    :func:`_kernels.decimate_fir` (2.5x faster than scipy's upfirdn)."""
    if m <= 1:
        return sig
    sig = np.ascontiguousarray(sig, dtype=np.float64)
    half_len = 10 * m  # resample_poly's filter half length and output alignment
    n_in = sig.shape[0]
    n_out = n_in // m + bool(n_in % m)
    n_pre_pad = m - half_len % m
    n_pre_remove = (half_len + n_pre_pad) // m
    xp = polyphase_split(sig, m)
    c0 = m * n_pre_remove - n_pre_pad  # output j sums x[m j + c0 - t] h[t]
    return decimate_fir(xp, xp.shape[0] // m, _decimation_taps(m), c0, n_in, n_out, m)


_WORK = threading.local()
#: largest work buffer (float64 values) kept between calls, per thread (32 MB)
_WORK_KEEP = 4_000_000


def _work_buffer(n: int, name: str = "poly") -> np.ndarray:
    """A float64 scratch array of at least n values, one per ``name`` and thread, reused between
    calls while it is at most ``_WORK_KEEP`` long (a fresh array of the full-rate signal's size
    costs a page fault per 4 kB, a few hundred microseconds for 2 s at 96 kHz); never returned to
    the caller of simulate()."""
    buf = getattr(_WORK, name, None)
    if buf is not None and buf.shape[0] >= n:
        return buf
    buf = np.empty(n)
    if n <= _WORK_KEEP:
        setattr(_WORK, name, buf)
    return buf


def _transfer_decimate(signal: np.ndarray, sections, m: int, j_first: int, n_keep: int) -> np.ndarray:
    """``_decimate(_apply_transfer(signal, sections), m)[j_first : j_first + n_keep]``, bit for bit:
    for second-order sections the filter writes straight into the decimator's polyphase layout
    (:func:`_kernels.transfer_polyphase`) and only the kept outputs are computed
    (:func:`_kernels.decimate_fir_span`; each output is its own sum in a fixed order)."""
    biquads = all(b.shape == a.shape == (3,) for b, a in sections)
    if m <= 1 or not biquads or signal.dtype != np.float64:
        out = _decimate(_apply_transfer(signal, sections), m)[j_first : j_first + n_keep]
        return out.copy() if np.shares_memory(out, signal) else out  # signal may be a work buffer
    n_in = signal.shape[0]
    n_out = n_in // m + bool(n_in % m)
    j_first = min(max(j_first, 0), n_out)
    n_keep = max(0, min(n_keep, n_out - j_first))
    sec_b = np.array([b for b, _ in sections], dtype=np.float64).reshape(len(sections), 3)
    sec_a = np.array([a for _, a in sections], dtype=np.float64).reshape(len(sections), 3)
    xp = transfer_polyphase(np.ascontiguousarray(signal), sec_b, sec_a, m, _work_buffer(m * -(-n_in // m)))
    half_len = 10 * m  # resample_poly's filter half length and output alignment (see _decimate)
    n_pre_pad = m - half_len % m
    c0 = m * ((half_len + n_pre_pad) // m) - n_pre_pad
    return decimate_fir_span(xp, xp.shape[0] // m, _decimation_taps(m), c0, n_in, j_first, n_keep, m)


def _linear_dofs(b: Bearing, rig: Rig, opts: ModelOptions) -> dict:
    """The linear degrees of freedom: housing x and y, then the cos/sin pairs of the outer-ring
    modes, then those of the inner-ring modes (natural frequency, damping ratio, mass of each)."""
    no, wo, mo = _ring_modes(b, "outer", rig.outer_foundation_n_m2, opts)
    ni, wi, mi = _ring_modes(b, "inner", rig.inner_foundation_n_m2, opts)
    wh = math.sqrt(rig.housing_stiffness_n_m / rig.housing_mass_kg)
    w = [wh, wh, *np.repeat(wo, 2), *np.repeat(wi, 2)]
    zeta = [rig.housing_damping_ratio] * 2 + [opts.ring_damping_ratio] * (2 * (no.size + ni.size))
    m = [rig.housing_mass_kg] * 2 + [*np.repeat(mo, 2), *np.repeat(mi, 2)]
    return {
        "w": np.array(w, float),
        "zeta": np.array(zeta, float),
        "m": np.array(m, float),
        "outer_orders": no,
        "inner_orders": ni,
        "outer_hz": wo / (2 * math.pi),
        "mode_omegas": np.concatenate([wo, wi]),
        "mode_masses": np.concatenate([mo, mi]),
        "n_outer": int(no[-1]) if no.size else 0,
        "n_inner": int(ni[-1]) if ni.size else 0,
        "i_outer": 2,
        "i_inner": 2 + 2 * no.size,
    }


def _step_size(b, op, opts, rig, dlist, qs, lin, cehl, fs_hz) -> dict:
    """The step-size rule of the module docstring: returns m (oversampling), dt_s, the contact
    and mode frequencies it rests on and omega_ext of the structural damping."""
    bs = contact.ball_stiffness(b)
    q_static = np.maximum(qs.ball_load_n, 0.0)
    loaded = q_static > 0
    k_tan = 1.5 * bs.k_total ** (2.0 / 3.0) * np.maximum(q_static, 1e-3) ** (1.0 / 3.0)
    k_bearing = max(float(np.sum(k_tan * np.cos(qs.ball_angle_rad) ** 2 * loaded)), float(k_tan.max()))
    m_min = min(rig.shaft_mass_kg, rig.housing_mass_kg)
    omega_contact = math.sqrt(k_bearing * 2.0 / m_min)  # contact loop against the lighter rigid body
    # stiffest ring mode, stiffened by the loaded balls pressing on it
    omega_mode = float(np.max(np.sqrt(lin["mode_omegas"] ** 2 + k_bearing / lin["mode_masses"]), initial=0.0))
    omega_ext = math.sqrt(k_bearing / rig.shaft_mass_kg)
    dt_max = opts.step_safety / omega_contact
    if omega_mode > 0:
        dt_max = min(dt_max, 2.8 * opts.step_safety / omega_mode)
    # explicit contact damping: dt below the damping time of the lightest body it acts on
    c_contact = float(np.sum((opts.structural_loss_factor / omega_ext) * k_tan * loaded))
    c_contact += float(np.sum(np.interp(np.cos(qs.ball_angle_rad), np.linspace(-1.0, 1.0, cehl.size), cehl)))
    m_light = float(np.min(lin["mode_masses"], initial=m_min))
    if c_contact > 0:
        dt_max = min(dt_max, 2.0 * opts.step_safety * m_light / c_contact)
    # a tenth of the time to roll over the rounded edge of the smallest defect
    surface_speed = b.outer_raceway_radius_m * (2 * math.pi * op.speed_rpm / 60.0) * b.fault_orders()["ftf"]
    dt_edge = math.inf
    for d in dlist:
        dt_edge = min(dt_edge, max(d.edge_radius_m, 0.1 * d.length_m) / surface_speed / 10.0)
    if not opts.multirate:
        dt_max = min(dt_max, dt_edge)
    m_rule = max(MIN_OVERSAMPLING, math.ceil(1.0 / (fs_hz * dt_max)))
    if opts.dt_s is not None:
        m = max(1, round(1.0 / (opts.dt_s * fs_hz)))
    else:
        m = m_rule
    # multirate: fine substeps near a defect; their number from the rule's own coarse step, so
    # that halving dt_s halves both steps (the convergence check); 1: the coarse step resolves it
    n_sub = max(1, math.ceil(1.0 / (m_rule * fs_hz) / dt_edge)) if opts.multirate and dlist else 1
    return {
        "m": m,
        "dt_s": 1.0 / (m * fs_hz),
        "n_sub": n_sub,
        "omega_max": max(omega_contact, omega_mode),
        "omega_ext": omega_ext,
        "m_rule": m_rule,
    }


def _defect_arrays(b: Bearing, dlist: list[Spall], opts: ModelOptions) -> tuple:
    """The defects as the kernel's arrays: type, cos/sin of the angle, half length, depth, edge
    radius, ball index, cos of the search window, arc radius, profile radius outer/inner."""
    radii = contact.contact_radii(b)
    nd = len(dlist)
    typ = np.zeros(nd, np.int64)
    cos_a, sin_a = np.zeros(nd), np.zeros(nd)
    half, depth, edge = np.zeros(nd), np.zeros(nd), np.zeros(nd)
    ball, wincos, arc = np.zeros(nd, np.int64), np.zeros(nd), np.zeros(nd)
    for k, d in enumerate(dlist):
        if d.location == "outer":
            typ[k], ang, arc[k] = OUTER, -0.5 * math.pi + math.radians(d.angle_deg), b.outer_raceway_radius_m
        elif d.location == "inner":
            typ[k], ang, arc[k] = INNER, -0.5 * math.pi + math.radians(d.angle_deg), b.inner_raceway_radius_m
        else:
            typ[k], ang, arc[k] = BALL, math.radians(d.angle_deg), b.ball_radius_m
        cos_a[k], sin_a[k] = math.cos(ang), math.sin(ang)
        half[k], depth[k], edge[k] = 0.5 * d.length_m, d.depth_m, d.edge_radius_m
        ball[k] = d.ball_index
        wincos[k] = math.cos(min(1.2 * 0.5 * d.length_m / arc[k], 0.5 * math.pi))
    if opts.defect_profile_radius == "ball":
        rx_outer = rx_inner = b.ball_radius_m
    else:
        rx_outer, rx_inner = radii.rx_outer_m, radii.rx_inner_m
    return (
        typ,
        cos_a,
        sin_a,
        half,
        depth,
        edge,
        ball,
        wincos,
        arc,
        np.full(nd, rx_outer),
        np.full(nd, rx_inner),
    )


# The integrator simulate() calls; tests swap in the slow reference (tests/reference_model.py),
# which takes the same arguments.
_INTEGRATOR = integrate
# The v2 kernel (multirate, unbalance/runout, traction cage); its twin: tests/reference_model_v2.py
_INTEGRATOR_V2 = integrate_v2

#: ISO 76 factor f0 of the basic static load rating C0 = f0 Z D^2 (N, mm) of a deep-groove ball
#: bearing near gamma = 0.2-0.25 (ISO 76 Table 1 gives 13.0-14.1 there); used only for the
#: load-dependent friction moment of the cage drag
ISO76_F0 = 13.5
#: Palmgren's load-independent friction factor f0 of a grease-lubricated deep-groove ball bearing
#: (Harris & Kotzalas: 0.7-2 for grease; the middle of the usual 0.75-1.5 of sealed bearings)
PALMGREN_F0_GREASE = 1.0
#: traction curve mu(s) = mu_lim (1 - exp(-|s|/s_c)): limiting traction and saturation slide-to-roll
#: ratio; grease EHL 0.04 and 0.02 (limiting 0.03-0.06, linear region to SRR ~1-2 %); dry
#: (boundary) contacts 0.1 and 0.005 (Coulomb-like creep, saturation at creepages ~ mu a / R)
TRACTION = {"grease": (0.04, 0.02), "dry": (0.10, 0.005)}


#: multirate: a coarse step is refined while the contact-stiffened ring modes reach omega dt of this
STABILITY_OMEGA_DT = 1.9
#: multirate: keep the fine step after a ball leaves a defect window while the impact rings down:
#: this many decay times 1/(zeta omega) of the slowest included ring mode, and at least
#: REFINE_HOLD_MIN_S (rigid races: the contacts and the housing)
REFINE_HOLD_DECAYS = 1.5
REFINE_HOLD_MIN_S = 3e-4
#: balls with mass: the fine step keeps omega_ball dt at most this (the ball's radial mode, elastic
#: part explicit in the kick-drift-kick, stable to 2, frequency off by (omega dt)^2 / 24 = 2 % of a
#: mode the contacts over-damp; its contacts' damping is implicit), omega_ball at the largest static
#: ball load. 4 fine steps for the 6203 instead of 6 at 0.5; 1.0 moved the chattering L 0.6 mm
#: spall's RMS by 6 % from a 0.25 run, 0.7 by 0.8 %, 0.5 by 2.8 % (docs/physics.md)
BALL_OMEGA_DT = 0.7
#: balls with mass: a ball stays a body this many decay times 1/(zeta_b omega_b) of its radial mode
#: after leaving a defect (and at least the refinement window's 2.5 coarse steps), so that its
#: vibration has died out (e^-5 = 0.7 %) when it returns to following its contacts
BALL_DECAYS = 5.0


def ball_mass_kg(bearing: Bearing) -> float:
    """Mass of one ball, rho pi D^3 / 6 (kg)."""
    return bearing.density_kg_m3 * math.pi * bearing.ball_diameter_m**3 / 6.0


def ball_radial_frequency_hz(bearing: Bearing, load_n: float) -> float:
    """Natural frequency (Hz) of a ball's radial mode between its two Hertz contacts at the ball
    load load_n (N): the tangent stiffnesses k = 1.5 K^(2/3) Q^(1/3) of the inner and the outer
    contact act in parallel on the ball mass, f = sqrt((k_i + k_o) / m_b) / (2 pi)."""
    bs = contact.ball_stiffness(bearing)
    q = max(float(load_n), 0.0) ** (1.0 / 3.0)
    k = 1.5 * (bs.k_inner ** (2.0 / 3.0) + bs.k_outer ** (2.0 / 3.0)) * q
    return math.sqrt(k / ball_mass_kg(bearing)) / (2 * math.pi)


def centrifugal_force_n(bearing: Bearing, speed_rpm: float) -> float:
    """Centrifugal force of a ball on the outer race at the kinematic cage speed,
    m_b (d_m / 2) omega_cage^2 (N)."""
    w_c = 2 * math.pi * speed_rpm / 60.0 * bearing.fault_orders()["ftf"]
    return ball_mass_kg(bearing) * 0.5 * bearing.pitch_diameter_m * w_c * w_c


def unbalance_force_n(grade_mm_s: float, mass_kg: float, speed_rpm: float) -> float:
    """Rotating unbalance force m e omega^2 of balance grade G (ISO 21940-11: e omega = G mm/s), N."""
    return mass_kg * grade_mm_s * 1e-3 * (2 * math.pi * speed_rpm / 60.0)


def cage_inertia_kg_m2(bearing: Bearing) -> float:
    """Inertia of the cage and ball set about the bearing axis, referred to the cage speed: the
    balls' orbit (Z m_b r_p^2), their spin (Z 2/5 m_b r_b^2 (omega_ball/omega_cage)^2, with
    omega_ball/omega_cage = (d_m/D)(1 + gamma)) and a pressed-steel cage of half the balls' mass
    on the pitch circle."""
    mb = ball_mass_kg(bearing)
    z = bearing.n_balls
    rp = 0.5 * bearing.pitch_diameter_m
    rb = 0.5 * bearing.ball_diameter_m
    gamma = (
        bearing.ball_diameter_m * math.cos(math.radians(bearing.contact_angle_deg)) / bearing.pitch_diameter_m
    )
    spin = bearing.pitch_diameter_m / bearing.ball_diameter_m * (1 + gamma)
    return 1.5 * z * mb * rp**2 + z * 0.4 * mb * rb**2 * spin**2


def cage_drag_torque_nm(bearing: Bearing, op: Operating, opts: ModelOptions, radial_n: float) -> float:
    """The torque that holds the cage and ball set back, N m: Palmgren's friction moments
    (Harris & Kotzalas) M1 = f1 P d_m, f1 = 0.0007 (P/C0)^0.5 (rolling friction of the loaded
    contacts, both variants) plus, with grease, the viscous M0 = 1e-7 f0 (nu n)^(2/3) d_m^3
    (N mm, nu in mm^2/s, n in rpm, d_m in mm; 160e-7 f0 d_m^3 below nu n = 2000)."""
    dm_mm = bearing.pitch_diameter_m * 1e3
    c0 = ISO76_F0 * bearing.n_balls * (bearing.ball_diameter_m * 1e3) ** 2
    p = max(radial_n, 0.0) + 0.0
    m1 = 0.0007 * math.sqrt(p / c0) * p * dm_mm
    m0 = 0.0
    if opts.lubrication == "grease":
        nu = opts.lubricant.base_viscosity_pa_s / 870.0 * 1e6  # mm^2/s (base-oil density 870 kg/m^3)
        vn = nu * op.speed_rpm
        m0 = PALMGREN_F0_GREASE * dm_mm**3 * (1e-7 * vn ** (2.0 / 3.0) if vn >= 2000 else 160e-7)
    return (m0 + m1) * 1e-3


def traction_params(opts: ModelOptions) -> tuple[float, float]:
    """(mu_lim, s_c) of the traction curve of this lubrication, or the ModelOptions overrides."""
    mu, sc = TRACTION[opts.lubrication]
    return (
        opts.traction_limit if opts.traction_limit is not None else mu,
        opts.traction_slip_scale if opts.traction_slip_scale is not None else sc,
    )


def steady_cage_slip(mu_lim: float, s_c: float, drag_nm: float, load_sum_n: float, pitch_m: float) -> float:
    """Slide-to-roll ratio at which the traction of the loaded balls balances the drag:
    mu(s) sum(Q) r_p = M, s = -s_c ln(1 - M / (mu_lim sum(Q) r_p)); 1 (gross skid) when the
    traction cannot carry the drag."""
    cap = mu_lim * load_sum_n * pitch_m
    if drag_nm <= 0:
        return 0.0
    if cap <= drag_nm:
        return 1.0
    return -s_c * math.log(1.0 - drag_nm / cap)


def _refine_hold_s(lin: dict, opts: ModelOptions) -> float:
    """How long the multirate kernel keeps the fine step after a defect (REFINE_HOLD_DECAYS)."""
    w = lin["mode_omegas"]
    if w.size == 0 or opts.ring_damping_ratio <= 0:
        return REFINE_HOLD_MIN_S
    return max(REFINE_HOLD_MIN_S, REFINE_HOLD_DECAYS / (opts.ring_damping_ratio * float(w.min())))


def _ball_dynamics(b, op, opts, qs, step, cehl, eta_over_omega, fs_hz) -> dict | None:
    """Balls with mass: their radial mode (Hz) and damping ratio at the largest static ball load,
    the fine substeps per coarse step of the rule (BALL_OMEGA_DT) and how long a ball stays a body
    after a defect (BALL_DECAYS); None when ``ball_mass`` is off."""
    if not opts.ball_mass:
        return None
    q = float(np.max(qs.ball_load_n, initial=0.0))
    f_hz = ball_radial_frequency_hz(b, max(q, 1e-3))
    w_b = 2 * math.pi * f_hz
    mb = ball_mass_kg(b)
    # both contacts' structural damping at their tangent stiffness plus their film damping
    # (each twice the series value cehl of the massless ball), in parallel on the ball; the
    # structural part's loss factor over omega_ext (the massless model's, "contact") or over the
    # ball's own mode ("own_mode")
    eta_ball = opts.structural_loss_factor / w_b if opts.ball_damping == "own_mode" else eta_over_omega
    c = eta_ball * mb * w_b * w_b + 4.0 * float(np.max(cehl, initial=0.0))
    zeta = c / (2.0 * mb * w_b)
    dt_rule = 1.0 / (step["m_rule"] * fs_hz)
    substeps = max(2, math.ceil(dt_rule * w_b / BALL_OMEGA_DT))
    # decay rate of the slower root (the contacts' dampers over-damp the mode: zeta > 1 at the
    # paper's case, structural damping tuned to the far lower omega_ext)
    sigma = w_b * (zeta - math.sqrt(zeta * zeta - 1.0)) if zeta > 1.0 else zeta * w_b
    return {
        "f_hz": f_hz,
        "zeta": zeta,
        "substeps": substeps,
        "hold_s": BALL_DECAYS / sigma,
        "eta_over_omega": eta_ball,
    }


def _run_v2(
    b, op, opts, rig, dlist, qs, lin, step, defs, n_steps, dt, rec_every, omega, cage_ratio, spin_ratio,
    total_radial, y_s0, lin_minv, q0, sens_w, slip, slip_dt, bs, r0, a0, kappa, film, cehl,
    eta_over_omega, gate, phase, fs_hz,
):  # fmt: skip
    """Assemble the v2 kernel's extra arguments and run it; returns its outputs and a dict of
    what it used (for the metadata)."""
    n_sub = step["n_sub"]
    # step kinds: 0 coarse, 1 a ball at a defect edge (the edge rule), 2 half steps (ring-down,
    # stiffened ring modes); an edge the coarse step already resolves needs no refinement
    edge_refine = n_sub > 1
    ball = _ball_dynamics(b, op, opts, qs, step, cehl, eta_over_omega, fs_hz)
    n_fine = max(n_sub, 2) if ball is None else max(n_sub, ball["substeps"])
    nsub_k = np.array([1, n_fine, 2], np.int64)
    phi_k = np.array(
        [[_transition(w, z, dt / k) for w, z in zip(lin["w"], lin["zeta"], strict=True)] for k in nsub_k]
    ).reshape(3, lin["w"].size, 4)
    xh = 0.5 * lin["w"] * dt
    if np.any(xh >= 1.2):
        raise FrbdError(
            "a ring mode is too stiff for the time step; lower max_mode_hz or give a smaller dt_s"
        )
    corr_k = np.array([np.tan(xh / k) / (xh / k) for k in nsub_k])
    # refinement windows: the defect's half length plus two coarse steps of relative motion
    typ, arc, half = defs[0], defs[8], defs[3]
    w_rel = {OUTER: omega * cage_ratio, INNER: omega * abs(1.0 - cage_ratio), BALL: omega * abs(spin_ratio)}
    t_after = 2.5 * dt if ball is None else max(2.5 * dt, ball["hold_s"])
    refcos = np.array(
        [
            math.cos(min(1.1 * half[k] / arc[k] + t_after * w_rel[int(typ[k])], 0.5 * math.pi))
            if edge_refine or ball is not None
            else 2.0  # never
            for k in range(len(typ))
        ]
    )
    m_unb = opts.unbalance_mass_kg if opts.unbalance_mass_kg is not None else total_radial / G
    f_unb = unbalance_force_n(opts.unbalance_grade_mm_s, m_unb, op.speed_rpm)
    k_sup = rig.shaft_support_stiffness_n_m
    c_sup = 2 * 0.05 * math.sqrt(k_sup * rig.shaft_mass_kg)
    mu_lim, s_c = traction_params(opts)
    pitch = 0.5 * b.pitch_diameter_m
    drag = cage_drag_torque_nm(b, op, opts, total_radial) if opts.cage == "traction" else 0.0
    load_sum = float(np.sum(np.maximum(qs.ball_load_n, 0.0)))
    s0 = steady_cage_slip(mu_lim, s_c, drag, load_sum, pitch) if opts.cage == "traction" else 0.0
    w0 = omega * cage_ratio * (1.0 - s0) if op.ramp_s <= 0 else 0.0
    beta = np.arange(b.n_balls) * 2.0 * math.pi / b.n_balls
    acc, rec_force, rec_cage, rec_shaft, n_ref = _INTEGRATOR_V2(
        n_steps, dt, nsub_k, rec_every, rig.shaft_mass_kg, 0.0, -total_radial, 0.0, y_s0,
        phi_k, corr_k, lin_minv, q0, sens_w,
        omega, op.ramp_s, cage_ratio, spin_ratio, -0.5 * math.pi, np.cos(beta), np.sin(beta), slip, slip_dt,
        bs.k_total, r0, a0, qs.axial_displacement_m, kappa, film, cehl, eta_over_omega,
        eta_over_omega if ball is None else ball["eta_over_omega"],
        lin["n_outer"], lin["n_inner"], lin["i_outer"], lin["i_inner"],
        *defs, gate, phase, refcos,
        f_unb, 0.0, 0.5 * opts.settle_s, opts.runout_um * 1e-6, 0.0, k_sup, c_sup,
        1 if opts.cage == "traction" else 0, cage_inertia_kg_m2(b), mu_lim, s_c, drag, pitch, w0,
        lin["w"] ** 2, (STABILITY_OMEGA_DT / dt) ** 2,
        int(math.ceil(_refine_hold_s(lin, opts) / dt)) if edge_refine else 0,
        1 if ball is not None else 0, ball_mass_kg(b), bs.k_inner, bs.k_outer,
    )  # fmt: skip
    info = {
        "fine_substeps": int(nsub_k[1]) if edge_refine or ball is not None else 1,
        "refined_step_fraction": n_ref / max(n_steps, 1),
        "unbalance_force_n": f_unb,
        "unbalance_mass_kg": m_unb,
        "cage_drag_torque_nm": drag,
        "cage_steady_slip": s0,
        "traction_limit": mu_lim if opts.cage == "traction" else None,
        "centrifugal_force_n": centrifugal_force_n(b, op.speed_rpm),  # in the model with ball_mass
    }
    if ball is not None:
        info["ball_radial_hz"] = ball["f_hz"]
        info["ball_damping_ratio"] = ball["zeta"]
    return acc, rec_force, rec_cage, rec_shaft, info


def simulate(
    bearing: Bearing | str = "6203-2RS",
    operating: Operating | None = None,
    defects: Spall | list[Spall] | tuple[Spall, ...] | None = None,
    model: ModelOptions | None = None,
    duration_s: float = 1.0,
    fs_hz: float = 12_000.0,
    seed: int = 0,
    *,
    rig: Rig | None = None,
    sensor: Sensor | None = None,
    outputs: bool = False,
    background: np.ndarray | None = None,
    twin_backgrounds: tuple[np.ndarray | None, ...] = (),
) -> SimulationResult:
    """Simulate the vibration of a ball bearing.

    Parameters
    ----------
    bearing : Bearing or catalogue name
    operating : Operating, default the paper's 1797 rpm and 50 N
    defects : Spall or list of Spall, default healthy
    model : ModelOptions, default flexible races with grease (the paper's FRBD model)
    duration_s : float, length of the output signal in s (after ``settle_s`` of discarded run-in)
    fs_hz : float, output sampling rate in Hz
    seed : int, seed of the slip and noise random streams (same seed, same bits)
    rig, sensor : surroundings and accelerometer
    outputs : also return ball loads, cage speed, shaft displacement (at ``fs_hz``, sampled) and
        the film-thickness profile
    background : 1-D array, optional
        A recorded background at ``fs_hz`` in m/s^2 (a healthy recording of the machine: its
        shaft lines, tones and bursts, which Gaussian noise does not have) used instead of the
        sensor's synthetic noise; see :func:`recorded_noise`. ``noise_std_m_s2`` 0 adds none.
    twin_backgrounds : tuple of (1-D array or None), optional
        Noises for twins of the signal, integrated once: ``twins[k]`` of the result is, bit for
        bit, the ``acceleration`` of the same call with ``background=twin_backgrounds[k]`` (None:
        the synthetic noise), each drawn from its own copy of the noise stream. A corpus and its
        recorded-background twin cost one simulation (:func:`frbd_data.datasets.sweep.run_sweep`'s
        ``twins``).

    Returns
    -------
    SimulationResult
    """
    return _simulate(
        bearing, operating, defects, model, duration_s, fs_hz, seed, rig=rig, sensor=sensor,
        outputs=outputs, background=background, twin_backgrounds=twin_backgrounds,
    )  # fmt: skip


def simulate_stream(
    bearing: Bearing | str = "6203-2RS",
    operating: Operating | None = None,
    defects: Spall | list[Spall] | tuple[Spall, ...] | None = None,
    model: ModelOptions | None = None,
    duration_s: float = 1.0,
    fs_hz: float = 12_000.0,
    seed: int = 0,
    *,
    rig: Rig | None = None,
    sensor: Sensor | None = None,
    outputs: bool = False,
    background: np.ndarray | None = None,
    chunk_samples: int = 65_536,
) -> SimulationStream:
    """:func:`simulate` in chunks of ``chunk_samples`` output samples, for signals too long to hold
    in memory: iterating the returned :class:`SimulationStream` integrates, filters and decimates
    one chunk at a time and yields :class:`SignalChunk` objects whose samples, joined, are bit for
    bit ``simulate(...)``'s with the same arguments. Its memory does not grow with ``duration_s``
    for the default (v1) physics with white or no sensor noise; a shaped noise (``noise_shape_hz``)
    or a recorded ``background`` is drawn for the whole signal at once (8 bytes per sample), and
    the v2 options run :func:`simulate` whole and hand out its result in chunks.
    """
    if (
        isinstance(chunk_samples, bool)
        or not isinstance(chunk_samples, (int, np.integer))
        or chunk_samples < 16
    ):
        raise FrbdError(f"chunk_samples must be an integer >= 16, got {chunk_samples!r}")
    return _simulate(
        bearing, operating, defects, model, duration_s, fs_hz, seed, rig=rig, sensor=sensor,
        outputs=outputs, background=background, chunk_samples=int(chunk_samples),
    )  # fmt: skip


def _simulate(
    bearing, operating, defects, model, duration_s, fs_hz, seed, *, rig=None, sensor=None, outputs=False,
    background=None, twin_backgrounds=(), chunk_samples=None,
):  # fmt: skip
    """:func:`simulate`; with ``chunk_samples`` a :class:`SimulationStream` instead of the result."""
    b = catalogue(bearing) if isinstance(bearing, str) else bearing
    if isinstance(b, KinematicBearing):
        raise FrbdError(
            f"bearing {b.name!r} is known only by its fault orders; simulating it needs its geometry "
            "(a catalogue name or a bearing YAML file)"
        )
    if not isinstance(b, Bearing):
        raise TypeError(f"bearing must be a Bearing or a catalogue name, got {type(bearing).__name__}")
    op = operating or Operating()
    opts = model or ModelOptions()
    rig = rig or Rig()
    sensor = sensor or Sensor()
    if defects is None:
        dlist: list[Spall] = []
    elif isinstance(defects, Spall):
        dlist = [defects]
    else:
        dlist = list(defects)
    for d in dlist:
        if not isinstance(d, Spall):
            raise TypeError(f"defects must be Spall objects, got {type(d).__name__}")
    duration_s = _finite("duration_s", duration_s, lo=0.0, lo_open=True, unit=" s")
    fs_hz = _finite("fs_hz", fs_hz, lo=0.0, lo_open=True, unit=" Hz")
    if duration_s * fs_hz < 16:
        raise FrbdError(f"duration_s x fs_hz gives {duration_s * fs_hz:.0f} samples; at least 16 are needed")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise FrbdError(f"seed must be a non-negative integer, got {seed!r}")
    if op.ramp_s > 0 and op.ramp_s >= opts.settle_s + duration_s:
        raise FrbdError(f"ramp_s {op.ramp_s} s must be shorter than the simulated time")

    # ---- defects fit the bearing
    r_in, r_out = b.inner_raceway_radius_m, b.outer_raceway_radius_m
    for d in dlist:
        circ = {
            "outer": 2 * math.pi * r_out,
            "inner": 2 * math.pi * r_in,
            "ball": math.pi * b.ball_diameter_m,
        }
        if d.length_m >= 0.5 * circ[d.location]:
            raise FrbdError(
                f"{d.location}-race defect length {d.length_mm} mm is longer than half the race "
                f"({0.5 * circ[d.location] * 1e3:.3g} mm)"
            )
        if d.location == "ball" and d.ball_index >= b.n_balls:
            raise FrbdError(f"ball_index {d.ball_index} must be < n_balls {b.n_balls}")

    # ---- speed and load profiles: the model's tables at their means over the signal, the step
    # size at their largest values, the initial state at their values at t = 0
    i0 = int(round(opts.settle_s * fs_hz))
    t_start = i0 / fs_hz  # the kernel's time of the first output sample
    weight = rig.shaft_mass_kg * G if op.gravity else 0.0
    given = op
    speed_tab, load_tab = np.zeros((0, 3)), np.zeros((0, 2))
    if given.speed_profile is not None or given.load_profile is not None:
        if opts.uses_v2 or rig.shaft_support_stiffness_n_m > 0:
            raise FrbdError("speed and load profiles run with the v1 physics: turn the v2 options off")
        mean_rpm = given.speed_rpm_over(duration_s)
        if not mean_rpm > 0:
            raise FrbdError("the speed profile does not turn the shaft during the signal")
        op = replace(
            given,
            speed_rpm=mean_rpm,
            load_n=given.load_n_over(duration_s),
            speed_profile=None,
            load_profile=None,
        )
        if given.speed_profile is not None:
            tk, wk = given.speed_profile.knot_table(t_start)
            speed_tab = np.column_stack([tk, wk, profiles.cumulative_angle(tk, wk)])
        if given.load_profile is not None:
            tk, lk = given.load_profile.knot_table(t_start)
            load_tab = np.column_stack([tk, -(lk + weight)])
    top = replace(
        op,
        speed_rpm=max(op.speed_rpm, float(np.max(speed_tab[:, 1], initial=0.0)) * 60.0 / (2 * math.pi)),
        load_n=max(op.load_n, given.load_profile.max_n() if given.load_profile is not None else 0.0),
    )
    load0 = float(given.load_profile.load_n_at(0.0)) if given.load_profile is not None else op.load_n

    # ---- loads and static solution
    total_radial = op.load_n + weight
    if total_radial <= 0 and op.axial_load_n <= 0:
        raise FrbdError("the bearing carries no load: give load_n > 0, axial_load_n > 0 or gravity")
    if (load0 + weight <= 0 or top.load_n + weight <= 0) and op.axial_load_n <= 0:
        raise FrbdError("the load profile leaves the bearing without load: give gravity or axial_load_n > 0")
    qs = _quasi_static(b, total_radial, op.axial_load_n)
    bs = contact.ball_stiffness(b)
    omega = 2 * math.pi * op.speed_rpm / 60.0
    orders = b.fault_orders()
    cage_ratio = orders["ftf"]
    spin_ratio = orders["bsf"]

    lin = _linear_dofs(b, rig, opts)
    kappa, film, cehl, film_detail = _film_tables(b, qs, op, opts)
    qs_top = qs if top.load_n == op.load_n else _quasi_static(b, top.load_n + weight, op.axial_load_n)
    step = _step_size(b, top, opts, rig, dlist, qs_top, lin, cehl, fs_hz)
    m, dt = step["m"], step["dt_s"]
    f_int = m * fs_hz

    lin_phi = np.array([_transition(w, z, dt) for w, z in zip(lin["w"], lin["zeta"], strict=True)])
    x_half = 0.5 * lin["w"] * dt
    if np.any(x_half >= 1.2):
        raise FrbdError(
            "a ring mode is too stiff for the time step; lower max_mode_hz or give a smaller dt_s"
        )
    lin_corr = np.tan(x_half) / x_half
    lin_minv = 1.0 / lin["m"]

    # sensor: radial direction at the sensor angle (rigid housing motion and outer-ring modes)
    psi_s = -0.5 * math.pi + math.radians(sensor.angle_deg)
    sens_w = np.zeros(lin["w"].size)
    sens_w[0], sens_w[1] = math.cos(psi_s), math.sin(psi_s)
    for k, n in enumerate(lin["outer_orders"]):
        sens_w[lin["i_outer"] + 2 * k] = math.cos(n * psi_s)
        sens_w[lin["i_outer"] + 2 * k + 1] = math.sin(n * psi_s)

    a0 = b.total_curvature * b.ball_diameter_m
    r0 = a0 - 0.5 * b.radial_clearance_m
    eta_over_omega = opts.structural_loss_factor / step["omega_ext"]
    defs = _defect_arrays(b, dlist, opts)

    # ---- random streams (independent children of one seed)
    ss = np.random.SeedSequence(int(seed))
    streams = ss.spawn(4)
    rng_slip, rng_noise, rng_wander, rng_spin = (np.random.default_rng(s) for s in streams)
    tail = 64.0 / fs_hz
    t_total = opts.settle_s + duration_s + tail
    n_steps = int(round(t_total * f_int))
    slip_dt = 2.0 * math.pi / (b.n_balls * omega * cage_ratio)
    n_knots = int(t_total / slip_dt) + 3
    slip = _slip_knots(rng_slip, b.n_balls, op.slip, n_knots)
    gate = np.ones((n_knots, len(dlist)))
    if opts.ball_wander > 0:
        gate = (rng_wander.random((n_knots, len(dlist))) >= opts.ball_wander).astype(float)
    phase = np.zeros((n_knots, len(dlist)))
    if opts.ball_spin_slip > 0:
        step_rad = opts.ball_spin_slip * abs(spin_ratio) * omega * slip_dt  # spin angle per interval x slip
        phase = np.cumsum(rng_spin.normal(0.0, step_rad, size=(n_knots, len(dlist))), axis=0)
    beta = np.arange(b.n_balls) * 2.0 * math.pi / b.n_balls

    # initial state: quasi-static shaft displacement, housing deflected by the load (at t = 0)
    qs0 = qs if load0 == op.load_n else _quasi_static(b, load0 + weight, op.axial_load_n)
    y_h0 = -(load0 + weight) / rig.housing_stiffness_n_m
    q0 = np.zeros(lin["w"].size)
    q0[1] = y_h0
    y_s0 = y_h0 - qs0.radial_displacement_m
    fy_shaft = -total_radial
    rec_every = m if outputs else n_steps
    n_out = int(round(duration_s * fs_hz))
    freqs = b.frequencies(op.speed_rpm)
    meta = {
        "bearing": b,
        "bearing_model": b.name,
        "speed_rpm": op.speed_rpm,
        "load_n": op.load_n,
        "axial_load_n": op.axial_load_n,
        "fs_hz": fs_hz,
        "duration_s": duration_s,
        "seed": int(seed),
        "races": opts.races,
        "lubrication": opts.lubrication,
        "variant": opts.variant,
        "fault_type": _fault_type(dlist),
        "defects": [asdict(d) for d in dlist],
        "dt_s": dt,
        "oversampling": m,
        "omega_max_rad_s": step["omega_max"],
        "ring_modes_outer": lin["outer_orders"].tolist(),
        "ring_modes_outer_hz": lin["outer_hz"].tolist(),
        "ring_modes_inner": lin["inner_orders"].tolist(),
        "unit": sensor.unit,
        "operating": asdict(given),
        "output_start_s": t_start,
        "model": {k: v for k, v in asdict(opts).items()},
        "rig": asdict(rig),
        "sensor": asdict(sensor),
        "fr_hz": freqs.fr_hz,
        "bpfo_hz": freqs.bpfo_hz,
        "bpfi_hz": freqs.bpfi_hz,
        "bsf_hz": freqs.bsf_hz,
        "ftf_hz": freqs.ftf_hz,
        "static_ball_load_max_n": float(np.max(qs.ball_load_n)),
    }
    kernel_args = (
        dt,
        rec_every,
        rig.shaft_mass_kg,
        0.0,
        fy_shaft,
        0.0,
        y_s0,
        lin_phi,
        lin_minv,
        lin_corr,
        q0,
        sens_w,
        omega,
        op.ramp_s,
        cage_ratio,
        spin_ratio,
        -0.5 * math.pi,
        np.cos(beta),
        np.sin(beta),
        slip,
        slip_dt,
        bs.k_total,
        r0,
        a0,
        qs.axial_displacement_m,
        kappa,
        film,
        cehl,
        eta_over_omega,
        lin["n_outer"],
        lin["n_inner"],
        lin["i_outer"],
        lin["i_inner"],
        *defs,
        gate,
        phase,
        speed_tab,
        load_tab,
    )
    use_v2 = opts.uses_v2 or rig.shaft_support_stiffness_n_m > 0
    if chunk_samples is not None and not use_v2:
        sections = _transfer_sos(sensor, f_int)
        if m > 1 and all(b_.shape == a_.shape == (3,) for b_, a_ in sections):
            return SimulationStream(
                meta, fs_hz, sensor, n_steps, m, i0, n_out, int(chunk_samples), kernel_args, sections,
                streams[1], background, outputs,
            )  # fmt: skip
    v2_info = {}
    if use_v2:
        acc, rec_force, rec_cage, rec_shaft, v2_info = _run_v2(
            b, op, opts, rig, dlist, qs, lin, step, defs, n_steps, dt, rec_every, omega, cage_ratio,
            spin_ratio, total_radial, y_s0, lin_minv, q0, sens_w, slip, slip_dt, bs, r0, a0, kappa,
            film, cehl, eta_over_omega, gate, phase, fs_hz,
        )  # fmt: skip
    else:
        acc, rec_force, rec_cage, rec_shaft = _INTEGRATOR(
            n_steps,
            *kernel_args,
            _work_buffer(n_steps, "acc"),  # the kernel's output, consumed below
        )
    if not np.all(np.isfinite(acc)):
        raise FrbdError("the integration diverged (non-finite acceleration); reduce dt_s or check parameters")
    sections = _transfer_sos(sensor, f_int, compensate=bool(v2_info) and opts.multirate)
    sig = _transfer_decimate(acc, sections, m, i0, n_out)  # only the kept samples
    if sensor.gain != 1.0:
        sig = sig * sensor.gain

    def measured(clean: np.ndarray, bg: np.ndarray | None, rng) -> np.ndarray:
        """The sensor's reading: ``clean`` plus the noise (``bg`` recorded, None synthetic)."""
        out = clean
        if sensor.noise_std_m_s2 > 0:
            if bg is None:
                out = clean + _noise(rng, sensor, clean.shape[0], fs_hz)
            else:
                out = clean + recorded_noise(rng, sensor, clean.shape[0], fs_hz, bg)
        return out / G if sensor.unit == "g" else out

    twins = tuple(measured(sig, bg, np.random.default_rng(streams[1])) for bg in twin_backgrounds)
    sig = measured(sig, background, rng_noise)
    if v2_info:
        meta["physics_v2"] = v2_info
    extra = {}
    if outputs:
        j0 = i0
        extra = dict(
            ball_load_n=rec_force[j0 : j0 + n_out],
            cage_speed_rad_s=rec_cage[j0 : j0 + n_out],
            shaft_displacement_m=rec_shaft[j0 : j0 + n_out],
            film_profile=film_detail,
        )
    result = SimulationResult(
        acceleration=sig, fs_hz=fs_hz, unit=sensor.unit, metadata=meta, twins=twins, **extra
    )
    if chunk_samples is not None:
        return SimulationStream.of_result(result, int(chunk_samples))
    return result


_FAULT_TYPE = {"inner": "inner", "outer": "outer", "ball": "rolling_element"}


def _fault_type(dlist) -> str:
    """bearing-datasets fault_type of a defect list ('+'-joined, 'normal' when healthy)."""
    kinds = sorted({_FAULT_TYPE[d.location] for d in dlist})
    return "+".join(kinds) if kinds else "normal"


def envelope_line_amplitude(x: np.ndarray, fs_hz: float, f0_hz: float, band_hz=(1500.0, 5500.0)) -> float:
    """Largest squared-envelope line within +-3 % of ``f0_hz`` (band-pass, Hilbert, Hann, FFT).

    A plain measure for convergence checks; the diagnosis uses :mod:`classify.features.envelope`.
    """
    hi = min(band_hz[1], 0.45 * fs_hz)
    sos = scipy.signal.butter(4, (band_hz[0], hi), "bandpass", fs=fs_hz, output="sos")
    e = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(sos, x))) ** 2
    e = (e - e.mean()) * np.hanning(e.size)
    n = 8 * e.size
    spec = np.abs(np.fft.rfft(e, n)) / e.size
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    m = (f > 0.97 * f0_hz) & (f < 1.03 * f0_hz)
    return float(spec[m].max())


def convergence_check(
    bearing: Bearing | str = "6203-2RS",
    operating: Operating | None = None,
    defects=None,
    model: ModelOptions | None = None,
    duration_s: float = 1.0,
    fs_hz: float = 12_000.0,
    seed: int = 0,
    **kw,
) -> dict:
    """Run a simulation at its own step and at half of it (without sensor noise) and report the
    relative change of RMS, MAX and of the envelope line at the defect's characteristic frequency
    (BPFO, BPFI or 2xBSF; BPFO when healthy). Below 0.02 the step is fine for that case."""
    model = model or ModelOptions()
    sensor = replace(kw.pop("sensor", None) or Sensor(), noise_std_m_s2=0.0)
    a = simulate(bearing, operating, defects, model, duration_s, fs_hz, seed, sensor=sensor, **kw)
    dt = a.metadata["dt_s"]
    half = replace(model, dt_s=dt / 2)
    b = simulate(bearing, operating, defects, half, duration_s, fs_hz, seed, sensor=sensor, **kw)
    key = {"inner": "bpfi_hz", "rolling_element": "bsf_hz"}.get(a.metadata["fault_type"], "bpfo_hz")
    f0 = a.metadata[key] * (2.0 if key == "bsf_hz" else 1.0)
    xa, xb = a.acceleration, b.acceleration

    def rel(u, v):
        return float(abs(v / u - 1.0))

    return {
        "dt_s": dt,
        "rms_change": rel(np.sqrt(np.mean(xa * xa)), np.sqrt(np.mean(xb * xb))),
        "max_change": rel(np.max(np.abs(xa)), np.max(np.abs(xb))),
        "envelope_line_hz": f0,
        "envelope_line_change": rel(
            envelope_line_amplitude(xa, fs_hz, f0), envelope_line_amplitude(xb, fs_hz, f0)
        ),
    }


__all__ = [
    "Lubricant",
    "ModelOptions",
    "Operating",
    "Rig",
    "Sensor",
    "SimulationResult",
    "convergence_check",
    "envelope_line_amplitude",
    "simulate",
]
