"""Diagnosing and scoring recordings, and the model-based versus neural benchmark.

* :mod:`~classify.evaluation.evaluate`: :func:`diagnose_recording` (rules, with evidence),
  :func:`evaluate_recordings` (any classifier over many recordings: accuracy, confusion, groups);
* :mod:`~classify.evaluation.machines`: :func:`evaluate_machines` (machine level: right bearing and
  fault, per bearing, false alarms on healthy bearings);
* :mod:`~classify.evaluation.benchmark`: ``frbd benchmark`` (sim->real, leak-free real->real
  splits, noise robustness, model-variant ablation).
"""

from frbd_data._lazy import lazy_exports

_EXPORTS = {
    **{
        name: ".evaluate"
        for name in (
            "Evaluation",
            "RecordingDiagnosis",
            "confusion_matrix",
            "diagnose_recording",
            "evaluate_recordings",
            "windows_of",
        )
    },
    **{name: ".machines" for name in ("MachineEvaluation", "evaluate_machines")},
    "run_benchmark": ".benchmark",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
