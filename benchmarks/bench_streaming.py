"""Peak memory and speed of ``frbd simulate`` writing long signals (issue 14, streaming).

    python benchmarks/bench_streaming.py [--quick]

prints a JSON list with one object per case: ``fs_hz``, ``duration_s``, ``out`` (the file type),
``peak_rss_mb`` (the largest resident set of the ``frbd simulate`` process, a fresh child per
case, from its own ``getrusage``), ``wall_s``, ``wall_s_per_sim_s`` (the wall time per simulated
second, the process's start included; a warm numba cache is made first), ``file_mb`` and
``target_mb`` (300). Cases: the default outer-race case of ``frbd simulate`` (the paper's 6203)
for 1 hour at 12 kHz and 10 minutes at 48 kHz to .npy, and 60 s at 12 kHz to .npy and to .csv;
``--quick`` runs 60 s and 120 s at 12 kHz only (the memory must be the same: it does not grow
with the duration). A last row ``case: "speed"`` compares in one process the whole simulation
(``simulate``) with the chunked one (``simulate_stream``, its chunks consumed) of the same 20 s at
12 kHz: the medians of 5 alternating runs, ``whole_s``, ``stream_s`` and ``stream_over_whole``
(target: within 5 %). Quote ratios from one run; the machine is shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_MB = 300.0


_CHILD = (
    "import atexit, resource, sys\n"
    "atexit.register(lambda: sys.stderr.write("
    "f'\\nFRBD_MAXRSS_KB {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}\\n'))\n"
    "from frbd_data.cli import main\n"
    "sys.exit(main())\n"
)


def _run(args: list[str], env: dict) -> tuple[float, float]:
    """Wall time and peak RSS (MB) of one ``frbd simulate`` in a fresh child process (the child's
    own ``getrusage(RUSAGE_SELF).ru_maxrss``, printed at its exit)."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, "simulate", *args], env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"frbd simulate {' '.join(args)} failed: {proc.stderr.strip().splitlines()[-1]}")
    kb = [line.split()[1] for line in proc.stderr.splitlines() if line.startswith("FRBD_MAXRSS_KB")]
    return wall, float(kb[-1]) / 1024.0


def _speed_row(duration_s: float = 20.0, repeats: int = 5) -> dict:
    """Whole against chunked simulation of the same signal in this process (after a warm-up)."""
    import statistics

    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import simulate, simulate_stream

    d = Spall("outer", 0.3, 0.4, 0.15)
    simulate("6203-2RS", None, d, None, 0.1)
    whole, stream = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate("6203-2RS", None, d, None, duration_s)
        whole.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _chunk in simulate_stream("6203-2RS", None, d, None, duration_s):
            pass
        stream.append(time.perf_counter() - t0)
    w, s = statistics.median(whole), statistics.median(stream)
    return {"case": "speed", "duration_s": duration_s, "whole_s": round(w, 3), "stream_s": round(s, 3),
            "stream_over_whole": round(s / w, 3)}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 s and 120 s at 12 kHz only")
    args = ap.parse_args(argv)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    cases = [(12_000.0, 60.0, ".npy"), (12_000.0, 120.0, ".npy")]
    if not args.quick:
        cases = [
            (12_000.0, 60.0, ".npy"),
            (12_000.0, 60.0, ".csv"),
            (12_000.0, 3600.0, ".npy"),
            (48_000.0, 600.0, ".npy"),
        ]
    rows = []
    with tempfile.TemporaryDirectory(prefix="frbd-bench-stream-") as tmp:
        _run(["--duration-s", "0.1", "--out", str(Path(tmp) / "warm.npy")], env)  # compile, warm cache
        for fs, dur, suffix in cases:
            out = Path(tmp) / f"s-{int(fs)}-{int(dur)}{suffix}"
            wall, peak = _run(["--duration-s", str(dur), "--fs-hz", str(fs), "--out", str(out)], env)
            rows.append(
                {
                    "fs_hz": fs,
                    "duration_s": dur,
                    "out": suffix,
                    "peak_rss_mb": round(peak, 1),
                    "wall_s": round(wall, 2),
                    "wall_s_per_sim_s": round(wall / dur, 5),
                    "file_mb": round(out.stat().st_size / 1e6, 1),
                    "target_mb": TARGET_MB,
                }
            )
            out.unlink()
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    rows.append(_speed_row())
    print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
