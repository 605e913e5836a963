"""Shared fixtures: the real CWRU files beside the repository, and small synthetic recordings.

The real CWRU folder
--------------------
Tests that read real CWRU files look in the folder named by the environment variable
``FRBD_CWRU_ROOT`` when it is set, else in ``../shared/data/cwru`` beside the repository (CI runs a
fresh clone with ``shared/`` beside it: ``<parent>/main`` is the repository, ``<parent>/shared/data/cwru``
the data). The folder's ``FILES.csv`` lists the .mat files it holds, one row each (file, label,
fs_hz, fault_end, element, fault_size_in, or_position, load_hp, rpm, sha256, bytes). Every count
and expectation of a real-data test is derived from that table (:func:`cwru_files`,
:func:`cwru_select`), never hard-coded, so the suite passes

- with the 86-file folder (97.mat, the 60 drive-end 12 kHz fault records, 25 fan-end records),
- with an older smaller one (e.g. the 66-file folder: 97.mat, the 60 drive-end records and the
  fan-end records 278, 282, 294, 298, 302), and
- without one: every real-data test skips with the reason (the folder or FILES.csv is missing,
  or the files a test needs are not listed).

To run the suite against another folder, e.g. a subset made of symlinks to some of the files plus
a FILES.csv of their rows::

    FRBD_CWRU_ROOT=/tmp/cwru66 python -m pytest -q
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

CWRU_ROOT_ENV = "FRBD_CWRU_ROOT"


def _cwru_root() -> Path:
    env = os.environ.get(CWRU_ROOT_ENV, "").strip()
    if env:
        return Path(env).expanduser().resolve()
    return Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cwru"


CWRU_DIR = _cwru_root()


@functools.cache
def cwru_files() -> pd.DataFrame | None:
    """The folder's FILES.csv with typed columns, or None when there is no such file.

    Columns: ``file`` ('105.mat'), ``number`` (105), ``label``, ``fs_hz`` (float), ``fault_end``
    ('DE', 'FE', 'none'), ``element`` ('inner_race', 'outer_race', 'rolling_element', 'normal'),
    ``fault_size_in`` (float, 0 for normal), ``or_position`` ('' unless outer race), ``load_hp``
    (int), ``rpm`` (float, the nominal speed), ``sha256``, ``bytes`` (int). Sorted by number.
    """
    path = CWRU_DIR / "FILES.csv"
    if not path.is_file():
        return None
    t = pd.read_csv(path, dtype=str, keep_default_na=False)
    t.insert(1, "number", t["file"].str.removesuffix(".mat").astype(int))
    for col in ("fs_hz", "fault_size_in", "rpm"):
        t[col] = t[col].astype(float)
    for col in ("load_hp", "bytes"):
        t[col] = t[col].astype(int)
    return t.sort_values("number", ignore_index=True)


def cwru_select(**where) -> pd.DataFrame:
    """Rows of FILES.csv where every column equals the given value (a list, tuple or set: is one
    of them; a callable: is true for the column), e.g. ``cwru_select(fault_end="FE", fs_hz=12000)``.
    Empty when there is no FILES.csv."""
    t = cwru_files()
    if t is None:
        return pd.DataFrame(columns=["file", "number"])
    mask = np.ones(len(t), dtype=bool)
    for col, value in where.items():
        if callable(value):
            mask &= np.asarray(value(t[col]), dtype=bool)
        elif isinstance(value, (list, tuple, set, frozenset)):
            mask &= t[col].isin(list(value)).to_numpy()
        else:
            mask &= (t[col] == value).to_numpy()
    return t[mask]


def cwru_count(**where) -> int:
    """Number of files of FILES.csv matching :func:`cwru_select`."""
    return len(cwru_select(**where))


def cwru_skip_reason(*numbers: int) -> str | None:
    """Why a real-data test cannot run (None when it can): no FILES.csv under CWRU_DIR, or one of
    the file ``numbers`` it needs is not listed there or not present."""
    t = cwru_files()
    if t is None:
        return f"real CWRU data not found: no FILES.csv in {CWRU_DIR} (set {CWRU_ROOT_ENV} to another folder)"
    missing = [n for n in numbers if n not in set(t["number"]) or not (CWRU_DIR / f"{n}.mat").is_file()]
    if missing:
        return f"CWRU files {', '.join(f'{n}.mat' for n in missing)} are not in {CWRU_DIR}"
    return None


def needs_cwru(*numbers: int) -> pytest.MarkDecorator:
    """Skip marker: the test needs the real CWRU folder (and these file numbers in it)."""
    reason = cwru_skip_reason(*numbers)
    return pytest.mark.skipif(reason is not None, reason=reason or "")


@pytest.fixture(scope="session")
def cwru_dir() -> Path:
    """Folder of the real CWRU .mat files and FILES.csv; skips the test when it is absent."""
    reason = cwru_skip_reason()
    if reason:
        pytest.skip(reason)
    return CWRU_DIR


@pytest.fixture(scope="session")
def cwru_channel_evaluation(cwru_dir):
    """The rule-based diagnoser on every CWRU file of the folder, each on the sensor of its faulty
    bearing (DE for drive-end faults and the normal records, FE for fan-end faults; the test
    chooses the channel from FILES.csv, as ``--channel DE|FE`` would): the loaded recordings and
    the :class:`~classify.evaluation.evaluate.Evaluation` (about 10 s, once)."""
    from classify.evaluation.evaluate import evaluate_recordings
    from frbd_data.recordings.loaders import load_cwru

    t = cwru_files()
    recs = [
        load_cwru(cwru_dir / f, "FE" if end == "FE" else "DE")
        for f, end in zip(t["file"], t["fault_end"], strict=True)
    ]
    return recs, evaluate_recordings(recs)  # mixed rates -> the 48 kHz normal resampled to 12 kHz


@pytest.fixture(scope="session")
def cwru_evaluation(cwru_dir):
    """The machine-level diagnosis of every CWRU file of the folder (every sensor, no label read):
    the :class:`~classify.evaluation.machines.MachineEvaluation` (about 45 s, once)."""
    from classify.evaluation.machines import evaluate_machines
    from frbd_data.recordings.machine import load_cwru_machines

    return evaluate_machines(load_cwru_machines(cwru_dir), resample_hz=12_000.0)


@pytest.fixture()
def sine_recording():
    """A 1 s, 12 kHz recording: a 100 Hz sine plus a little noise, on the 6205-2RS bearing."""
    from frbd_data.bearings import catalogue
    from frbd_data.recordings.recording import Recording

    fs = 12_000.0
    t = np.arange(12_000) / fs
    rng = np.random.default_rng(0)
    x = np.sin(2 * np.pi * 100.0 * t) + 0.01 * rng.standard_normal(t.size)
    return Recording(
        signal=x,
        fs_hz=fs,
        speed_rpm=1797.0,
        bearing=catalogue("6205-2RS"),
        fault_type="normal",
        recording_id="test/sine",
        bearing_id="test/bearing",
    )
