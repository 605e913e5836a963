"""Loaders of real vibration recordings: CWRU and MFPT .mat files, and generic CSV/NPY/WAV/Parquet.

Every loader returns a :class:`~frbd_data.recordings.Recording` and reports bad input as one
line :class:`~frbd_data.errors.FrbdError` (a ``ValueError``) naming the file and the problem;
unknown names (dataset, channel) raise :class:`~frbd_data.errors.UnknownNameError` with close
matches. Nothing is cached on disk.

CWRU (Case Western Reserve University Bearing Data Center): one .mat file per recording, named by
its number (``105.mat``), holding ``X105_DE_time``, ``X105_FE_time``, ``X105_BA_time`` (g) and
``X105RPM`` (measured speed). The labels come from the built-in table of the 161 official files
(:func:`cwru_table`). Known quirks handled: some files hold arrays of another number (174.mat holds
``X173_*``, 3001-3008 hold ``X048``-``X059``), some hold those of two numbers (99.mat also holds
``X098_*``: the file's own number wins), extra variables (278.mat has ``i``), no BA channel in the
normal baseline, no FE/BA channel and no RPM in 3001-3008 (the table's nominal speed is used).
A quirk left as the file says: the RPM variable of 279.mat (fan-end inner race 0.007 in, 1 hp) reads
1732 rpm, the value of the 3 hp record, while its nominal speed is 1772 rpm and the shaft line in
its signal sits at about 1774 rpm; the loader gives the file's own value (``speed_source``
'measured'), which the diagnosers' slip tolerance absorbs for this file.

MFPT (Society for Machinery Failure Prevention Technology, Bechhoefer 2013): a struct ``bearing``
per file. The test-rig files are the NICE bearing; the three real-world examples are other
bearings (:func:`load_mfpt` says which can be diagnosed and why the others cannot).

Batches (:func:`load_cwru_dir`, :func:`load_mfpt_dir`, :func:`load_each`): with
``errors="keep"`` a file that cannot be loaded (unreadable, truncated, unsupported, a missing
channel, no published bearing) becomes a :class:`LoadFailure` in its place in the list, with the
one-line reason, instead of stopping the batch; ``errors="raise"`` (the default) raises at the
first one as single-file loading does.
"""

from __future__ import annotations

import functools
import json
import math
import re
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from frbd_data.bearings import Bearing, KinematicBearing, catalogue, is_bearing
from frbd_data.errors import FrbdError, UnknownNameError, positive_number
from frbd_data.recordings.recording import Recording, canonical_unit

__all__ = [
    "BATCH_ERRORS",
    "LoadFailure",
    "RecordingFailedError",
    "cwru_files",
    "cwru_table",
    "dataset_of",
    "failure_reason",
    "load_cwru",
    "load_cwru_dir",
    "load_each",
    "load_mfpt",
    "load_mfpt_dir",
    "load_generic",
    "load_recording",
    "DATASETS",
    "CWRU_CHANNELS",
    "GENERIC_SUFFIXES",
]

DATASETS = ("auto", "cwru", "mfpt", "generic")
CWRU_CHANNELS = ("DE", "FE", "BA", "auto")
GENERIC_SUFFIXES = (".csv", ".txt", ".npy", ".wav", ".parquet", ".pq")
INCH_MM = 25.4

# CWRU: bearing nearest each accelerometer (CWRU "Bearing Information" page), and locations in
# the bearing-datasets vocabulary (accelerometers on the motor housing at 12 o'clock, and the base).
_CWRU_BEARING = {"DE": "6205-2RS", "FE": "6203-2RS"}
_CWRU_SENSOR_LOCATION = {"DE": "motor_bearing_de", "FE": "motor_bearing_nde", "BA": "base"}
_CWRU_FAULT_LOCATION = {"DE": "motor_bearing_de", "FE": "motor_bearing_nde", "none": "none"}
_CWRU_FAULT_TYPE = {
    "normal": "normal",
    "inner_race": "inner",
    "outer_race": "outer",
    "rolling_element": "rolling_element",
}
_CWRU_VAR = re.compile(r"^X(\d+)_(DE|FE|BA)_time$")


# ---- helpers -----------------------------------------------------------------------------
def file_sha256(path) -> str:
    """SHA-256 of a file's bytes (hex), read in blocks of 1 MB."""
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _existing_file(path, what: str) -> Path:
    p = Path(path)
    if not p.exists():
        raise FrbdError(f"{what} file '{p}' does not exist")
    if not p.is_file():
        raise FrbdError(f"{what} path '{p}' is not a file")
    return p


def _read_mat(path: Path, **kwargs) -> dict:
    """Variables of a MATLAB v4/v5/v7 file (without ``__header__`` etc.), or a one-line FrbdError."""
    from scipy.io import loadmat

    try:
        mat = loadmat(str(path), **kwargs)
    except NotImplementedError:  # v7.3 files are HDF5
        raise FrbdError(
            f"cannot read '{path}': MATLAB v7.3 (HDF5) .mat files are not supported; save it with -v7"
        ) from None
    except MemoryError:
        raise
    except Exception as exc:  # scipy raises ValueError, OSError, IndexError, MatReadError ...
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrbdError(
            f"cannot read '{path}' as a MATLAB .mat file (unreadable or truncated): {reason}"
        ) from None
    return {k: v for k, v in mat.items() if not k.startswith("__")}


def _resolve_bearing(bearing) -> Bearing | KinematicBearing:
    if is_bearing(bearing):
        return bearing
    if isinstance(bearing, str):
        return catalogue(bearing)
    raise TypeError(f"bearing must be a catalogue name or a Bearing, got {type(bearing).__name__}")


def _number(value, what: str) -> float:
    """A scalar stored as a number, a 1x1 array or a string (MFPT files vary)."""
    a = np.asarray(value).squeeze()
    if a.size != 1:
        raise FrbdError(f"{what} must be one number, got an array of shape {np.shape(value)}")
    try:
        return float(str(a.item()).strip()) if a.dtype.kind in "US" else float(a.item())
    except (TypeError, ValueError):
        raise FrbdError(f"{what} must be a number, got {a.item()!r}") from None


# ---- batches -----------------------------------------------------------------------------
#: Errors that mean "this recording cannot be loaded or diagnosed" (FrbdError and other ValueErrors,
#: UnknownNameError, OSError, arithmetic errors): a batch records them per recording and goes on.
#: Anything else (TypeError, MemoryError ...) is a bug or a resource problem and stops the batch.
BATCH_ERRORS: tuple[type[BaseException], ...] = (ValueError, KeyError, OSError, ArithmeticError)


class RecordingFailedError(FrbdError):
    """One recording of a batch cannot be loaded or diagnosed (raised where a batch stops at the
    first failure: ``errors="raise"``, ``--fail-fast``). ``source`` is its file or id; the message
    is the one-line reason. Commands exit 1 on it (a recording failed), not 2 (bad usage)."""

    def __init__(self, message: str, source: str = ""):
        super().__init__(message)
        self.source = source


#: What ``errors=`` of the batch loaders accepts.
ERROR_MODES = ("raise", "keep")


def failure_reason(exc: BaseException) -> str:
    """The one-line reason of a failed recording: the error's first line (prefixed by the error
    type unless it is one of frbd's own one-line errors)."""
    text = str(exc).strip()
    line = text.splitlines()[0] if text else ""
    if isinstance(exc, (FrbdError, UnknownNameError)):
        return line or type(exc).__name__
    return f"{type(exc).__name__}: {line}" if line else type(exc).__name__


@dataclass(frozen=True)
class LoadFailure:
    """A recording of a batch that could not be loaded, in the place of its :class:`Recording`.

    Parameters
    ----------
    source_file : str
        The file.
    error : str
        The one-line reason (:func:`failure_reason`).
    dataset : str
        'cwru', 'mfpt', 'generic' ...
    recording_id, label : str
        As the recording would have had them, where the file name or the dataset's table tells.
    fault_type : str
        The label the dataset gives the file ('unknown' when nothing tells it).
    extra : dict
        Table information that does not need the file (CWRU: ``file_number``, ``fault_end``,
        ``fs_hz``).
    """

    source_file: str
    error: str
    dataset: str = ""
    recording_id: str = ""
    label: str = ""
    fault_type: str = "unknown"
    extra: dict = field(default_factory=dict)

    @property
    def file(self) -> str:
        """The file name (without its folder)."""
        return Path(self.source_file).name


def _check_errors(errors: str) -> str:
    if errors not in ERROR_MODES:
        raise FrbdError(f"errors must be one of {', '.join(ERROR_MODES)}, got {errors!r}")
    return errors


def load_each(
    paths: Iterable,
    load: Callable[[Path], Recording],
    *,
    errors: str = "raise",
    failure: Callable[[Path, str], LoadFailure] | None = None,
    progress: bool = False,
    desc: str = "loading",
) -> list[Recording | LoadFailure]:
    """``load(path)`` for every path, in order; with ``errors="keep"`` a path whose loading raises
    one of :data:`BATCH_ERRORS` becomes a :class:`LoadFailure` (built by ``failure(path, reason)``,
    by default with the file and the reason only) and the batch goes on; with ``errors="raise"`` it
    is raised as :class:`RecordingFailedError` (the same one-line message).

    ``progress`` shows a tqdm bar on stderr.
    """
    _check_errors(errors)
    items = list(paths)
    if progress:
        from tqdm import tqdm

        items = tqdm(items, desc=desc, unit="file")
    out: list[Recording | LoadFailure] = []
    for p in items:
        try:
            out.append(load(Path(p)))
        except BATCH_ERRORS as exc:
            reason = failure_reason(exc)
            if errors == "raise":
                raise RecordingFailedError(reason, str(p)) from exc
            out.append(failure(Path(p), reason) if failure else LoadFailure(str(p), reason))
    return out


# ---- CWRU table --------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def _cwru_table() -> pd.DataFrame:
    text = resources.files("frbd_data").joinpath("data/cwru_files.csv")
    with text.open("r", encoding="utf-8") as fh:
        df = pd.read_csv(fh, comment="#", dtype=str, keep_default_na=False)
    df.insert(1, "file_number", df["file"].str.removesuffix(".mat").astype(int))
    df["fs_hz"] = df["fs_hz"].astype(float)
    df["fault_size_in"] = df["fault_size_in"].astype(float)
    df["fault_size_mm"] = (df["fault_size_in"] * INCH_MM).round(4)
    df["load_hp"] = df["load_hp"].astype(float)
    df["rpm"] = df["rpm"].astype(float)
    df["fault_type"] = df["element"].map(_CWRU_FAULT_TYPE)
    df["bearing_id"] = [
        "cwru/normal" if end == "none" else f"cwru/{end}/{label.rsplit('_', 1)[0]}"
        for end, label in zip(df["fault_end"], df["label"], strict=True)
    ]
    return df.set_index("file_number", drop=False).sort_index()


def cwru_table() -> pd.DataFrame:
    """The official table of the 161 CWRU Bearing Data Center files, built into the package.

    Returns
    -------
    DataFrame
        One row per file, indexed by file number, with columns ``file`` ('105.mat'),
        ``file_number``, ``label`` (the site's name, e.g. 'IR007_1', 'OR007@6_0', 'Normal_0'),
        ``fs_hz`` (12000 or 48000), ``fault_end`` ('DE', 'FE', 'none'), ``element``
        ('normal', 'inner_race', 'outer_race', 'rolling_element'), ``fault_size_in`` and
        ``fault_size_mm`` (EDM fault diameter), ``or_position`` ('3:00', '6:00', '12:00', ''),
        ``load_hp`` (0-3), ``rpm`` (nominal speed), ``fault_type`` (bearing-datasets vocabulary)
        and ``bearing_id`` (one physical faulty bearing: fault end, element, size, or_position).
    """
    return _cwru_table().copy()


def _cwru_number(path: Path, file_number: int | None) -> int:
    if file_number is None:
        if not path.stem.isdigit():
            raise FrbdError(
                f"cannot tell the CWRU file number of '{path.name}': CWRU files are named by number "
                "(e.g. 105.mat); rename it or pass file_number="
            )
        file_number = int(path.stem)
    table = _cwru_table()
    if int(file_number) not in table.index:
        nums = table.index
        raise FrbdError(
            f"CWRU file number {file_number} is not in the table of the {len(nums)} official files "
            f"({nums.min()}-{nums.max()}); see frbd_data.cwru_table()"
        )
    return int(file_number)


def _cwru_arrays(mat: dict, number: int, path: Path) -> tuple[str, dict[str, np.ndarray]]:
    """The X###_{DE,FE,BA}_time arrays of the file's own number, or of the single other prefix."""
    found: dict[str, dict[str, np.ndarray]] = {}
    for key, value in mat.items():
        m = _CWRU_VAR.match(key)
        if m:
            found.setdefault(m[1], {})[m[2]] = value
    if not found:
        names = ", ".join(sorted(mat)) or "none"
        raise FrbdError(
            f"'{path}' holds no CWRU signal (X###_DE_time, X###_FE_time or X###_BA_time); "
            f"variables found: {names}"
        )
    own = [p for p in found if int(p) == number]
    if own:
        prefix = own[0]
    elif len(found) == 1:
        prefix = next(iter(found))
    else:
        raise FrbdError(
            f"'{path}' is file {number} but holds the arrays of several other files "
            f"({', '.join('X' + p for p in sorted(found))}): cannot tell which one is its recording"
        )
    return prefix, found[prefix]


def load_cwru(
    path,
    channel: str = "DE",
    *,
    file_number: int | None = None,
    speed_rpm: float | None = None,
) -> Recording:
    """One channel of a CWRU Bearing Data Center .mat file.

    Parameters
    ----------
    path : str or Path
        The original file as downloaded (``105.mat``); its number gives the labels.
    channel : {'DE', 'FE', 'BA', 'auto'}
        Drive-end or fan-end housing accelerometer, or base plate. 'auto': DE, the channel every
        file has (never chosen from the label; all channels of a file together:
        :func:`~frbd_data.recordings.machine.load_cwru_machine`).
    file_number : int, optional
        The file's CWRU number when the file was renamed.
    speed_rpm : float, optional
        Override the speed (rpm); by default the file's ``X###RPM`` (measured), else the table's
        nominal speed (``extra['speed_source']`` says which).

    Returns
    -------
    Recording
        In g; bearing 6205-2RS for the DE channel, 6203-2RS for FE, the tested bearing (fault
        end; DE for normal) for BA. ``recording_id`` 'cwru/<number>/<channel>', ``bearing_id``
        'cwru/<end>/<fault>' (e.g. 'cwru/DE/OR007@6', shared by the 4 loads and the 12/48 kHz
        records) or 'cwru/normal'. ``extra`` holds ``cwru_variable`` (the X### prefix read) and
        ``cwru_prefix_fallback`` (True when it is not the file's own number).

    Raises
    ------
    FrbdError
        Missing, unreadable or truncated file; no CWRU arrays (the variables found are listed);
        arrays of several other files; a number not in the table; a missing channel; a bad
        signal or speed.
    UnknownNameError
        Unknown channel.
    """
    p = _existing_file(path, "CWRU")
    ch = _cwru_channel(channel)
    number = _cwru_number(p, file_number)
    row = _cwru_table().loc[number]
    mat = _read_mat(p)
    prefix, arrays = _cwru_arrays(mat, number, p)
    if ch == "AUTO":  # never from the label: the drive-end sensor, which every file has
        ch = "DE"
    if ch not in arrays:
        raise FrbdError(
            f"'{p}' has no {ch} channel (X{prefix}_{ch}_time); channels present: "
            f"{', '.join(c for c in ('DE', 'FE', 'BA') if c in arrays)}"
        )
    rpm_key = f"X{prefix}RPM"
    if speed_rpm is not None:
        speed, source = speed_rpm, "user"
    elif rpm_key in mat:
        speed, source = _number(mat[rpm_key], f"'{p}': {rpm_key}"), "measured"
    else:
        speed, source = float(row["rpm"]), "nominal"
    end = row["fault_end"]
    bearing_end = ch if ch in _CWRU_BEARING else ("DE" if end == "none" else end)
    fault_type = row["fault_type"]
    signal = arrays[ch]
    if signal.ndim != 2 or 1 not in signal.shape:
        raise FrbdError(f"'{p}': X{prefix}_{ch}_time must be a vector, got shape {signal.shape}")
    return Recording(
        signal=signal.ravel(),
        fs_hz=float(row["fs_hz"]),
        speed_rpm=speed,
        bearing=catalogue(_CWRU_BEARING[bearing_end]),
        fault_type=fault_type,
        fault_size_mm=float(row["fault_size_mm"]),
        fault_location=_CWRU_FAULT_LOCATION[end],
        or_position=row["or_position"],
        load_hp=float(row["load_hp"]),
        channel=ch,
        sensor_location=_CWRU_SENSOR_LOCATION[ch],
        unit="g",
        dataset="cwru",
        recording_id=f"cwru/{number}/{ch}",
        bearing_id=row["bearing_id"],
        source_file=str(p),
        label=row["label"],
        extra={
            "speed_source": source,
            "nominal_rpm": float(row["rpm"]),
            "file_number": number,
            "fault_end": end,
            "fault_size_in": float(row["fault_size_in"]),
            "fault_origin": "none" if fault_type == "normal" else "artificial",
            "cwru_variable": f"X{prefix}",
            "cwru_prefix_fallback": int(prefix) != number,
            "channels_present": tuple(c for c in ("DE", "FE", "BA") if c in arrays),
        },
    )


def _cwru_channel(channel: str) -> str:
    ch = str(channel).strip().upper()
    if ch not in ("DE", "FE", "BA", "AUTO"):
        raise UnknownNameError("CWRU channel", str(channel), list(CWRU_CHANNELS))
    return ch


def load_cwru_dir(
    root, channel: str = "auto", progress: bool = False, *, errors: str = "raise"
) -> list[Recording | LoadFailure]:
    """Every CWRU file under ``root`` (recursively) that is in the table, sorted by file number.

    Files not named by a number of the table are skipped. ``channel`` as in :func:`load_cwru`;
    ``progress`` shows a tqdm bar on stderr. ``errors="keep"``: a file that cannot be loaded
    (unreadable, truncated, no such channel ...) is a :class:`LoadFailure` in its place, with its
    labels from the table; ``"raise"``: the first such error is raised.

    Raises
    ------
    FrbdError
        If ``root`` is not a folder, holds no CWRU file, or holds one file number twice; with
        ``errors="raise"``, every error of :func:`load_cwru`.
    """
    _check_errors(errors)
    _cwru_channel(channel)
    paths = cwru_files(root)
    return load_each(
        paths,
        lambda p: load_cwru(p, channel),
        errors=errors,
        failure=lambda p, reason: _cwru_failure(p, channel, reason),
        progress=progress,
        desc="loading CWRU",
    )


def cwru_files(root) -> list[Path]:
    """The CWRU .mat files of the table under ``root`` (recursively), sorted by file number.

    Raises
    ------
    FrbdError
        If ``root`` is not a folder, holds no CWRU file, or holds one file number twice.
    """
    r = Path(root)
    if not r.is_dir():
        raise FrbdError(f"CWRU folder '{r}' does not exist or is not a folder")
    table = _cwru_table()
    files: dict[int, Path] = {}
    for p in r.rglob("*.mat"):
        if p.stem.isdigit() and int(p.stem) in table.index:
            n = int(p.stem)
            if n in files:
                raise FrbdError(f"CWRU file {n} is twice under '{r}': '{files[n]}' and '{p}'")
            files[n] = p
    if not files:
        raise FrbdError(f"no CWRU .mat file of the table (named by number, e.g. 105.mat) under '{r}'")
    return [files[n] for n in sorted(files)]


def _cwru_failure(path: Path, channel: str, reason: str, *, machine: bool = False) -> LoadFailure:
    """A CWRU file that failed to load, with its labels from the table (``machine``: the id of the
    whole file, 'cwru/<number>', as :func:`~frbd_data.recordings.machine.load_cwru_machine` names it)."""
    row = _cwru_table().loc[int(path.stem)]
    ch = _cwru_channel(channel)
    if ch == "AUTO":
        ch = "DE"
    return LoadFailure(
        source_file=str(path),
        error=reason,
        dataset="cwru",
        recording_id=f"cwru/{int(row['file_number'])}" + ("" if machine else f"/{ch}"),
        label=row["label"],
        fault_type=row["fault_type"],
        extra={
            "file_number": int(row["file_number"]),
            "fault_end": row["fault_end"],
            "fs_hz": float(row["fs_hz"]),
            "fault_size_in": float(row["fault_size_in"]),
            "channel": ch,
        },
    )


# ---- MFPT --------------------------------------------------------------------------------
# Source of every statement below: the MFPT "Fault Data Sets" page (https://www.mfpt.org/fault-data-sets/;
# E. Bechhoefer, "Condition Based Maintenance Fault Database for Testing of Diagnostic and Prognostics
# Algorithms", MFPT 2013), as mirrored in the bearing-datasets 0.3.0 MFPT builder
# (bearing_datasets/datasets/mfpt/dataset.yaml and builder.py).
#
# * Test rig: a NICE bearing (MFPT-NICE in the catalogue: 8 rollers of 0.235 in on a 1.245 in pitch
#   diameter, 0 deg), 3 baseline files (folder "1 - ..."), 3 + 7 outer race faults ("2 - ", "3 - "),
#   7 inner race faults ("4 - "); file names baseline_*, OuterRaceFault_*, InnerRaceFault_*.
# * "Three real world example files are also included: an intermediate shaft bearing from a wind
#   turbine (data structure holds bearing rates and shaft rate), an oil pump shaft bearing from a
#   wind turbine, and a real world planet bearing fault" (folder "6 - Real World Examples":
#   IntermediateSpeedBearing.mat, OilPumpBearing.mat, PlanetBearing.mat). They are not the NICE
#   bearing. The page names no failed element for any of them (bearing-datasets labels them
#   fault_type 'bearing' for that reason: "The zip ships no document saying which element failed")
#   and publishes no geometry and no fault frequency for the oil pump and planet bearings; only the
#   intermediate shaft bearing's file carries its bearing rates.
# * "5 - Analyses" holds the MATLAB scripts of the introductory paper and a copy of a data file
#   (bearing-datasets' builder skips it): :func:`load_mfpt_dir` skips it too.

# label from the file or folder name, most specific first
_MFPT_LABELS = (
    ("innerracefault", "inner"),
    ("inner", "inner"),
    ("outerracefault", "outer"),
    ("outer", "outer"),
    ("baseline", "normal"),
)

#: The MFPT real-world examples: normalised file stem -> (what it is, whether its file carries
#: published bearing rates). Labels: 'bearing' (a faulted bearing whose element is not documented).
MFPT_REAL_WORLD = {
    "intermediatespeedbearing": ("intermediate shaft bearing of a wind turbine", True),
    "oilpumpbearing": ("oil pump shaft bearing of a wind turbine", False),
    "planetbearing": ("planet bearing with a real-world fault", False),
}
#: Struct fields holding the intermediate shaft bearing's "bearing rates", in the names of the file
#: (cage, outer, inner, ball) and of bearing-datasets (ftf, bpfo, bpfi, bsf).
_MFPT_RATE_FIELDS = {
    "ftf": ("cage", "ftf"),
    "bpfo": ("outer", "bpfo"),
    "bpfi": ("inner", "bpfi"),
    "bsf": ("ball", "bsf"),
}
#: Any ball or roller bearing has a cage order FTF = (1 - d cos(a) / D) / 2 between these bounds
#: (d / D up to 0.5): the test that tells orders from Hz in the published rates.
_FTF_ORDER_RANGE = (0.25, 0.5)
_MFPT_REAL_WORLD_LABEL = "bearing"


def _key(text: str) -> str:
    return re.sub(r"[^a-z]", "", text.lower())


def _mfpt_label(path: Path) -> str:
    for part in (path.stem, *[q.name for q in path.parents][:2]):
        key = _key(part)
        for word, fault in _MFPT_LABELS:
            if word in key:
                return fault
    return "unknown"


def _mfpt_real_world(path: Path) -> tuple[str, bool] | None:
    """(description, carries rates) of a real-world example, ('', False) for an unknown file in the
    real-world folder, None for a test-rig file."""
    known = MFPT_REAL_WORLD.get(_key(path.stem))
    if known is not None:
        return known
    if any("realworld" in _key(q.name) for q in list(path.parents)[:2]):
        return ("", False)
    return None


def _mfpt_fields(mat: dict, path: Path) -> dict:
    """The ``bearing`` struct (or the same fields as top-level variables) as a dict."""
    if "bearing" in mat:
        b = mat["bearing"]
        if hasattr(b, "_fieldnames"):  # struct_as_record=False
            return {f: getattr(b, f) for f in b._fieldnames}
        if isinstance(b, np.ndarray) and b.dtype.names:  # struct_as_record=True
            rec = b.ravel()
            if rec.size != 1:
                raise FrbdError(f"'{path}': 'bearing' must be one struct, got a {b.shape} struct array")
            return {f: rec[0][f] for f in b.dtype.names}
        raise FrbdError(f"'{path}': variable 'bearing' is not a struct ({type(b).__name__})")
    if "gs" in mat and "sr" in mat:
        return dict(mat)
    raise FrbdError(
        f"'{path}' holds no MFPT struct 'bearing' (fields gs, sr, rate, load) nor variables gs and sr; "
        f"variables found: {', '.join(sorted(mat)) or 'none'}"
    )


def _mfpt_published_bearing(fields: dict, rate_hz: float, path: Path, what: str) -> KinematicBearing:
    """The intermediate shaft bearing from the bearing rates its struct holds.

    Whether the rates are shaft orders or Hz is not documented: the cage rate tells, since a cage
    order lies in :data:`_FTF_ORDER_RANGE` for any bearing. Orders if the cage value does, Hz if the
    cage value over the file's shaft rate does; neither or both is an error. The ``ball`` rate is
    taken as the ball spin frequency (BSF), as bearing-datasets' ``bsf``.
    """
    low = {k.lower(): v for k, v in fields.items()}
    values, missing = {}, []
    for key, names in _MFPT_RATE_FIELDS.items():
        name = next((n for n in names if n in low), None)
        if name is None:
            missing.append(names[0])
        else:
            values[key] = _number(low[name], f"'{path}': bearing rate {name}")
    if missing:
        raise FrbdError(
            f"'{path}' is the MFPT real-world example of the {what}, whose struct should hold its "
            f"bearing rates (MFPT documentation), but it lacks field(s) {', '.join(missing)} (fields found: "
            f"{', '.join(sorted(fields))}): not diagnosable without them; give its bearing "
            "(--bearing, or bearing=)"
        )
    lo, hi = _FTF_ORDER_RANGE
    as_orders = lo < values["ftf"] < hi
    as_hz = lo < values["ftf"] / rate_hz < hi
    if as_orders == as_hz:
        raise FrbdError(
            f"'{path}': cannot tell whether the bearing rates (cage {values['ftf']:g}) are shaft orders "
            f"or Hz at the shaft rate {rate_hz:g} Hz (a cage order lies between {lo:g} and {hi:g}); "
            "give its bearing (--bearing, or bearing=)"
        )
    source = f"bearing rates in the MFPT file {path.name} ({'shaft orders' if as_orders else 'Hz'})"
    name = f"MFPT {path.stem}"
    try:
        if as_orders:
            b = KinematicBearing(name, values["ftf"], values["bpfo"], values["bpfi"], values["bsf"], source)
        else:
            b = KinematicBearing.from_frequencies_hz(
                name,
                rate_hz * 60.0,
                ftf_hz=values["ftf"],
                bpfo_hz=values["bpfo"],
                bpfi_hz=values["bpfi"],
                bsf_hz=values["bsf"],
                source=source,
            )
    except FrbdError as exc:
        raise FrbdError(f"'{path}': {exc}") from None
    if not b.bpfi > b.bpfo > b.ftf:
        raise FrbdError(
            f"'{path}': the bearing rates are not those of a bearing with a fixed outer race "
            f"(need inner > outer > cage, got {b.bpfi:g} / {b.bpfo:g} / {b.ftf:g} orders)"
        )
    return b


def load_mfpt(
    path,
    *,
    fault_type: str | None = None,
    bearing: str | Bearing | KinematicBearing | None = None,
    speed_rpm: float | None = None,
) -> Recording:
    """A recording of the MFPT bearing fault data sets (Bechhoefer 2013).

    The .mat file holds a struct ``bearing`` with fields ``gs`` (signal, g), ``sr`` (sampling
    rate, Hz), ``rate`` (shaft rate, Hz) and ``load`` (lbs); files that store the same names as
    top-level variables are read too.

    Which bearing, by default (``bearing=None``):

    * test-rig files: the NICE bearing of the MFPT rig (catalogue ``MFPT-NICE``); label from the
      file or folder name (baseline -> normal, OuterRaceFault -> outer, InnerRaceFault -> inner,
      else 'unknown');
    * the real-world examples of the MFPT documentation (other bearings than the rig's; label
      'bearing': a faulted bearing whose element the documentation does not name):
      ``IntermediateSpeedBearing.mat`` (intermediate shaft bearing of a wind turbine) gets a
      :class:`~frbd_data.bearings.KinematicBearing` from the bearing rates its struct holds
      (fields ``cage``, ``outer``, ``inner``, ``ball``, shaft orders or Hz: told apart by the cage
      rate); ``OilPumpBearing.mat`` and ``PlanetBearing.mat`` are not diagnosable: MFPT publishes
      neither their geometry nor their fault frequencies (an error saying so), as is any other file
      of the real-world folder.

    Parameters
    ----------
    path : str or Path
    fault_type : str, optional
        Override the label.
    bearing : str, Bearing or KinematicBearing, optional
        Override the bearing (a catalogue name, or e.g.
        ``KinematicBearing.from_frequencies_hz(...)`` for a real-world file whose fault frequencies
        you know).
    speed_rpm : float, optional
        Override the speed (rpm); by default ``rate`` x 60.

    Raises
    ------
    FrbdError
        Missing or unreadable file, missing fields (the ones found are listed), bad signal, rate
        or speed; a real-world file without published bearing data (and no ``bearing=``).
    """
    p = _existing_file(path, "MFPT")
    mat = _read_mat(p, squeeze_me=True, struct_as_record=False)
    fields = _mfpt_fields(mat, p)
    missing = [f for f in ("gs", "sr") if f not in fields]
    if missing or (speed_rpm is None and "rate" not in fields):
        need = missing + ([] if speed_rpm is not None or "rate" in fields else ["rate"])
        raise FrbdError(
            f"'{p}': MFPT struct lacks field(s) {', '.join(need)}; fields found: "
            f"{', '.join(sorted(fields)) or 'none'}"
        )
    fs = _number(fields["sr"], f"'{p}': sr")
    rate_hz = _number(fields["rate"], f"'{p}': rate (shaft Hz)") if "rate" in fields else None
    if speed_rpm is not None:
        speed, source = speed_rpm, "user"
    else:
        speed, source = rate_hz * 60.0, "measured"
    real = _mfpt_real_world(p)
    extra: dict = {"speed_source": source, "fault_origin": "unknown", "mfpt_part": "test_rig"}
    if "load" in fields:
        extra["load"] = _number(fields["load"], f"'{p}': load")
        extra["load_unit"] = "lbs"
    if real is None:
        ft = _mfpt_label(p) if fault_type is None else fault_type
        if ft != "unknown" and fault_type is None:
            extra["fault_origin"] = "none" if ft == "normal" else "artificial"
        b = _resolve_bearing("MFPT-NICE" if bearing is None else bearing)
    else:
        what, has_rates = real
        extra["mfpt_part"] = "real_world"
        extra["machine"] = what or "unknown"
        ft = _MFPT_REAL_WORLD_LABEL if fault_type is None else fault_type
        if ft != "unknown" and fault_type is None:
            extra["fault_origin"] = "real"
        if bearing is not None:
            b = _resolve_bearing(bearing)
        elif has_rates:
            if rate_hz is None or not rate_hz > 0:
                raise FrbdError(f"'{p}': the bearing rates need the file's shaft rate 'rate' (> 0 Hz)")
            b = _mfpt_published_bearing(fields, rate_hz, p, what)
        elif what:
            raise FrbdError(
                f"'{p}' is the MFPT real-world example of the {what}, not the NICE test-rig bearing: the "
                "MFPT documentation publishes neither its geometry nor its fault frequencies, so it is not "
                "diagnosable (give its bearing with --bearing, or bearing=, if you know it)"
            )
        else:
            raise FrbdError(
                f"'{p}' is in the MFPT real-world folder but is none of the three documented examples "
                f"({', '.join(k for k in ('IntermediateSpeedBearing', 'OilPumpBearing', 'PlanetBearing'))}): "
                "its bearing is not known, so it is not diagnosable (give it with --bearing, or bearing=)"
            )
    return Recording(
        signal=np.asarray(fields["gs"]),
        fs_hz=fs,
        speed_rpm=speed,
        bearing=b,
        fault_type=ft,
        fault_size_mm=0.0 if ft == "normal" else math.nan,
        fault_location="none" if ft == "normal" else ("unknown" if ft == "unknown" else "test_bearing"),
        channel="vibration",
        sensor_location="test_bearing",
        unit="g",
        dataset="mfpt",
        recording_id=f"mfpt/{p.stem}",
        bearing_id=f"mfpt/{p.stem}" if ft != "normal" else "mfpt/normal",
        source_file=str(p),
        label=p.stem,
        extra=extra,
    )


def _mfpt_failure(path: Path, reason: str) -> LoadFailure:
    """An MFPT file that failed to load, labelled from its name as :func:`load_mfpt` would."""
    ft = _MFPT_REAL_WORLD_LABEL if _mfpt_real_world(path) is not None else _mfpt_label(path)
    return LoadFailure(
        source_file=str(path),
        error=reason,
        dataset="mfpt",
        recording_id=f"mfpt/{path.stem}",
        label=path.stem,
        fault_type=ft,
    )


def _is_mfpt_analyses(path: Path, root: Path) -> bool:
    """True for files under the '5 - Analyses' folder of the MFPT zip (scripts, a copy of a data file)."""
    return any(
        re.fullmatch(r"\s*5\s*-\s*analys[ie]s\s*", q.name.lower()) for q in path.relative_to(root).parents
    )


def load_mfpt_dir(root, *, errors: str = "raise", progress: bool = False) -> list[Recording | LoadFailure]:
    """Every MFPT .mat file under ``root`` (recursively, sorted by path), as :func:`load_mfpt` reads it.

    The ``5 - Analyses`` folder of the MFPT zip is skipped (MATLAB scripts and a copy of a data
    file). ``errors="keep"``: a file that cannot be loaded (unreadable, truncated, a real-world
    recording without published bearing data ...) is a :class:`LoadFailure` in its place, labelled
    from its name; ``"raise"``: the first such error is raised. ``progress``: a tqdm bar on stderr.

    Raises
    ------
    FrbdError
        If ``root`` is not a folder or holds no .mat file; with ``errors="raise"``, every error of
        :func:`load_mfpt`.
    """
    _check_errors(errors)
    r = Path(root)
    if not r.is_dir():
        raise FrbdError(f"MFPT folder '{r}' does not exist or is not a folder")
    files = sorted(p for p in r.rglob("*.mat") if p.is_file() and not _is_mfpt_analyses(p, r))
    if not files:
        raise FrbdError(f"no .mat file under '{r}' (MFPT files hold a struct 'bearing')")
    return load_each(
        files, load_mfpt, errors=errors, failure=_mfpt_failure, progress=progress, desc="loading MFPT"
    )


# ---- generic files -----------------------------------------------------------------------
def _csv_column(path: Path, column) -> tuple[np.ndarray, str]:
    return _pick_column(_csv_frame(path), column, path)


#: Column names (case-insensitive) of a generic file's speed channels: a once-per-revolution
#: tachometer pulse train, and the instantaneous speed in rpm (bearing-datasets: a channel of
#: quantity 'tachometer', and of quantity 'speed' in unit 'rpm').
TACHOMETER_COLUMNS = ("tachometer", "tacho", "tach")
SPEED_TRACE_COLUMNS = ("speed_rpm", "speed_trace_rpm")


def _speed_columns(names) -> dict[str, str]:
    """{'tachometer': column, 'speed_trace_rpm': column} of the speed channels among ``names``."""
    out = {}
    low = {str(n).strip().lower(): n for n in names}
    for field_name, options in (("tachometer", TACHOMETER_COLUMNS), ("speed_trace_rpm", SPEED_TRACE_COLUMNS)):
        hit = next((low[o] for o in options if o in low), None)
        if hit is not None:
            out[field_name] = hit
    return out


def _csv_frame(path: Path) -> pd.DataFrame:
    try:
        with path.open("r", encoding="utf-8-sig", errors="replace") as fh:
            head: list[str] = []
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    head.append(line)
                    if len(head) == 5:
                        break
            first = head[0] if head else ""
    except OSError as exc:
        raise FrbdError(f"cannot read '{path}': {exc.strerror or exc}") from None
    if not first:
        raise FrbdError(f"'{path}': the file is empty (no samples)")
    sep = next((s for s in ("\t", ";", ",") if s in first), r"\s+")
    decimal = "," if sep in ("\t", ";") and re.search(r"\d,\d", "".join(head)) else "."  # 1,5;2,5 (European)
    cells = [c.strip().strip('"') for c in re.split(sep, first.strip())]

    def is_number(c: str) -> bool:
        try:
            float(c.replace(decimal, "."))
            return True
        except ValueError:
            return False

    header = 0 if not all(is_number(c) for c in cells) else None
    try:
        df = pd.read_csv(
            path,
            sep=sep,
            header=header,
            comment="#",
            encoding="utf-8-sig",
            decimal=decimal,
            engine="c" if sep != r"\s+" else "python",
            skip_blank_lines=True,
        )
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        reason = str(exc).strip().splitlines()[0]
        raise FrbdError(f"cannot read '{path}' as CSV: {reason}") from None
    if header is None:
        df.columns = [str(i) for i in range(df.shape[1])]
    else:
        df.columns = [str(c).strip() for c in df.columns]
    return df


def _pick_column(df: pd.DataFrame, column, path: Path) -> tuple[np.ndarray, str]:
    cols = list(df.columns)
    if column is None:
        numeric = [c for c in cols if pd.api.types.is_numeric_dtype(df[c])]
        if len(cols) == 1:
            name = cols[0]
        elif len(numeric) == 1:
            name = numeric[0]
        else:
            raise FrbdError(
                f"'{path}' has {len(cols)} columns ({', '.join(map(str, cols))}): choose one with column="
            )
    else:
        name = str(column) if str(column) in cols else column
        if isinstance(column, int) and not isinstance(column, bool) and column not in cols:
            if not -len(cols) <= column < len(cols):
                raise FrbdError(f"'{path}' has {len(cols)} columns; column index {column} is out of range")
            name = cols[column]
        if name not in cols:
            raise UnknownNameError(f"column of '{path.name}'", str(column), [str(c) for c in cols])
    values = pd.to_numeric(df[name], errors="coerce")
    bad = values.isna() & df[name].notna()
    if bad.any():
        i = int(np.argmax(bad.to_numpy()))
        raise FrbdError(
            f"'{path}': column {name!r} holds {int(bad.sum())} non-numeric value(s) "
            f"(first at row {i}: {df[name].iloc[i]!r})"
        )
    return values.to_numpy(dtype=np.float64), str(name)


def _npy_column(path: Path, column) -> tuple[np.ndarray, str]:
    try:
        a = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrbdError(f"cannot read '{path}' as a NumPy .npy file: {reason}") from None
    if not isinstance(a, np.ndarray):
        raise FrbdError(f"'{path}' is an .npz archive, not an .npy array")
    if a.ndim == 2 and 1 in a.shape and column is None:
        return a.ravel(), "0"
    if a.ndim == 1:
        if column not in (None, 0):
            raise FrbdError(f"'{path}' is 1-D; column={column!r} does not apply")
        return a, "0"
    if a.ndim == 2:
        if column is None:
            raise FrbdError(f"'{path}' is 2-D of shape {a.shape}: choose a column index with column=")
        if isinstance(column, bool) or not isinstance(column, (int, np.integer)):
            raise TypeError(f"column of an .npy file must be an int index, got {column!r}")
        if not -a.shape[1] <= column < a.shape[1]:
            raise FrbdError(f"'{path}' has {a.shape[1]} columns; column index {column} is out of range")
        return a[:, column], str(column)
    raise FrbdError(f"'{path}': expected a 1-D or 2-D array, got shape {a.shape}")


def _wav_column(path: Path, column) -> tuple[np.ndarray, str, float]:
    from scipy.io import wavfile

    try:
        rate, data = wavfile.read(path)
    except (ValueError, OSError, EOFError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrbdError(f"cannot read '{path}' as a WAV file: {reason}") from None
    if data.ndim == 2:
        if column is None and data.shape[1] > 1:
            raise FrbdError(f"'{path}' has {data.shape[1]} channels: choose one with column=")
        c = 0 if column is None else column
        is_index = isinstance(c, (int, np.integer)) and not isinstance(c, bool)
        if not is_index or not -data.shape[1] <= c < data.shape[1]:
            raise FrbdError(f"'{path}' has {data.shape[1]} channels; column={column!r} is not one of them")
        return data[:, c], str(c), float(rate)
    return data, "0", float(rate)


def _parquet_column(path: Path, column, row: int) -> tuple[np.ndarray, str]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(path)
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError ...
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrbdError(f"cannot read '{path}' as Parquet: {reason}") from None
    names = list(pf.schema_arrow.names)
    if column is None:
        if "signal" in names:
            name = "signal"
        elif len(names) == 1:
            name = names[0]
        else:
            raise FrbdError(f"'{path}' has columns {', '.join(names)}: choose one with column=")
    else:
        name = str(column)
        if name not in names:
            raise UnknownNameError(f"column of '{path.name}'", name, names)
    col = pf.read(columns=[name]).column(0)
    t = pa.types
    if t.is_list(col.type) or t.is_large_list(col.type) or t.is_fixed_size_list(col.type):
        if not 0 <= row < len(col):
            raise FrbdError(f"'{path}': column {name!r} has {len(col)} rows; row {row} does not exist")
        values = col[row].values
        if values is None:
            raise FrbdError(f"'{path}': row {row} of column {name!r} is null")
        return np.asarray(values.to_numpy(zero_copy_only=False), dtype=np.float64), name
    if not (pa.types.is_integer(col.type) or pa.types.is_floating(col.type)):
        raise FrbdError(f"'{path}': column {name!r} is {col.type}, not numbers")
    return np.asarray(col.to_numpy(), dtype=np.float64), name


#: bearing-datasets columns of a signal row that a Parquet file may carry (frbd simulate writes them)
_PARQUET_ROW_FIELDS = {
    "fs": "fs_hz",
    "speed_rpm": "speed_rpm",
    "bearing_model": "bearing",
    "unit": "unit",
    "fault_type": "fault_type",
}


def _parquet_row_metadata(path: Path, row: int) -> dict:
    """fs_hz, speed_rpm, bearing, unit and fault_type of row ``row`` where the file has those columns."""
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(path)
    except Exception:
        return {}  # _parquet_column reports the unreadable file
    meta = pf.schema_arrow.metadata or {}
    if meta.get(b"frbd_layout") == b"samples":
        # a long frbd simulate signal written as a table of samples: its row's fields are in the
        # file's frbd metadata (frbd_data.datasets.io.save_stream)
        try:
            md = json.loads(meta[b"frbd"])
        except (KeyError, ValueError):
            return {}
        own = {"fs_hz": md.get("fs_hz"), "speed_rpm": md.get("speed_rpm"), "bearing": md.get("bearing_model")}
        own["unit"] = "g" if md.get("unit") == "g" else "m/s^2"
        own["fault_type"] = md.get("fault_type")
        return {k: v for k, v in own.items() if v is not None}
    names = [c for c in _PARQUET_ROW_FIELDS if c in pf.schema_arrow.names]
    if not names:
        return {}
    table = pf.read(columns=names)
    if not 0 <= row < table.num_rows:
        return {}
    out = {}
    for c in names:
        v = table.column(c)[row].as_py()
        if v is not None:
            out[_PARQUET_ROW_FIELDS[c]] = v
    return out


def load_generic(
    path,
    *,
    fs_hz: float | None = None,
    speed_rpm: float | None = None,
    bearing: str | Bearing | None = None,
    column: str | int | None = None,
    unit: str = "g",
    fault_type: str = "unknown",
    row: int = 0,
    recording_id: str | None = None,
    bearing_id: str | None = None,
) -> Recording:
    """A recording from a CSV, NPY, WAV or Parquet file, with the operating point given by the user.

    Parameters
    ----------
    path : str or Path
        ``.csv``/``.txt`` (one numeric column, or ``column=`` name or index; header optional; ``#``
        comments skipped), ``.npy`` (1-D, or 2-D with ``column=`` index), ``.wav`` (the rate is
        read from the file; ``column=`` channel index; integer PCM samples are kept as stored),
        ``.parquet`` (``column=`` name; by default a bearing-datasets list<float> ``signal`` column,
        row ``row``).
    fs_hz : float
        Sampling rate in Hz; required except for WAV, where it must match the file's rate if given,
        and for a Parquet row that carries an ``fs`` column (bearing-datasets; ``frbd simulate``
        writes one).
    speed_rpm : float
        Shaft speed in rpm (> 0); a Parquet row's ``speed_rpm`` column is used when not given.
    bearing : str or Bearing
        Catalogue name (e.g. '6205-2RS') or a :class:`Bearing`; a Parquet row's ``bearing_model``
        column is used when not given (as are its ``unit`` and ``fault_type``, over the defaults).
    column : str or int, optional
    unit : str
        Unit of the samples ('g', 'm/s^2'/'m/s2', or 'V', 'counts', 'normalized', 'unknown').
    fault_type : str
        Label, if known ('unknown' by default).
    row : int
        Row of a Parquet list column (default 0).
    recording_id, bearing_id : str, optional
        Defaults 'generic/<file stem>[/<column>]' and the same recording id.

    Raises
    ------
    FrbdError
        Missing or unreadable file, unsupported suffix, ambiguous column, fs_hz missing or not
        matching the WAV file, bad signal, rate or speed.
    """
    p = _existing_file(path, "recording")
    suffix = p.suffix.lower()
    if suffix not in GENERIC_SUFFIXES:
        raise FrbdError(
            f"'{p}': unsupported file type {p.suffix or '(none)'!r}; generic files are "
            f"{', '.join(GENERIC_SUFFIXES)} (CWRU/MFPT .mat files: dataset='cwru' or 'mfpt')"
        )
    if suffix == ".parquet":
        own = _parquet_row_metadata(p, int(row))
        speed_user = speed_rpm
        fs_hz = own.get("fs_hz") if fs_hz is None else fs_hz
        speed_rpm = own.get("speed_rpm") if speed_rpm is None else speed_rpm
        bearing = own.get("bearing") if bearing is None else bearing
        unit = own.get("unit", unit) if unit == "g" else unit
        fault_type = own.get("fault_type", fault_type) if fault_type == "unknown" else fault_type
    if bearing is None or (speed_rpm is None and suffix not in (".csv", ".txt", ".parquet")):
        _missing_operating_point(p, speed_rpm, bearing)
    channels: dict = {}
    fs_given = None if fs_hz is None else positive_number("fs_hz", fs_hz, "Hz")
    if suffix == ".wav":
        x, name, fs_file = _wav_column(p, column)
        if x.dtype.kind in "iu" and canonical_unit(unit) in ("g", "m/s^2"):
            warnings.warn(
                f"'{p}' holds integer PCM samples (raw counts) but unit={unit!r}: the values are kept "
                "as stored; scale them to the unit yourself or pass unit='counts'",
                stacklevel=2,
            )
        if fs_given is not None and not math.isclose(fs_given, fs_file, rel_tol=1e-9):
            raise FrbdError(f"'{p}': fs_hz={fs_given:g} Hz does not match the WAV file's rate {fs_file:g} Hz")
        fs = fs_file
    else:
        if fs_given is None:
            raise FrbdError(f"'{p}': give the sampling rate fs_hz (Hz) for {suffix} files")
        fs = fs_given
        if suffix in (".csv", ".txt"):
            df = _csv_frame(p)
            speed_cols = {k: c for k, c in _speed_columns(df.columns).items() if c != column}
            sig_df = df.drop(columns=list(speed_cols.values())) if column is None and speed_cols else df
            x, name = _pick_column(sig_df, column, p)
            channels = {k: _pick_column(df, c, p)[0] for k, c in speed_cols.items() if c != name}
        elif suffix == ".npy":
            x, name = _npy_column(p, column)
        else:
            x, name, channels = _parquet_signal_and_speed(p, column, int(row))
            if "speed_trace_rpm" in channels and speed_user is None:
                speed_rpm = None  # a per-sample speed column, not a bearing-datasets row's speed
    rid = recording_id or (f"generic/{p.stem}" + (f"/{name}" if column is not None else ""))
    extra = {"speed_source": "user"}
    if channels:
        what = f"'{p}'"
        if speed_rpm is None:  # the mean speed of the file's own channels
            if "speed_trace_rpm" in channels:
                speed_rpm = float(np.mean(channels["speed_trace_rpm"]))
            else:
                from frbd_data.recordings.tachometer import mean_speed_rpm

                try:
                    speed_rpm = mean_speed_rpm(channels["tachometer"], fs)
                except FrbdError as exc:
                    raise FrbdError(f"{what}: {exc}") from None
            extra["speed_source"] = "measured"
        extra["speed_channels"] = sorted(channels)
    if speed_rpm is None or bearing is None:
        _missing_operating_point(p, speed_rpm, bearing)
    return Recording(
        signal=x,
        fs_hz=fs,
        speed_rpm=speed_rpm,
        bearing=_resolve_bearing(bearing),
        fault_type=fault_type,
        fault_size_mm=0.0 if fault_type == "normal" else math.nan,
        channel=name,
        sensor_location="unknown",
        unit=unit,
        dataset="generic",
        recording_id=rid,
        bearing_id=bearing_id or rid,
        source_file=str(p),
        label=p.stem,
        extra=extra,
        tachometer=channels.get("tachometer"),
        speed_trace_rpm=channels.get("speed_trace_rpm"),
    )


def _missing_operating_point(p: Path, speed_rpm, bearing) -> None:
    missing = [n for n, v in (("speed_rpm", speed_rpm), ("bearing", bearing)) if v is None]
    flags = {"speed_rpm": "--rpm", "bearing": "--bearing"}
    raise FrbdError(
        f"'{p}': give {' and '.join(missing)} ({', '.join(flags[m] for m in missing)}); "
        "the file does not carry them"
    )


def _parquet_signal_and_speed(p: Path, column, row: int) -> tuple[np.ndarray, str, dict]:
    """The signal column of a Parquet file and its speed channels (:data:`TACHOMETER_COLUMNS`,
    :data:`SPEED_TRACE_COLUMNS`), each read as :func:`_parquet_column` reads the signal."""
    import pyarrow.parquet as pq

    try:
        names = list(pq.ParquetFile(p).schema_arrow.names)
    except Exception:
        names = []  # _parquet_column reports the unreadable file
    table = "signal" in names  # a bearing-datasets table: one row per signal, speed_rpm is its speed
    speed_cols = _speed_columns([n for n in names if not (table and n.lower() == "speed_rpm")])
    speed_cols = {k: c for k, c in speed_cols.items() if c != column}
    if column is None and speed_cols:
        rest = [n for n in names if n not in speed_cols.values()]
        if len(rest) == 1:
            column = rest[0]
    x, name = _parquet_column(p, column, row)
    return x, name, {k: _parquet_column(p, c, row)[0] for k, c in speed_cols.items() if c != name}


# ---- dispatch ----------------------------------------------------------------------------
def dataset_of(path) -> str:
    """The loader ``load_recording(path, 'auto')`` picks: 'cwru', 'mfpt' or 'generic'.

    A .mat file is told apart by its variables (a one-line FrbdError when it is unreadable or of no
    known dataset); any other file is 'generic'.
    """
    p = _existing_file(path, "recording")
    return _sniff_mat(p) if p.suffix.lower() == ".mat" else "generic"


def _sniff_mat(path: Path) -> str:
    from scipy.io import whosmat

    try:
        names = [v[0] for v in whosmat(str(path))]
    except NotImplementedError:
        raise FrbdError(f"cannot read '{path}': MATLAB v7.3 (HDF5) .mat files are not supported") from None
    except MemoryError:
        raise
    except Exception as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrbdError(
            f"cannot read '{path}' as a MATLAB .mat file (unreadable or truncated): {reason}"
        ) from None
    if any(_CWRU_VAR.match(n) for n in names):
        return "cwru"
    if "bearing" in names or {"gs", "sr"} <= set(names):
        return "mfpt"
    raise FrbdError(
        f"cannot tell the dataset of '{path}': no CWRU arrays (X###_DE_time ...) nor MFPT struct "
        f"'bearing'; variables found: {', '.join(sorted(names)) or 'none'}"
    )


_LOADER_OPTIONS = {
    "cwru": {"file_number", "speed_rpm"},
    "mfpt": {"fault_type", "bearing", "speed_rpm"},
    "generic": {
        "fs_hz",
        "speed_rpm",
        "bearing",
        "column",
        "unit",
        "fault_type",
        "row",
        "recording_id",
        "bearing_id",
    },
}


def load_recording(path, dataset: str = "auto", channel: str = "auto", **kw) -> Recording:
    """Load one recording, choosing the loader by ``dataset`` or, for 'auto', by the file.

    Parameters
    ----------
    path : str or Path
    dataset : {'auto', 'cwru', 'mfpt', 'generic'}
        'auto': a .mat file holding ``X###_DE_time``-like arrays is CWRU, one holding a struct
        ``bearing`` is MFPT; other suffixes are generic.
    channel : str
        CWRU channel ('DE', 'FE', 'BA', 'auto'); for generic files a column ('auto' = the only
        one); must be 'auto' for MFPT.
    **kw
        Passed to the loader (keyword arguments that are None are dropped), e.g. ``speed_rpm``,
        ``fs_hz``, ``bearing`` for generic files.

    Raises
    ------
    UnknownNameError
        Unknown dataset.
    FrbdError
        As the loaders.
    """
    ds = str(dataset).strip().lower()
    if ds not in DATASETS:
        raise UnknownNameError("dataset", str(dataset), list(DATASETS))
    kw = {k: v for k, v in kw.items() if v is not None}
    p = _existing_file(path, "recording")
    if ds == "auto":
        ds = dataset_of(p)
    unused = sorted(set(kw) - _LOADER_OPTIONS[ds])
    if unused:
        raise FrbdError(
            f"option(s) {', '.join(unused)} do not apply to {ds} files ('{p.name}'); "
            f"{ds} options: {', '.join(sorted(_LOADER_OPTIONS[ds]))}"
        )
    if ds == "cwru":
        return load_cwru(p, channel, **kw)
    if ds == "mfpt":
        if str(channel).lower() not in ("auto", "vibration"):
            raise UnknownNameError("MFPT channel", str(channel), ["auto", "vibration"])
        return load_mfpt(p, **kw)
    if str(channel).lower() != "auto":
        kw.setdefault("column", int(channel) if str(channel).lstrip("-").isdigit() else channel)
    return load_generic(p, **kw)
