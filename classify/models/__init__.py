"""Classifiers of vibration windows, all behind one interface (:class:`WindowModel`).

* :mod:`~classify.models.rules`: the interpretable rule-based diagnoser
  (:class:`EnvelopeRuleClassifier`, a scikit-learn classifier of raw windows);
* :mod:`~classify.models.machine`: machine-level diagnosis (:class:`MachineDiagnoser`: which
  bearing of a machine is faulty, from all its sensors);
* :mod:`~classify.models.transformers`: :class:`FeatureExtractor` (windows -> named features);
* :mod:`~classify.models.classifiers`: the registry (:func:`make_model`), the rules, tree,
  logistic, forest, svm, hybrid and mlp models, soft voting (:class:`SoftVote`) and model files
  (:func:`save_model`, :func:`load_model`);
* :mod:`~classify.models.neural`: the torch CNNs (torch is imported only when they are used).
"""

from frbd_data._lazy import lazy_exports

_EXPORTS = {
    **{
        name: ".classifiers"
        for name in (
            "CLASSIFIER_NAMES",
            "SoftVote",
            "WindowModel",
            "load_classifier",
            "load_model",
            "make_model",
            "model_suffix",
            "model_class",
            "physics_features",
            "read_model_file",
            "save_model",
        )
    },
    **{name: ".rules" for name in ("CLASSES", "Diagnosis", "EnvelopeRuleClassifier")},
    **{name: ".machine" for name in ("MachineDiagnoser", "MachineDiagnosis")},
    "FeatureExtractor": ".transformers",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
