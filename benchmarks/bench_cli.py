"""Wall time of the diagnosis commands in fresh processes, as a user sees them.

    python benchmarks/bench_cli.py --json [--cwru ../shared/data/cwru]

prints one JSON object: ``frbd_version_s`` (start-up alone), ``diagnose_one_file_s`` (best of 5
fresh ``frbd diagnose 130.mat`` runs after one warm-up that fills numba's cache: the machine-level
diagnosis of its three sensors, DE and FE at their bearings and BA; target < 2 s),
``diagnose_one_channel_s`` (the same with ``--channel DE``) and ``evaluate_cwru_s``
(``frbd evaluate cwru ROOT --json``, every file as a machine), with ``n_recordings``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

DEFAULT_CWRU = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cwru"


def _frbd() -> list[str]:
    exe = shutil.which("frbd")
    return [exe] if exe else [sys.executable, "-c", "from frbd_data.cli import main; main()"]


def _best(cmd: list[str], repeats: int) -> tuple[float, str]:
    walls, out = [], ""
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True)
        walls.append(time.perf_counter() - t0)
        if res.returncode != 0:
            raise SystemExit(f"{' '.join(map(str, cmd))} failed: {res.stderr.strip()}")
        out = res.stdout
    return min(walls), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cwru", type=Path, default=DEFAULT_CWRU)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    if not (args.cwru / "130.mat").is_file():
        raise SystemExit(f"no CWRU data under {args.cwru}")
    base = _frbd()
    one = [*base, "diagnose", str(args.cwru / "130.mat")]
    subprocess.run(one, capture_output=True)  # warm the numba and file caches
    t_version, _ = _best([*base, "--version"], args.repeats)
    t_diag, _ = _best(one, args.repeats)
    t_chan, _ = _best([*one, "--channel", "DE"], args.repeats)
    t_eval, out = _best([*base, "evaluate", "cwru", str(args.cwru), "--json"], 1)
    result = {
        "frbd_version_s": round(t_version, 3),
        "diagnose_one_file_s": round(t_diag, 3),
        "diagnose_one_channel_s": round(t_chan, 3),
        "evaluate_cwru_s": round(t_eval, 2),
        "n_recordings": len(json.loads(out)["per_recording"]),
    }
    print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
