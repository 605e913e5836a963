"""Speed of the FRBD simulator on one core, per model variant and output rate.

    python benchmarks/bench_simulator.py --json

prints a JSON list with one object per variant and rate: ``races``, ``lubrication``, ``fs_hz``,
``wall_s_per_sim_s`` (median of repeated 2 s simulations of the paper's outer-race case, after
compilation), ``compile_s`` (first call in a fresh numba cache minus a warm call), ``dt_s``,
``oversampling``, and the accuracy at that step: the relative change of RMS and of the
squared-envelope BPFO amplitude when dt is halved (``dt_halving_rms_change``,
``dt_halving_bpfo_change``; the line of the defect's own frequency for the CWRU-like rows), and
``case`` and ``physics``: the rows of the paper's case with the default model (``v1``), then
(issue 13) the paper's case and CWRU-like 6205-2RS cases (0.007 in = 0.1778 mm pits with r 0.07
mm on the outer race, the inner race and a ball; healthy) with the default model and with every
v2 option on (``ModelOptions.v2()``: multirate stepping, unbalance G 6.3, traction cage), and
``v2+ball_mass``: v2 with balls with mass (``ball_mass=True``), with ``fine_substeps`` and
``refined_step_fraction`` of the multirate rows; ``--issue13`` runs only those rows. Targets:
issue 2, FRBD with grease at 12 kHz at most 0.02 s per simulated second; issue 13, with every v2 option on the
paper's case and the CWRU-like cases at most 0.02 s, the default model at most 0.012 s. Quote
ratios from one run; the machine is shared and noisy.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON list (default: a table)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--issue13", action="store_true", help="only the issue 13 rows (v1, v2, v2+ball_mass)")
    ap.add_argument("--duration-s", type=float, default=2.0)
    args = ap.parse_args(argv)
    # a fresh numba cache so that compile_s is a real compilation
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="frbd-bench-numba-")
    from frbd_data import ModelOptions, Operating, Spall, catalogue, simulate
    from frbd_data.physics.simulator import convergence_check, model_for

    b = catalogue("6203-2RS")
    defect = Spall("outer", 0.3, 0.4, 0.15)
    t0 = time.perf_counter()
    simulate(b, Operating(), defect, ModelOptions(), 0.05, 12_000.0, 0)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(b, Operating(), defect, ModelOptions(), 0.05, 12_000.0, 0)
    compile_s = first - (time.perf_counter() - t0)
    rows = []
    for fs in () if args.issue13 else (12_000.0, 48_000.0):
        for races in ("rigid", "flexible"):
            for lub in ("dry", "grease"):
                model = ModelOptions(races, lub)
                walls = []
                for rep in range(args.repeats):
                    t0 = time.perf_counter()
                    r = simulate(b, Operating(), defect, model, args.duration_s, fs, rep)
                    walls.append(time.perf_counter() - t0)
                conv = convergence_check(b, Operating(), defect, model, args.duration_s, fs, 1)
                rows.append(
                    {
                        "case": "paper_outer",
                        "physics": "v1",
                        "bearing": b.name,
                        "races": races,
                        "lubrication": lub,
                        "fs_hz": fs,
                        "wall_s_per_sim_s": round(statistics.median(walls) / args.duration_s, 5),
                        "compile_s": round(compile_s, 2),
                        "dt_s": r.metadata["dt_s"],
                        "oversampling": r.metadata["oversampling"],
                        "dt_halving_rms_change": round(conv["rms_change"], 5),
                        "dt_halving_bpfo_change": round(conv["envelope_line_change"], 5),
                    }
                )
    # issue 13: the paper's case and CWRU-like cases, default model against every v2 option on
    b5 = catalogue("6205-2RS")
    cases = [
        ("paper_outer", b, defect),
        ("cwru_outer_r0.07", b5, Spall("outer", 0.28, 0.1778, 0.07)),
        ("cwru_inner_r0.07", b5, Spall("inner", 0.28, 0.1778, 0.07)),
        ("cwru_ball_r0.07", b5, Spall("ball", 0.28, 0.1778, 0.07)),
        ("cwru_healthy", b5, None),
    ]
    for case, bb, d in cases:
        for physics in ("v1", "v2", "v2+ball_mass"):
            if case == "paper_outer" and physics == "v1" and not args.issue13:
                continue  # the flexible-grease 12 kHz row above
            model = model_for("v2", ball_mass=True) if physics == "v2+ball_mass" else model_for(physics)
            simulate(bb, Operating(), d, model, 0.05, 12_000.0, 0)  # compile the v2 kernel
            walls = []
            for rep in range(args.repeats):
                t0 = time.perf_counter()
                r = simulate(bb, Operating(), d, model, args.duration_s, 12_000.0, rep)
                walls.append(time.perf_counter() - t0)
            conv = convergence_check(bb, Operating(), d, model, args.duration_s, 12_000.0, 1)
            v2 = r.metadata.get("physics_v2", {})
            rows.append(
                {
                    "case": case,
                    "physics": physics,
                    "bearing": bb.name,
                    "races": model.races,
                    "lubrication": model.lubrication,
                    "fs_hz": 12_000.0,
                    "wall_s_per_sim_s": round(statistics.median(walls) / args.duration_s, 5),
                    "compile_s": round(compile_s, 2),
                    "dt_s": r.metadata["dt_s"],
                    "oversampling": r.metadata["oversampling"],
                    "fine_substeps": v2.get("fine_substeps", 1),
                    "refined_step_fraction": round(v2.get("refined_step_fraction", 0.0), 4),
                    "dt_halving_rms_change": round(conv["rms_change"], 5),
                    "dt_halving_bpfo_change": round(conv["envelope_line_change"], 5),
                }
            )
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        print()
    else:
        print(
            f"{'case':17s} {'phys':4s} {'races':9s} {'lubrication':11s} {'fs_hz':>7s} {'s/sim-s':>9s} "
            f"{'x real time':>11s} {'dt_s':>9s} {'dRMS(dt/2)':>10s} {'dBPFO(dt/2)':>11s}"
        )
        for r in rows:
            print(
                f"{r['case']:17s} {r['physics']:4s} "
                f"{r['races']:9s} {r['lubrication']:11s} {r['fs_hz']:7.0f} {r['wall_s_per_sim_s']:9.4f} "
                f"{1 / r['wall_s_per_sim_s']:11.0f} {r['dt_s']:9.2e} {r['dt_halving_rms_change']:10.2%} "
                f"{r['dt_halving_bpfo_change']:11.2%}"
            )
        print(f"compile (first call, fresh cache): {compile_s:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
