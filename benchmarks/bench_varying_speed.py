"""The rule-based diagnoser at varying speed: order-tracked vs constant speed, on 30 signals.

    python benchmarks/bench_varying_speed.py [--source auto|sim|synthetic] [--normals 4] [--json]

30 fault signals of 10 s at 12 kHz on the 6205-2RS: outer, inner and ball faults (5 each) under a
run-up from 600 to 1800 rpm in 10 s, and 5 each under a +/-10 % sinusoidal speed fluctuation (mean
1000-1797 rpm, 0.5-2 Hz: one mean and rate per seed). Each is diagnosed twice by the rules
(:func:`classify.evaluation.evaluate.diagnose_recording`): order-tracked from its tachometer
(``order_tracking='auto'``) and at its constant mean speed (``'off'``, today's diagnoser). Prints
one JSON object: the accuracy of each, per profile and fault, and every signal's two verdicts;
``--normals N`` adds N healthy signals per profile (false alarms, reported apart).

``--source sim`` generates the signals with the frbd simulator (``frbd_data.physics.profiles
.SpeedProfile`` and ``Operating(speed_profile=...)``; CWRU-like spalls of 0.5 mm length, 0.3 mm
depth); ``synthetic`` with the phenomenological impact model of :mod:`frbd_data.physics.synthetic`
(impacts at the fault order through a 3 kHz resonance, 1 % slip, noise RMS ``--noise`` times the
impact train's, a shaft line); ``auto`` (default) the simulator when it has speed profiles, else
the synthetic model.
"""

from __future__ import annotations

import argparse
import json
import time

FAULTS = ("outer", "inner", "rolling_element")
#: (mean rpm, fluctuation rate in Hz) of the fluctuating-speed signal of each seed
FLUCTUATIONS = ((1000.0, 0.5), (1200.0, 0.8), (1400.0, 1.0), (1600.0, 1.5), (1797.0, 2.0))
DURATION_S = 10.0
FS_HZ = 12_000.0
BEARING = "6205-2RS"


def _have_simulator_profiles() -> bool:
    try:
        from frbd_data.physics.profiles import SpeedProfile  # noqa: F401
    except ImportError:
        return False
    return True


def _profile(kind: str, seed: int):
    from frbd_data.physics.profiles import SpeedProfile

    mean, rate = FLUCTUATIONS[seed % len(FLUCTUATIONS)]
    if kind == "run-up":
        return SpeedProfile.ramp(600.0, 1800.0, DURATION_S)
    return SpeedProfile.sinusoidal(mean, 0.10, rate, DURATION_S)


def make_recording(fault: str, kind: str, seed: int, source: str, noise: float):
    """One signal: ``fault`` ('outer', 'inner', 'rolling_element', 'normal') under ``kind`` ('run-up'
    or 'fluctuation')."""

    profile = _profile(kind, seed)
    if source == "synthetic":
        from frbd_data.physics.synthetic import varying_speed_recording

        return varying_speed_recording(
            fault, profile, duration_s=DURATION_S, fs_hz=FS_HZ, bearing=BEARING, seed=seed,
            noise_to_impact_rms=noise,
        )  # fmt: skip
    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import Operating, simulate

    where = {"outer": "outer", "inner": "inner", "rolling_element": "ball"}
    defects = (
        None if fault == "normal" else Spall(where[fault], length_mm=0.5, depth_mm=0.3, edge_radius_mm=0.1)
    )
    res = simulate(
        BEARING, Operating(speed_profile=profile), defects, duration_s=DURATION_S, fs_hz=FS_HZ, seed=seed
    )
    return res.to_recording(recording_id=f"sim/{kind}/{fault}/seed{seed}")


def _score(rows: list[dict], key: str) -> dict:
    out = {"correct": sum(r[key] == r["truth"] for r in rows), "n": len(rows)}
    out["accuracy"] = out["correct"] / out["n"] if rows else float("nan")
    return out


def run(source: str = "auto", n_per_cell: int = 5, normals: int = 4, noise: float = 2.0) -> dict:
    from classify.evaluation.evaluate import diagnose_recording

    if source == "auto":
        source = "sim" if _have_simulator_profiles() else "synthetic"
    t0 = time.perf_counter()
    rows = []
    cells = [(k, f) for k in ("run-up", "fluctuation") for f in FAULTS]
    cells += [(k, "normal") for k in ("run-up", "fluctuation")]
    for kind, fault in cells:
        count = n_per_cell if fault != "normal" else normals
        for seed in range(count):
            rec = make_recording(fault, kind, seed, source, noise)
            ot = diagnose_recording(rec)
            const = diagnose_recording(rec, order_tracking="off")
            rows.append(
                {
                    "profile": kind,
                    "truth": fault,
                    "seed": seed,
                    "order_tracked": ot.prediction,
                    "order_tracked_rule": ot.diagnosis.rule,
                    "constant_speed": const.prediction,
                    "constant_speed_rule": const.diagnosis.rule,
                    "speed_source": ot.speed["source"],
                    "speed_range_rpm": [
                        round(ot.speed["min_speed_rpm"], 1),
                        round(ot.speed["max_speed_rpm"], 1),
                    ],
                }
            )
    faults = [r for r in rows if r["truth"] != "normal"]
    healthy = [r for r in rows if r["truth"] == "normal"]
    by_cell = {
        f"{k}/{f}": {m: _score([r for r in faults if r["profile"] == k and r["truth"] == f], m)["correct"]
                     for m in ("order_tracked", "constant_speed")}
        for k, f in cells if f != "normal"
    }  # fmt: skip
    return {
        "source": source,
        "bearing": BEARING,
        "fs_hz": FS_HZ,
        "duration_s": DURATION_S,
        "noise_to_impact_rms": noise if source == "synthetic" else None,
        "n_fault_signals": len(faults),
        "order_tracked": _score(faults, "order_tracked"),
        "constant_speed": _score(faults, "constant_speed"),
        "correct_per_profile_and_fault": by_cell,
        "normals": {
            "n": len(healthy),
            "order_tracked_false_alarms": sum(r["order_tracked"] != "normal" for r in healthy),
            "constant_speed_false_alarms": sum(r["constant_speed"] != "normal" for r in healthy),
        },
        "signals": rows,
        "wall_time_s": round(time.perf_counter() - t0, 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", choices=("auto", "sim", "synthetic"), default="auto")
    ap.add_argument("--per-cell", type=int, default=5, help="signals per profile and fault (default 5)")
    ap.add_argument("--normals", type=int, default=4, help="healthy signals per profile (default 4)")
    ap.add_argument("--noise", type=float, default=2.0, help="synthetic: noise RMS / impact RMS (default 2)")
    ap.add_argument("--json", action="store_true", help="(the output is always JSON; kept for symmetry)")
    a = ap.parse_args()
    if a.source == "sim" and not _have_simulator_profiles():
        raise SystemExit("--source sim: this frbd has no frbd_data.physics.profiles (use --source synthetic)")
    print(json.dumps(run(a.source, a.per_cell, a.normals, a.noise), indent=1))


if __name__ == "__main__":
    main()
