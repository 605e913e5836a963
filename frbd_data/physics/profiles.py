"""Speed and load profiles: how the shaft speed and the radial load change during a signal.

A profile is piecewise linear between its knots ``(time_s[k], value[k])`` and constant before
the first and after the last knot. Time is measured from the start of the output signal (the
simulator's run-in ``settle_s`` runs at the profile's value at t = 0). Constructors cover the
cases users meet: a table (``SpeedProfile(time_s=..., speed_rpm=...)`` or :meth:`from_csv`), a
run-up or run-down (:meth:`SpeedProfile.ramp`) and a sinusoidal fluctuation around a mean
(:meth:`SpeedProfile.sinusoidal`, tabulated at ``points_per_period`` knots per period: with the
default 64 the piecewise-linear speed is within 0.12 % of the sinusoid's amplitude).

The shaft angle of a piecewise-linear speed is piecewise quadratic, integrated exactly
(:meth:`SpeedProfile.revolutions_at`); the simulator's kernel evaluates the same formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frbd_data.errors import FrbdError

__all__ = ["LoadProfile", "SpeedProfile", "angle_from_table", "cumulative_angle", "varying_speed"]


def _knots(name: str, unit: str, time_s, values, *, positive_somewhere: bool) -> tuple[tuple, tuple]:
    try:
        t = np.asarray(time_s, dtype=float).ravel()
        v = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise FrbdError(f"{name} profile: time_s and values must be numbers") from None
    if t.size == 0:
        raise FrbdError(f"{name} profile is empty: give at least one (time_s, {name}) knot")
    if t.size != v.size:
        raise FrbdError(f"{name} profile: {t.size} times but {v.size} values")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise FrbdError(f"{name} profile has NaN or infinite values")
    if np.any(t < 0):
        raise FrbdError(f"{name} profile: time_s must be >= 0 s (from the start of the signal)")
    if np.any(np.diff(t) <= 0):
        raise FrbdError(f"{name} profile: time_s must be strictly increasing")
    if np.any(v < 0):
        raise FrbdError(f"{name} profile: {name} must be >= 0 {unit}, got {v.min():g}")
    if positive_somewhere and not np.any(v > 0):
        raise FrbdError(f"{name} profile: the shaft never turns ({name} is 0 everywhere)")
    return tuple(float(x) for x in t), tuple(float(x) for x in v)


def _at(t_knots: np.ndarray, v_knots: np.ndarray, t) -> np.ndarray:
    return np.interp(np.asarray(t, dtype=float), t_knots, v_knots)


@dataclass(frozen=True)
class SpeedProfile:
    """Shaft speed (rpm) piecewise linear in time (s from the start of the signal)."""

    time_s: tuple = (0.0,)
    speed_rpm: tuple = (1797.0,)
    kind: str = "table"

    def __post_init__(self):
        t, v = _knots("speed_rpm", "rpm", self.time_s, self.speed_rpm, positive_somewhere=True)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_rpm", v)
        if self.kind not in ("table", "ramp", "sinusoidal"):
            raise FrbdError(f"speed profile kind must be table, ramp or sinusoidal, got {self.kind!r}")

    @classmethod
    def ramp(cls, start_rpm: float, end_rpm: float, duration_s: float, start_s: float = 0.0) -> SpeedProfile:
        """A run-up (or run-down) from ``start_rpm`` to ``end_rpm`` over ``duration_s``, starting at
        ``start_s`` (constant before and after)."""
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise FrbdError(f"ramp duration_s must be > 0 s, got {duration_s!r}")
        if not (math.isfinite(start_s) and start_s >= 0):
            raise FrbdError(f"ramp start_s must be >= 0 s, got {start_s!r}")
        if start_s > 0:
            return cls((0.0, start_s, start_s + duration_s), (start_rpm, start_rpm, end_rpm), "ramp")
        return cls((0.0, duration_s), (start_rpm, end_rpm), "ramp")

    @classmethod
    def sinusoidal(
        cls,
        mean_rpm: float,
        amplitude_fraction: float,
        frequency_hz: float,
        duration_s: float,
        points_per_period: int = 64,
    ) -> SpeedProfile:
        """``mean_rpm (1 + amplitude_fraction sin(2 pi frequency_hz t))`` over ``duration_s``,
        tabulated at ``points_per_period`` knots per period."""
        if not (math.isfinite(mean_rpm) and mean_rpm > 0):
            raise FrbdError(f"mean_rpm must be > 0 rpm, got {mean_rpm!r}")
        if not (math.isfinite(amplitude_fraction) and 0 <= amplitude_fraction < 1):
            raise FrbdError(f"amplitude_fraction must be in [0, 1), got {amplitude_fraction!r}")
        if not (math.isfinite(frequency_hz) and frequency_hz > 0):
            raise FrbdError(f"frequency_hz must be > 0 Hz, got {frequency_hz!r}")
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise FrbdError(f"duration_s must be > 0 s, got {duration_s!r}")
        if int(points_per_period) < 8:
            raise FrbdError(f"points_per_period must be >= 8, got {points_per_period!r}")
        n = int(math.ceil(duration_s * frequency_hz * int(points_per_period))) + 1
        t = np.linspace(0.0, duration_s, n)
        v = mean_rpm * (1.0 + amplitude_fraction * np.sin(2 * math.pi * frequency_hz * t))
        return cls(tuple(t), tuple(v), "sinusoidal")

    @classmethod
    def from_csv(cls, path) -> SpeedProfile:
        """A table from a CSV file with columns ``time_s,speed_rpm``."""
        t, v = _read_csv(path, "speed_rpm")
        return cls(t, v, "table")

    def speed_rpm_at(self, t_s) -> np.ndarray:
        """Speed (rpm) at the times ``t_s`` (s from the start of the signal)."""
        return _at(np.array(self.time_s), np.array(self.speed_rpm), t_s)

    def revolutions_at(self, t_s) -> np.ndarray:
        """Shaft revolutions turned from t = 0 to ``t_s`` (exact integral of the speed; negative
        times count backwards at the first knot's speed)."""
        t = np.asarray(t_s, dtype=float)
        tk, wk = self.knot_table()
        return angle_from_table(t, tk, wk, self.revolution_table()) / (2 * math.pi)

    def knot_table(self, offset_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Knot times shifted by ``offset_s`` (the kernel's clock starts ``settle_s`` before the
        signal) with a knot at the first time, and the speeds in rad/s."""
        tk = np.array(self.time_s) + offset_s
        wk = np.array(self.speed_rpm) * (2 * math.pi / 60.0)
        if tk[0] > 0.0:
            tk = np.concatenate([[0.0], tk])
            wk = np.concatenate([[wk[0]], wk])
        return tk, wk

    def revolution_table(self, offset_s: float = 0.0) -> np.ndarray:
        """Shaft angle (rad) at the knots of :meth:`knot_table` (0 at its first knot)."""
        tk, wk = self.knot_table(offset_s)
        return cumulative_angle(tk, wk)

    def mean_rpm(self, t0_s: float, t1_s: float) -> float:
        """Mean speed over [t0_s, t1_s] (rpm): revolutions turned over the time."""
        if not t1_s > t0_s:
            return float(self.speed_rpm_at(t0_s))
        rev = self.revolutions_at(np.array([t0_s, t1_s]))
        return float((rev[1] - rev[0]) / (t1_s - t0_s) * 60.0)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "time_s": list(self.time_s), "speed_rpm": list(self.speed_rpm)}


@dataclass(frozen=True)
class LoadProfile:
    """Radial load (N) piecewise linear in time (s from the start of the signal)."""

    time_s: tuple = (0.0,)
    load_n: tuple = (50.0,)

    def __post_init__(self):
        t, v = _knots("load_n", "N", self.time_s, self.load_n, positive_somewhere=False)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "load_n", v)

    @classmethod
    def from_csv(cls, path) -> LoadProfile:
        """A table from a CSV file with columns ``time_s,load_n``."""
        return cls(*_read_csv(path, "load_n"))

    def load_n_at(self, t_s) -> np.ndarray:
        return _at(np.array(self.time_s), np.array(self.load_n), t_s)

    def mean_n(self, t0_s: float, t1_s: float) -> float:
        """Time average of the load over [t0_s, t1_s] (N), exact for the piecewise-linear load."""
        if not t1_s > t0_s:
            return float(self.load_n_at(t0_s))
        t = np.unique(np.concatenate([[t0_s, t1_s], [x for x in self.time_s if t0_s < x < t1_s]]))
        v = self.load_n_at(t)
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)) / (t1_s - t0_s))

    def max_n(self) -> float:
        return float(max(self.load_n))

    def knot_table(self, offset_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        tk = np.array(self.time_s) + offset_s
        vk = np.array(self.load_n)
        if tk[0] > 0.0:
            tk = np.concatenate([[0.0], tk])
            vk = np.concatenate([[vk[0]], vk])
        return tk, vk

    def to_dict(self) -> dict:
        return {"time_s": list(self.time_s), "load_n": list(self.load_n)}


def cumulative_angle(tk: np.ndarray, wk: np.ndarray) -> np.ndarray:
    """Angle (rad) at each knot of a piecewise-linear speed wk (rad/s), 0 at the first knot
    (trapezoid rule: exact for a linear speed between knots)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (wk[1:] + wk[:-1]) * np.diff(tk))])


def angle_from_table(t: np.ndarray, tk: np.ndarray, wk: np.ndarray, thk: np.ndarray) -> np.ndarray:
    """Angle (rad) at times t of the piecewise-linear speed (tk, wk) with knot angles thk: the
    vectorised twin of the kernel's :func:`frbd_data.physics._kernels.profile_angle` (constant
    speed before the first and after the last knot)."""
    t = np.asarray(t, dtype=float)
    k = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tk.size - 1)
    dtk = t - tk[k]
    nxt = np.minimum(k + 1, tk.size - 1)
    span = np.where(nxt > k, tk[nxt] - tk[k], 1.0)
    slope = np.where((nxt > k) & (dtk >= 0), (wk[nxt] - wk[k]) / span, 0.0)
    return thk[k] + wk[k] * dtk + 0.5 * slope * dtk * dtk


def varying_speed(metadata: dict) -> bool:
    """True when a simulation's speed changes during its signal (a speed profile or a run-up
    ``ramp_s``), from its metadata."""
    op = metadata["operating"]
    return bool(op.get("speed_profile")) or op.get("ramp_s", 0.0) > 0


def _read_csv(path, column: str) -> tuple[np.ndarray, np.ndarray]:
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise FrbdError(f"{column} profile {p}: no such file")
    try:
        df = pd.read_csv(p)
    except Exception as e:  # noqa: BLE001 - any parse error is one line for the user
        raise FrbdError(f"{column} profile {p}: cannot read it as CSV ({str(e).splitlines()[0]})") from None
    missing = [c for c in ("time_s", column) if c not in df.columns]
    if missing:
        raise FrbdError(
            f"{column} profile {p}: needs the columns time_s,{column}; missing {', '.join(missing)} "
            f"(it has {', '.join(map(str, df.columns)) or 'none'})"
        )
    try:
        return df["time_s"].to_numpy(dtype=float), df[column].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise FrbdError(f"{column} profile {p}: time_s and {column} must be numbers") from None
