"""Diagnose recordings and score the diagnoses: per-recording table, accuracy, confusion matrix.

:func:`diagnose_recording` cuts one :class:`~frbd_data.recordings.Recording` into windows of
``window_s`` seconds (no overlap; the same duration for every file, so every SES has the same
resolution ``1 / window_s`` Hz) and runs the rule-based diagnoser at the recording's own
sampling rate, speed and bearing. :func:`evaluate_recordings` does that for a list and compares
with the labels.

Batches survive bad recordings: a recording that could not be loaded (a
:class:`~frbd_data.recordings.loaders.LoadFailure` in the input list) or whose diagnosis raises
(too short to resolve the cage frequency, a rate too low, a constant signal ...) becomes a
:class:`RecordingFailure` row with the one-line reason and no prediction; the others are
diagnosed and scored (``fail_fast=True`` raises at the first failure instead). Accuracy, the
confusion matrix and the groups are over the diagnosed recordings whose label names a class
(:data:`UNSCORED_LABELS` are listed, not scored).

Window length: 1 s by default. At 1730-1797 rpm that is ~29 shaft turns, ~100 outer-race
impacts and 12 cage turns per window, a 1 Hz SES resolution (a +/-2 % slip on BPFO is
+/-2 Hz, and the FTF sidebands 12 Hz apart are resolved), and every CWRU record still gives at
least 5 windows (the 0.028 in files are 10 s, the 48 kHz normal 5 s).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import pandas as pd

from classify.features.windowing import windows_of
from classify.models.rules import CLASSES, Diagnosis, EnvelopeRuleClassifier, RecordingAnalysis, aggregate
from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.recordings.loaders import BATCH_ERRORS, LoadFailure, RecordingFailedError, failure_reason
from frbd_data.recordings.recording import Recording, Windows

__all__ = [
    "CLASSIFIERS",
    "Evaluation",
    "ModelDiagnosis",
    "RecordingDiagnosis",
    "RecordingFailure",
    "UNSCORED_LABELS",
    "confusion_matrix",
    "reporting_groups",
    "diagnose_recording",
    "diagnose_recording_model",
    "evaluate_recordings",
    "per_class_scores",
    "windows_of",
]

#: Classifiers :func:`evaluate_recordings` knows.
CLASSIFIERS: tuple[str, ...] = ("rules",)

#: Default analysis window in seconds.
WINDOW_S = 1.0

#: Labels that name no class a diagnosis can be compared with: 'unknown' (not labelled) and
#: 'bearing' (a faulted bearing whose element the dataset does not name, e.g. the MFPT real-world
#: examples). Such recordings are diagnosed and listed, not scored.
UNSCORED_LABELS: tuple[str, ...] = ("unknown", "bearing")


def is_scored(truth: str) -> bool:
    """Whether a diagnosis can be scored against the label ``truth``."""
    return str(truth) not in UNSCORED_LABELS


@dataclass(frozen=True)
class RecordingDiagnosis:
    """One recording's diagnosis with the evidence behind it."""

    recording: Recording
    diagnosis: Diagnosis
    analysis: RecordingAnalysis
    window_s: float
    #: why the speed is taken as constant when order tracking was asked for but not possible
    speed_note: str | None = None

    @property
    def prediction(self) -> str:
        return self.diagnosis.prediction

    @property
    def speed(self) -> dict:
        """Which speed the diagnosis used: the order tracking's source and range, or
        ``{'source': 'constant', ...}`` at the recording's ``speed_rpm``."""
        sp = getattr(self.diagnosis, "speed", None) or self.recording.extra.get("order_tracking")
        if sp is not None:
            return dict(sp)
        v = self.recording.speed_rpm
        out = {"source": "constant", "order_tracked": False, "mean_speed_rpm": v, "min_speed_rpm": v,
               "max_speed_rpm": v}  # fmt: skip
        if self.speed_note:
            out["note"] = self.speed_note
        return out

    def to_dict(self) -> dict:
        r = self.recording
        return {
            "file": _file_name(r),
            "recording_id": r.recording_id,
            "label": r.label,
            "truth": r.fault_type,
            "prediction": self.prediction,
            "correct": r.fault_type == self.prediction,
            "scored": is_scored(r.fault_type),
            "error": None,
            "fs_hz": r.fs_hz,
            "speed_rpm": r.speed_rpm,
            "bearing": r.bearing.name,
            "channel": r.channel,
            "window_s": self.window_s,
            "evidence": self.diagnosis.evidence_summary(),
            **_build_labels(r.extra),
            **{k: v for k, v in self.diagnosis.to_dict().items() if k != "prediction"},
            "speed": self.speed,
            # the machine-level fields, for a machine of this one sensor at its bearing
            "faulty_bearing": None if self.prediction == "normal" else r.channel,
            "bearings": [
                {
                    "channel": r.channel,
                    "bearing_model": r.bearing.name,
                    "verdict": self.prediction,
                    "evidence": self.diagnosis.evidence_summary(),
                }
            ],
        }


@dataclass(frozen=True)
class RecordingFailure:
    """A recording of an evaluation without a diagnosis: it could not be loaded (``stage``
    'load') or its diagnosis raised (``stage`` 'diagnose'); ``error`` is the one-line reason.

    ``position`` is its index in the list given to :func:`evaluate_recordings` (the tables keep
    that order); ``recording`` is the loaded recording when there is one.
    """

    file: str
    recording_id: str
    label: str
    truth: str
    stage: str
    error: str
    position: int = -1
    recording: Recording | None = None
    extra: dict = field(default_factory=dict)

    @property
    def prediction(self) -> None:
        return None

    @classmethod
    def from_load(cls, failure: LoadFailure, position: int = -1) -> RecordingFailure:
        return cls(
            file=failure.file,
            recording_id=failure.recording_id or failure.file,
            label=failure.label,
            truth=failure.fault_type,
            stage="load",
            error=failure.error,
            position=position,
            extra=dict(failure.extra),
        )

    @classmethod
    def from_recording(cls, recording: Recording, error: str, position: int = -1) -> RecordingFailure:
        return cls(
            file=_file_name(recording),
            recording_id=recording.recording_id,
            label=recording.label,
            truth=recording.fault_type,
            stage="diagnose",
            error=error,
            position=position,
            recording=recording,
            extra=dict(recording.extra),
        )

    def to_dict(self) -> dict:
        """The ``per_recording`` entry: ``file``, ``truth``, ``prediction`` (None), ``error`` ..."""
        r = self.recording
        return {
            "file": self.file,
            "recording_id": self.recording_id,
            "label": self.label,
            "truth": self.truth,
            "prediction": None,
            "correct": None,
            "scored": False,
            "error": self.error,
            "stage": self.stage,
            "fs_hz": None if r is None else r.fs_hz,
            "speed_rpm": None if r is None else r.speed_rpm,
            "bearing": None if r is None else r.bearing.name,
            "channel": None if r is None else r.channel,
            **_build_labels(self.extra),
            "faulty_bearing": None,
            "bearings": [],
        }


#: Labels of a signal of a bearing-datasets build that its per_recording entry repeats.
_BUILD_LABELS = ("signal_id", "scoring_group", "machine_fault_type", "sensor_at_fault")


def _build_labels(extra: dict) -> dict:
    return {k: extra[k] for k in _BUILD_LABELS if k in extra}


def _file_name(r: Recording) -> str:
    from pathlib import Path

    return Path(r.source_file).name if r.source_file else r.recording_id


def diagnose_recording(
    recording: Recording,
    *,
    window_s: float = WINDOW_S,
    classifier: EnvelopeRuleClassifier | None = None,
    order_tracking: str = "auto",
) -> RecordingDiagnosis:
    """Diagnose one recording with the rule-based classifier at its own rate, speed and bearing.

    A recording with a tachometer or a speed trace is order-tracked
    (:meth:`EnvelopeRuleClassifier.analyse_order_tracked`, at its mean speed); one without keeps
    the constant-speed analysis of its windows, bit for bit.

    Parameters
    ----------
    recording : Recording
    window_s : float
        Window duration in s (default 1).
    classifier : EnvelopeRuleClassifier, optional
        Its settings are used (``fs_hz``, ``speed_rpm`` and ``bearing`` are replaced by the
        recording's); default settings otherwise.
    order_tracking : str
        :data:`classify.features.order_tracking.MODES`: 'auto' (tachometer, else speed trace, else
        constant speed), 'off', 'tacho', 'trace', 'estimate' (also from the signal itself).

    Returns
    -------
    RecordingDiagnosis
    """
    from sklearn.base import clone

    from classify.features.order_tracking import shaft_angle

    if not isinstance(recording, Recording):
        raise TypeError(f"recording must be a Recording, got {type(recording).__name__}")
    angle = shaft_angle(recording, order_tracking)
    if angle is not None:
        base = EnvelopeRuleClassifier() if classifier is None else clone(classifier)
        X0 = windows_of(recording, window_s)[:1]  # the length check and its message; fit validates
        n = X0.shape[1]
        clf = base.set_params(
            fs_hz=recording.fs_hz, speed_rpm=angle.mean_speed_rpm, bearing=recording.bearing
        )
        clf.fit(X0)
        analysis = clf.analyse_order_tracked(recording.signal, angle, n)
        return RecordingDiagnosis(recording, aggregate(analysis, clf.aggregate), analysis, float(window_s))
    X = windows_of(recording, window_s)
    base = EnvelopeRuleClassifier() if classifier is None else clone(classifier)
    clf = base.set_params(fs_hz=recording.fs_hz, speed_rpm=recording.speed_rpm, bearing=recording.bearing)
    clf.fit(X)
    diag = clf.diagnose(X)
    note = None
    if str(order_tracking).strip().lower() == "estimate":
        note = "no tachometer or speed trace, and the speed estimated from the signal was not reliable"
    return RecordingDiagnosis(recording, diag, clf.analysis_, float(window_s), note)


def confusion_matrix(
    truth: Sequence[str], prediction: Sequence[str], labels: Sequence[str] = CLASSES
) -> pd.DataFrame:
    """Counts with rows = truth and columns = prediction, over ``labels`` (others are added)."""
    labs = list(labels) + sorted((set(truth) | set(prediction)) - set(labels))
    at = {c: i for i, c in enumerate(labs)}
    counts = np.zeros((len(labs), len(labs)), dtype=np.int64)
    for t, p in zip(truth, prediction, strict=True):
        counts[at[t], at[p]] += 1
    return pd.DataFrame(counts, index=pd.Index(labs, name="truth"), columns=pd.Index(labs, name="prediction"))


def per_class_scores(cm: pd.DataFrame) -> pd.DataFrame:
    """Support, correct, recall and precision of each class from a confusion matrix."""
    rows = []
    for c in cm.index:
        support = int(cm.loc[c].sum())
        correct = int(cm.loc[c, c]) if c in cm.columns else 0
        predicted = int(cm[c].sum()) if c in cm.columns else 0
        rows.append(
            {
                "class": c,
                "support": support,
                "correct": correct,
                "recall": correct / support if support else float("nan"),
                "precision": correct / predicted if predicted else float("nan"),
            }
        )
    return pd.DataFrame(rows).set_index("class")


@dataclass(frozen=True)
class Evaluation:
    """Diagnoses of a list of recordings against their labels, and the recordings that failed.

    ``results`` are the diagnosed recordings in input order, ``failures`` the others (each with its
    ``position`` in the input); :meth:`rows` gives both in input order.
    """

    results: tuple[RecordingDiagnosis, ...]
    wall_time_s: float
    settings: dict = field(default_factory=dict)
    failures: tuple[RecordingFailure, ...] = ()

    @property
    def n_recordings(self) -> int:
        """Recordings evaluated: diagnosed and failed."""
        return len(self.results) + len(self.failures)

    @property
    def n_failed(self) -> int:
        return len(self.failures)

    def _in_input_order(self, done: list[dict], failed_row) -> list[dict]:
        """The diagnosed rows ``done`` and ``failed_row(f)`` of each failure, in input order (the
        failures' positions; appended when the positions are unknown or from several inputs)."""
        n = self.n_recordings
        failed = {f.position: f for f in self.failures if 0 <= f.position < n}
        if len(failed) != len(self.failures):
            return done + [failed_row(f) for f in self.failures]
        it = iter(done)
        return [failed_row(failed[i]) if i in failed else next(it) for i in range(n)]

    @property
    def table(self) -> pd.DataFrame:
        """One row per *diagnosed* recording: file, recording_id, label, truth, prediction, correct,
        scored, rule, family, evidence, fs_hz, speed_rpm, bearing, channel, n_windows, and the CWRU
        numbers when known. The failed recordings are in :attr:`failures` (and :meth:`rows`).
        A copy: the evaluation is immutable, so its table is built once."""
        return self._table.copy()

    @cached_property
    def _table(self) -> pd.DataFrame:
        rows = []
        for r in self.results:
            rec = r.recording
            rows.append(
                {
                    "file": _file_name(rec),
                    "recording_id": rec.recording_id,
                    "label": rec.label,
                    "truth": rec.fault_type,
                    "prediction": r.prediction,
                    "correct": rec.fault_type == r.prediction,
                    "scored": is_scored(rec.fault_type),
                    "rule": r.diagnosis.rule,
                    "family": r.diagnosis.family or "",
                    "evidence": r.diagnosis.evidence_summary(),
                    "fs_hz": rec.fs_hz,
                    "speed_rpm": rec.speed_rpm,
                    "bearing": rec.bearing.name,
                    "channel": rec.channel,
                    "n_windows": r.diagnosis.n_windows,
                    "fault_size_mm": rec.fault_size_mm,
                    "file_number": rec.extra.get("file_number"),
                    "fault_end": rec.extra.get("fault_end"),
                    "fault_size_in": rec.extra.get("fault_size_in"),
                    "resampled_from_hz": rec.extra.get("resampled_from_hz"),
                    "signal_id": rec.extra.get("signal_id"),
                    "scoring_group": rec.extra.get("scoring_group"),
                }
            )
        columns = [
            "file", "recording_id", "label", "truth", "prediction", "correct", "scored", "rule", "family",
            "evidence", "fs_hz", "speed_rpm", "bearing", "channel", "n_windows", "fault_size_mm",
            "file_number", "fault_end", "fault_size_in", "resampled_from_hz", "signal_id", "scoring_group",
        ]  # fmt: skip
        return pd.DataFrame(rows, columns=columns)

    @property
    def scored_table(self) -> pd.DataFrame:
        """The rows of :attr:`table` that are scored (their label names a class)."""
        t = self._table
        return t[t["scored"].astype(bool)].reset_index(drop=True)

    @property
    def accuracy(self) -> float:
        """Share of correct diagnoses over the scored diagnosed recordings (NaN if there is none)."""
        t = self.scored_table
        return float(t["correct"].mean()) if len(t) else float("nan")

    @property
    def confusion(self) -> pd.DataFrame:
        t = self.scored_table
        return confusion_matrix(t["truth"].tolist(), t["prediction"].tolist())

    def per_class(self) -> pd.DataFrame:
        return per_class_scores(self.confusion)

    def groups(self) -> pd.DataFrame:
        """Accuracy by reporting group over the scored diagnosed recordings: the scoring groups of a
        bearing-datasets build (sensor at the fault, at a healthy bearing ...), the CWRU groups
        when the recordings are CWRU files, and every class. Columns ``group``, ``n``,
        ``correct``, ``accuracy``, ``false_alarms`` (truth normal, diagnosed faulty) and ``missed``
        (truth a fault, diagnosed normal)."""
        return reporting_groups(self.scored_table)

    def rows(self) -> list[dict]:
        """Every recording in input order: the diagnosed ones (:meth:`RecordingDiagnosis.to_dict`)
        and the failed ones (:meth:`RecordingFailure.to_dict`, ``prediction`` None and ``error``)."""
        return self._in_input_order([r.to_dict() for r in self.results], RecordingFailure.to_dict)

    def summary(self) -> str:
        """One line: accuracy over the scored diagnosed recordings, and how many failed."""
        t = self.scored_table
        n_ok = int(t["correct"].sum()) if len(t) else 0
        acc = "n/a" if not len(t) else f"{self.accuracy:.3f}"
        text = f"accuracy {acc} ({n_ok}/{len(t)} diagnosed recordings)"
        n_unscored = len(self.results) - len(t)
        if n_unscored:
            text += f"; {n_unscored} diagnosed, not scored (label {'/'.join(UNSCORED_LABELS)})"
        text += f"; {self.n_failed} failed" + (" (listed above)" if self.n_failed else "")
        return text

    def to_dict(self) -> dict:
        cm = self.confusion
        pc = self.per_class()
        t = self.scored_table
        return {
            "accuracy": self.accuracy,
            "n_recordings": self.n_recordings,
            "n_diagnosed": len(self.results),
            "n_scored": int(len(t)),
            "n_correct": int(t["correct"].sum()) if len(t) else 0,
            "n_failed": self.n_failed,
            "failed": [{"file": f.file, "stage": f.stage, "error": f.error} for f in self.failures],
            "wall_time_s": self.wall_time_s,
            "settings": self.settings,
            "labels": list(cm.index),
            "confusion_matrix": cm.values.tolist(),
            "per_class": {c: {k: _plain(v) for k, v in row.items()} for c, row in pc.iterrows()},
            "groups": [{k: _plain(v) for k, v in row.items()} for _, row in self.groups().iterrows()],
            "per_recording": [_plain_dict(r) for r in self.rows()],
        }


def _plain(v):
    if isinstance(v, (np.generic,)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _plain_dict(d: dict) -> dict:
    return {k: _plain(v) for k, v in d.items()}


def reporting_groups(table: pd.DataFrame) -> pd.DataFrame:
    """Accuracy by reporting group (see :meth:`Evaluation.groups` for the columns).

    Signals of a bearing-datasets build (rows with ``scoring_group``): each scoring group of
    :data:`frbd_data.recordings.built.SCORING_GROUPS`, so that the sensors of healthy bearings are
    scored apart from those at the fault and their false alarms show. CWRU (rows with
    ``file_number``): IR/OR 0.007-0.021 in (DE, 12 kHz); all 60 DE 12 kHz fault records (105-261
    and 3001-3008); DE ball 0.007-0.021 in; 0.028 in (3001-3008) inner and ball; fan-end records;
    normal. Every class is also reported over all rows.
    """
    t = table
    rows = []
    truth_normal = (t["truth"] == "normal").to_numpy(bool)
    pred_normal = (t["prediction"] == "normal").to_numpy(bool)
    correct = t["correct"].to_numpy(bool)

    def add(name: str, mask) -> None:
        m = np.asarray(mask, dtype=bool)
        n = int(m.sum())
        if n:
            rows.append(
                {
                    "group": name,
                    "n": n,
                    "correct": int(correct[m].sum()),
                    "accuracy": float(correct[m].mean()),
                    "false_alarms": int((truth_normal[m] & ~pred_normal[m]).sum()),
                    "missed": int((~truth_normal[m] & pred_normal[m]).sum()),
                }
            )

    if "scoring_group" in t and t["scoring_group"].notna().any():
        from frbd_data.recordings.built import SCORING_GROUPS

        present = list(dict.fromkeys(t["scoring_group"].dropna()))
        for g in [
            *(g for g in SCORING_GROUPS if g in present),
            *(g for g in present if g not in SCORING_GROUPS),
        ]:
            add(g, t["scoring_group"] == g)
    if "file_number" in t and t["file_number"].notna().any():
        num = pd.to_numeric(t["file_number"], errors="coerce")
        size = pd.to_numeric(t["fault_size_in"], errors="coerce")
        de12 = (t["fault_end"] == "DE") & (t["fs_hz"] == 12000.0) & (t["channel"] == "DE")
        race = t["truth"].isin(["inner", "outer"])
        small = size.between(0.0065, 0.0215)
        add("DE 12 kHz inner+outer 0.007-0.021 in", de12 & race & small)
        add("DE 12 kHz all fault records (105-261, 3001-3008)", de12)
        add("DE 12 kHz inner 0.007-0.021 in", de12 & (t["truth"] == "inner") & small)
        add("DE 12 kHz outer 0.007-0.021 in", de12 & (t["truth"] == "outer") & small)
        add("DE 12 kHz ball 0.007-0.021 in", de12 & (t["truth"] == "rolling_element") & small)
        add("DE 0.028 in inner (3001-3004)", de12 & (num >= 3001) & (t["truth"] == "inner"))
        add("DE 0.028 in ball (3005-3008)", de12 & (num >= 3001) & (t["truth"] == "rolling_element"))
        fe = t["fault_end"] == "FE"
        add("fan-end records (FE channel, 6203-2RS)", fe)
        add("normal", t["truth"] == "normal")
    for c in sorted(set(t["truth"])):
        add(f"class {c} (all rows)", t["truth"] == c)
    columns = ["group", "n", "correct", "accuracy", "false_alarms", "missed"]
    return pd.DataFrame(rows, columns=columns)


@dataclass(frozen=True)
class ModelDiagnosis:
    """A trained classifier's verdict on one recording: the mean of its window probabilities.

    Has the attributes of :class:`~classify.models.rules.Diagnosis` that the evaluation tables use
    (``prediction``, ``rule`` = the classifier name, ``family``, ``n_windows``, ``votes``,
    :meth:`evidence_summary`, :meth:`to_dict`).
    """

    prediction: str
    rule: str
    n_windows: int
    votes: dict[str, int]
    probabilities: dict[str, float]
    window_labels: tuple[str, ...]
    family: str | None = None

    @property
    def reason(self) -> str:
        return (
            f"{self.rule}: mean class probability over {self.n_windows} windows is highest for "
            f"{self.prediction} ({self.probabilities.get(self.prediction, float('nan')):.2f})"
        )

    def evidence_summary(self) -> str:
        ranked = sorted(self.probabilities.items(), key=lambda kv: -kv[1])
        p = ", ".join(f"{k} {v:.2f}" for k, v in ranked if v >= 0.005)
        w = ", ".join(f"{k} {v}" for k, v in self.votes.items() if v)
        return f"mean p: {p}; windows: {w}"

    def to_dict(self) -> dict:
        return {
            "prediction": self.prediction,
            "rule": self.rule,
            "family": self.family,
            "reason": self.reason,
            "n_windows": self.n_windows,
            "votes": dict(self.votes),
            "probabilities": dict(self.probabilities),
            "window_labels": list(self.window_labels),
        }


def _model_diagnosis(recording: Recording, model, proba: np.ndarray, window_s: float) -> RecordingDiagnosis:
    """The diagnosis of one recording from its windows' class probabilities ``proba``."""
    proba = np.asarray(proba, dtype=float)
    classes = [str(c) for c in model.classes_]
    labels = [classes[i] for i in np.argmax(proba, axis=1)]
    mean = proba.mean(axis=0)
    votes = {c: labels.count(c) for c in classes}
    diag = ModelDiagnosis(
        prediction=classes[int(np.argmax(mean))],
        rule=str(model.name),
        n_windows=len(proba),
        votes=votes,
        probabilities={c: float(v) for c, v in zip(classes, mean, strict=True)},
        window_labels=tuple(labels),
    )
    return RecordingDiagnosis(recording, diag, None, float(window_s))


def diagnose_recording_model(
    recording: Recording, model, *, window_s: float = WINDOW_S, order_tracking: str = "auto"
) -> RecordingDiagnosis:
    """Diagnose one recording with a trained :class:`~classify.models.WindowModel`.

    The recording is cut into windows of ``window_s`` seconds (in m/s^2, as in training); the
    decision is the class of the largest mean window probability (ties: the first in
    ``model.classes_``). A recording with a tachometer or a speed trace is first resampled to a
    constant angular rate at its mean speed
    (:func:`classify.features.order_tracking.resample_to_angle`; ``order_tracking='off'``: not);
    one without is used as it is.

    Returns
    -------
    RecordingDiagnosis
        ``diagnosis`` is a :class:`ModelDiagnosis`; ``analysis`` is None; ``recording`` the
        resampled one when order-tracked.
    """
    from classify.features.order_tracking import resample_to_angle
    from classify.features.windowing import recording_windows

    if not isinstance(recording, Recording):
        raise TypeError(f"recording must be a Recording, got {type(recording).__name__}")
    recording = resample_to_angle(recording, mode=order_tracking)
    w = recording_windows(recording, window_s)
    return _model_diagnosis(recording, model, model.predict_proba(w), window_s)


#: Samples of the recordings :func:`evaluate_recordings` diagnoses with one model call (a model's
#: per-call cost, e.g. a forest's 200 trees, is paid once per batch instead of once per recording).
_BATCH_SAMPLES = 4_000_000


def diagnose_recordings_model(
    recordings: Sequence[Recording], model, *, window_s: float = WINDOW_S
) -> list[RecordingDiagnosis]:
    """:func:`diagnose_recording_model` of every recording, the same bits, with one
    ``predict_proba`` call on the windows of all of them when the model is ``rowwise_exact`` (a
    window's probabilities do not depend on the other windows of the call; a model that looks at a
    whole recording, the hybrid's rules prior, groups the windows by ``recording_id``). Other
    models (a matrix product may sum in another order for another batch shape), recordings without
    distinct, non-empty ids and recordings of several sampling rates are diagnosed one at a time.

    Raises
    ------
    FrbdError
        As :func:`diagnose_recording_model`, for the first recording that cannot be diagnosed.
    """
    from classify.features.order_tracking import resample_to_angle
    from classify.features.windowing import recording_windows

    recs = list(recordings)
    for r in recs:
        if not isinstance(r, Recording):
            raise TypeError(f"recording must be a Recording, got {type(r).__name__}")
    recs = [resample_to_angle(r) for r in recs]  # the same object without speed information
    ids = [r.recording_id for r in recs]
    if len(recs) < 2 or len({r.fs_hz for r in recs}) > 1 or not all(ids) or len(set(ids)) < len(ids):
        return [diagnose_recording_model(r, model, window_s=window_s) for r in recs]
    w = recording_windows(recs, window_s)  # one table of windows, not one per recording
    n = int(round(window_s * recs[0].fs_hz))
    ends = np.cumsum([r.n_samples // n for r in recs])
    if ends[-1] != len(w):  # pragma: no cover - segment() cuts n_samples // n windows of each
        raise FrbdError(f"{len(w)} windows of {len(recs)} recordings, expected {ends[-1]}")
    starts = np.concatenate([[0], ends[:-1]])
    if getattr(model, "rowwise_exact", False):
        proba = np.asarray(model.predict_proba(w), dtype=float)
    else:  # each recording's windows alone, as diagnose_recording_model gives them
        parts = []
        for a, b in zip(starts, ends, strict=True):
            meta = w.meta.iloc[a:b].reset_index(drop=True)
            meta.attrs = dict(w.meta.attrs)
            parts.append(np.asarray(model.predict_proba(Windows(X=w.X[a:b], meta=meta)), dtype=float))
        proba = np.concatenate(parts)
    return [
        _model_diagnosis(r, model, proba[a:b], window_s) for r, a, b in zip(recs, starts, ends, strict=True)
    ]


def evaluate_recordings(
    recordings: Iterable[Recording | LoadFailure],
    *,
    classifier="rules",
    window_s: float = WINDOW_S,
    resample_hz: float | str | None = "auto",
    progress: bool = False,
    fail_fast: bool = False,
    keep_signals: bool = True,
) -> Evaluation:
    """Diagnose every recording and compare with its ``fault_type``.

    Parameters
    ----------
    recordings : iterable of Recording or LoadFailure
        What a batch loader returned (``errors="keep"``): a
        :class:`~frbd_data.recordings.loaders.LoadFailure` is listed as a failed recording. Read one
        at a time (a generator never has to fit in memory) unless ``resample_hz`` is 'auto', which
        needs every rate first; a trained model diagnoses them in batches of about
        :data:`_BATCH_SAMPLES` samples (:func:`diagnose_recordings_model`, the same bits as one at a
        time).
    classifier : 'rules', EnvelopeRuleClassifier or a trained classify.models.WindowModel
        A trained model (:func:`classify.models.load_model`) decides each recording by the mean
        of its window probabilities; the names of the trainable classifiers are an error (train
        one first: ``frbd train``).
    window_s : float
        Window duration in s.
    resample_hz : float, 'auto' or None
        'auto': when the recordings mix sampling rates, resample every recording to the most
        common rate (CWRU: the 48 kHz normal to 12 kHz), so that no comparison mixes rates;
        a number resamples all to that rate; None keeps every recording's own rate.
    progress : bool
        tqdm progress bar on stderr.
    fail_fast : bool
        Raise :class:`~frbd_data.recordings.loaders.RecordingFailedError` (naming the file) at the
        first recording that failed to load or to be diagnosed, instead of listing it.
    keep_signals : bool
        Keep each recording's samples in the result (for plots); False keeps only its description
        (:meth:`~frbd_data.recordings.recording.Recording.without_samples`), so that memory does not
        grow with the number of recordings.

    Returns
    -------
    Evaluation
        ``failures`` lists the recordings that failed (stage 'load' or 'diagnose', one-line
        ``error``), in their input positions.

    Raises
    ------
    FrbdError
        No recordings; an unknown or untrained classifier; a bad ``resample_hz``.
    """
    model = None
    if isinstance(classifier, str):
        if classifier not in CLASSIFIERS:
            from classify.models.classifiers import CLASSIFIER_NAMES

            if classifier in CLASSIFIER_NAMES:
                raise FrbdError(
                    f"classifier {classifier!r} must be trained first: frbd train {classifier} DATASET --out "
                    "MODEL, then pass the model file"
                )
            raise UnknownNameError("classifier", classifier, list(CLASSIFIER_NAMES))
        clf = EnvelopeRuleClassifier()
    elif isinstance(classifier, EnvelopeRuleClassifier):
        clf = classifier
    elif _is_rules_model(classifier):
        clf = EnvelopeRuleClassifier()
    elif hasattr(classifier, "predict_proba") and hasattr(classifier, "classes_"):
        model, clf = classifier, None
    else:
        raise TypeError(
            "classifier must be 'rules', an EnvelopeRuleClassifier or a trained WindowModel, got "
            f"{type(classifier).__name__}"
        )
    if resample_hz == "auto":
        items = list(recordings)  # the rates must all be known before the first diagnosis
        values, counts = np.unique([r.fs_hz for r in items if isinstance(r, Recording)], return_counts=True)
        target = float(values[np.argmax(counts)]) if len(values) > 1 else None
    else:
        items = recordings  # read one at a time
        try:
            target = None if resample_hz is None else float(resample_hz)
        except (TypeError, ValueError):
            raise FrbdError(
                f"resample_hz must be a rate in Hz, 'auto' or None, got {resample_hz!r}"
            ) from None
    if model is not None and getattr(model, "needs_target_windows", False):
        items = list(items)
        model = adapted_to(model, [r for r in items if isinstance(r, Recording)], window_s, target)
    from tqdm import tqdm

    t0 = time.perf_counter()
    out: list[tuple[int, RecordingDiagnosis]] = []
    failures: list[RecordingFailure] = []
    pending: list[tuple[int, Recording, Recording]] = []  # (position, as given, resampled): a model's batch

    def failed(i: int, r: Recording, exc: Exception) -> None:
        reason = failure_reason(exc)
        if fail_fast:
            raise RecordingFailedError(f"{_file_name(r)}: {reason}", r.source_file or r.recording_id) from exc
        failures.append(
            RecordingFailure.from_recording(r if keep_signals else r.without_samples(), reason, i)
        )

    def kept(rd: RecordingDiagnosis, q: Recording) -> RecordingDiagnosis:
        return rd if keep_signals else replace(rd, recording=q.without_samples())

    def flush() -> None:
        if not pending:
            return
        try:
            done = diagnose_recordings_model([q for _, _, q in pending], model, window_s=window_s)
        except BATCH_ERRORS:
            done = None  # one of them fails: each alone, so that only that one is listed
        for k, (i, r, q) in enumerate(pending):
            if done is not None:
                out.append((i, kept(done[k], q)))
                continue
            try:
                out.append((i, kept(diagnose_recording_model(q, model, window_s=window_s), q)))
            except BATCH_ERRORS as exc:
                failed(i, r, exc)
        pending.clear()

    n_items = 0
    for i, r in enumerate(tqdm(items, desc="diagnosing", unit="rec", disable=not progress)):
        n_items += 1
        if not isinstance(r, (Recording, LoadFailure)):
            raise TypeError(f"recordings must be Recording or LoadFailure objects, got {type(r).__name__}")
        if isinstance(r, LoadFailure):
            if fail_fast:
                flush()  # the recordings before it first, as one at a time would
                raise RecordingFailedError(r.error, r.source_file)
            failures.append(RecordingFailure.from_load(r, i))
            continue
        try:
            q = r.resample(target) if target is not None and r.fs_hz != target else r
            if model is None:
                out.append((i, kept(diagnose_recording(q, window_s=window_s, classifier=clf), q)))
                continue
        except BATCH_ERRORS as exc:
            failed(i, r, exc)
            continue
        pending.append((i, r, q))
        if fail_fast or sum(p[2].n_samples for p in pending) >= _BATCH_SAMPLES:
            flush()  # with fail_fast one at a time: the first failure in input order stops
    flush()
    out.sort(key=lambda t: t[0])
    failures.sort(key=lambda f: f.position)
    if not n_items:
        raise FrbdError("no recordings to evaluate")
    if model is not None:
        settings = {
            "classifier": str(model.name),
            "window_s": float(window_s),
            "resample_hz": target,
            "decision": "mean window probability",
            **{
                k: _plain(v)
                for k, v in (model.get_params() if hasattr(model, "get_params") else {}).items()
                if not isinstance(v, (list, tuple, dict))
            },
        }
    else:
        settings = {
            "classifier": "rules",
            "window_s": float(window_s),
            "resample_hz": target,
            **{k: v for k, v in clf.get_params().items() if k not in ("fs_hz", "speed_rpm", "bearing")},
        }
    return Evaluation(tuple(rd for _, rd in out), time.perf_counter() - t0, settings, tuple(failures))


def adapted_to(model, recordings: Sequence[Recording], window_s: float, resample_hz: float | None):
    """A model adapted without labels (``needs_target_windows``: classify.models' ``adapted()``,
    frbd benchmark's sim_to_real_da) adapted again, to the unlabelled windows of the recordings it is
    about to diagnose (resampled as they will be); the model itself when it needs none. Recordings
    that cannot be windowed are left out here (they fail, and are listed, in the diagnosis)."""
    if not getattr(model, "needs_target_windows", False):
        return model
    from classify.features.windowing import recording_windows

    usable = []
    for r in recordings:
        try:
            usable.append(
                r.resample(resample_hz) if resample_hz is not None and r.fs_hz != resample_hz else r
            )
        except BATCH_ERRORS:
            continue
    try:  # every one at once; when that fails, only those that can be windowed alone
        windows = recording_windows(usable, window_s) if usable else None
    except BATCH_ERRORS:
        ok = []
        for q in usable:
            try:
                recording_windows(q, window_s)
            except BATCH_ERRORS:
                continue
            ok.append(q)
        windows = recording_windows(ok, window_s) if ok else None
    return model.adapted(windows) if windows is not None else model


def _is_rules_model(obj) -> bool:
    from classify.models.classifiers import RulesModel

    return isinstance(obj, RulesModel)
