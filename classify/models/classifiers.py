"""The frbd classifiers behind one interface, and their model files.

Every classifier (``rules``, ``tree``, ``logistic``, ``forest``, ``svm``, ``hybrid``, ``mlp``,
``cnn_raw``, ``cnn_envelope``) is a :class:`WindowModel`: it is fitted on and predicts
:class:`~frbd_data.recordings.Windows` (samples plus one metadata row per window, so that each
window is analysed at its own sampling rate, shaft speed and bearing), with labels in the
``fault_type`` vocabulary (normal, inner, outer, rolling_element).

* ``rules``: the rule-based envelope diagnoser (:class:`~classify.models.rules.EnvelopeRuleClassifier`),
  nothing learned.
* ``tree``, ``logistic``: interpretable models on the physics features of
  :class:`~classify.models.transformers.FeatureExtractor` (time indicators and envelope family evidence
  in dB): a shallow decision tree (its thresholds printed by :meth:`WindowModel.explain`) and a
  standardised multinomial logistic regression (its coefficients per class and feature).
* ``forest``, ``svm``: feature baselines (random forest; RBF SVM with Platt probabilities).
* ``hybrid``: the forest with the rules' confirmed fault families as a prior.
* ``mlp``: a small neural network (scikit-learn's multi-layer perceptron) on the same standardised
  physics features: the neural classifier on the model-based representation.
* ``cnn_raw``, ``cnn_envelope``: torch CNNs in :mod:`classify.models.neural` (imported only when
  asked for).

Every model is seeded (``random_state``) and deterministic. :func:`save_model` writes one file
that is safe to share: a skops file (``.skops``) for the scikit-learn models, a safetensors
file (``.safetensors``) for the torch networks, the metadata (class, parameters, classes,
feature names, window, versions) as plain JSON inside. :func:`load_classifier` (alias
:func:`load_model`) reads it back without running code from the file; an old pickle (joblib)
model file is refused with a one-line error unless ``trust_pickle=True``.

Examples
--------
>>> from classify.models import make_model
>>> make_model("tree", max_depth=3).name
'tree'
"""

from __future__ import annotations

import importlib
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from classify.features.windowing import _groups, bearings_of
from frbd_data.errors import FrbdError, UnknownNameError, check_output_path
from frbd_data.recordings.recording import Windows

__all__ = [
    "CLASSIFIER_NAMES",
    "FEATURE_MODELS",
    "MODEL_FORMAT",
    "ForestModel",
    "HybridModel",
    "LogisticModel",
    "MlpModel",
    "RulesModel",
    "SoftVote",
    "SvmModel",
    "TreeModel",
    "WindowModel",
    "load_classifier",
    "load_model",
    "make_model",
    "model_suffix",
    "physics_features",
    "save_model",
]

#: Every classifier name, in results and on the command line.
CLASSIFIER_NAMES: tuple[str, ...] = (
    "rules",
    "tree",
    "logistic",
    "forest",
    "svm",
    "hybrid",
    "mlp",
    "cnn_raw",
    "cnn_envelope",
)
#: Format version of the model files written by :func:`save_model`.
MODEL_FORMAT = 2
_TORCH_CLASSES = {"cnn_raw": "CnnRawModel", "cnn_envelope": "CnnEnvelopeModel"}


def _check_windows(windows) -> Windows:
    if not isinstance(windows, Windows):
        raise TypeError(f"windows must be frbd_data.recordings.Windows, got {type(windows).__name__}")
    if len(windows) == 0:
        raise FrbdError("no windows")
    return windows


def _labels(windows: Windows, y) -> np.ndarray:
    lab = windows.y if y is None else np.asarray(y)
    if lab.shape != (len(windows),):
        raise FrbdError(f"y must have one label per window ({len(windows)}), got shape {lab.shape}")
    return lab.astype(str).astype(object)


def physics_features(windows: Windows, **params) -> tuple[np.ndarray, list[str]]:
    """Physics features of every window at its own operating point.

    Windows are grouped by (``fs``, ``speed_rpm``, ``bearing_model``) of their metadata and each
    group is transformed by a :class:`~classify.models.transformers.FeatureExtractor` set to that point.

    Parameters
    ----------
    windows : Windows
    **params
        FeatureExtractor settings (``features``, ``prewhiten``, ``n_harmonics``, ``slip``,
        ``threshold_db``).

    Returns
    -------
    F : ndarray of shape (n_windows, n_features)
    names : list of str
    """
    from classify.models.transformers import FeatureExtractor

    w = _check_windows(windows)
    bearings = bearings_of(w.meta)
    F = None
    names: list[str] = []
    for (fs, rpm, model), idx in _groups(w.meta):
        fx = FeatureExtractor(fs_hz=fs, speed_rpm=rpm, bearing=bearings[model], **params)
        block = fx.fit_transform(w.X[idx])
        if F is None:
            F = np.empty((len(w), block.shape[1]))
            names = [str(n) for n in fx.get_feature_names_out()]
        F[idx] = block
    return F, names


class WindowModel:
    """Base class of the frbd classifiers: fit/predict on :class:`Windows`.

    Subclasses set ``name`` and implement :meth:`fit`, :meth:`predict_proba`, :meth:`explain`,
    :meth:`get_state` and :meth:`from_state`. After ``fit``: ``classes_`` (sorted labels, the
    columns of :meth:`predict_proba`) and ``training_`` (a dict: n_windows, class counts,
    wall time).
    """

    name: ClassVar[str] = ""
    #: Allowed constructor parameters and their defaults.
    defaults: ClassVar[dict[str, Any]] = {}
    #: True when a window's probabilities are the same bits whatever other windows share the
    #: ``predict_proba`` call (trees, forests, libsvm: row by row). False where a matrix product
    #: (BLAS, oneDNN) may sum in another order for another batch shape.
    rowwise_exact: ClassVar[bool] = False

    def __init__(self, **params: Any) -> None:
        unknown = [k for k in params if k not in self.defaults]
        if unknown:
            raise UnknownNameError(f"{self.name} parameter", unknown[0], list(self.defaults) or ["(none)"])
        self.params = {**self.defaults, **params}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({args})"

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor parameters (scikit-learn convention)."""
        return dict(self.params)

    def _check_fitted(self) -> None:
        if not hasattr(self, "classes_"):
            raise FrbdError(f"the {self.name} model is not trained: call fit() (frbd train) first")

    def fit(self, windows: Windows, y=None) -> WindowModel:
        """Learn from labelled windows (``y`` defaults to ``windows.meta['fault_type']``)."""
        raise NotImplementedError

    def predict_proba(self, windows: Windows) -> np.ndarray:
        """Class probabilities, shape (n_windows, n_classes), columns ``classes_``."""
        raise NotImplementedError

    def predict(self, windows: Windows) -> np.ndarray:
        """Label of every window (object array of str in the fault_type vocabulary)."""
        p = self.predict_proba(windows)
        return np.asarray(self.classes_, dtype=object)[np.argmax(p, axis=1)]

    def explain(self) -> str:
        """What the model learned, readable."""
        raise NotImplementedError

    def get_state(self) -> dict:
        """Everything needed to rebuild the fitted model (picklable)."""
        raise NotImplementedError

    @classmethod
    def from_state(cls, state: dict) -> WindowModel:
        """The model rebuilt from :meth:`get_state`."""
        raise NotImplementedError

    def _record_training(self, y: np.ndarray, t0: float) -> None:
        labels, counts = np.unique(y, return_counts=True)
        self.training_ = {
            "n_windows": int(len(y)),
            "class_counts": {str(k): int(v) for k, v in zip(labels, counts, strict=True)},
            "fit_time_s": time.perf_counter() - t0,
        }


# ---- rules ---------------------------------------------------------------------------------
class RulesModel(WindowModel):
    """The rule-based envelope diagnoser as a WindowModel: nothing is learned.

    Each window gets the rules' window label (:meth:`EnvelopeRuleClassifier.predict`) at its own
    operating point; :meth:`predict_proba` is the one-hot of it. (``frbd evaluate --classifier
    rules`` keeps the recording-level diagnosis with its averaged-spectrum evidence.)
    """

    name = "rules"
    defaults: ClassVar[dict[str, Any]] = {}

    def fit(self, windows: Windows, y=None) -> RulesModel:
        from classify.models.rules import CLASSES

        t0 = time.perf_counter()
        w = _check_windows(windows)
        self.classes_ = np.array(sorted(CLASSES), dtype=object)
        labelled = y is not None or "fault_type" in w.meta.columns
        self._record_training(_labels(w, y) if labelled else np.array([], dtype=object), t0)
        return self

    def _ensure(self) -> None:
        if not hasattr(self, "classes_"):
            from classify.models.rules import CLASSES

            self.classes_ = np.array(sorted(CLASSES), dtype=object)

    def predict(self, windows: Windows) -> np.ndarray:
        from classify.models.rules import EnvelopeRuleClassifier

        self._ensure()
        w = _check_windows(windows)
        bearings = bearings_of(w.meta)
        out = np.empty(len(w), dtype=object)
        for (fs, rpm, model), idx in _groups(w.meta):
            clf = EnvelopeRuleClassifier(fs_hz=fs, speed_rpm=rpm, bearing=bearings[model]).fit(w.X[idx])
            out[idx] = clf.predict(w.X[idx])
        return out

    def predict_proba(self, windows: Windows) -> np.ndarray:
        pred = self.predict(windows)
        return (pred[:, None] == self.classes_[None, :]).astype(float)

    def explain(self) -> str:
        return (
            "rules: envelope diagnosis with no training. A window is outer / inner / rolling_element when "
            "at least 3 of the first 5 BPFO / BPFI (+/- fr sidebands) / 2xBSF (+/- FTF) harmonics stand "
            "12 dB above the local floor of the squared envelope spectrum in a kurtogram band; otherwise "
            "normal (see classify.models.rules)."
        )

    def get_state(self) -> dict:
        return {"params": dict(self.params), "training": getattr(self, "training_", None)}

    @classmethod
    def from_state(cls, state: dict) -> RulesModel:
        m = cls(**state.get("params", {}))
        m._ensure()
        if state.get("training") is not None:
            m.training_ = state["training"]
        return m


# ---- models on the physics features ---------------------------------------------------------
_FEATURE_PARAMS = ("features", "prewhiten", "n_harmonics", "slip", "threshold_db")


class _FeatureModel(WindowModel):
    """A scikit-learn estimator on :func:`physics_features`."""

    defaults: ClassVar[dict[str, Any]] = {"random_state": 0}

    def _estimator(self):
        raise NotImplementedError

    def _feature_params(self) -> dict:
        out = {}
        for k in _FEATURE_PARAMS:
            if k in self.params:
                v = self.params[k]
                out[k] = tuple(v) if k == "features" else v
        return out

    def _design(self, windows: Windows) -> tuple[np.ndarray, list[str]]:
        """The feature matrix and names the estimator is fitted on (the physics features)."""
        return physics_features(windows, **self._feature_params())

    def features(self, windows: Windows) -> np.ndarray:
        """The feature matrix the model sees, shape (n_windows, n_features); for a model adapted to
        a target (:meth:`adapted`), moved from the target's statistics to the training set's."""
        F, names = self._design(windows)
        if hasattr(self, "feature_names_") and names != self.feature_names_:
            raise FrbdError(f"the {self.name} model was trained on other features than these windows give")
        return self._moved(F)

    def _moved(self, F: np.ndarray) -> np.ndarray:
        """Features of target windows moved to the training set's statistics (:meth:`adapted`)."""
        if getattr(self, "target_stats_", None) is not None:
            mu_s, sd_s = (np.asarray(v, dtype=float) for v in self.source_stats_)
            mu_t, sd_t = (np.asarray(v, dtype=float) for v in self.target_stats_)
            F = (F - mu_t) / sd_t * sd_s + mu_s
        return F

    @property
    def needs_target_windows(self) -> bool:
        """True for a model from :meth:`adapted`: it is meant to be adapted, with
        :meth:`adapted`, to the unlabelled windows of the recordings it diagnoses."""
        return getattr(self, "adaptation_", None) is not None

    def adapted(self, windows: Windows) -> _FeatureModel:
        """A copy adapted to a target domain without its labels (feature standardisation on the
        target): every feature of a target window is standardised with the mean and standard
        deviation of ``windows`` (unlabelled target windows, e.g. every window of the recordings
        to be diagnosed) and mapped to the training set's mean and standard deviation, so that the
        fitted estimator sees target features on the scale it learned. ``fault_type`` labels of
        ``windows``, if any, are not read."""
        import copy

        self._check_fitted()
        w = _check_windows(windows)
        F, names = self._design(w)
        if names != self.feature_names_:
            raise FrbdError(f"the {self.name} model was trained on other features than these windows give")
        m = copy.deepcopy(self)
        m.target_stats_ = (F.mean(axis=0).tolist(), np.maximum(F.std(axis=0), 1e-9).tolist())
        m.adaptation_ = {"method": "feature standardisation on the target", "n_target_windows": int(len(w))}
        return m

    def fit(self, windows: Windows, y=None) -> _FeatureModel:
        """Compute the physics features of the windows and fit the estimator.

        Parameters
        ----------
        windows : Windows
        y : array-like of str, optional
            One label per window; default ``windows.meta['fault_type']``.

        Returns
        -------
        self
        """
        t0 = time.perf_counter()
        w = _check_windows(windows)
        lab = _labels(w, y)
        if len(set(lab)) < 2:
            raise FrbdError(f"training needs at least 2 classes, got only {sorted(set(lab))}")
        F, names = self._design(w)
        est = self._estimator()
        try:
            est.fit(F, lab)
        except (TypeError, ValueError) as exc:  # a bad --param value reaches sklearn's validation
            raise FrbdError(f"{self.name}: {str(exc).splitlines()[0]}") from None
        self.estimator_ = est
        self.feature_names_ = names
        self.source_stats_ = (F.mean(axis=0).tolist(), np.maximum(F.std(axis=0), 1e-9).tolist())
        self.target_stats_ = None
        self.classes_ = np.asarray(est.classes_, dtype=object)
        self._after_fit(F, names, lab)
        self._record_training(lab, t0)
        self.training_["train_accuracy"] = float(np.mean(est.predict(F) == lab))
        return self

    def _after_fit(self, F: np.ndarray, names: list[str], y: np.ndarray) -> None:
        """What a subclass learns besides the estimator, from the training features."""

    def predict_proba(self, windows: Windows) -> np.ndarray:
        self._check_fitted()
        return self.estimator_.predict_proba(self.features(windows))

    def predict(self, windows: Windows) -> np.ndarray:
        self._check_fitted()
        return np.asarray(self.estimator_.predict(self.features(windows)), dtype=object)

    def get_state(self) -> dict:
        self._check_fitted()
        return {
            "params": dict(self.params),
            "estimator": self.estimator_,
            "feature_names": list(self.feature_names_),
            "classes": [str(c) for c in self.classes_],
            "training": dict(self.training_),
            "source_stats": getattr(self, "source_stats_", None),
            "target_stats": getattr(self, "target_stats_", None),
            "adaptation": getattr(self, "adaptation_", None),
        }

    @classmethod
    def from_state(cls, state: dict) -> _FeatureModel:
        m = cls(**state["params"])
        m.estimator_ = state["estimator"]
        m.feature_names_ = list(state["feature_names"])
        m.classes_ = np.asarray(state["classes"], dtype=object)
        m.training_ = dict(state.get("training") or {})
        m.source_stats_ = state.get("source_stats")
        m.target_stats_ = state.get("target_stats")
        if state.get("adaptation"):
            m.adaptation_ = dict(state["adaptation"])
        return m

    def _header(self) -> str:
        t = getattr(self, "training_", {})
        counts = ", ".join(f"{k} {v}" for k, v in t.get("class_counts", {}).items())
        text = (
            f"{self.name}: {len(self.feature_names_)} physics features; trained on "
            f"{t.get('n_windows')} windows ({counts})"
        )
        a = getattr(self, "adaptation_", None)
        if a:
            text += (
                f"\nadapted to the target without labels ({a['method']}): it needs the target's "
                f"unlabelled windows and saw {a['n_target_windows']} of them; adapt it to other "
                "recordings with adapted(windows)"
            )
        return text


def _with_feature_defaults(d: dict) -> dict:
    return {
        **d,
        "features": ("time", "envelope"),
        "prewhiten": True,
        "n_harmonics": 5,
        "slip": 0.02,
        "threshold_db": 12.0,
    }


class TreeModel(_FeatureModel):
    """A shallow decision tree (CART, Gini) on the physics features; its rules are printable."""

    name = "tree"
    rowwise_exact = True
    defaults: ClassVar[dict[str, Any]] = _with_feature_defaults(
        {"max_depth": 4, "min_samples_leaf": 5, "class_weight": "balanced", "random_state": 0}
    )

    def _estimator(self):
        from sklearn.tree import DecisionTreeClassifier

        p = self.params
        return DecisionTreeClassifier(
            max_depth=p["max_depth"],
            min_samples_leaf=p["min_samples_leaf"],
            class_weight=p["class_weight"],
            random_state=p["random_state"],
        )

    def explain(self) -> str:
        from sklearn.tree import export_text

        self._check_fitted()
        imp = self.estimator_.feature_importances_
        top = np.argsort(imp)[::-1][:5]
        tops = ", ".join(f"{self.feature_names_[i]} {imp[i]:.2f}" for i in top if imp[i] > 0)
        text = export_text(self.estimator_, feature_names=list(self.feature_names_), decimals=2)
        return f"{self._header()}\nimportance: {tops}\n{text.rstrip()}"


class LogisticModel(_FeatureModel):
    """Multinomial logistic regression on standardised physics features."""

    name = "logistic"
    defaults: ClassVar[dict[str, Any]] = _with_feature_defaults(
        {"C": 1.0, "max_iter": 2000, "class_weight": "balanced", "random_state": 0}
    )

    def _estimator(self):
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        p = self.params
        return make_pipeline(
            StandardScaler(),
            LogisticRegression(
                C=p["C"],
                max_iter=p["max_iter"],
                class_weight=p["class_weight"],
                random_state=p["random_state"],
            ),
        )

    def explain(self, top: int = 8) -> str:
        """Per class: intercept and the ``top`` largest coefficients (per standard deviation of the
        feature), with feature names."""
        self._check_fitted()
        lr = self.estimator_[-1]
        lines = [self._header(), "coefficients per standard deviation of each feature (log-odds):"]
        coef = lr.coef_
        classes = list(self.classes_)
        if coef.shape[0] == 1:  # binary: one row, for classes[1]
            coef = np.vstack([-coef, coef])
        for k, c in enumerate(classes):
            order = np.argsort(-np.abs(coef[k]))[:top]
            terms = ", ".join(f"{self.feature_names_[i]} {coef[k, i]:+.2f}" for i in order)
            icpt = lr.intercept_[k] if lr.intercept_.size == len(classes) else 0.0
            lines.append(f"  {c:16s} intercept {icpt:+.2f}; {terms}")
        return "\n".join(lines)

    def coefficients(self) -> pd.DataFrame:
        """All coefficients: rows = classes, columns = feature names (per standard deviation)."""
        self._check_fitted()
        lr = self.estimator_[-1]
        return pd.DataFrame(
            lr.coef_, index=list(self.classes_)[-lr.coef_.shape[0] :], columns=self.feature_names_
        )


class ForestModel(_FeatureModel):
    """Random forest on the physics features (a baseline)."""

    name = "forest"
    rowwise_exact = True
    defaults: ClassVar[dict[str, Any]] = _with_feature_defaults(
        {
            "n_estimators": 200,
            "max_depth": None,
            "min_samples_leaf": 1,
            "class_weight": "balanced",
            "random_state": 0,
            "n_jobs": 1,
        }
    )

    def _estimator(self):
        from sklearn.ensemble import RandomForestClassifier

        p = self.params
        return RandomForestClassifier(
            n_estimators=p["n_estimators"],
            max_depth=p["max_depth"],
            min_samples_leaf=p["min_samples_leaf"],
            class_weight=p["class_weight"],
            random_state=p["random_state"],
            n_jobs=p["n_jobs"],
        )

    def explain(self, top: int = 10) -> str:
        self._check_fitted()
        imp = self.estimator_.feature_importances_
        order = np.argsort(imp)[::-1][:top]
        lines = [self._header(), f"{self.params['n_estimators']} trees; impurity importances:"]
        lines += [f"  {self.feature_names_[i]:28s} {imp[i]:.3f}" for i in order]
        return "\n".join(lines)


class SvmModel(_FeatureModel):
    """RBF support-vector machine on standardised physics features, with sigmoid (Platt)
    probabilities from :class:`~sklearn.calibration.CalibratedClassifierCV` (``cv`` folds,
    ``ensemble=False``: one SVM fitted on all the data; ``SVC(probability=True)`` is deprecated)."""

    name = "svm"
    rowwise_exact = True
    defaults: ClassVar[dict[str, Any]] = _with_feature_defaults(
        {"C": 1.0, "gamma": "scale", "class_weight": "balanced", "cv": 5, "random_state": 0}
    )

    def _estimator(self):
        from sklearn.calibration import CalibratedClassifierCV
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler
        from sklearn.svm import SVC

        p = self.params
        svc = SVC(C=p["C"], gamma=p["gamma"], class_weight=p["class_weight"], random_state=p["random_state"])
        return make_pipeline(
            StandardScaler(), CalibratedClassifierCV(svc, method="sigmoid", cv=p["cv"], ensemble=False)
        )

    def predict(self, windows: Windows) -> np.ndarray:
        # argmax of the calibrated probabilities, so that predict and predict_proba agree
        return WindowModel.predict(self, windows)

    def explain(self) -> str:
        self._check_fitted()
        svc = self.estimator_[-1].calibrated_classifiers_[0].estimator
        per = ", ".join(f"{c} {n}" for c, n in zip(self.classes_, svc.n_support_, strict=True))
        return (
            f"{self._header()}\nRBF SVM, C={self.params['C']}, gamma={self.params['gamma']}: "
            f"{int(svc.n_support_.sum())} support vectors ({per}); sigmoid-calibrated probabilities; "
            "not interpretable per feature (use tree or logistic for readable evidence)."
        )


class MlpModel(_FeatureModel):
    """A small neural network on the standardised physics features: scikit-learn's
    :class:`~sklearn.neural_network.MLPClassifier` (ReLU layers of ``hidden`` units, L2 penalty
    ``alpha``), trained full-batch by L-BFGS for at most ``max_iter`` iterations (scikit-learn's
    advice for small training sets: a corpus gives a few hundred windows). The same features as
    ``forest`` and ``svm``, so that it answers whether a neural classifier does better or worse
    than those on the model-based representation (the CNNs learn their own representation from
    the spectra instead).

    The settings were fixed before any run (docs/benchmark.md, "A neural network on the physics
    features"): two hidden layers of 64 and 32 units, ``alpha`` 1e-3 (ten times scikit-learn's
    default, for the small corpus), at most 500 iterations.
    """

    name = "mlp"
    defaults: ClassVar[dict[str, Any]] = _with_feature_defaults(
        {"hidden": (64, 32), "alpha": 1e-3, "max_iter": 500, "random_state": 0}
    )

    def _estimator(self):
        from sklearn.neural_network import MLPClassifier
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        p = self.params
        hidden = p["hidden"]
        if isinstance(hidden, (int, np.integer)):
            hidden = (hidden,)
        if not (
            isinstance(hidden, (list, tuple))
            and hidden
            and all(isinstance(h, (int, np.integer)) and not isinstance(h, bool) and h >= 1 for h in hidden)
        ):
            raise FrbdError(f"mlp: hidden must be a list of layer sizes >= 1, got {hidden!r}")
        return make_pipeline(
            StandardScaler(),
            MLPClassifier(
                hidden_layer_sizes=tuple(int(h) for h in hidden),
                solver="lbfgs",
                alpha=p["alpha"],
                max_iter=p["max_iter"],
                random_state=p["random_state"],
            ),
        )

    def fit(self, windows: Windows, y=None) -> MlpModel:
        import warnings

        from sklearn.exceptions import ConvergenceWarning

        with warnings.catch_warnings():  # max_iter reached: reported in training_ instead
            warnings.simplefilter("ignore", ConvergenceWarning)
            super().fit(windows, y)
        net = self.estimator_[-1]
        self.training_["iterations"] = int(net.n_iter_)
        self.training_["final_loss"] = float(net.loss_)
        return self

    def explain(self) -> str:
        self._check_fitted()
        net = self.estimator_[-1]
        sizes = [len(self.feature_names_), *net.hidden_layer_sizes, len(self.classes_)]
        n_par = int(sum(w.size for w in net.coefs_) + sum(b.size for b in net.intercepts_))
        t = self.training_
        return (
            f"{self._header()}\nMLP {'-'.join(map(str, sizes))} "
            f"(ReLU, L-BFGS, alpha {self.params['alpha']:g}), {n_par} parameters; "
            f"{t.get('iterations')} iterations, final loss {t.get('final_loss', float('nan')):.4f}; "
            "not interpretable per feature (use tree or logistic for readable evidence)."
        )


# ---- hybrid: the forest with the rules' evidence --------------------------------------------
#: The rules' verdict on a window or a recording as the hybrid reads it: the label of a periodic
#: family found (BPFO outer, BPFI inner, 2xBSF rolling_element), ``impulsive`` (the rules'
#: rolling_element by exclusion: no family, spectral kurtosis >= 1) or ``normal``.
RULE_VERDICTS: tuple[str, ...] = ("normal", "inner", "outer", "rolling_element", "impulsive")
#: Likelihood of a confirmed periodic family under any other class (``prior``): the rules confirm a
#: family by chance with probability below ``alpha`` = 0.01 (binomial window count,
#: :func:`classify.models.rules.min_confirming_windows`), not a value fitted to any recording.
CONFIRMED_FALSE_ALARM: float = 0.01
_VERDICT_CACHE: dict[tuple, str] = {}
_VERDICT_CACHE_SIZE = 4096


def rules_window_verdicts(
    F: np.ndarray, names: list[str], *, min_harmonics: int = 3, sk_threshold: float = 1.0
) -> np.ndarray:
    """The rules' decision on each window (:mod:`classify.models.rules`, step 4) read from its
    physics features (the envelope group holds the numbers the rules compare): the decision family
    with the most significant harmonics (then the largest summed dB) among those with at least
    ``min_harmonics``; else ``impulsive`` when ``sk_max`` >= ``sk_threshold``; else ``normal``."""
    from classify.models.rules import DECISION_FAMILIES

    ix = {n: i for i, n in enumerate(names)}
    missing = [f"{f}_n_significant" for f in DECISION_FAMILIES if f"{f}_n_significant" not in ix]
    if missing or "sk_max" not in ix:
        raise FrbdError("the hybrid needs the envelope features (features: [time, envelope])")
    fams = list(DECISION_FAMILIES)
    nsig = np.column_stack([F[:, ix[f"{f}_n_significant"]] for f in fams])
    score = np.column_stack([F[:, ix[f"{f}_score_db"]] for f in fams])
    rank = np.where(nsig >= min_harmonics, nsig * 1e6 + score, -np.inf)
    best = np.argmax(rank, axis=1)
    found = np.isfinite(rank[np.arange(len(F)), best])
    labels = np.array([DECISION_FAMILIES[fams[j]] for j in best], dtype=object)
    out = np.where(found, labels, np.where(F[:, ix["sk_max"]] >= sk_threshold, "impulsive", "normal"))
    return out.astype(object)


def rules_recording_verdict(X: np.ndarray, fs_hz: float, speed_rpm: float, bearing) -> str:
    """The rules' diagnosis of the windows ``X`` of one recording (the window-averaged evidence and
    the confirmation rule of :func:`classify.models.rules.aggregate`) as one of
    :data:`RULE_VERDICTS`; cached by the windows' digest (the benchmark asks once per seed)."""
    import hashlib

    from classify.models.rules import DECISION_FAMILIES, EnvelopeRuleClassifier

    a = np.ascontiguousarray(X, dtype=float)
    key = (
        float(fs_hz),
        float(speed_rpm),
        getattr(bearing, "name", str(bearing)),
        a.shape,
        hashlib.blake2b(a.tobytes(), digest_size=16).digest(),
    )
    if key not in _VERDICT_CACHE:
        d = EnvelopeRuleClassifier(fs_hz=fs_hz, speed_rpm=speed_rpm, bearing=bearing).fit(a).diagnose(a)
        if d.rule == "periodic_family" and d.family in DECISION_FAMILIES:
            v = DECISION_FAMILIES[d.family]
        elif d.rule == "impulsive_without_family":
            v = "impulsive"
        else:
            v = "normal"
        if len(_VERDICT_CACHE) >= _VERDICT_CACHE_SIZE:
            _VERDICT_CACHE.clear()
        _VERDICT_CACHE[key] = v
    return _VERDICT_CACHE[key]


def _recording_groups(meta: pd.DataFrame) -> list[tuple[tuple, np.ndarray]]:
    """Row indices of the windows of one recording at one operating point (``recording_id``; each
    window alone when the windows have no recording ids)."""
    ids = (
        meta["recording_id"].astype(str).to_numpy()
        if "recording_id" in meta.columns
        else np.array([f"#{i}" for i in range(len(meta))], dtype=object)
    )
    out = []
    for key, idx in _groups(meta):
        for rid in dict.fromkeys(ids[idx]):
            out.append(((*key, rid), idx[ids[idx] == rid]))
    return out


class HybridModel(ForestModel):
    """The forest on the physics features combined with the rules' verdict (``combine``):

    * ``prior`` (default): the rules' *positive* evidence as a prior at the recording level. When
      the rules confirm a periodic family in a window's recording (the rules' recording diagnosis
      of the windows sharing its ``recording_id``, ``evidence: recording``; or its own window,
      ``evidence: window``), the forest's probabilities of the other classes are multiplied by
      :data:`CONFIRMED_FALSE_ALARM` (the rules' confirmation is built to be reached by chance with
      probability below that, ``alpha`` of :func:`classify.models.rules.min_confirming_windows`),
      i.e. a likelihood ratio of 100 for the confirmed class, and renormalised. A ``normal`` or
      ``impulsive`` verdict leaves the forest alone: how often the rules miss a fault depends on
      the machine's signal-to-noise ratio, which the rules cannot know.
    * ``learned_prior``: naive-Bayes fusion with ``P(verdict | class)`` learned on the training
      corpus (counts of the rules' window verdicts per class plus one); on simulated training
      data the rules miss few faults, so a ``normal`` verdict weighs heavily for normal.
    * ``features``: the rules' window verdict as five one-hot features next to the physics
      features of the same forest.

    The forest itself is the ``forest`` model's (same features, parameters and seed) except with
    ``features``. The counts of the training windows' verdicts per class are kept (``explain``).
    """

    name = "hybrid"
    defaults: ClassVar[dict[str, Any]] = {**ForestModel.defaults, "combine": "prior", "evidence": "recording"}

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if self.params["combine"] not in ("prior", "learned_prior", "features"):
            raise FrbdError(
                "hybrid combine must be 'prior', 'learned_prior' or 'features', got "
                f"{self.params['combine']!r}"
            )
        if self.params["evidence"] not in ("recording", "window"):
            raise FrbdError(
                f"hybrid evidence must be 'recording' or 'window', got {self.params['evidence']!r}"
            )

    def _design(self, windows: Windows) -> tuple[np.ndarray, list[str]]:
        F, names = physics_features(windows, **self._feature_params())
        if self.params["combine"] != "features":
            return F, names
        v = rules_window_verdicts(F, names)
        onehot = (v[:, None] == np.array(RULE_VERDICTS, dtype=object)[None, :]).astype(float)
        return np.hstack([F, onehot]), [*names, *(f"rules_{r}" for r in RULE_VERDICTS)]

    def _after_fit(self, F: np.ndarray, names: list[str], y: np.ndarray) -> None:
        v = rules_window_verdicts(F, names)
        counts = np.array([[np.sum((y == c) & (v == r)) for r in RULE_VERDICTS] for c in self.classes_])
        self.verdict_counts_ = counts.astype(int).tolist()
        lik = (counts + 1.0) / (counts.sum(axis=1, keepdims=True) + len(RULE_VERDICTS))
        self.likelihood_ = lik.tolist()

    def _verdicts(self, windows: Windows, F: np.ndarray, names: list[str]) -> np.ndarray:
        if self.params["evidence"] == "window":
            return rules_window_verdicts(F, names)
        out = np.empty(len(windows), dtype=object)
        bearings = bearings_of(windows.meta)
        for (fs, rpm, model, _), idx in _recording_groups(windows.meta):
            out[idx] = rules_recording_verdict(windows.X[idx], fs, rpm, bearings[model])
        return out

    def predict_proba(self, windows: Windows) -> np.ndarray:
        self._check_fitted()
        w = _check_windows(windows)
        F, names = self._design(w)
        if names != self.feature_names_:
            raise FrbdError(f"the {self.name} model was trained on other features than these windows give")
        p = self.estimator_.predict_proba(self._moved(F))
        if self.params["combine"] == "features":
            return p
        v = self._verdicts(w, F, names)
        table = self.likelihood_ if self.params["combine"] == "learned_prior" else self.confirmed_likelihood()
        lik = np.asarray(table, dtype=float)[:, [RULE_VERDICTS.index(x) for x in v]].T
        post = p * lik
        return post / np.maximum(post.sum(axis=1, keepdims=True), 1e-300)

    def confirmed_likelihood(self) -> list[list[float]]:
        """The ``prior`` table, rows ``classes_``, columns :data:`RULE_VERDICTS`: 1 for a
        confirmed family's own class, :data:`CONFIRMED_FALSE_ALARM` for the other classes, 1 for
        every class under a ``normal`` or ``impulsive`` verdict."""
        families = set(RULE_VERDICTS) - {"normal", "impulsive"}
        return [
            [1.0 if (v not in families or v == c) else CONFIRMED_FALSE_ALARM for v in RULE_VERDICTS]
            for c in self.classes_
        ]

    def predict(self, windows: Windows) -> np.ndarray:
        return WindowModel.predict(self, windows)

    def explain(self, top: int = 10) -> str:
        self._check_fitted()
        forest = super().explain(top)
        if self.params["combine"] == "features":
            return f"hybrid (rules' window verdict as 5 one-hot features of the forest)\n{forest}"
        rec = self.params["evidence"] == "recording"
        src = "its recording's rules diagnosis" if rec else "its own window's rules verdict"
        if self.params["combine"] == "prior":
            head = (
                "hybrid: forest probabilities of a window; when the rules confirm a periodic family in "
                f"{src}, the other classes' times {CONFIRMED_FALSE_ALARM:g} (the rules' confirmation "
                "false-alarm bound), renormalised; a normal or impulsive verdict leaves the forest "
                "alone. Training windows' rules verdicts per class:"
            )
            table, fmt = self.verdict_counts_, "{:15d}"
        else:
            head = (
                "hybrid: forest probabilities of a window x P(rules verdict | class), the verdict being "
                f"{src}; P learned from the training corpus (counts + 1):"
            )
            table, fmt = self.likelihood_, "{:15.3f}"
        lines = [head, "  class            " + " ".join(f"{r:>15s}" for r in RULE_VERDICTS)]
        for c, row in zip(self.classes_, table, strict=True):
            lines.append(f"  {str(c):16s} " + " ".join(fmt.format(x) for x in row))
        return "\n".join([*lines, forest])

    def get_state(self) -> dict:
        st = super().get_state()
        st["likelihood"] = [list(map(float, r)) for r in self.likelihood_]
        st["verdict_counts"] = [list(map(int, r)) for r in self.verdict_counts_]
        return st

    @classmethod
    def from_state(cls, state: dict) -> HybridModel:
        m = super().from_state(state)
        m.likelihood_ = [list(map(float, r)) for r in state["likelihood"]]
        m.verdict_counts_ = [list(map(int, r)) for r in state["verdict_counts"]]
        return m


_CLASSES: dict[str, type[WindowModel]] = {
    "rules": RulesModel,
    "tree": TreeModel,
    "logistic": LogisticModel,
    "forest": ForestModel,
    "svm": SvmModel,
    "hybrid": HybridModel,
    "mlp": MlpModel,
}


class SoftVote(WindowModel):
    """Soft voting of trained models: the mean of their window probabilities, equal weights.

    Built from fitted members (a :class:`WindowModel` or a CNN of :mod:`classify.models.neural`,
    not one that needs the target's windows);
    ``classes_`` is the union of theirs, a member's missing class counting 0. Nothing is fitted
    here and nothing is weighted, so the vote adds no constant to choose. A vote is not saved as a
    file: its members are (``save_model`` on each).
    """

    name = "soft_vote"

    def __init__(self, members: Sequence[WindowModel]) -> None:
        members = list(members)
        if len(members) < 2:
            raise FrbdError(f"a soft vote needs at least 2 trained models, got {len(members)}")
        for m in members:
            if not callable(getattr(m, "predict_proba", None)) or not hasattr(m, "classes_"):
                raise FrbdError(f"a soft vote's members are trained models, got {type(m).__name__}")
            if getattr(m, "needs_target_windows", False):
                raise FrbdError(
                    f"{m.name}: a model adapted to target windows cannot vote (adapt the vote's members)"
                )
        super().__init__()
        self.members = members
        self.classes_ = np.array(sorted({str(c) for m in members for c in m.classes_}), dtype=object)

    def __repr__(self) -> str:
        return f"SoftVote([{', '.join(m.name for m in self.members)}])"

    @property
    def rowwise_exact(self) -> bool:  # type: ignore[override]
        """Exact row by row when every member is."""
        return all(getattr(m, "rowwise_exact", False) for m in self.members)

    def fit(self, windows: Windows, y=None) -> SoftVote:
        raise FrbdError("a soft vote is not trained: train its members, then build SoftVote(members)")

    def predict_proba(self, windows: Windows) -> np.ndarray:
        col = {c: i for i, c in enumerate(self.classes_)}
        out = np.zeros((len(windows), len(self.classes_)))
        for m in self.members:
            p = np.asarray(m.predict_proba(windows), dtype=float)
            out[:, [col[str(c)] for c in m.classes_]] += p
        return out / len(self.members)

    def explain(self) -> str:
        head = f"soft vote of {len(self.members)} models (mean of their window probabilities, equal weights):"
        return "\n\n".join([head, *(f"[{i + 1}] {m.explain()}" for i, m in enumerate(self.members))])

    def get_state(self) -> dict:
        raise FrbdError("a soft vote is not saved: save its members")


#: The classifiers on the physics features.
FEATURE_MODELS: tuple[str, ...] = ("tree", "logistic", "forest", "svm", "hybrid", "mlp")


def model_class(name: str) -> type[WindowModel]:
    """The class of classifier ``name`` (torch ones imported here)."""
    key = str(name).strip().lower()
    if key not in CLASSIFIER_NAMES:
        raise UnknownNameError("classifier", str(name), list(CLASSIFIER_NAMES))
    if key in _TORCH_CLASSES:
        try:
            mod = importlib.import_module("classify.models.neural")
        except ImportError as exc:
            raise FrbdError(
                f"classifier {key!r} needs torch (pip install torch==2.13.0, then "
                f"pip install -e '.[nn]'): {exc}"
            ) from None
        return getattr(mod, _TORCH_CLASSES[key])
    return _CLASSES[key]


def make_model(name: str, **params: Any) -> WindowModel:
    """A new (untrained) classifier by name.

    Parameters
    ----------
    name : str
        One of :data:`CLASSIFIER_NAMES`.
    **params
        Its settings (``TreeModel.defaults`` etc.; unknown keys are an error).

    Raises
    ------
    UnknownNameError
        Unknown classifier or parameter name, with close matches.
    """
    cls = model_class(name)
    try:
        return cls(**params)
    except TypeError as exc:  # a duck-typed class (torch) with its own keyword-only __init__
        raise FrbdError(f"{cls.name}: {exc}") from None


def _versions() -> dict:
    import sklearn

    import frbd_data

    v = {
        "frbd": getattr(frbd_data, "__version__", None),
        "numpy": np.__version__,
        "sklearn": sklearn.__version__,
    }
    try:
        import torch  # noqa: F401  (only if it is already loaded: never import it just for this)
    except ImportError:
        pass
    import sys

    if "torch" in sys.modules:
        v["torch"] = sys.modules["torch"].__version__
    return v


#: File extension of the scikit-learn (and rules) models: a skops file (``skops.io``).
SKOPS_SUFFIX = ".skops"
#: File extension of the torch networks: safetensors weights, metadata as JSON in its header.
TORCH_SUFFIX = ".safetensors"
#: Extensions of the format-1 pickle (joblib) model files, read only with ``trust_pickle``.
PICKLE_SUFFIXES = (".joblib", ".pkl", ".pickle")
#: Types inside frbd's skops files that skops does not trust by default: the scikit-learn
#: internals of the tree, forest and calibrated SVM. Anything else in a file is refused.
SKOPS_TRUSTED = (
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._SigmoidCalibration",
    "sklearn.tree._tree.Tree",
)
_TORCH_MODULE = "classify.models.neural"


def model_suffix(model) -> str:
    """The file extension a model is saved with: ``.safetensors`` for the torch networks,
    ``.skops`` for the others."""
    return TORCH_SUFFIX if type(model).__module__ == _TORCH_MODULE else SKOPS_SUFFIX


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON data")


def save_model(model: WindowModel, path, *, overwrite: bool = False, training: Mapping | None = None) -> Path:
    """Write a trained model to one file that is safe to share, atomically.

    scikit-learn models (and the rules) go to a skops file (``.skops``, :mod:`skops.io`: loading
    it builds only known types) holding the fitted estimator and ``frbd_json``, the metadata as a
    JSON string; the torch networks to a safetensors file (``.safetensors``: tensors only) with
    the metadata as JSON in its header. The metadata: ``{"frbd_model_format": 2, "class":
    "module:QualName", "name", "state" (model.get_state() without the estimator or weights),
    "versions", "training"}``.

    Parameters
    ----------
    model : WindowModel
    path : path of the file (its folder must exist), with the extension of :func:`model_suffix`
    overwrite : bool
        Replace an existing file (otherwise a FrbdError).
    training : mapping, optional
        Extra provenance (dataset, window_s ...), merged into ``training``.

    Returns
    -------
    Path
    """
    import json

    if not isinstance(model, WindowModel) and not all(
        hasattr(model, a) for a in ("name", "get_state", "predict", "predict_proba")
    ):
        raise TypeError(f"model must be a WindowModel, got {type(model).__name__}")
    p = check_output_path(path, overwrite, "model file")
    if p.is_dir():
        raise FrbdError(f"model file '{p}' is a folder")
    want = model_suffix(model)
    if p.suffix.lower() != want:
        raise FrbdError(
            f"model file '{p}': a {model.name} model is saved as a {want} file, not "
            f"'{p.suffix or '(no extension)'}' (pickle files are no longer written)"
        )
    cls = type(model)
    state = dict(model.get_state())
    estimator = state.pop("estimator", None)
    weights = state.pop("state_dict", None)
    meta = {
        "frbd_model_format": MODEL_FORMAT,
        "class": f"{cls.__module__}:{cls.__qualname__}",
        "name": model.name,
        "state": state,
        "versions": _versions(),
        "training": {**(getattr(model, "training_", None) or {}), **dict(training or {})},
    }
    text = json.dumps(meta, default=_json_default)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    try:
        if want == TORCH_SUFFIX:
            import io

            import torch
            from safetensors.torch import save_file

            sd = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
            save_file({k: v.contiguous() for k, v in sd.items()}, str(tmp), metadata={"frbd_json": text})
        else:
            import skops.io as sio

            sio.dump({"frbd_json": text, "estimator": estimator}, tmp)
        check_output_path(p, overwrite, "model file")  # again: it may have appeared meanwhile
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


def _file_kind(p: Path) -> str:
    """'skops' (a zip), 'safetensors' (8-byte header length, then JSON) or 'other'."""
    with open(p, "rb") as fh:
        head = fh.read(9)
    if head[:4] == b"PK\x03\x04":
        return "skops"
    if len(head) == 9 and head[8:9] == b"{":
        return "safetensors"
    return "other"


def _check_payload(p: Path, payload, formats: tuple[int, ...]) -> dict:
    if not isinstance(payload, dict) or "frbd_model_format" not in payload:
        raise FrbdError(f"'{p}' is not an frbd model file (write one with frbd train)")
    if payload["frbd_model_format"] not in formats:
        raise FrbdError(
            f"'{p}' has model format {payload['frbd_model_format']!r}; this frbd reads format "
            f"{' or '.join(str(f) for f in formats)}"
        )
    return payload


def read_model_file(path, *, trust_pickle: bool = False) -> dict:
    """The payload of a model file (checked), without rebuilding the model.

    A skops or safetensors file (format 2) is read without running any code it could hold: skops
    builds only known scikit-learn / numpy types (and :data:`SKOPS_TRUSTED`), safetensors holds
    tensors and a JSON header. A pickle (joblib, format 1) can run arbitrary code when it is
    read, so it is refused with a one-line error unless ``trust_pickle`` is True.

    Returns
    -------
    dict
        The metadata, with ``state["estimator"]`` (skops) or ``state["tensors"]`` (safetensors).
    """
    import json

    p = Path(path)
    if not p.exists():
        raise FrbdError(f"model file '{p}' does not exist")
    if not p.is_file():
        raise FrbdError(f"model file '{p}' is not a file")
    try:
        kind = _file_kind(p)
    except OSError as exc:
        raise FrbdError(f"model file '{p}' cannot be read ({exc.strerror or type(exc).__name__})") from None
    if kind == "skops":
        import skops.io as sio

        try:
            untrusted = [t for t in sio.get_untrusted_types(file=p) if t not in SKOPS_TRUSTED]
        except Exception as exc:  # noqa: BLE001 - any failure to parse is "not a model file"
            raise FrbdError(f"'{p}' is not a readable frbd model file ({type(exc).__name__})") from None
        if untrusted:
            raise FrbdError(
                f"'{p}' holds types an frbd model does not use ({', '.join(untrusted[:3])}); refused"
            )
        try:
            obj = sio.load(p, trusted=list(SKOPS_TRUSTED))
            payload = json.loads(obj["frbd_json"])
        except Exception as exc:  # noqa: BLE001
            raise FrbdError(f"'{p}' is not a readable frbd model file ({type(exc).__name__})") from None
        payload = _check_payload(p, payload, (MODEL_FORMAT,))
        payload["state"]["estimator"] = obj.get("estimator")
        return payload
    if kind == "safetensors":
        try:
            from safetensors import safe_open
        except ImportError as exc:
            raise FrbdError(
                f"'{p}' is a torch model: it needs torch and safetensors (pip install torch==2.13.0, "
                f"then pip install -e '.[nn]'): {exc}"
            ) from None
        try:
            with safe_open(str(p), framework="pt") as fh:
                payload = json.loads((fh.metadata() or {})["frbd_json"])
                tensors = {k: fh.get_tensor(k) for k in fh.keys()}  # noqa: SIM118
        except Exception as exc:  # noqa: BLE001
            raise FrbdError(f"'{p}' is not a readable frbd model file ({type(exc).__name__})") from None
        payload = _check_payload(p, payload, (MODEL_FORMAT,))
        payload["state"]["tensors"] = tensors
        return payload
    if not trust_pickle:
        raise FrbdError(
            f"'{p}' is not a .skops or .safetensors model file; if it is an old pickle (joblib) model, "
            "loading it can run any code it holds: refused (retrain it, or pass --trust-pickle if you "
            "trust its source)"
        )
    import joblib

    try:
        payload = joblib.load(p)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure is "not a model file"
        raise FrbdError(f"'{p}' is not a readable frbd model file ({type(exc).__name__})") from None
    return _check_payload(p, payload, (1,))


def load_classifier(path, *, trust_pickle: bool = False) -> WindowModel:
    """Read a model written by :func:`save_model` (``.skops`` or ``.safetensors``) safely.

    A pickle (joblib) model file of format 1 is refused with a one-line error unless
    ``trust_pickle`` is True (unpickling can run any code the file holds).

    Raises
    ------
    FrbdError
        Missing, unreadable or foreign file, a pickle without ``trust_pickle``, types skops does
        not trust, unknown format version, or a class that cannot be imported.
    """
    payload = read_model_file(path, trust_pickle=trust_pickle)
    spec = str(payload.get("class", ""))
    mod_name, _, qual = spec.partition(":")
    if not mod_name.startswith("classify.") or not qual:
        raise FrbdError(f"'{path}': model class {spec!r} is not an frbd classifier")
    try:
        obj = importlib.import_module(mod_name)
        for part in qual.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise FrbdError(f"'{path}': cannot import model class {spec!r} ({exc})") from None
    if not (isinstance(obj, type) and hasattr(obj, "from_state")):
        raise FrbdError(f"'{path}': model class {spec!r} is not an frbd classifier")
    try:
        model = obj.from_state(payload["state"])
    except (KeyError, TypeError, ValueError) as exc:
        raise FrbdError(f"'{path}': damaged model state ({type(exc).__name__}: {exc})") from None
    model.training_ = {**(getattr(model, "training_", None) or {}), **payload.get("training", {})}
    model.file_versions_ = payload.get("versions", {})
    return model


def load_model(path, *, trust_pickle: bool = False) -> WindowModel:
    """:func:`load_classifier` (the name ``frbd evaluate`` and ``frbd diagnose`` call): a
    ``.skops`` / ``.safetensors`` model file, a pickle only with ``trust_pickle=True``."""
    return load_classifier(path, trust_pickle=trust_pickle)
