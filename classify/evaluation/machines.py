"""Diagnose machines and score the verdicts: machine-level accuracy, per-bearing accuracy, false alarms.

:func:`evaluate_machines` runs :class:`~classify.models.machine.MachineDiagnoser` on every
:class:`~frbd_data.recordings.machine.Machine` and compares with the labels:

* **machine level**: right bearing *and* right fault (``prediction`` equals the machine's
  ``fault_type`` and ``faulty_bearing`` the channel of the faulty bearing; a normal machine is
  right when every bearing is called healthy);
* **per bearing**: each bearing's verdict against its own truth (the machine's fault for the
  faulty one, normal for the others);
* **false alarms**: healthy bearings called faulty, counted on every record (fault records
  included: the bearing that is not faulty must say normal).

A machine that cannot be loaded or diagnosed is a failure row with its one-line reason, and the
batch goes on (``fail_fast`` raises instead), as in :func:`~classify.evaluation.evaluate.evaluate_recordings`.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

import pandas as pd

from classify.evaluation.evaluate import (
    UNSCORED_LABELS,
    Evaluation,
    RecordingFailure,
    adapted_to,
    confusion_matrix,
)
from classify.models.machine import MachineDiagnoser, MachineDiagnosis
from frbd_data.errors import FrbdError
from frbd_data.recordings.loaders import BATCH_ERRORS, LoadFailure, RecordingFailedError, failure_reason
from frbd_data.recordings.machine import Machine, source_name

__all__ = ["MachineEvaluation", "evaluate_machines", "machine_groups"]


def _truth_bearing(m: Machine) -> str | None:
    """The channel naming the faulty bearing (its first sensor), None for a normal machine."""
    if m.fault_type in ("normal", *UNSCORED_LABELS):
        return None
    return m.bearing_channel(m.fault_channel)


def _row(d: MachineDiagnosis) -> dict:
    m = d.machine
    tb = _truth_bearing(m)
    scored = m.scored and (m.fault_type == "normal" or tb is not None or len(m.bearing_sensors) == 1)
    if len(m.bearing_sensors) == 1 and tb is None and m.fault_type not in ("normal", *UNSCORED_LABELS):
        tb = m.bearing_sensors[0].channel
    s0 = m.sensors[0]
    e = m.extra
    return {
        "file": source_name(m),
        "recording_id": m.machine_id,
        "label": m.label,
        "truth": m.fault_type,
        "truth_bearing": tb,
        "prediction": d.prediction,
        "faulty_bearing": d.faulty_bearing,
        "correct": d.prediction == m.fault_type and d.faulty_bearing == tb,
        "fault_correct": d.prediction == m.fault_type,
        "scored": bool(scored),
        "confidence": d.confidence,
        "rule": d.rule,
        "evidence": d.evidence_summary(),
        "reason": d.reason,
        "error": None,
        "fs_hz": s0.fs_hz,
        "speed_rpm": s0.speed_rpm,
        "channels": "+".join(m.channels),
        "bearings": [b.to_dict() for b in d.bearings],
        "n_windows": d.n_windows,
        "file_number": e.get("file_number"),
        "fault_end": e.get("fault_end"),
        "fault_size_in": e.get("fault_size_in"),
        "or_position": e.get("or_position"),
        "resampled_from_hz": s0.extra.get("resampled_from_hz"),
    }


@dataclass(frozen=True)
class MachineEvaluation(Evaluation):
    """Machine verdicts of a list of machines against their labels, and the machines that failed
    (``results`` are :class:`~classify.models.machine.MachineDiagnosis` objects; the counts and the
    input order are :class:`~classify.evaluation.evaluate.Evaluation`'s)."""

    results: tuple[MachineDiagnosis, ...]

    @property
    def table(self) -> pd.DataFrame:
        """One row per diagnosed machine (see :func:`_row` keys; ``bearings`` as a list of dicts)."""
        return pd.DataFrame([_row(d) for d in self.results])

    @property
    def scored_table(self) -> pd.DataFrame:
        t = self.table
        return t[t["scored"].astype(bool)].reset_index(drop=True) if len(t) else t

    @property
    def bearing_table(self) -> pd.DataFrame:
        """One row per bearing of every diagnosed machine: file, channel, bearing_model, truth (of that
        bearing), verdict, confidence, correct, false_alarm (healthy, called faulty), missed."""
        rows = []
        for d in self.results:
            m = d.machine
            for b in d.bearings:
                truth = m.truth_for(b.channel)
                if m.fault_type in UNSCORED_LABELS:
                    truth = "unknown"
                rows.append(
                    {
                        "file": source_name(m),
                        "recording_id": m.machine_id,
                        "channel": b.channel,
                        "bearing_model": b.bearing_model,
                        "truth": truth,
                        "verdict": b.verdict,
                        "confidence": b.confidence,
                        "correct": b.verdict == truth,
                        "false_alarm": truth == "normal" and b.verdict != "normal",
                        "missed": truth not in ("normal", "unknown") and b.verdict == "normal",
                        "fault_end": m.extra.get("fault_end"),
                        "fs_hz": m.sensors[0].fs_hz,
                    }
                )
        cols = ["file", "recording_id", "channel", "bearing_model", "truth", "verdict", "confidence",
                "correct", "false_alarm", "missed", "fault_end", "fs_hz"]  # fmt: skip
        return pd.DataFrame(rows, columns=cols)

    @property
    def accuracy(self) -> float:
        """Machine level: right bearing and right fault, over the scored diagnosed machines."""
        t = self.scored_table
        return float(t["correct"].mean()) if len(t) else float("nan")

    def bearing_scores(self) -> dict:
        """Per-bearing accuracy, false alarms over the healthy bearings, misses over the faulty ones."""
        b = self.bearing_table
        b = b[b["truth"] != "unknown"]
        healthy = b[b["truth"] == "normal"]
        faulty = b[b["truth"] != "normal"]
        return {
            "n_bearings": int(len(b)),
            "bearing_accuracy": float(b["correct"].mean()) if len(b) else float("nan"),
            "n_healthy_bearings": int(len(healthy)),
            "false_alarms": int(healthy["false_alarm"].sum()),
            "n_faulty_bearings": int(len(faulty)),
            "faulty_bearings_correct": int(faulty["correct"].sum()),
            "missed": int(faulty["missed"].sum()),
        }

    @property
    def confusion(self) -> pd.DataFrame:
        t = self.scored_table
        if not len(t):
            return confusion_matrix([], [])
        return confusion_matrix(t["truth"].tolist(), t["prediction"].tolist())

    def groups(self) -> pd.DataFrame:
        return machine_groups(self.scored_table, self.bearing_table)

    def rows(self) -> list[dict]:
        """Every machine in input order: diagnosed rows and failure rows (``prediction`` None)."""
        return self._in_input_order([_row(d) for d in self.results], _failure_row)

    def summary(self) -> str:
        t = self.scored_table
        n_ok = int(t["correct"].sum()) if len(t) else 0
        acc = "n/a" if not len(t) else f"{self.accuracy:.3f}"
        bs = self.bearing_scores()
        text = (
            f"machine-level accuracy {acc} ({n_ok}/{len(t)} machines: right bearing and right fault); "
            f"false alarms {bs['false_alarms']}/{bs['n_healthy_bearings']} healthy bearings; "
            f"per-bearing accuracy {bs['bearing_accuracy']:.3f} ({bs['n_bearings']} bearings)"
        )
        n_unscored = len(self.results) - len(t)
        if n_unscored:
            text += f"; {n_unscored} diagnosed, not scored"
        return text + f"; {self.n_failed} failed" + (" (listed above)" if self.n_failed else "")

    def to_dict(self) -> dict:
        """:meth:`Evaluation.to_dict` of the machine verdicts, with ``level`` 'machine',
        ``machine_accuracy`` (= ``accuracy``) and the per-bearing scores (:meth:`bearing_scores`)."""
        d = super().to_dict()
        return {"level": "machine", "machine_accuracy": self.accuracy, **self.bearing_scores(), **d}


def _failure_row(f: RecordingFailure) -> dict:
    return {
        "file": f.file,
        "recording_id": f.recording_id,
        "label": f.label,
        "truth": f.truth,
        "truth_bearing": f.extra.get("fault_end") if f.extra.get("fault_end") in ("DE", "FE") else None,
        "prediction": None,
        "faulty_bearing": None,
        "correct": None,
        "scored": False,
        "bearings": [],
        "error": f.error,
        "stage": f.stage,
        "evidence": None,
    }


def _group(name: str, sub: pd.DataFrame) -> dict:
    return {
        "group": name,
        "n": int(len(sub)),
        "correct": int(sub["correct"].sum()),
        "accuracy": float(sub["correct"].mean()) if len(sub) else float("nan"),
        "false_alarms": int(sub["false_alarm"].sum()) if "false_alarm" in sub else None,
    }


def machine_groups(table: pd.DataFrame, bearings: pd.DataFrame) -> pd.DataFrame:
    """Machine-level accuracy by group (CWRU groups when the machines are CWRU files, every class,
    all fault records), and the per-bearing rows: faulty bearings, healthy bearings with their false
    alarms, the healthy bearings of fault records."""
    rows = []
    t = table

    def add(name, mask):
        sub = t[mask]
        if len(sub):
            g = _group(name, sub)
            g["false_alarms"] = None
            rows.append(g)

    if len(t):
        fault = t["truth"] != "normal"
        add("machine: all fault records (right bearing and fault)", fault)
        if "file_number" in t and t["file_number"].notna().any():
            size = pd.to_numeric(t["fault_size_in"], errors="coerce")
            de12 = (t["fault_end"] == "DE") & (t["fs_hz"] == 12000.0)
            small = size.between(0.0065, 0.0215)
            add(
                "machine: DE 12 kHz inner+outer 0.007-0.021 in",
                de12 & t["truth"].isin(["inner", "outer"]) & small,
            )
            add("machine: DE 12 kHz all fault records", de12)
            add("machine: DE 12 kHz ball 0.007-0.021 in", de12 & (t["truth"] == "rolling_element") & small)
            add("machine: DE 0.028 in", de12 & (size > 0.0275))
            add("machine: fan-end fault records", t["fault_end"] == "FE")
        add("machine: normal", t["truth"] == "normal")
        for c in sorted(set(t["truth"])):
            add(f"machine: class {c}", t["truth"] == c)
    b = bearings[bearings["truth"] != "unknown"]
    if len(b):
        for name, mask in (
            ("bearings: faulty", b["truth"] != "normal"),
            ("bearings: healthy (false alarms)", b["truth"] == "normal"),
            ("bearings: healthy, in fault records", (b["truth"] == "normal") & b["recording_id"].isin(
                t["recording_id"][t["truth"] != "normal"] if len(t) else [])),
        ):  # fmt: skip
            sub = b[mask]
            if len(sub):
                rows.append(_group(name, sub))
    # object columns: false_alarms an int for the bearing rows and None for the machine rows
    return pd.DataFrame(rows, columns=["group", "n", "correct", "accuracy", "false_alarms"], dtype=object)


def evaluate_machines(
    machines: Iterable,
    *,
    classifier=None,
    window_s: float = 1.0,
    resample_hz: float | None = None,
    progress: bool = False,
    fail_fast: bool = False,
    methods: tuple[str, ...] = ("cpw",),
) -> MachineEvaluation:
    """Diagnose every machine and compare with its labels.

    Parameters
    ----------
    machines : iterable of Machine or LoadFailure
        Read one at a time; a LoadFailure is listed as a failed machine.
    classifier : EnvelopeRuleClassifier or trained WindowModel, optional
        See :class:`~classify.models.machine.MachineDiagnoser` (default: the rules).
    window_s : float
    resample_hz : float, optional
        Resample every sensor to this rate first (None: each at its own rate).
    progress, fail_fast : bool
        As :func:`~classify.evaluation.evaluate.evaluate_recordings`.
    methods : tuple of str
        The rules' signal-processing chains, see :class:`~classify.models.machine.MachineDiagnoser`.

    Raises
    ------
    FrbdError
        When there is no machine.
    """
    from tqdm import tqdm

    if classifier is not None and getattr(classifier, "needs_target_windows", False):
        machines = list(machines)  # adapted to the bearings' sensors first, as evaluate_recordings does
        sensors = [r for m in machines if isinstance(m, Machine) for r in m.bearing_sensors]
        classifier = adapted_to(
            classifier, sensors, window_s, None if resample_hz is None else float(resample_hz)
        )
    diagnoser = MachineDiagnoser(classifier, window_s=window_s, methods=methods)
    t0 = time.perf_counter()
    out, failures = [], []
    n = 0
    for i, m in enumerate(tqdm(machines, desc="diagnosing", unit="machine", disable=not progress)):
        n += 1
        if isinstance(m, LoadFailure):
            if fail_fast:
                raise RecordingFailedError(m.error, m.source_file)
            failures.append(RecordingFailure.from_load(m, i))
            continue
        if not isinstance(m, Machine):
            raise TypeError(f"machines must be Machine or LoadFailure objects, got {type(m).__name__}")
        try:
            q = m.resample(float(resample_hz)) if resample_hz is not None else m
            d = diagnoser.diagnose(q)
            out.append(_strip(d))
        except BATCH_ERRORS as exc:
            reason = failure_reason(exc)
            if fail_fast:
                raise RecordingFailedError(
                    f"{source_name(m)}: {reason}", m.source_file or m.machine_id
                ) from exc
            failures.append(
                RecordingFailure(
                    file=source_name(m),
                    recording_id=m.machine_id,
                    label=m.label,
                    truth=m.fault_type,
                    stage="diagnose",
                    error=reason,
                    position=i,
                    extra=dict(m.extra),
                )  # fmt: skip
            )
    if not n:
        raise FrbdError("no recordings to evaluate")
    clf = diagnoser.classifier
    settings = {
        "level": "machine",
        "classifier": "rules" if not hasattr(clf, "predict_proba") else str(clf.name),
        "window_s": float(window_s),
        "resample_hz": resample_hz,
        "methods": list(methods),
    }
    if hasattr(clf, "get_params") and settings["classifier"] == "rules":
        settings.update(
            {k: v for k, v in clf.get_params().items() if k not in ("fs_hz", "speed_rpm", "bearing")}
        )
    return MachineEvaluation(tuple(out), time.perf_counter() - t0, settings, tuple(failures))


def _strip(d: MachineDiagnosis) -> MachineDiagnosis:
    from dataclasses import replace

    return replace(d, machine=d.machine.without_samples())
