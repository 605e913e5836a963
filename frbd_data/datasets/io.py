"""Writing simulated signals: one signal to .npy, .csv or .parquet.

- ``.npy``: just the 1-D float64 array (in the result's unit).
- ``.csv``: one column named after the quantity and unit, e.g. ``acceleration_m_s2``.
- ``.parquet``: one row in the bearing-datasets column vocabulary (``fault_type``,
  ``fault_size_mm``, ``speed_rpm``, ``fs``, ``bearing_model``, ``bpfo``... in shaft orders) plus the
  simulation's own ``sim_*`` columns and a list<float64> ``signal`` column; the full provenance
  (every model parameter, package and numba versions) is in the file's key-value metadata under
  ``frbd``. ``frbd diagnose FILE.parquet`` reads it back.

Files are written to a temporary name and renamed, and an existing file is never replaced
unless ``overwrite=True``.

:func:`save_stream` writes a :class:`~frbd_data.physics.simulator.SimulationStream` chunk by chunk,
so its memory does not grow with the signal's length: the same bytes as :func:`save_simulation`
for .npy and .csv. A signal with a varying speed (a speed profile or a run-up) carries its
tachometer and speed channels: the CSV columns ``tachometer`` (V) and ``speed_rpm`` after the
acceleration, the Parquet list columns ``tachometer`` and ``speed_trace_rpm`` (a .npy file holds
the acceleration alone). A Parquet signal of more than ``PARQUET_ROW_MAX_SAMPLES`` samples (one
bearing-datasets row must be written whole) is written as a table of samples instead, one row
group per chunk, columns named as the CSV's, the provenance in the same ``frbd`` metadata.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from frbd_data.errors import check_output_path
from frbd_data.physics.profiles import varying_speed

SUFFIXES = (".npy", ".csv", ".parquet")
#: longest signal written as one bearing-datasets Parquet row (32 MB of float64); longer ones are
#: a table of samples in row groups
PARQUET_ROW_MAX_SAMPLES = 1 << 22


def provenance() -> dict:
    """Versions of frbd and of the libraries that shape the numbers."""
    import numba
    import scipy

    from frbd_data import __version__

    return {
        "frbd": __version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "to_dict"):
        return o.to_dict()
    return str(o)


def save_simulation(result, path, *, overwrite: bool = False) -> Path:
    """Write a :class:`~frbd_data.physics.simulator.SimulationResult` to ``path`` (.npy, .csv or .parquet)."""
    from frbd_data.physics.simulator import SimulationStream

    return save_stream(SimulationStream.of_result(result, 1 << 16), path, overwrite=overwrite)


def metadata_row(result) -> dict:
    """The bearing-datasets columns and the simulation's ``sim_*`` columns of one signal."""
    md = result.metadata
    b = md["bearing"]
    orders = b.fault_orders()
    defects = md["defects"]
    d0 = defects[0] if defects else {}
    return {
        "signal_id": f"sim-{md['variant']}-{md['fault_type']}-seed{md['seed']}",
        "fault_type": md["fault_type"],
        "fault_size_mm": float(max((d["length_mm"] for d in defects), default=0.0)),
        "fault_location": "test_bearing" if defects else "none",
        "speed_rpm": float(md["speed_rpm"]),
        "fs": float(result.fs_hz),
        "load": float(md["load_n"]),
        "load_unit": "N",
        "bearing_model": b.name,
        "unit": "m/s^2" if result.unit == "m/s2" else "g",
        "sensor_location": "test_bearing",
        "n_samples": int(result.n_samples if hasattr(result, "n_samples") else result.acceleration.size),
        "bpfo": orders["bpfo"],
        "bpfi": orders["bpfi"],
        "bsf": orders["bsf"],
        "ftf": orders["ftf"],
        "sim_races": md["races"],
        "sim_lubrication": md["lubrication"],
        "sim_seed": int(md["seed"]),
        "sim_dt_s": float(md["dt_s"]),
        "sim_axial_load_n": float(md["axial_load_n"]),
        "sim_defect_location": d0.get("location", "none"),
        "sim_defect_depth_mm": float(d0.get("depth_mm", 0.0)),
        "sim_defect_length_mm": float(d0.get("length_mm", 0.0)),
        "sim_defect_edge_radius_mm": float(d0.get("edge_radius_mm", 0.0)),
        "sim_defect_angle_deg": float(d0.get("angle_deg", 0.0)),
        "sim_n_defects": len(defects),
    }


def _write_parquet(result, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    row = metadata_row(result)
    cols = {k: [v] for k, v in row.items()}
    cols["signal"] = [np.asarray(result.acceleration, dtype=np.float64)]
    if varying_speed(result.metadata):
        cols["tachometer"] = [result.tachometer_v]
        cols["speed_trace_rpm"] = [result.speed_trace_rpm]
    table = pa.table(cols)
    meta = dict(table.schema.metadata or {})
    meta[b"frbd"] = _file_metadata(result)
    pq.write_table(table.replace_schema_metadata(meta), path, compression="zstd")


def _acc_column(unit: str) -> str:
    return "acceleration_g" if unit == "g" else "acceleration_m_s2"


def save_stream(stream, path, *, overwrite: bool = False) -> Path:
    """Write a :class:`~frbd_data.physics.simulator.SimulationStream` to ``path`` (.npy, .csv or
    .parquet) one chunk at a time (see the module docstring); returns the path."""
    p = check_output_path(path, overwrite, "output", SUFFIXES)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    suffix = p.suffix.lower()
    channels = varying_speed(stream.metadata)
    try:
        if suffix == ".npy":
            with open(tmp, "wb") as fh:
                header = {"descr": np.lib.format.dtype_to_descr(np.dtype(np.float64)), "fortran_order": False}
                np.lib.format.write_array_header_1_0(fh, {**header, "shape": (stream.n_samples,)})
                for chunk in stream:
                    fh.write(np.ascontiguousarray(chunk.acceleration, dtype=np.float64).tobytes())
        elif suffix == ".csv":
            cols = [_acc_column(stream.unit), *(("tachometer", "speed_rpm") if channels else ())]
            with open(tmp, "wb") as fh:
                fh.write((",".join(cols) + "\n").encode())
                for chunk in stream:
                    n = chunk.acceleration.shape[0]
                    if channels:
                        block = np.column_stack(
                            [
                                chunk.acceleration,
                                stream.tachometer_v(chunk.start, n),
                                stream.speed_trace_rpm(chunk.start, n),
                            ]
                        )
                        np.savetxt(fh, block, delimiter=",", fmt=("%.9g", "%g", "%.6f"))
                    else:
                        np.savetxt(fh, chunk.acceleration, delimiter=",", fmt="%.9g")
        elif stream.n_samples <= PARQUET_ROW_MAX_SAMPLES:
            _write_parquet(_whole(stream), tmp)
        else:
            _write_parquet_samples(stream, tmp, channels)
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


def _whole(stream):
    """The stream's signal as one SimulationResult (for a Parquet row)."""
    from frbd_data.physics.simulator import SimulationResult

    x = np.concatenate([c.acceleration for c in stream]) if stream.n_samples else np.zeros(0)
    return SimulationResult(acceleration=x, fs_hz=stream.fs_hz, unit=stream.unit, metadata=stream.metadata)


def _file_metadata(result) -> bytes:
    md = {k: v for k, v in result.metadata.items() if k != "bearing"}
    md["bearing"] = result.metadata["bearing"].to_dict()
    md["provenance"] = provenance()
    return json.dumps(md, default=_json_default).encode()


def _write_parquet_samples(stream, path: Path, channels: bool) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = [_acc_column(stream.unit), *(("tachometer", "speed_rpm") if channels else ())]
    schema = pa.schema([(n, pa.float64()) for n in names])
    meta = {b"frbd": _file_metadata(stream), b"frbd_layout": b"samples"}
    with pq.ParquetWriter(path, schema.with_metadata(meta), compression="zstd") as writer:
        for chunk in stream:
            n = chunk.acceleration.shape[0]
            cols = [np.asarray(chunk.acceleration, dtype=np.float64)]
            if channels:
                cols += [stream.tachometer_v(chunk.start, n), stream.speed_trace_rpm(chunk.start, n)]
            writer.write_table(pa.table(dict(zip(names, cols, strict=True)), schema=schema))
