"""Spall growth: the size of a defect as a function of machine time, for run-to-failure series.

A spall grows from ``initial_length_mm`` at t = 0 to ``final_length_mm`` at the end of life
t = ``life_s`` (the length taken as failure), by one of two laws:

* ``exponential``: dL/dt = L / tau, so L(t) = L0 exp(t / tau) = L0 (Lf / L0)^(t / T), with
  tau = T / ln(Lf / L0). Exponential growth of the defect and of the vibration it causes is the
  degradation model of Gebraeel et al. (IIE Transactions 37, 2005, 543-557), widely used in RUL
  studies on the XJTU-SY and FEMTO (PRONOSTIA) run-to-failure data.
* ``power``: dL/dt = C L^n (n != 1), the Paris-type defect propagation law of Li et al.
  (Mechanical Systems and Signal Processing 13, 1999, 103-113), integrated exactly:
  L(t) = [L0^(1-n) + (Lf^(1-n) - L0^(1-n)) t / T]^(1 / (1 - n)), with
  C = (Lf^(1-n) - L0^(1-n)) / ((1 - n) T). n > 1 accelerates towards failure (a Paris law with
  dK ~ sqrt(L) and Paris exponent m gives n = m / 2); n = 1 is the exponential law.

Both laws are fixed by the two sizes and the life, so a user states what he knows (the spall
found at the first inspection, the length called a failure, the life) and the rate follows. The
spall depth follows the length linearly between ``initial_depth_mm`` and ``final_depth_mm``
(the same depth by default): H(t) = H0 + (Hf - H0) (L(t) - L0) / (Lf - L0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbd_data.errors import FrbdError

__all__ = ["GROWTH_LAWS", "SpallGrowth"]

GROWTH_LAWS = ("exponential", "power")


def _positive(name: str, value, unit: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise FrbdError(f"spall growth {name} must be a finite number > 0{unit}, got {value!r}")


@dataclass(frozen=True)
class SpallGrowth:
    """A spall growing from ``initial_length_mm`` (t = 0) to ``final_length_mm`` (t = ``life_s``,
    the end of life) by ``law`` (``exponential`` or ``power`` with ``exponent`` n); depths in mm."""

    initial_length_mm: float
    final_length_mm: float
    life_s: float
    initial_depth_mm: float
    final_depth_mm: float
    law: str = "exponential"
    exponent: float | None = None

    def __post_init__(self):
        if self.law not in GROWTH_LAWS:
            raise FrbdError(f"spall growth law must be one of {', '.join(GROWTH_LAWS)}, got {self.law!r}")
        for name in ("initial_length_mm", "final_length_mm", "initial_depth_mm", "final_depth_mm"):
            _positive(name, getattr(self, name), " mm")
        _positive("life_s", self.life_s, " s")
        if not self.final_length_mm > self.initial_length_mm:
            raise FrbdError(
                f"spall growth final_length_mm ({self.final_length_mm:g}) must be greater than "
                f"initial_length_mm ({self.initial_length_mm:g})"
            )
        if self.final_depth_mm < self.initial_depth_mm:
            raise FrbdError(
                f"spall growth final_depth_mm ({self.final_depth_mm:g}) must be at least "
                f"initial_depth_mm ({self.initial_depth_mm:g}): a spall does not heal"
            )
        if self.law == "power":
            if self.exponent is None:
                raise FrbdError("spall growth law power needs exponent (n of dL/dt = C L^n)")
            if not (math.isfinite(self.exponent) and self.exponent > 0 and self.exponent != 1):
                raise FrbdError(
                    f"spall growth exponent must be a finite number > 0 other than 1 (1 is the "
                    f"exponential law), got {self.exponent!r}"
                )
        elif self.exponent is not None:
            raise FrbdError("spall growth exponent is for law power; the exponential law has none")

    @property
    def time_constant_s(self) -> float:
        """tau of the exponential law (s): L grows by e every tau."""
        return self.life_s / math.log(self.final_length_mm / self.initial_length_mm)

    @property
    def rate_constant(self) -> float:
        """C of dL/dt = C L^n (mm^(1-n)/s); 1/tau (1/s) for the exponential law."""
        if self.law == "exponential":
            return 1.0 / self.time_constant_s
        n = self.exponent
        a, b = self.initial_length_mm ** (1 - n), self.final_length_mm ** (1 - n)
        return (b - a) / ((1 - n) * self.life_s)

    def length_mm(self, t_s) -> np.ndarray:
        """Spall length (mm) at machine times ``t_s`` (s, 0 <= t <= life_s)."""
        t = np.asarray(t_s, dtype=float)
        if np.any(t < 0) or np.any(t > self.life_s * (1 + 1e-12)):
            raise FrbdError(f"spall growth is defined from 0 to the end of life {self.life_s:g} s")
        L0, Lf, x = self.initial_length_mm, self.final_length_mm, t / self.life_s
        if self.law == "exponential":
            return L0 * (Lf / L0) ** x
        e = 1.0 - self.exponent
        return (L0**e + (Lf**e - L0**e) * x) ** (1.0 / e)

    def depth_mm(self, t_s) -> np.ndarray:
        """Spall depth (mm) at machine times ``t_s``: linear in the length between its two depths."""
        L = self.length_mm(t_s)
        L0, Lf = self.initial_length_mm, self.final_length_mm
        H0, Hf = self.initial_depth_mm, self.final_depth_mm
        return H0 + (Hf - H0) * (L - L0) / (Lf - L0)
