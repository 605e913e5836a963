"""Simulated datasets on disk, in the layout of the bearing-datasets package, and reading them back.

Layout of a dataset folder ``DIR`` (exactly bearing-datasets' own)::

    DIR/manifest.json          dataset name, schema version, column descriptions, content hash;
                               under "frbd": the config, its SHA-256, versions, git revision,
                               seeds, per-part checksums
    DIR/metadata.parquet       one row per signal: bearing-datasets columns + sim_* columns
    DIR/signals/part-00000.parquet ...   signal_id (string) + signal (list<float32>), zstd,
                               row groups of about 8 MB; rows referenced by signal_file,
                               signal_row_group, signal_row of the metadata

``bearing_datasets.open(DIR.name, root=DIR.parent)`` reads it like any dataset it built.

While a sweep runs, ``DIR/.frbd-sweep/`` holds the plan (config, hash, versions) and one small
record per finished part (its checksum and metadata rows). Every part is written under a
temporary name and renamed, then its record likewise, so after a crash or ``kill -9`` a part is
either complete (its record exists and its checksum matches) or redone. ``metadata.parquet`` and
``manifest.json`` are built from the records at the end (the manifest last: a folder with a
manifest is a complete dataset), and the work folder is removed.

A simulation that raises does not stop the sweep: its part is written without it and its record
lists it (index, block, case, replicate, seed, parameters, one-line error). The dataset is then
built from the others, its manifest lists them under ``frbd.failed_simulations`` (and
``n_signals`` counts the signals written), and the work folder is kept: rerunning the same sweep
redoes only the parts with a failed (or missing) simulation, so the simulations that succeeded
keep their bytes. A dataset whose manifest lists no failure is complete (the work folder is gone).

Signals are stored as float32 (the simulator computes float64): 7 significant digits, far below
the model's and the sensor noise's accuracy, half the disk.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from frbd_data.errors import FrbdError, UnknownNameError

__all__ = [
    "DatasetWriter",
    "SimulationFailedError",
    "SimDataset",
    "VerifyReport",
    "open_dataset",
    "provenance_info",
    "verify",
    "write_part",
]

WORK_DIR = ".frbd-sweep"
FORMAT = "frbd-sweep-1"
#: bearing-datasets' metadata layout version this writer follows (bearing_datasets.schema).
BD_SCHEMA_VERSION = 2
SIGNAL_DTYPE = "float32"
COMPRESSION = {"compression": "zstd", "compression_level": 7}
CITATION = (
    "Wang et al., flexible-rigid combined bearing dynamics (FRBD) with grease EHL, Machines 2025, 13, "
    "499; simulated with frbd"
)


class SimulationFailedError(FrbdError):
    """A simulation of a sweep raised and the sweep stopped (``fail_fast``), or every simulation
    raised (no dataset). The message names the simulation (index, block, case and its values) and
    the reason; ``frbd sweep`` exits 1 on it, not 2 (bad usage)."""


def part_file(part: int) -> str:
    """File name of part ``part`` inside ``signals/``."""
    return f"part-{part:05d}.parquet"


def _record_file(out: Path, part: int) -> Path:
    return out / WORK_DIR / "parts" / f"part-{part:05d}.json"


def _tmp(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp-{socket.gethostname()}-{os.getpid()}")


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = _tmp(path)
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _sha256_file(path: Path) -> str:
    from frbd_data.recordings.loaders import file_sha256

    return file_sha256(path)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _dumps(obj) -> bytes:
    return json.dumps(obj, indent=1, default=_json_default, allow_nan=False).encode()


def git_revision() -> str | None:
    """Git commit of the frbd source tree (``+dirty`` with local changes), None outside git."""
    here = Path(__file__).resolve().parents[1]  # the frbd_data package
    try:
        rev = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no", "--", "."],
            capture_output=True,
            text=True,
            timeout=5,
        )
        return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


#: frbd modules and data whose source shapes the stored bytes (see code_sha256).
_CODE = (
    "bearings.py",
    "physics/_kernels.py",
    "physics/_kernels_v2.py",
    "physics/contact.py",
    "physics/defects.py",
    "physics/simulator.py",
    "datasets/config.py",
    "datasets/io.py",
    "datasets/store.py",
    "datasets/sweep.py",
)


@lru_cache(maxsize=1)
def code_sha256() -> str:
    """SHA-256 of the frbd source that shapes a dataset's bytes (the simulator, its kernels and
    laws, the bearing catalogue, the sweep and dataset code): an edited checkout with an unchanged
    version number is still told apart."""
    here = Path(__file__).resolve().parents[1]  # the frbd_data package
    files = [here / name for name in _CODE] + sorted((here / "data" / "bearings").glob("*.yaml"))
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(here).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def provenance_info(git: bool = True) -> dict:
    """Versions of the packages that shape the stored bytes (frbd, numpy, scipy, numba, pyarrow),
    the hash of frbd's own source (:func:`code_sha256`), and the git revision of frbd when
    ``git`` and known."""
    import pyarrow

    from frbd_data.datasets.io import provenance

    out = {**provenance(), "pyarrow": pyarrow.__version__, "frbd_code_sha256": code_sha256()}
    if git:
        out["git_revision"] = git_revision()
    return out


# ---- writing ----------------------------------------------------------------------------
def _part_table(rows: list[dict], signals: Sequence[np.ndarray]):
    import pyarrow as pa

    lengths = np.array([len(s) for s in signals], dtype=np.int64)
    if lengths.sum() >= 2**31:
        raise FrbdError("a part holds more than 2^31 samples: lower part_size")
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32)
    values = (
        np.concatenate([np.asarray(s, dtype=np.float32) for s in signals]) if signals else np.zeros(0, "f4")
    )
    return pa.table(
        {
            "signal_id": pa.array([r["signal_id"] for r in rows], pa.string()),
            "signal": pa.ListArray.from_arrays(pa.array(offsets), pa.array(values, pa.float32())),
        }
    )


def _signal_digest(x: np.ndarray) -> str:
    """bearing-datasets' digest of one signal: sha256 of dtype name + little-endian bytes."""
    x = np.ascontiguousarray(x, dtype="<f4")
    return hashlib.sha256(SIGNAL_DTYPE.encode() + x.tobytes()).hexdigest()


def write_part(
    out: Path,
    part: int,
    rows: list[dict],
    signals: Sequence[np.ndarray],
    rows_per_row_group: int,
    config_sha256: str,
    failed: Sequence[Mapping] = (),
) -> dict:
    """Write ``signals/part-NNNNN.parquet`` and its record (run by the worker that simulated it).

    ``rows`` are the metadata rows of the signals (without the location columns, which are added
    here); ``failed`` the simulations of the part that raised (see :mod:`frbd_data.datasets.sweep`),
    kept in the record. A part without any row has no file (``file`` None). Returns the summary
    (file, sha256, bytes, n_rows, n_failed); no samples.
    """
    import pyarrow.parquet as pq

    out = Path(out)
    plan_path = out / WORK_DIR / "plan.json"
    try:
        plan = json.loads(plan_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise FrbdError(
            f"{out}: no sweep plan in {WORK_DIR}/ (removed? the workers of a Dask cluster must see "
            "the output folder)"
        ) from None
    if plan.get("config_sha256") != config_sha256:
        raise FrbdError(f"{out}: the folder now holds another sweep; part {part} not written")
    name = part_file(part)
    path = out / "signals" / name
    if not rows:  # every simulation of the part failed: no file
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        name, sha, size = None, None, 0
    else:
        tmp = _tmp(path)
        table = _part_table(rows, signals)
        try:
            pq.write_table(
                table,
                tmp,
                row_group_size=rows_per_row_group,
                use_dictionary=False,
                column_encoding={"signal.list.element": "BYTE_STREAM_SPLIT"},
                **COMPRESSION,
            )
            sha = _sha256_file(tmp)
            size = tmp.stat().st_size
            os.replace(tmp, path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
    located = []
    for r, row in enumerate(rows):
        new = {}
        for k, v in row.items():
            new[k] = v
            if k == "sensor_at_fault":
                new["signal_file"] = name
                new["signal_row_group"] = r // rows_per_row_group
                new["signal_row"] = r % rows_per_row_group
        located.append(new)
    summary = {
        "part": part,
        "file": name,
        "sha256": sha,
        "bytes": size,
        "n_rows": len(rows),
        "row_groups": math.ceil(len(rows) / rows_per_row_group),
        "n_failed": len(failed),
    }
    record = {
        **summary,
        "digests": [_signal_digest(s) for s in signals],
        "rows": located,
        "failed": [dict(f) for f in failed],
    }
    _write_atomic(_record_file(out, part), _dumps(record))
    return summary


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _is_ours(manifest: dict | None) -> bool:
    return isinstance(manifest, dict) and isinstance(manifest.get("frbd"), dict)


class DatasetWriter:
    """The dataset folder of a running sweep: checks, lock, resume state and the final build.

    ``status`` after entering: ``"new"``, ``"resume"`` (some parts done, in ``done``; also a
    dataset of the same config whose manifest lists failed simulations: their parts are redone) or
    ``"complete"`` (the same config was fully written before: nothing to do). After
    :meth:`finalize`, ``failed`` lists the simulations that raised and ``n_signals`` counts the
    signals written.
    """

    def __init__(self, out: Path, spec, sims, *, overwrite: bool = False) -> None:
        self.out = Path(out)
        self.spec = spec
        self.sims = sims
        self.overwrite = overwrite
        self.n_parts = math.ceil(len(sims) / spec.part_size)
        self.n_signals = len(sims) * spec.signals_per_simulation
        self.status = "new"
        self.done: set[int] = set()
        self.failed: list[dict] = []
        self._lock_fh = None
        self.versions = provenance_info(git=False)

    # -- state
    def _plan(self) -> dict:
        spec = self.spec
        return {
            "format": FORMAT,
            "dataset": spec.name,
            "config_sha256": spec.config_sha256,
            "config": dict(spec.config),
            "bearing": spec.bearing.to_dict(),
            "versions": self.versions,
            "n_simulations": len(self.sims),
            "n_signals": self.n_signals,
            "n_parts": self.n_parts,
            "part_size": spec.part_size,
            "rows_per_row_group": spec.rows_per_row_group,
            "started_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }

    def _clear(self) -> None:
        for name in ("manifest.json", "metadata.parquet"):
            with contextlib.suppress(FileNotFoundError):
                (self.out / name).unlink()
        for name in ("signals", WORK_DIR):
            shutil.rmtree(self.out / name, ignore_errors=True)

    def _classify(self) -> str:
        out, sha = self.out, self.spec.config_sha256
        if out.exists() and not out.is_dir():
            raise FrbdError(f"{out} exists and is not a folder")
        manifest = _read_json(out / "manifest.json") if (out / "manifest.json").exists() else None
        plan = _read_json(out / WORK_DIR / "plan.json")
        if manifest is not None or (out / "manifest.json").exists():
            if not _is_ours(manifest):
                raise FrbdError(f"{out} holds a dataset not written by frbd sweep; choose another folder")
            theirs = manifest["frbd"].get("config_sha256")
            if theirs == sha and not self.overwrite:
                n_failed = len(manifest["frbd"].get("failed_simulations") or [])
                if not n_failed:
                    return "complete"
                # retry the failed simulations from the kept work folder, if it can give the same bytes
                if plan is None or plan.get("config_sha256") != sha:
                    raise FrbdError(
                        f"{out} lists {n_failed} failed simulation(s) but its work folder {WORK_DIR}/ is "
                        "gone: pass --overwrite to simulate everything again"
                    )
                if plan.get("versions") != self.versions:
                    raise FrbdError(
                        f"{out}: its parts were written with {plan.get('versions')}, this is "
                        f"{self.versions}; retrying its {n_failed} failed simulation(s) would not be "
                        "bit-identical: pass --overwrite to start again"
                    )
                for name in ("manifest.json", "metadata.parquet"):  # an unfinished sweep again
                    with contextlib.suppress(FileNotFoundError):
                        (out / name).unlink()
                return "resume"
            if not self.overwrite:
                raise FrbdError(
                    f"{out} holds the dataset of another config (sha256 {str(theirs)[:12]}, this one "
                    f"{sha[:12]}); pass --overwrite to replace it"
                )
            return "clear"
        if plan is not None:
            if plan.get("config_sha256") != sha:
                if not self.overwrite:
                    raise FrbdError(
                        f"{out} holds an unfinished sweep of another config (sha256 "
                        f"{str(plan.get('config_sha256'))[:12]}, this one {sha[:12]}); pass --overwrite "
                        "to replace it"
                    )
                return "clear"
            if plan.get("versions") != self.versions:
                if not self.overwrite:
                    raise FrbdError(
                        f"{out}: its parts were written with {plan.get('versions')}, this is "
                        f"{self.versions}; the resumed dataset would not be bit-identical: pass "
                        "--overwrite to start again"
                    )
                return "clear"
            return "resume"
        if out.exists() and any(out.iterdir()):
            if (out / WORK_DIR).exists() or (out / "signals").exists():
                if not self.overwrite:
                    raise FrbdError(f"{out} holds an unreadable sweep; pass --overwrite to start again")
                return "clear"
            raise FrbdError(f"{out} is not empty and not an frbd dataset; choose a new or empty folder")
        return "new"

    def _lock(self) -> None:
        path = self.out / WORK_DIR / "lock"
        self._lock_fh = open(path, "a+")  # noqa: SIM115 - held until __exit__
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            return
        try:
            fcntl.flock(self._lock_fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_fh.close()
            self._lock_fh = None
            raise FrbdError(f"another frbd sweep is writing into {self.out}") from None

    def __enter__(self) -> DatasetWriter:
        state = self._classify()
        if state == "complete":
            self.status = "complete"
            shutil.rmtree(self.out / WORK_DIR, ignore_errors=True)  # left by a kill after the manifest
            return self
        if state == "clear":
            self._clear()
        (self.out / WORK_DIR / "parts").mkdir(parents=True, exist_ok=True)
        (self.out / "signals").mkdir(exist_ok=True)
        self._lock()
        if state == "resume":
            self.status = "resume"
        else:
            _write_atomic(self.out / WORK_DIR / "plan.json", _dumps(self._plan()))
        for folder in (self.out / "signals", self.out / WORK_DIR / "parts"):
            for tmp in folder.glob(".*.tmp-*"):
                tmp.unlink(missing_ok=True)
        self.done = {p for p in range(self.n_parts) if self._part_done(p)}
        if self.status == "resume" and not self.done:
            self.status = "new"
        return self

    def _part_written(self, part: int, rec: dict | None = None) -> bool:
        """The part's record exists and its file (if it has rows) matches the record's checksum."""
        rec = _read_json(_record_file(self.out, part)) if rec is None else rec
        if rec is None:
            return False
        if rec.get("file") is None:
            return rec.get("n_rows") == 0 and bool(rec.get("failed"))
        path = self.out / "signals" / part_file(part)
        if not path.is_file() or rec.get("bytes") != path.stat().st_size:
            return False
        return _sha256_file(path) == rec.get("sha256")

    def _part_done(self, part: int) -> bool:
        """Written and without a failed simulation (a part with one is redone on a rerun)."""
        rec = _read_json(_record_file(self.out, part))
        return rec is not None and not rec.get("failed") and self._part_written(part, rec)

    def __exit__(self, *exc) -> None:
        if self._lock_fh is not None:
            self._lock_fh.close()
            self._lock_fh = None

    def bytes(self) -> int:
        """Bytes of the dataset on disk (manifest, metadata and parts)."""
        return sum(f.stat().st_size for f in self.out.rglob("*") if f.is_file() and WORK_DIR not in f.parts)

    # -- the final build
    def finalize(self, notes: Mapping[str, str]) -> None:
        """Build metadata.parquet and manifest.json from the part records; remove the work folder
        unless a simulation failed (then it is kept, for a rerun to retry them).

        Raises
        ------
        FrbdError
            A part is missing or damaged, or every simulation failed (no dataset is written; the
            work folder is kept).
        """
        import pandas as pd
        import pyarrow as pa
        import pyarrow.parquet as pq

        records = []
        for p in range(self.n_parts):
            rec = _read_json(_record_file(self.out, p))
            if rec is None or not self._part_written(p, rec):
                raise FrbdError(
                    f"{self.out}: part {p} is missing or damaged (with a Dask cluster, the workers must "
                    "write into the same shared folder); rerun the sweep to redo it"
                )
            records.append(rec)
        self.failed = sorted(
            (f for rec in records for f in rec.get("failed", [])), key=lambda f: f["sim_index"]
        )
        expected = self.n_signals - len(self.failed) * self.spec.signals_per_simulation
        if expected == 0:
            first = self.failed[0]
            raise SimulationFailedError(
                f"every one of the {len(self.sims)} simulations failed; first: {first['where']}: "
                f"{first['error']}"
            )
        rows = [r for rec in records for r in rec["rows"]]
        digests = [d for rec in records for d in rec["digests"]]
        meta = pd.DataFrame(rows)
        meta = meta.sort_values(["sim_index", "sim_segment"], kind="stable").reset_index(drop=True)
        if len(meta) != expected or meta["signal_id"].duplicated().any():
            raise FrbdError(f"{self.out}: {len(meta)} rows for {expected} signals; rerun with --overwrite")
        self.n_signals = expected
        notes = {k: v for k, v in notes.items() if k in meta.columns}
        columns = _validate(meta, notes)
        meta_path = self.out / "metadata.parquet"
        tmp = _tmp(meta_path)
        try:
            pq.write_table(pa.Table.from_pandas(meta, preserve_index=False), tmp, compression="zstd")
            os.replace(tmp, meta_path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        h = hashlib.sha256()
        for sid, dig in sorted(zip(meta["signal_id"], _sorted_digests(rows, digests, meta), strict=True)):
            h.update(f"{sid}:{dig}\n".encode())
        spec = self.spec
        manifest = {
            "dataset": spec.name,
            "title": spec.description.strip() or f"frbd simulation sweep {spec.name}",
            "license": "generated data: no licence restrictions from frbd (MIT); cite the model",
            "citation": CITATION,
            "schema_version": BD_SCHEMA_VERSION,
            "built_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "content_hash": h.hexdigest(),
            "n_recordings": int(meta["recording_id"].nunique()),
            "n_signals": len(meta),
            "columns": columns,
            "frbd": {
                "format": FORMAT,
                "generator": "frbd sweep",
                "simulated": True,
                "config": dict(spec.config),
                "config_sha256": spec.config_sha256,
                "bearing": {
                    k: (None if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in spec.bearing.to_dict().items()
                },
                "provenance": provenance_info(git=True),
                "signal_dtype": SIGNAL_DTYPE,
                "signal_unit": "g" if spec.base.sensor.unit == "g" else "m/s^2",
                "signal_encoding": "list<float32>, BYTE_STREAM_SPLIT, zstd level 7",
                "rows_per_row_group": spec.rows_per_row_group,
                "part_size": spec.part_size,
                "n_simulations": len(self.sims),
                "n_failed_simulations": len(self.failed),
                "failed_simulations": self.failed,
                "seeds": {
                    "scheme": "SeedSequence(int(seeds_sha256, 16), spawn_key=(0, sim_index))"
                    ".generate_state(1, uint64) >> 1; block samples: spawn_key=(1, block); seeds_sha256: "
                    "config_sha256 without the background section",
                    "seeds_sha256": spec.seeds_sha256,
                    "by_sim_index": [s.seed for s in self.sims],
                },
                "column_notes": notes,
                "metadata_sha256": _sha256_file(meta_path),
                "parts": [
                    {k: rec[k] for k in ("file", "sha256", "bytes", "n_rows", "row_groups")}
                    for rec in records
                    if rec.get("file") is not None
                ],
            },
        }
        _write_atomic(self.out / "manifest.json", _dumps(manifest))
        if not self.failed:
            shutil.rmtree(self.out / WORK_DIR, ignore_errors=True)


def _sorted_digests(rows, digests, meta) -> list[str]:
    by_id = {r["signal_id"]: d for r, d in zip(rows, digests, strict=True)}
    return [by_id[s] for s in meta["signal_id"]]


def _validate(meta, notes: Mapping[str, str]) -> dict[str, str]:
    """Check the metadata with bearing-datasets when installed; return the column descriptions."""
    try:
        from bearing_datasets.schema import describe, validate
    except ImportError:  # frbd runs without bearing-datasets: describe the frbd columns only
        return {
            c: notes.get(c, "bearing-datasets standard column (bearing_datasets.schema)")
            for c in meta.columns
        }
    try:
        validate(meta, dict(notes))
    except ValueError as exc:
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        raise FrbdError("; ".join(lines)) from None
    return describe(meta, dict(notes))


# ---- reading ----------------------------------------------------------------------------
@lru_cache(maxsize=8)
def _row_group(file: str, group: int, pid: int, mtime_ns: int) -> tuple[np.ndarray, np.ndarray]:
    # pid in the key: each DataLoader worker process reads with its own file handles
    import pyarrow.parquet as pq

    col = pq.ParquetFile(file).read_row_group(group, columns=["signal"]).column(0).combine_chunks()
    return col.offsets.to_numpy(), col.values.to_numpy(zero_copy_only=False)


def _filters(filters, names: Sequence[str]):
    """pyarrow DNF filters from a mapping ``{column: value or list}`` or pass a list through."""
    if filters is None:
        return None
    import pyarrow.compute as pc

    if isinstance(filters, pc.Expression):
        return filters
    if isinstance(filters, Mapping):
        out = []
        for col, v in filters.items():
            if isinstance(v, (list, tuple, set, frozenset)):
                out.append((col, "in", list(v)))
            else:
                out.append((col, "==", v))
        filters = out
    cols = set()
    for f in filters:
        for term in f if f and isinstance(f[0], (list, tuple)) else [f]:
            cols.add(term[0])
    for c in sorted(cols):
        if c not in names:
            raise UnknownNameError("metadata column", c, list(names))
    return filters


class SimDataset:
    """A dataset folder: ``metadata`` (pandas, the rows selected when opening) and lazy signals.

    Signals are read one row group (about 8 MB) at a time when asked for, with a small cache;
    nothing is loaded until then.
    """

    def __init__(self, path, filters=None, columns: Sequence[str] | None = None) -> None:
        import pyarrow.parquet as pq

        self.path = Path(path)
        man = self.path / "manifest.json"
        if not man.is_file():
            hint = " (an unfinished sweep: rerun it to complete)" if (self.path / WORK_DIR).exists() else ""
            raise FrbdError(f"{self.path} is not a dataset: no manifest.json{hint}")
        self.manifest = json.loads(man.read_text(encoding="utf-8"))
        file = self.path / "metadata.parquet"
        names = pq.read_schema(file).names
        loc = ["signal_id", "signal_file", "signal_row_group", "signal_row"]
        if columns is not None:
            unknown = [c for c in columns if c not in names]
            if unknown:
                raise UnknownNameError("metadata column", unknown[0], names)
            columns = list(dict.fromkeys([*loc, *columns]))
        table = pq.read_table(file, columns=columns, filters=_filters(filters, names))
        self.metadata = table.to_pandas()
        self._loc = self.metadata[loc].set_index("signal_id")

    @property
    def name(self) -> str:
        return self.manifest["dataset"]

    @property
    def config(self) -> dict:
        """The sweep config the dataset was made from (canonical form)."""
        return self.manifest.get("frbd", {}).get("config", {})

    def __repr__(self) -> str:
        return f"<SimDataset {self.name}: {len(self.metadata)} of {self.manifest['n_signals']} signals>"

    def __len__(self) -> int:
        return len(self.metadata)

    def _where(self, key) -> tuple[str, int, int]:
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            if not -len(self) <= key < len(self):
                raise IndexError(f"row {key} out of range ({len(self)} rows)")
            row = self.metadata.iloc[int(key)]
            return row["signal_file"], int(row["signal_row_group"]), int(row["signal_row"])
        if key not in self._loc.index:
            raise UnknownNameError("signal", str(key), list(self._loc.index[:5]) + ["..."])
        f, g, r = self._loc.loc[key, ["signal_file", "signal_row_group", "signal_row"]]
        return f, int(g), int(r)

    def signal(self, key, dtype=None) -> np.ndarray:
        """Samples of one signal (by ``signal_id`` or row position in ``metadata``): a read-only
        float32 array in its row's ``unit`` (the ``acc`` channel's: ``manifest['frbd']['signal_unit']``;
        ``tacho``: V, ``speed``: rpm), or a copy in ``dtype``."""
        file, group, row = self._where(key)
        path = self.path / "signals" / file
        offsets, values = _row_group(str(path), group, os.getpid(), path.stat().st_mtime_ns)
        x = values[offsets[row] : offsets[row + 1]]
        return x if dtype is None else np.asarray(x, dtype=dtype)

    def iter_signals(self, keys: Iterable | None = None) -> Iterator[tuple[str, np.ndarray]]:
        """``(signal_id, samples)`` one at a time, in storage order when ``keys`` is None."""
        ids = self.metadata["signal_id"] if keys is None else list(keys)
        for sid in ids:
            yield (
                (sid if isinstance(sid, str) else self.metadata["signal_id"].iloc[int(sid)]),
                self.signal(sid),
            )

    def signals(self, keys: Iterable | None = None, dtype=np.float32) -> np.ndarray:
        """Signals stacked as an array of shape (n_signals, n_samples) (equal lengths only)."""
        xs = [x for _, x in self.iter_signals(keys)]
        if len({len(x) for x in xs}) > 1:
            raise FrbdError("signals of different lengths cannot be stacked: use iter_signals()")
        return np.stack(xs).astype(dtype, copy=False) if xs else np.zeros((0, 0), dtype)

    def to_recording(self, key):
        """One signal as a :class:`frbd_data.recordings.Recording` (for features and diagnosis)."""
        from frbd_data.bearings import catalogue
        from frbd_data.recordings.recording import Recording

        file, group, row = self._where(key)
        sel = self.metadata[
            (self.metadata["signal_file"] == file)
            & (self.metadata["signal_row_group"] == group)
            & (self.metadata["signal_row"] == row)
        ].iloc[0]
        bearing_dict = self.manifest.get("frbd", {}).get("bearing")
        if bearing_dict:
            from frbd_data.bearings import Bearing

            b = Bearing(**{k: (math.nan if v is None else v) for k, v in bearing_dict.items()})
        else:
            b = catalogue(sel["bearing_model"])
        get = sel.get
        angle = float(get("sim_defect_angle_deg", 0.0))
        outer = get("sim_defect_location") == "outer"
        hour = (6 - angle / 30.0) % 12
        pos = (f"{int(round(hour)) or 12}:00" if abs(hour - round(hour)) < 1e-6 else "") if outer else ""
        return Recording(
            signal=self.signal(key, dtype=np.float64),
            fs_hz=float(sel["fs"]),
            speed_rpm=float(sel["speed_rpm"]),
            bearing=b,
            fault_type=str(sel["fault_type"]),
            fault_size_mm=float(get("fault_size_mm", 0.0)),
            fault_location=str(sel["fault_location"]),
            or_position=pos if pos in ("3:00", "6:00", "12:00") else "",
            channel=str(sel["channel"]),
            sensor_location=str(sel["sensor_location"]),
            unit=str(get("unit", "m/s^2")),
            dataset=self.name,
            recording_id=str(sel["recording_id"]),
            bearing_id=str(get("bearing_id", sel["recording_id"])),
            label=str(sel["fault_type"]),
        )

    def to_torch(self, label: str | None = "fault_type", classes: Sequence | None = None, transform=None):
        """A ``torch.utils.data.Dataset`` of ``(signal (1, n_samples) float32 tensor, label)``.

        ``label``: metadata column of the targets (None: no target); string labels become class
        indices into ``classes`` (default: their sorted unique values). Imports torch here.
        """
        from frbd_data.datasets import store as _self

        return _self.TorchSignals(self, label=label, classes=classes, transform=transform)


def open_dataset(path, *, filters=None, columns: Sequence[str] | None = None) -> SimDataset:
    """Open a dataset folder written by ``frbd sweep`` (or any bearing-datasets build).

    Parameters
    ----------
    path : the dataset folder
    filters : rows to read, pushed down to the Parquet reader: ``{"fault_type": "inner",
        "speed_rpm": [1730.0, 1797.0]}`` (== or in), or pyarrow DNF filters
        ``[("speed_rpm", ">", 1750), ("sim_variant", "==", "rigid_dry")]``
    columns : metadata columns to read (the signal location columns are always read)

    Returns
    -------
    SimDataset
        ``.metadata`` (pandas DataFrame), ``.signal(id)``, ``.signals()``, ``.to_torch()``.
    """
    return SimDataset(path, filters=filters, columns=columns)


def _make_torch_class():
    import pandas as pd
    import torch
    from torch.utils.data import Dataset

    class TorchSignals(Dataset):
        """Signals of a :class:`SimDataset` for torch: ``(x, y)`` with x of shape (1, n_samples)."""

        def __init__(self, ds: SimDataset, label="fault_type", classes=None, transform=None):
            self.ds, self.label, self.transform = ds, label, transform
            self.ids = ds.metadata["signal_id"].tolist()
            self.classes = None
            self.targets = None
            if label is not None:
                if label not in ds.metadata.columns:
                    raise UnknownNameError("metadata column", label, list(ds.metadata.columns))
                col = ds.metadata[label]
                if not pd.api.types.is_numeric_dtype(col) or pd.api.types.is_bool_dtype(col):
                    self.classes = list(classes) if classes is not None else sorted(col.astype(str).unique())
                    index = {c: i for i, c in enumerate(self.classes)}
                    unknown = sorted(set(col.astype(str)) - set(index))
                    if unknown:
                        raise FrbdError(f"labels {unknown} are not in classes {self.classes}")
                    self.targets = torch.tensor([index[v] for v in col.astype(str)], dtype=torch.int64)
                else:
                    self.targets = torch.tensor(col.to_numpy(), dtype=torch.float32)

        def __len__(self) -> int:
            return len(self.ids)

        def __getitem__(self, i):
            x = torch.from_numpy(np.array(self.ds.signal(self.ids[i]), dtype=np.float32))[None, :]
            if self.transform is not None:
                x = self.transform(x)
            return x if self.targets is None else (x, self.targets[i])

    TorchSignals.__module__ = __name__
    TorchSignals.__qualname__ = "TorchSignals"
    return TorchSignals


def __getattr__(name: str) -> Any:
    if name == "TorchSignals":  # created on first use: importing frbd_data never imports torch
        cls = _make_torch_class()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---- verification -----------------------------------------------------------------------
@dataclass(frozen=True)
class VerifyReport:
    """Result of :func:`verify`: ``ok`` when ``problems`` is empty."""

    path: Path
    n_parts: int
    n_signals: int
    bytes: int
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


def verify(path) -> VerifyReport:
    """Check every part (and the metadata) of a dataset against the checksums of its manifest.

    Also checks that no part is missing or unlisted and that every metadata row points into a
    part that has it. Raises :class:`FrbdError` only when ``path`` is not an frbd dataset.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    man = _read_json(path / "manifest.json")
    if man is None:
        raise FrbdError(f"{path} is not a dataset: no readable manifest.json")
    if not _is_ours(man):
        raise FrbdError(f"{path}: the manifest has no frbd checksums (not written by frbd sweep)")
    info = man["frbd"]
    problems: list[str] = []
    total = 0
    listed = {p["file"]: p for p in info.get("parts", [])}
    for file, p in listed.items():
        f = path / "signals" / file
        if not f.is_file():
            problems.append(f"{file}: missing")
            continue
        total += f.stat().st_size
        if f.stat().st_size != p["bytes"]:
            problems.append(f"{file}: {f.stat().st_size} bytes, the manifest says {p['bytes']}")
        elif _sha256_file(f) != p["sha256"]:
            problems.append(f"{file}: checksum mismatch (corrupted or changed)")
    for f in sorted((path / "signals").glob("part-*.parquet")):
        if f.name not in listed:
            problems.append(f"{f.name}: not listed in the manifest")
    meta_file = path / "metadata.parquet"
    n_signals = 0
    if not meta_file.is_file():
        problems.append("metadata.parquet: missing")
    elif _sha256_file(meta_file) != info.get("metadata_sha256"):
        problems.append("metadata.parquet: checksum mismatch (corrupted or changed)")
    else:
        meta = pq.read_table(meta_file, columns=["signal_file", "signal_row_group", "signal_row"]).to_pandas()
        n_signals = len(meta)
        if n_signals != man.get("n_signals"):
            problems.append(f"metadata.parquet: {n_signals} rows, the manifest says {man.get('n_signals')}")
        for file, rows in meta.groupby("signal_file"):
            if file not in listed:
                problems.append(f"metadata points to {file}, which is not a part")
            elif len(rows) != listed[file]["n_rows"]:
                problems.append(
                    f"metadata has {len(rows)} rows in {file}, the part has {listed[file]['n_rows']}"
                )
    return VerifyReport(path, len(listed), n_signals, total, tuple(problems))
