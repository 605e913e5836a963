"""Datasets built by bearing-datasets, read signal by signal as :class:`Recording` objects.

bearing-datasets (``bearing_datasets.build``) turns about 70 public datasets into one Parquet layout:
``manifest.json``, ``metadata.parquet`` (one row per signal, the columns of
``bearing_datasets.schema``) and ``signals/``. ``frbd sweep`` writes the same layout, so a sweep
folder opens here too. :func:`open_built` opens a build by folder or by name (in ``root``, else
bearing-datasets' own root: ``$BEARING_DATASETS_ROOT`` or the folder saved with
``bearing-datasets root``), selects signals with ``where`` terms (``"COLUMN=VALUE"``), and reads them
lazily, one at a time (a dataset never has to fit in RAM).

Each signal becomes a :class:`Recording` with

* the samples in m/s^2 when they are an acceleration (bearing-datasets' own conversion,
  ``Dataset.signal(id, unit="m/s^2")``, sensor sensitivity included), else as stored (V, counts,
  normalized, unknown);
* its own rate ``fs``, speed ``speed_rpm`` and bearing: a :class:`~frbd_data.bearings.KinematicBearing`
  named ``bearing_model`` with the signal's own fault orders ``ftf``, ``bpfo``, ``bpfi``, ``bsf``
  (no catalogue entry needed);
* the truth *for the bearing the sensor measures*, not the machine's label (see :func:`signal_labels`):
  a sensor at a healthy bearing of a machine whose fault is elsewhere (CWRU's fan-end sensor on a
  drive-end fault) has the truth 'normal', and each signal carries a scoring group
  (:data:`SCORING_GROUPS`) so that such sensors are scored apart from those at the fault.

What the Recording carries beyond its fields is in ``extra``: ``signal_id`` (bearing-datasets' id),
``acquisition_id`` (its ``recording_id``), ``machine_fault_type`` and ``machine_fault_location`` (the
dataset's labels of the machine), ``sensor_at_fault``, ``scoring_group``, ``quantity``,
``stored_unit``, ``speed_source`` and ``built_dataset`` (the folder).

A signal that cannot be diagnosed (no speed, no fault orders, a varying speed, a quantity that is
not a vibration, samples that cannot be read) never stops a batch: :meth:`BuiltDataset.iter_signals`
yields a :class:`BuiltSignal` whose ``error`` is the one-line reason and ``recording`` is None, with
the truth and group still set; :meth:`BuiltDataset.recording` raises that reason as
:class:`SignalError` (a :class:`~frbd_data.errors.FrbdError`).
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from frbd_data.bearings import Bearing, KinematicBearing
from frbd_data.errors import FrbdError, UnknownNameError, positive_number
from frbd_data.recordings.recording import Recording

__all__ = [
    "AT_FAULT",
    "HEALTHY_BEARING",
    "HEALTHY_MACHINE",
    "OFF_BEARING",
    "POSITION_UNKNOWN",
    "SCORING_GROUPS",
    "BuiltDataset",
    "BuiltSignal",
    "Condition",
    "SignalError",
    "local_cwru_spec",
    "open_built",
    "parse_where",
    "signal_labels",
]

#: Scoring group of a signal whose sensor is at the faulty part (``sensor_at_fault``): truth = the fault.
AT_FAULT = "sensor at the fault"
#: A sensor at a bearing of a faulty machine whose fault is elsewhere: truth 'normal' (that bearing).
HEALTHY_BEARING = "sensor at a healthy bearing"
#: A sensor at no bearing (base plate, frame ...) of a faulty machine: truth = the fault of the bearing
#: whose orders the signal carries ('normal' when they are not the faulty bearing's).
OFF_BEARING = "sensor away from the bearings"
#: Any sensor of a machine labelled 'normal'.
HEALTHY_MACHINE = "healthy machine"
#: A faulty machine where the sensor's or the fault's position is 'unknown': truth = the machine's fault.
POSITION_UNKNOWN = "sensor or fault position unknown"
#: Every scoring group, in reporting order.
SCORING_GROUPS: tuple[str, ...] = (AT_FAULT, HEALTHY_BEARING, OFF_BEARING, HEALTHY_MACHINE, POSITION_UNKNOWN)

#: Quantities read by default (vibration, or unknown but possibly vibration); select others with a
#: ``quantity=...`` where term (they are then per-signal errors: frbd diagnoses vibration).
VIBRATION_QUANTITIES = ("acceleration", "unknown")
#: Units a Recording can carry without conversion (raw vibration: diagnosable, not scaled).
_RAW_UNITS = ("V", "counts", "normalized", "unknown")
#: Speed profiles the diagnosers can use (they assume one shaft speed per signal).
_CONSTANT_SPEED = ("constant", "unknown")
_ORDER_KEYS = ("ftf", "bpfo", "bpfi", "bsf")
_OR_POSITIONS = ("3:00", "6:00", "12:00")
_KNOWN_LIMIT = 25  # names listed in an "unknown ..." message


class SignalError(FrbdError):
    """One signal of a build that cannot be read or diagnosed; ``signal_id`` and ``reason`` name it."""

    def __init__(self, signal_id: str, reason: str):
        self.signal_id, self.reason = str(signal_id), str(reason)
        super().__init__(f"{self.signal_id}: {self.reason}")


@dataclass(frozen=True)
class Condition:
    """One where term: ``column`` ``op`` (``'='`` or ``'!='``) any of ``values`` (text as given)."""

    column: str
    op: str
    values: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.column}{self.op}{','.join(self.values)}"


@dataclass(frozen=True)
class BuiltSignal:
    """One selected signal: its labels, and its Recording or the reason it has none.

    Attributes
    ----------
    signal_id : str
        bearing-datasets' id of the signal ('<recording_id>/<channel>').
    truth : str
        Fault type of the bearing the sensor measures (see :func:`signal_labels`).
    scoring_group : str
        One of :data:`SCORING_GROUPS`.
    machine_fault_type : str
        The dataset's ``fault_type`` of the machine.
    row : dict
        The signal's metadata row.
    dataset : str
        The build's name.
    extra : dict
        The label keys a Recording of this signal has in its ``extra`` (``signal_id``,
        ``acquisition_id``, ``machine_fault_type``, ``machine_fault_location``, ``sensor_at_fault``,
        ``scoring_group``), also when it has none.
    recording : Recording or None
        None exactly when ``error`` is set.
    error : str or None
        One-line reason the signal cannot be diagnosed.
    """

    signal_id: str
    truth: str
    scoring_group: str
    machine_fault_type: str
    row: dict
    dataset: str = ""
    extra: dict = field(default_factory=dict)
    recording: Recording | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the signal was read into a Recording."""
        return self.error is None

    @property
    def recording_id(self) -> str:
        """The id its Recording has (or would have): '<dataset>/<signal_id>'."""
        return f"{self.dataset}/{self.signal_id}"

    @property
    def file(self) -> str:
        """The dataset's source file of the signal (``source_file``), else the signal id."""
        return str(self.row.get("source_file") or self.signal_id)

    @property
    def label(self) -> str:
        """The dataset's own label (``native_label``)."""
        return str(self.row.get("native_label", ""))


# ---- where terms ---------------------------------------------------------------------------
def parse_where(where: str | Iterable[str] | Mapping | None) -> list[Condition]:
    """Where terms as :class:`Condition` objects.

    Parameters
    ----------
    where : str, iterable of str, mapping or None
        ``"COLUMN=VALUE"`` or ``"COLUMN!=VALUE"`` terms, AND-ed; ``VALUE`` may list alternatives
        separated by commas (``"fault_type=inner,outer"``). A mapping ``{column: value or list}``
        means ``column=value``.

    Returns
    -------
    list of Condition

    Raises
    ------
    FrbdError
        A term without ``=``, or with an empty column or value.
    """
    if where is None:
        return []
    if isinstance(where, Condition):
        return [where]
    if isinstance(where, Mapping):
        out = []
        for col, v in where.items():
            vals = v if isinstance(v, (list, tuple, set, frozenset)) else [v]
            out.append(Condition(str(col), "=", tuple(str(x) for x in vals)))
        return out
    terms = [where] if isinstance(where, str) else list(where)
    out = []
    for term in terms:
        if isinstance(term, Condition):
            out.append(term)
            continue
        text = str(term).strip()
        col, op, value = text.partition("!=")
        if not op:
            col, op, value = text.partition("=")
        col, value = col.strip(), value.strip()
        if not op or not col or not value:
            raise FrbdError(
                f"where term {text!r} must be COLUMN=VALUE or COLUMN!=VALUE (e.g. fault_type=inner, "
                "channel!=BA, fault_type=inner,outer)"
            )
        out.append(Condition(col, op, tuple(v.strip() for v in value.split(",") if v.strip())))
    return out


def _unknown(kind: str, name: str, known: Sequence[str], context: str = "") -> UnknownNameError:
    """UnknownNameError with close matches from all of ``known``, listing at most a few of them;
    ``context`` follows the name ("unknown build 'x' in '/data'. Did you mean ...")."""
    known = [str(k) for k in known]
    exc = UnknownNameError(kind, name, known)
    if len(known) > _KNOWN_LIMIT or context:
        close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.4)
        hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        shown = ", ".join(known[:_KNOWN_LIMIT])
        more = f", ... ({len(known)} in all)" if len(known) > _KNOWN_LIMIT else ""
        exc.message = f"unknown {kind} {name!r}{context}.{hint} Known: {shown}{more}."
        exc.args = (exc.message,)
    return exc


_TRUE, _FALSE = ("true", "1", "yes", "y", "t"), ("false", "0", "no", "n", "f")


def _term_mask(meta: pd.DataFrame, cond: Condition) -> np.ndarray:
    """Rows of ``meta`` matching one term, comparing as the column's type (bool, number, text)."""
    col = meta[cond.column]
    if pd.api.types.is_bool_dtype(col):
        wanted = []
        for v in cond.values:
            low = v.lower()
            if low not in _TRUE + _FALSE:
                raise FrbdError(f"where {cond}: {cond.column} is True/False, {v!r} is neither")
            wanted.append(low in _TRUE)
        mask = col.isin(wanted).to_numpy()
    elif pd.api.types.is_numeric_dtype(col):
        nums = []
        for v in cond.values:
            try:
                nums.append(float(v))
            except ValueError:
                raise FrbdError(f"where {cond}: {cond.column} holds numbers, {v!r} is not one") from None
        x = col.to_numpy(dtype=float)
        mask = np.zeros(len(x), dtype=bool)
        for n in nums:
            mask |= np.isclose(x, n, rtol=1e-9, atol=0.0) | (np.isnan(x) & math.isnan(n))
    else:
        text = col.astype(str)
        present = set(text)
        for v in cond.values:
            if v not in present:
                raise _unknown(f"{cond.column} value", v, sorted(present))
        mask = text.isin(cond.values).to_numpy()
    return ~mask if cond.op == "!=" else mask


def _select(meta: pd.DataFrame, conditions: Sequence[Condition], what: str) -> np.ndarray:
    """Rows matching every condition; one-line errors for unknown columns and empty selections."""
    mask = np.ones(len(meta), dtype=bool)
    counts = []
    for cond in conditions:
        if cond.column not in meta.columns:
            raise UnknownNameError("metadata column", cond.column, list(meta.columns))
        m = _term_mask(meta, cond)
        if not m.any():  # a number or a True/False no signal has: say which values there are
            values = pd.unique(meta[cond.column])
            shown = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values[:10])
            raise FrbdError(
                f"no signal of {what} matches {cond}: {cond.column} is {shown}"
                f"{f', ... ({len(values)} values)' if len(values) > 10 else ''}"
            )
        counts.append(f"{cond}: {int(m.sum())}")
        mask &= m
    if conditions and not mask.any():
        raise FrbdError(
            f"no signal of {what} matches {' and '.join(str(c) for c in conditions)} (signals matching "
            f"each term: {'; '.join(counts)})"
        )
    return mask


# ---- labels ---------------------------------------------------------------------------------
def _contains(a: str, b: str) -> bool:
    """bearing-datasets' rule: location ``a`` is ``b`` or contains it (the motor supply excepted)."""
    return a == b or (b.startswith(a + "_") and not b.endswith("_supply"))


def _at(sensor: str, fault: str) -> bool:
    return (
        sensor != "unknown"
        and fault not in ("none", "unknown")
        and (_contains(sensor, fault) or _contains(fault, sensor))
    )


def _is_bearing_location(location: str) -> bool:
    """True for locations that name a bearing (motor_bearing_de, test_bearing, support_bearing ...)."""
    return "bearing" in str(location).split("_")


def _orders_key(row: Mapping) -> tuple | None:
    try:
        vals = tuple(round(float(row[k]), 6) for k in _ORDER_KEYS)
    except (KeyError, TypeError, ValueError):
        return None
    return None if any(math.isnan(v) for v in vals) else vals


def signal_labels(meta: pd.DataFrame) -> pd.DataFrame:
    """The truth of every signal for the bearing its sensor measures, and its scoring group.

    The dataset labels the machine (``fault_type`` at ``fault_location``); a sensor sees the bearing
    it is on. Per signal, in this order:

    1. machine 'normal' -> 'normal', group :data:`HEALTHY_MACHINE`;
    2. ``sensor_at_fault`` -> the fault parts at the sensor's location (all of ``fault_type`` when
       the locations do not say which), group :data:`AT_FAULT`;
    3. sensor or fault position 'unknown' -> the machine's ``fault_type``, group :data:`POSITION_UNKNOWN`;
    4. sensor at a bearing (its location names one: motor_bearing_nde, support_bearing ...) -> 'normal'
       for that bearing, group :data:`HEALTHY_BEARING`;
    5. sensor at no bearing (base, frame, motor ...) -> the machine's ``fault_type``, since its fault
       orders are the tested bearing's (bearing-datasets' ``bpfo``: "of the test bearing"); 'normal'
       when they differ from those of the recording's signals at the fault (they then describe another
       bearing); group :data:`OFF_BEARING`.

    Parameters
    ----------
    meta : DataFrame of n rows
        bearing-datasets metadata: ``fault_type``, ``fault_location``, ``sensor_location``; optional
        ``sensor_at_fault`` (computed from the locations when absent), ``recording_id`` and the
        fault orders.

    Returns
    -------
    DataFrame of n rows (same index)
        ``truth``, ``truth_location`` (fault location of the truth, 'none' for normal),
        ``scoring_group``, ``machine_fault_type``, ``machine_fault_location``, ``sensor_at_fault``.
    """
    n = len(meta)
    ft = meta["fault_type"].astype(str).tolist() if "fault_type" in meta else ["unknown"] * n
    fl = meta["fault_location"].astype(str).tolist() if "fault_location" in meta else ["unknown"] * n
    sl = meta["sensor_location"].astype(str).tolist() if "sensor_location" in meta else ["unknown"] * n
    computed = [any(_at(s, f) for f in loc.split("+")) for s, loc in zip(sl, fl, strict=True)]
    given = meta["sensor_at_fault"].tolist() if "sensor_at_fault" in meta else [None] * n
    at = [bool(g) if isinstance(g, (bool, np.bool_)) else c for g, c in zip(given, computed, strict=True)]
    rec_ids = (
        meta["recording_id"].astype(str).tolist() if "recording_id" in meta else [str(i) for i in range(n)]
    )
    rows = meta.to_dict("records")
    faulty_orders: dict[str, set] = {}  # recording -> fault orders of its signals at the fault
    for rid, a, row in zip(rec_ids, at, rows, strict=True):
        key = _orders_key(row)
        if a and key is not None:
            faulty_orders.setdefault(rid, set()).add(key)
    out = []
    for i in range(n):
        machine, loc, sensor = ft[i], fl[i], sl[i]
        if machine == "normal":
            truth, where, group = "normal", "none", HEALTHY_MACHINE
        elif at[i]:
            types, locs = machine.split("+"), loc.split("+")
            parts = (
                [(t, p) for t, p in zip(types, locs, strict=True) if _at(sensor, p)]
                if len(types) == len(locs)
                else []
            )
            truth, where = (
                ("+".join(t for t, _ in parts), "+".join(p for _, p in parts)) if parts else (machine, loc)
            )
            group = AT_FAULT
        elif sensor == "unknown" or "unknown" in loc.split("+"):
            truth, where, group = machine, loc, POSITION_UNKNOWN
        elif _is_bearing_location(sensor):
            truth, where, group = "normal", "none", HEALTHY_BEARING
        else:
            known = faulty_orders.get(rec_ids[i])
            other = known is not None and _orders_key(rows[i]) not in known
            truth, where = ("normal", "none") if other else (machine, loc)
            group = OFF_BEARING
        out.append((truth, where, group, machine, loc, at[i]))
    cols = ["truth", "truth_location", "scoring_group", "machine_fault_type", "machine_fault_location"]
    return pd.DataFrame(out, columns=[*cols, "sensor_at_fault"], index=meta.index)


# ---- opening a build --------------------------------------------------------------------------
def _builds_in(root: Path) -> list[str]:
    try:
        return sorted(p.parent.name for p in root.glob("*/manifest.json"))
    except OSError:
        return []


def _resolve(name_or_dir, root) -> Path:
    """The folder of a build given by folder or by name (in ``root`` or bearing-datasets' root)."""
    from bearing_datasets.dataset import get_root

    text = str(name_or_dir).strip()
    if not text:
        raise FrbdError("no dataset given: a bearing-datasets build folder or the name of a build")
    p = Path(text).expanduser()
    if p.is_dir():
        if (p / "manifest.json").is_file():
            return p
        inside = _builds_in(p)
        if inside:
            raise FrbdError(
                f"'{p}' is not a bearing-datasets build (no manifest.json) but holds builds "
                f"{', '.join(inside[:8])}{' ...' if len(inside) > 8 else ''}: give one of them, with "
                f"'{p}' as the root"
            )
        hint = " (an unfinished frbd sweep: rerun it to complete)" if (p / ".frbd-sweep").exists() else ""
        raise FrbdError(f"'{p}' is not a bearing-datasets build: no manifest.json{hint}")
    if p.exists():
        raise FrbdError(f"'{p}' is a file, not a bearing-datasets build folder")
    if root is not None and str(root).strip():
        base, origin = Path(root).expanduser(), "--root"
        if not base.is_dir():
            raise FrbdError(f"datasets root '{base}' does not exist or is not a folder")
    else:
        base, origin = get_root()
        if base is None:
            looks_like_path = os.sep in text or "/" in text or text.startswith(".")
            if looks_like_path:
                raise FrbdError(f"folder '{p}' does not exist")
            raise FrbdError(
                f"cannot find the build {text!r}: no datasets root (give root / --root ROOT, set "
                "$BEARING_DATASETS_ROOT, or run `bearing-datasets root FOLDER` once), or give the folder"
            )
    path = base / text
    if (path / "manifest.json").is_file():
        return path
    built = _builds_in(base)
    if not built:
        raise FrbdError(
            f"no dataset is built in '{base}' (root from {origin}): build one with `bearing-datasets build "
            f"NAME --root {base}`, or give the folder of a build"
        )
    raise _unknown("build", text, built, f" in '{base}' (root from {origin})")


def open_built(
    name_or_dir,
    *,
    root=None,
    where: str | Iterable[str] | Mapping | None = None,
    quantities: Sequence[str] | None = VIBRATION_QUANTITIES,
) -> BuiltDataset:
    """Open a bearing-datasets build (or an ``frbd sweep`` folder) and select signals.

    Parameters
    ----------
    name_or_dir : str or Path
        The folder of a build (it holds ``manifest.json``), or the name of a build in ``root``.
    root : str or Path, optional
        Folder of the builds; default bearing-datasets' own (``$BEARING_DATASETS_ROOT``, else the
        folder saved with ``bearing-datasets root``), as ``bearing_datasets.open()`` resolves it.
    where : str, iterable of str or mapping, optional
        ``"COLUMN=VALUE"`` / ``"COLUMN!=VALUE"`` terms, AND-ed (see :func:`parse_where`); values are
        compared as the column's type (``fs=12000`` matches 12000.0, ``sensor_at_fault=true``).
    quantities : sequence of str or None
        Quantities selected when ``where`` does not name ``quantity`` (default acceleration and
        unknown: the vibration signals); None selects every signal. The others are counted in
        :attr:`BuiltDataset.excluded`.

    Returns
    -------
    BuiltDataset

    Raises
    ------
    FrbdError
        Missing folder, no build of that name, no root, a bad where term, an empty selection.
    UnknownNameError
        Unknown build name (with the builds of the root), unknown column (listing the columns) or
        unknown text value of a column (with close matches).
    """
    return BuiltDataset(_resolve(name_or_dir, root), where=where, quantities=quantities)


class BuiltDataset:
    """A bearing-datasets build with selected signals, read one at a time as Recordings.

    Attributes
    ----------
    path : Path
        The build's folder.
    name : str
        The build's dataset name (``manifest['dataset']``).
    metadata : DataFrame of n_selected rows
        The selected signals' metadata rows (bearing-datasets columns), in the build's order.
    labels : DataFrame of n_selected rows, indexed by signal_id
        :func:`signal_labels` of the selection: ``truth``, ``truth_location``, ``scoring_group``,
        ``machine_fault_type``, ``machine_fault_location``, ``sensor_at_fault``.
    where : list of Condition
        The where terms applied.
    excluded : dict
        Quantity -> number of signals left out by the default ``quantities`` selection.
    n_signals_total : int
        Signals in the whole build.
    """

    def __init__(self, path, *, where=None, quantities: Sequence[str] | None = VIBRATION_QUANTITIES) -> None:
        import warnings

        from bearing_datasets import Dataset

        self.path = Path(path)
        if not (self.path / "manifest.json").is_file():
            raise FrbdError(f"'{self.path}' is not a bearing-datasets build: no manifest.json")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # an old build's renamed columns: read with today's names
                self._ds = Dataset(self.path)
                meta = self._ds.metadata()
        except (OSError, ValueError, KeyError) as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise FrbdError(f"cannot read the build '{self.path}': {reason}") from None
        self.name = str(self._ds.name)
        self.n_signals_total = len(meta)
        self.where = parse_where(where)
        mask = _select(meta, self.where, self.name)
        self.excluded: dict[str, int] = {}
        if (
            quantities is not None
            and "quantity" in meta
            and not any(c.column == "quantity" for c in self.where)
        ):
            q = meta["quantity"].astype(str)
            keep = q.isin(list(quantities)).to_numpy()
            self.excluded = {k: int(v) for k, v in q[mask & ~keep].value_counts().sort_index().items()}
            if mask.any() and not (mask & keep).any():
                raise FrbdError(
                    f"no {' or '.join(quantities)} signal in {self.name} "
                    f"({', '.join(f'{k}: {v}' for k, v in self.excluded.items())} signals): select others "
                    "with a where term quantity=..."
                )
            mask &= keep
        if not mask.any():
            raise FrbdError(f"{self.name} ('{self.path}') has no signals")
        self._speed_rows, self._speed_meta = _speed_channel_rows(meta)
        self.metadata = meta[mask].reset_index(drop=True)
        self.labels = signal_labels(self.metadata).set_index(self.metadata["signal_id"].astype(str))
        self._names = self._bearing_names(self.metadata)
        self._ids = self.metadata["signal_id"].astype(str).tolist()
        self._index = {sid: i for i, sid in enumerate(self._ids)}

    def __len__(self) -> int:
        return len(self._ids)

    def __repr__(self) -> str:
        return f"<BuiltDataset {self.name}: {len(self)} of {self.n_signals_total} signals>"

    @property
    def signal_ids(self) -> list[str]:
        """Ids of the selected signals, in the build's order."""
        return list(self._ids)

    def group_counts(self) -> dict[str, int]:
        """Number of selected signals per scoring group (groups without signals left out)."""
        counts = self.labels["scoring_group"].value_counts()
        return {g: int(counts[g]) for g in SCORING_GROUPS if g in counts}

    @staticmethod
    def _bearing_names(meta: pd.DataFrame) -> dict[int, str]:
        """Bearing name per row: ``bearing_model``, made unique where one model has several orders."""
        models = (
            meta["bearing_model"].astype(str)
            if "bearing_model" in meta
            else pd.Series(["unknown"] * len(meta))
        )
        keys = [_orders_key(r) for r in meta.to_dict("records")]
        by_model: dict[str, set] = {}
        for m, k in zip(models, keys, strict=True):
            by_model.setdefault(m, set()).add(k)
        out = {}
        for i, (m, k) in enumerate(zip(models, keys, strict=True)):
            ambiguous = len(by_model[m]) > 1 and k is not None
            out[i] = f"{m} (bpfo {k[1]:.5g}, bpfi {k[2]:.5g})" if ambiguous else m
        return out

    # ---- choosing one signal ----------------------------------------------------------------
    def find_signal(self, signal: str | None = None, channel: str | None = None) -> str:
        """The id of the one signal a user names.

        Parameters
        ----------
        signal : str, optional
            A signal id ('<recording_id>/<channel>'), or a recording id: then ``channel`` picks the
            signal, or without it the recording's one signal at the fault.
        channel : str, optional
            Channel name ('auto' or None: not given).

        Returns
        -------
        str
            The signal id.

        Raises
        ------
        UnknownNameError
            Unknown signal, recording or channel (with close matches).
        FrbdError
            The names match several signals, or a signal outside the where selection.
        """
        channel = (
            None if channel is None or str(channel).strip().lower() in ("", "auto") else str(channel).strip()
        )
        meta = self.metadata
        if signal is None:
            rows = meta if channel is None else meta[meta["channel"].astype(str) == channel]
            if channel is not None and rows.empty:
                raise _unknown("channel", channel, sorted(set(meta["channel"].astype(str))))
            return self._only(rows, "selected")
        sid = str(signal).strip()
        if sid in self._index:
            if channel is not None and str(meta.iloc[self._index[sid]]["channel"]) != channel:
                raise FrbdError(
                    f"signal {sid!r} is channel {meta.iloc[self._index[sid]]['channel']}, not {channel}"
                )
            return sid
        rows = meta[meta["recording_id"].astype(str) == sid] if "recording_id" in meta else meta.iloc[:0]
        if not rows.empty:
            if channel is not None:
                hit = rows[rows["channel"].astype(str) == channel]
                if hit.empty:
                    raise _unknown(
                        f"channel of recording {sid!r}", channel, rows["channel"].astype(str).tolist()
                    )
                return str(hit["signal_id"].iloc[0])
            if len(rows) == 1:
                return str(rows["signal_id"].iloc[0])
            at = rows[self.labels.loc[rows["signal_id"].astype(str), "scoring_group"].to_numpy() == AT_FAULT]
            if len(at) == 1:
                return str(at["signal_id"].iloc[0])
            raise FrbdError(
                f"recording {sid!r} has {len(rows)} signals ({', '.join(rows['signal_id'].astype(str))}): "
                "choose one with a channel or its signal id"
            )
        everything = self._ds.metadata()["signal_id"].astype(str)
        if sid in set(everything):
            terms = " and ".join(str(c) for c in self.where) or "the default quantity selection"
            raise FrbdError(f"signal {sid!r} of {self.name} is not selected by {terms}")
        raise _unknown(f"signal of {self.name}", sid, self._ids)

    def _only(self, rows: pd.DataFrame, what: str) -> str:
        if len(rows) == 1:
            return str(rows["signal_id"].iloc[0])
        ids = rows["signal_id"].astype(str).tolist()
        shown = ", ".join(ids[:4]) + (", ..." if len(ids) > 4 else "")
        raise FrbdError(
            f"{len(rows)} signals of {self.name} are {what} ({shown}): "
            "name one (a signal id, or a recording id and a channel) or narrow the where terms"
        )

    # ---- reading ------------------------------------------------------------------------------
    def recording(
        self,
        signal_id: str,
        *,
        speed_rpm: float | None = None,
        bearing: Bearing | KinematicBearing | None = None,
    ) -> Recording:
        """One selected signal as a :class:`Recording` (samples read now).

        Parameters
        ----------
        signal_id : str
        speed_rpm : float, optional
            Shaft speed in rpm, replacing the dataset's (``extra['speed_source']`` becomes 'user').
        bearing : Bearing or KinematicBearing, optional
            Replaces the bearing made from the signal's fault orders.

        Raises
        ------
        UnknownNameError
            ``signal_id`` is not a selected signal (with close matches).
        SignalError
            The signal cannot be read or diagnosed (the reason in one line).
        """
        i = self._index.get(str(signal_id))
        if i is None:
            raise _unknown(f"signal of {self.name}", str(signal_id), self._ids)
        return self._read(i, speed_rpm=speed_rpm, bearing=bearing)

    def iter_signals(self) -> Iterator[BuiltSignal]:
        """Every selected signal, read one at a time: a :class:`BuiltSignal` with its Recording, or
        with ``error`` (the one-line reason) and no Recording when it cannot be diagnosed.

        Never raises for one signal; the samples of one signal at a time are in memory.
        """
        for i in range(len(self._ids)):
            yield self._signal(i)

    def iter_recordings(self) -> Iterator[list[BuiltSignal]]:
        """The selected signals grouped by ``recording_id`` (the recordings in the order they first
        appear, their signals in stored order), one recording at a time: what a machine-level
        diagnosis reads (:func:`~frbd_data.recordings.machine.machines_of_built`)."""
        meta = self.metadata
        if "recording_id" in meta:
            rids = meta["recording_id"].astype(str).tolist()
        else:
            rids = [sid.rsplit("/", 1)[0] for sid in self._ids]
        groups: dict[str, list[int]] = {}
        for i, rid in enumerate(rids):
            groups.setdefault(rid, []).append(i)
        for idx in groups.values():
            yield [self._signal(i) for i in idx]

    def _signal(self, i: int) -> BuiltSignal:
        sid = self._ids[i]
        lab = self.labels.iloc[i]
        row = _plain_row(self.metadata.iloc[i])
        base = {
            "signal_id": sid,
            "truth": str(lab["truth"]),
            "scoring_group": str(lab["scoring_group"]),
            "machine_fault_type": str(lab["machine_fault_type"]),
            "row": row,
            "dataset": self.name,
            "extra": _label_extra(sid, row, lab),
        }
        try:
            return BuiltSignal(**base, recording=self._read(i))
        except SignalError as exc:
            return BuiltSignal(**base, error=exc.reason)

    def recordings(self) -> Iterator[Recording]:
        """Every selected signal as a Recording, one at a time; the first that cannot be diagnosed
        raises its :class:`SignalError` (use :meth:`iter_signals` to go on past it)."""
        for i in range(len(self._ids)):
            yield self._read(i)

    def _read(self, i: int, *, speed_rpm=None, bearing=None) -> Recording:
        row = self.metadata.iloc[i]
        sid = self._ids[i]
        lab = self.labels.iloc[i]
        try:
            return self._build(i, row, lab, speed_rpm, bearing)
        except SignalError:
            raise
        except (FrbdError, UnknownNameError, ValueError, TypeError, KeyError, OSError) as exc:
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            prefix = f"{self.name}/{sid}: "
            raise SignalError(sid, text.removeprefix(prefix)) from None

    def _build(self, i: int, row: pd.Series, lab: pd.Series, speed_rpm, bearing) -> Recording:
        sid = self._ids[i]
        get = row.get
        quantity = str(get("quantity", "unknown"))
        stored = str(get("unit", "unknown"))
        if quantity not in VIBRATION_QUANTITIES:
            raise SignalError(
                sid, f"quantity {quantity!r} ({stored}) is not a vibration: frbd diagnoses accelerations"
            )
        profile = str(get("speed_profile", "constant"))
        channels = self._speed_channels(row)
        if speed_rpm is None and profile not in _CONSTANT_SPEED and not channels:
            raise SignalError(
                sid,
                f"speed_profile {profile!r} without a tachometer or speed channel: frbd's diagnosers need "
                "one constant shaft speed per signal, or the shaft angle to order-track it",
            )
        given = get("speed_rpm")
        no_speed = given is None or pd.isna(pd.to_numeric(pd.Series([given]), errors="coerce").iloc[0])
        if speed_rpm is None and channels and no_speed:
            speed, source = _channels_mean_rpm(channels, float(get("fs")), sid), "measured"
        elif speed_rpm is None:
            speed = _number(get("speed_rpm"), "speed_rpm", "rpm", sid)
            source = "dataset"
        else:
            speed, source = positive_number("speed_rpm", speed_rpm, "rpm"), "user"
        fs = _number(get("fs"), "fs", "Hz", sid)
        if bearing is None:
            missing = [k for k in _ORDER_KEYS if k not in row.index]
            if missing:
                raise SignalError(sid, f"no fault orders: the build has no {', '.join(missing)} column")
            orders = {k: _number(get(k), k, "shaft orders", sid) for k in _ORDER_KEYS}
            bearing = KinematicBearing(
                self._names[i],
                **orders,
                source=f"fault orders of {self.name}'s metadata (bpfo, bpfi, bsf, ftf)",
            )
        x, unit = self._samples(sid, quantity, stored)
        truth = str(lab["truth"])
        size = float(pd.to_numeric(get("fault_size_mm"), errors="coerce")) if truth != "normal" else 0.0
        or_pos = str(get("or_position", ""))
        load = get("load")
        load_unit = str(get("load_unit", ""))
        extra = {
            **_label_extra(sid, row, lab),
            "quantity": quantity,
            "stored_unit": stored,
            "speed_source": source,
            "built_dataset": str(self.path),
        }
        if truth != "normal" and "fault_origin" in row.index:
            extra["fault_origin"] = str(get("fault_origin"))
        if load is not None and load_unit and load_unit != "hp":
            extra["load"], extra["load_unit"] = load, load_unit
        return Recording(
            signal=x,
            fs_hz=fs,
            speed_rpm=speed,
            bearing=bearing,
            fault_type=truth,
            fault_size_mm=size,
            fault_location=str(lab["truth_location"]),
            or_position=or_pos if truth == "outer" and or_pos in _OR_POSITIONS else "",
            load_hp=float(load) if load_unit == "hp" and load is not None and not pd.isna(load) else None,
            channel=str(get("channel", "")),
            sensor_location=str(get("sensor_location", "unknown")),
            unit=unit,
            dataset=self.name,
            recording_id=f"{self.name}/{sid}",
            bearing_id=str(get("bearing_id", get("recording_id", sid))),
            source_file=str(get("source_file", "")),
            label=str(get("native_label", "")),
            extra=extra if not channels else {**extra, "speed_channels": sorted(channels)},
            tachometer=channels.get("tachometer"),
            speed_trace_rpm=channels.get("speed_trace_rpm"),
        )

    def _speed_channels(self, row: pd.Series) -> dict[str, np.ndarray]:
        """The tachometer (quantity 'tachometer') and speed trace (quantity 'speed', read in rpm)
        recorded with this signal: the signals of its acquisition (``recording_id``) with its rate and
        length, which order tracking uses (:mod:`classify.features.order_tracking`)."""
        rid = str(row.get("recording_id", ""))
        out: dict[str, np.ndarray] = {}
        for field_name, sid2 in self._speed_rows.get(rid, {}).items():
            other = self._speed_meta.get(sid2, {})
            if other.get("fs") != row.get("fs") or other.get("n_samples") != row.get("n_samples"):
                continue
            unit = "rpm" if field_name == "speed_trace_rpm" else None
            try:
                out[field_name] = self._ds.signal(sid2, unit=unit, dtype=np.float64)
            except ValueError:
                continue  # a speed in a unit bearing-datasets cannot convert to rpm: not used
        return out

    def _samples(self, sid: str, quantity: str, stored: str) -> tuple[np.ndarray, str]:
        """The samples in m/s^2 (bearing-datasets' conversion) or, when that is impossible, raw."""
        try:
            return self._ds.signal(sid, unit="m/s^2", dtype=np.float64), "m/s^2"
        except ValueError as exc:
            if stored in _RAW_UNITS:
                return self._ds.signal(sid, dtype=np.float64), stored
            if stored == "mV":
                return self._ds.signal(sid, unit="V", dtype=np.float64), "V"
            reason = str(exc).strip().splitlines()[0].removeprefix(f"{sid}: ")
            raise SignalError(sid, f"cannot read it in m/s^2: {reason}") from None


def _speed_channel_rows(meta: pd.DataFrame) -> tuple[dict[str, dict[str, str]], dict[str, dict]]:
    """The speed channels of a build's acquisitions: recording_id -> {'tachometer': signal_id,
    'speed_trace_rpm': signal_id}, and signal_id -> {'fs', 'n_samples'} of those signals."""
    if "quantity" not in meta or "recording_id" not in meta:
        return {}, {}
    rows: dict[str, dict[str, str]] = {}
    info: dict[str, dict] = {}
    q = meta["quantity"].astype(str)
    for quantity, field_name in (("tachometer", "tachometer"), ("speed", "speed_trace_rpm")):
        for _, r in meta[q == quantity].iterrows():
            sid = str(r["signal_id"])
            rows.setdefault(str(r["recording_id"]), {}).setdefault(field_name, sid)
            info[sid] = {"fs": r.get("fs"), "n_samples": r.get("n_samples")}
    return rows, info


def _channels_mean_rpm(channels: dict, fs_hz: float, sid: str) -> float:
    """Mean speed of a signal's speed channels: the trace's mean, else the tachometer's."""
    if "speed_trace_rpm" in channels:
        return positive_number("speed_rpm", float(np.mean(channels["speed_trace_rpm"])), "rpm")
    from frbd_data.recordings.tachometer import mean_speed_rpm

    try:
        return mean_speed_rpm(channels["tachometer"], fs_hz)
    except FrbdError as exc:
        raise SignalError(sid, str(exc)) from None


def _number(value, name: str, unit: str, sid: str) -> float:
    """``value`` as a finite float > 0, or a SignalError saying the build does not give it."""
    if value is None:
        raise SignalError(
            sid, f"{name} is not known (the build has no {name} column): give it to diagnose it"
        )
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SignalError(sid, f"{name} is {value!r}, not a number in {unit}") from None
    if math.isnan(v):
        raise SignalError(sid, f"{name} is not known (NaN in the metadata): give it to diagnose it")
    if not math.isfinite(v) or v <= 0:
        raise SignalError(sid, f"{name} must be a finite number > 0 {unit}, got {v:g}")
    return v


def _label_extra(sid: str, row, lab: pd.Series) -> dict:
    """The label keys of a signal's ``extra`` (see :class:`BuiltSignal`)."""
    return {
        "signal_id": sid,
        "acquisition_id": str(row.get("recording_id", sid)),
        "machine_fault_type": str(lab["machine_fault_type"]),
        "machine_fault_location": str(lab["machine_fault_location"]),
        "sensor_at_fault": bool(lab["sensor_at_fault"]),
        "scoring_group": str(lab["scoring_group"]),
    }


def _plain_row(row: pd.Series) -> dict:
    out = {}
    for k, v in row.items():
        if isinstance(v, np.generic):
            v = v.item()
        out[str(k)] = v
    return out


# ---- a private build of local CWRU files ----------------------------------------------------------
_LOCAL_CWRU_BUILDER = '''"""bearing-datasets' CWRU builder, on the files listed in files.csv beside it."""
import importlib.util
from pathlib import Path

import bearing_datasets

_path = Path(bearing_datasets.__file__).parent / "datasets" / "cwru" / "builder.py"
_spec = importlib.util.spec_from_file_location("_bd_cwru_builder", _path)
_cwru = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_cwru)
_cwru.FILES = Path(__file__).with_name("files.csv")
CHANNELS = _cwru.CHANNELS
recordings = _cwru.recordings
'''


def local_cwru_spec(
    spec_dir, cwru_dir, *, name: str = "cwru_local", files: Iterable[str] | None = None
) -> int:
    """Write a private bearing-datasets dataset spec for CWRU .mat files already on disk.

    bearing-datasets builds CWRU by downloading it; a user who has the files (or some of them)
    builds them offline instead: ``spec_dir`` gets a ``dataset.yaml`` with a ``type: local`` source
    pointing at ``cwru_dir``, bearing-datasets' own CWRU metadata columns, its file table
    restricted to the files present (and to ``files`` when given), and a builder that runs
    bearing-datasets' own CWRU builder on them. Build it with
    ``bearing_datasets.build(spec_dir, root=ROOT)``, then open it with :func:`open_built`.

    Returns
    -------
    int
        The number of files of the spec.

    Raises
    ------
    FrbdError
        No file of bearing-datasets' CWRU table is in ``cwru_dir`` (among ``files``).
    """
    import csv

    import bearing_datasets
    import yaml

    cwru_dir, spec_dir = Path(cwru_dir), Path(spec_dir)
    pkg = Path(bearing_datasets.__file__).parent / "datasets" / "cwru"
    with open(pkg / "files.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    wanted = None if files is None else {str(f) for f in files}
    present = [
        r for r in rows if (cwru_dir / r["file"]).is_file() and (wanted is None or r["file"] in wanted)
    ]
    if not present:
        raise FrbdError(f"no file of bearing-datasets' CWRU table in '{cwru_dir}'")
    spec = yaml.safe_load((pkg / "dataset.yaml").read_text(encoding="utf-8"))
    spec.update(
        name=name,
        sources=[{"type": "local", "path": str(cwru_dir.resolve()), "include": "*.mat"}],
        files="files.csv:file",
    )
    spec_dir.mkdir(parents=True, exist_ok=True)
    (spec_dir / "dataset.yaml").write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    (spec_dir / "builder.py").write_text(_LOCAL_CWRU_BUILDER, encoding="utf-8")
    with open(spec_dir / "files.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(present)
    return len(present)
