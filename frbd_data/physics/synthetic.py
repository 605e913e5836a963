"""A phenomenological bearing-fault signal at a varying speed (tests and benchmarks of order tracking).

Not the physics simulator (:mod:`frbd_data.physics.simulator`): the textbook model of a localized
fault (McFadden & Smith 1984; Randall & Antoni 2011) with the speed as a function of time. Impacts
fall at fixed **shaft angles** -- every ``1 / order`` revolution for the fault's order (BPFO, BPFI
or 2xBSF of the bearing), with a random jitter of ``slip`` of the spacing (the rolling elements
slip) -- and each excites a structural resonance fixed in Hz (a decaying sinusoid). The inner-race
impacts are modulated by the shaft rotation through the load zone, the ball impacts by the cage
(FTF); the impact strength grows with the speed (proportional to it). A shaft-order line
(unbalance, amplitude proportional to the speed squared) and white noise are added. The result
carries a 5 V tachometer (rising edge at each revolution, a 3-sample rise as a real sensor's
bandwidth gives) and the speed trace.

The speed is a :class:`~frbd_data.physics.profiles.SpeedProfile`, as for the simulator (any object
with its ``speed_rpm_at`` and ``revolutions_at`` can be passed).
"""

from __future__ import annotations

import math

import numpy as np

from frbd_data.errors import FrbdError, positive_number

__all__ = ["FAULT_ORDERS", "varying_speed_recording"]

#: fault_type -> attribute of ``Bearing.fault_orders()`` of the impact order
FAULT_ORDERS = {"outer": "bpfo", "inner": "bpfi", "rolling_element": "two_bsf"}


def varying_speed_recording(
    fault_type: str,
    profile,
    *,
    duration_s: float = 10.0,
    fs_hz: float = 12_000.0,
    bearing="6205-2RS",
    resonance_hz: float = 3000.0,
    damping_ratio: float = 0.05,
    slip: float = 0.01,
    noise_to_impact_rms: float = 1.0,
    shaft_to_impact_rms: float = 1.0,
    seed: int = 0,
):
    """A :class:`~frbd_data.recordings.Recording` of a fault under the speed ``profile``.

    Parameters
    ----------
    fault_type : {'outer', 'inner', 'rolling_element', 'normal'}
    profile
        Any object with ``speed_rpm_at(t)`` and ``revolutions_at(t)`` (t in s).
    noise_to_impact_rms : float
        RMS of the white noise over the RMS of the impact train.
    shaft_to_impact_rms : float
        RMS of the shaft-order line over that of the impact train (at the mean speed).

    Returns
    -------
    Recording
        ``speed_rpm`` the mean speed, ``tachometer`` and ``speed_trace_rpm`` set,
        ``dataset='synthetic'``-like id ``synthetic/<fault>/seed<seed>``.
    """
    from frbd_data.bearings import is_bearing, load_bearing
    from frbd_data.recordings.recording import Recording

    if fault_type not in (*FAULT_ORDERS, "normal"):
        raise FrbdError(
            f"fault_type must be one of {', '.join((*FAULT_ORDERS, 'normal'))}, got {fault_type!r}"
        )
    fs = positive_number("fs_hz", fs_hz, "Hz")
    dur = positive_number("duration_s", duration_s, "s")
    b = bearing if is_bearing(bearing) else load_bearing(bearing)
    orders = b.fault_orders()
    rng = np.random.default_rng(seed)
    n = int(round(dur * fs))
    t = np.arange(n) / fs
    rev = np.asarray(profile.revolutions_at(t), dtype=float)
    rev = rev - rev[0]
    speed = np.asarray(profile.speed_rpm_at(t), dtype=float)
    if (speed <= 0).any():
        raise FrbdError("the speed profile must stay above 0 rpm")
    total = float(rev[-1])
    mean_rpm = 60.0 * total / ((n - 1) / fs)
    x = np.zeros(n)
    if fault_type != "normal":
        order = orders["bpfo" if fault_type == "outer" else "bpfi" if fault_type == "inner" else "bsf"]
        if fault_type == "rolling_element":
            order = 2.0 * order
        n_imp = int(math.floor(total * order))
        spacing = 1.0 / order
        jitter = rng.normal(0.0, slip * spacing, n_imp)
        ang = (np.arange(n_imp) + 0.5) * spacing + jitter  # revolutions
        ang = ang[(ang > 0) & (ang < total)]
        t_imp = np.interp(ang, rev, t)
        v_imp = np.interp(t_imp, t, speed) / mean_rpm
        amp = v_imp.copy()
        if fault_type == "inner":
            amp *= 0.6 + 0.4 * np.cos(2 * np.pi * ang)  # the load zone, once per shaft turn
        elif fault_type == "rolling_element":
            amp *= 0.6 + 0.4 * np.cos(2 * np.pi * orders["ftf"] * ang)  # once per cage turn
        wn = 2 * np.pi * resonance_hz
        wd = wn * math.sqrt(1 - damping_ratio**2)
        length = int(math.ceil(8.0 / (damping_ratio * wn) * fs))  # 8 time constants
        for ti, ai in zip(t_imp, amp, strict=True):
            i0 = int(math.ceil(ti * fs))
            i1 = min(n, i0 + length)
            if i0 >= n:
                continue
            tau = t[i0:i1] - ti
            x[i0:i1] += ai * np.exp(-damping_ratio * wn * tau) * np.sin(wd * tau)
        imp_rms = float(np.sqrt(np.mean(x * x)))
    else:
        imp_rms = 0.05
    shaft = (speed / mean_rpm) ** 2 * np.cos(2 * np.pi * rev)
    shaft *= shaft_to_impact_rms * imp_rms / max(float(np.sqrt(np.mean(shaft * shaft))), 1e-300)
    y = x + shaft + rng.normal(0.0, noise_to_impact_rms * imp_rms, n)
    # 5 V TTL, high for the first 30 % of each revolution, rising over 3 samples
    rise = 3.0 * (speed / 60.0) / fs  # revolutions in 3 samples
    r_sh = rev + 0.5 * rise  # mid level (2.5 V) at each whole revolution
    frac = r_sh - np.floor(r_sh)
    tach = 5.0 * np.clip(np.minimum(frac / rise, (0.3 - frac) / rise + 1.0), 0.0, 1.0)
    rid = f"synthetic/{fault_type}/seed{seed}"
    return Recording(
        signal=y,
        fs_hz=fs,
        speed_rpm=mean_rpm,
        bearing=b,
        fault_type=fault_type,
        fault_size_mm=math.nan if fault_type != "normal" else 0.0,
        channel="synthetic",
        sensor_location="test_bearing",
        unit="g",
        dataset="generic",
        recording_id=rid,
        bearing_id=rid,
        extra={"speed_source": "simulated"},
        tachometer=tach,
        speed_trace_rpm=speed,
    )
