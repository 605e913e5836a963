"""The classifier benchmark of issue 5: model-based versus neural, simulated versus real training.

``run_benchmark(config, report_dir)`` (``frbd benchmark CONFIG --report DIR``) runs, for every
classifier of the config (:mod:`classify.models.classifiers`):

* ``sim_to_real``: trained on a simulated corpus only (a ``frbd sweep`` config, optionally
  calibrated), tested on the real recordings;
* ``fault_size_split``, ``load_split``, ``recording_split``: real-to-real without leakage, the
  folds of :func:`real_splits` (no ``bearing_id`` and no recording on both sides of any fold,
  checked by :func:`check_no_leakage` before any training);
* ``sim_to_real_uncalibrated`` (with a ``calibration``): the feature models trained on the same
  sweep without the calibration fragment, for comparison.
* ``noise_snr_<dB>``: the ``sim_to_real`` models (and the rules) on the real windows with white
  noise added at each SNR (relative to each window's power, seeded);
* ``ablation_<races>_<lubrication>``: the feature models trained on each of the paper's four
  model variants (same sweep, ``model.races`` and ``model.lubrication`` set), tested on the
  same real recordings.

Bad real recordings do not stop the benchmark: a file that cannot be loaded (unreadable,
truncated, a missing channel) or cut into windows is skipped and listed (``skipped_records`` and
``notes`` of ``results.json``, a section of ``report.md``); a recording whose diagnosis fails in a
scenario is a ``per_recording`` entry with ``prediction`` None and its ``error`` (``n_failed`` of
the result), not counted in the accuracy. ``fail_fast=True`` stops at the first instead.

Recordings are decided as ``frbd evaluate`` decides them (:func:`classify.evaluation.evaluate_recordings`:
a trained model by the mean of its window probabilities, the rules by their recording-level
diagnosis); accuracy and macro-F1 are per recording, window accuracy is reported beside them.
The report folder gets ``results.json``, ``report.md``, ``confusion/<scenario>__<classifier>.png``,
the ``sim_to_real`` model files (``models/``) and, by default, the simulated corpora
(``sims/<name>``, reused on a rerun when the config, the frbd code and the checksums match).

Config (YAML; unknown keys are a one-line error with close matches)::

    name: benchmark_cwru
    dataset: cwru
    root: ../../shared/data/cwru     # relative to the config file's folder; --data overrides
    records: null                    # null: the 60 drive-end 12 kHz fault records + the normal ones
    window_s: 1.0
    resample_hz: 12000
    classifiers: {rules: {}, tree: {}, logistic: {}, forest: {}, svm: {}, cnn_raw: {max_epochs: 12}}
    sim_to_real: {config: cwru_like.yaml, calibration: null, set: {}}
    ablation: {variants: [rigid_dry, rigid_grease, flexible_dry, flexible_grease],
               classifiers: [tree, logistic, forest, svm]}   # corpus: sim_to_real's unless given
    splits: {fault_size: {}, load: {train_loads_hp: [0, 1], test_loads_hp: [2, 3]}, recording: {folds: 4}}
    noise: {snr_db: [10, 5, 0, -5], seed: 0}
    cache: null                      # null: REPORT_DIR/sims
    quick: {...}                     # what --quick changes (records, corpus sizes, epochs)
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import difflib
import importlib
import json
import math
import os
import re
import time
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from classify.evaluation.environment import environment
from classify.evaluation.evaluate import Evaluation, RecordingFailure, evaluate_recordings, per_class_scores
from classify.models.classifiers import CLASSIFIER_NAMES, SoftVote
from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.recordings.loaders import (
    BATCH_ERRORS,
    LoadFailure,
    RecordingFailedError,
    failure_reason,
)
from frbd_data.recordings.recording import Recording, Windows

__all__ = [
    "REAL_SPLITS",
    "BenchmarkConfig",
    "Fold",
    "add_white_noise",
    "check_no_leakage",
    "load_benchmark_config",
    "real_splits",
    "run_benchmark",
    "scores",
]

#: The real-to-real scenarios (folds from :func:`real_splits`).
REAL_SPLITS: tuple[str, ...] = ("fault_size_split", "load_split", "recording_split")
#: Their keys under ``splits`` in the config.
_SPLIT_KEYS = {"fault_size_split": "fault_size", "load_split": "load", "recording_split": "recording"}
#: Classes in the order of the tables and confusion matrices.
CLASS_ORDER: tuple[str, ...] = ("normal", "inner", "outer", "rolling_element")
RESULTS_FORMAT = 1
_TORCH_NAMES = ("cnn_raw", "cnn_envelope")

SPLIT_NOTES = {
    "sim_to_real": "trained on the simulated corpus only (no real data), tested on every real recording.",
    "sim_to_real_da": (
        "the sim_to_real models adapted, without labels, to the target: every window of the tested "
        "recordings was seen unlabelled before the test (feature standardisation on the target for the "
        "feature models, AdaBN batch-norm statistics for the CNNs); no test label is used."
    ),
    "sim_to_real_da_coral": (
        "CNNs trained with deep CORAL on the target's unlabelled windows (every window of the tested "
        "recordings was seen without its label during training: the covariance of the network's "
        "penultimate features on the target is pulled towards the simulated corpus'), then AdaBN on "
        "the same windows; no test label is used."
    ),
    "sim_to_real_da_dann": (
        "CNNs trained with DANN (domain-adversarial training, Ganin & Lempitsky 2015) on the target's "
        "unlabelled windows (every window of the tested recordings was seen without its label during "
        "training: a domain classifier on the network's penultimate features, reached through a gradient "
        "reversal layer, pushes the features to hide whether a window is simulated or real), then AdaBN "
        "on the same windows; no test label is used."
    ),
    "sim_to_real_da_self": (
        "CNNs adapted with AdaBN, then self-trained on their own pseudo-labels of the target's unlabelled "
        "windows (class-balanced: in each round the most confident windows of each predicted class are "
        "trained on with that class; every window of the tested recordings was seen without its label), "
        "then AdaBN again; no test label is used."
    ),
    "sim_to_real_uncalibrated": (
        "as sim_to_real, on the same sweep simulated without the calibration fragment (the model's "
        "default transfer path and noise): what the calibration is worth."
    ),
    "fault_size_split": (
        "leave-one-fault-size-out: each fold tests every fault recording of one size and trains on the "
        "other sizes; pooled over the folds (each fault recording tested once). Fault size is part of "
        "the physical bearing, so no bearing is on both sides. A recording whose class has no other size "
        "to train on is not tested (listed in the folds)."
    ),
    "load_split": (
        "the fault bearings of each class are split into two halves (sorted by size, alternating); a "
        "fold trains on the training loads of one half and tests on the other loads of the other half "
        "(4 folds: both halves, both directions), pooled: bearing-disjoint and load-disjoint."
    ),
    "recording_split": (
        "stratified grouped k-fold over bearing_id (all loads of one physical bearing in one fold), "
        "pooled predictions."
    ),
    "noise": (
        "the sim_to_real models (and the rules) on the real recordings with white noise added at this "
        "SNR, relative to the power of each window (seeded, reproducible)."
    ),
    "ablation": (
        "trained on the simulated corpus in one model variant (races rigid/flexible, lubrication "
        "dry/grease; everything else as sim_to_real), tested on every real recording."
    ),
}
NORMAL_NOTE = (
    "CWRU has one normal recording per load at 48 kHz (here 97.mat): a real-to-real split cannot put "
    "it on both sides, so it is in the training set of every fold and never tested; macro-F1 of these "
    "splits is over the classes present in the test set."
)


# ---- config --------------------------------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class CorpusConfig(_Strict):
    """A simulated training corpus: a sweep config, an optional calibration fragment, overrides."""

    config: str = Field(description="sweep YAML, relative to the benchmark config's folder")
    calibration: str | None = Field(None, description="calibration fragment YAML (frbd calibrate)")
    set: dict[str, Any] = Field(default_factory=dict, description="sweep overrides {path: value}")
    uncalibrated: list[str] = Field(
        default_factory=lambda: ["tree", "logistic", "forest", "svm"],
        description="with a calibration: these classifiers are also trained on the same corpus "
        "without it (scenario sim_to_real_uncalibrated); [] to skip",
    )
    uncalibrated_set: dict[str, Any] = Field(
        default_factory=dict, description="extra sweep overrides of the uncalibrated corpus (its size)"
    )
    background_classifiers: list[str] = Field(
        default_factory=list,
        description="with a calibration: these classifiers train on the same corpus with the recorded "
        "background of the calibration's healthy record (its calibrated part, the target's channel, "
        "read from the benchmark's data root) in place of the synthetic noise, in every scenario of "
        "their sim_to_real models",
    )


class AblationConfig(_Strict):
    """The four model variants; the corpus is sim_to_real's unless ``config`` is given."""

    enabled: bool = True
    config: str | None = None
    calibration: str | None = None
    set: dict[str, Any] = Field(default_factory=dict)
    variants: list[Literal["rigid_dry", "rigid_grease", "flexible_dry", "flexible_grease"]] = Field(
        default_factory=lambda: ["rigid_dry", "rigid_grease", "flexible_dry", "flexible_grease"]
    )
    classifiers: list[str] = Field(default_factory=lambda: ["tree", "logistic", "forest", "svm"])


class _SplitConfig(_Strict):
    enabled: bool = True
    classifiers: list[str] | None = Field(None, description="classifiers of this split (null: all)")
    targets: list[str] | None = Field(None, description="targets of this split (null: the primary one)")
    params: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="classifier parameters of this split, merged over `classifiers` (and under "
        "`quick.classifiers`)",
    )


class FaultSizeSplitConfig(_SplitConfig):
    sizes_mm: list[float] | None = Field(None, description="sizes to use (null: every fault size)")


class LoadSplitConfig(_SplitConfig):
    train_loads_hp: list[float] = Field(default_factory=lambda: [0.0, 1.0])
    test_loads_hp: list[float] = Field(default_factory=lambda: [2.0, 3.0])


class RecordingSplitConfig(_SplitConfig):
    folds: int = Field(4, ge=2)


class SplitsConfig(_Strict):
    fault_size: FaultSizeSplitConfig = Field(default_factory=FaultSizeSplitConfig)
    load: LoadSplitConfig = Field(default_factory=LoadSplitConfig)
    recording: RecordingSplitConfig = Field(default_factory=RecordingSplitConfig)


class NoiseConfig(_Strict):
    enabled: bool = True
    snr_db: list[float] = Field(default_factory=lambda: [10.0, 5.0, 0.0, -5.0])
    seed: int = Field(0, ge=0)


class TargetConfig(_Strict):
    """One real target: the CWRU records of one end (its bearing and accelerometer) and the
    simulated corpus that stands for it."""

    fault_end: Literal["DE", "FE"] = Field("DE", description="the fault records of this end (12 kHz)")
    channel: str = Field("auto", description="CWRU channel read from every record (auto: the fault end's)")
    records: list[int] | None = Field(
        None, description="file numbers (null: this end's 12 kHz faults + normal)"
    )
    sim_to_real: CorpusConfig


class DAConfig(_Strict):
    """Scenario ``sim_to_real_da``: the sim_to_real models adapted to the target's unlabelled
    windows (feature standardisation on the target, AdaBN for the CNNs)."""

    enabled: bool = True
    classifiers: list[str] = Field(
        default_factory=lambda: ["tree", "logistic", "forest", "svm", "cnn_raw", "cnn_envelope"]
    )
    coral_classifiers: list[str] = Field(
        default_factory=list,
        description="CNNs also trained with deep CORAL on the target's unlabelled windows "
        "(scenario sim_to_real_da_coral)",
    )
    coral_weight: float = Field(1.0, gt=0, description="weight of the deep CORAL loss")
    dann_classifiers: list[str] = Field(
        default_factory=list,
        description="CNNs also trained with DANN on the target's unlabelled windows "
        "(scenario sim_to_real_da_dann)",
    )
    dann_weight: float = Field(1.0, gt=0, description="weight of the DANN domain-classifier loss")
    self_training_classifiers: list[str] = Field(
        default_factory=list,
        description="CNNs also self-trained on the target's pseudo-labels after AdaBN "
        "(scenario sim_to_real_da_self; classify.models.neural.SELF_TRAINING)",
    )
    dann_params: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="settings of the DANN fits only, per CNN, over its `classifiers` settings "
        "(e.g. {cnn_envelope: {n_members: 5}}); --quick's classifiers settings still win",
    )


class QuickConfig(_Strict):
    """What ``--quick`` changes (merged over the main settings)."""

    records: list[int] | None = None
    target_records: dict[str, list[int]] = Field(
        default_factory=dict, description="records of the other targets under --quick"
    )
    seeds: list[int] | None = None
    max_duration_s: float | None = Field(None, gt=0)
    set: dict[str, Any] = Field(default_factory=dict, description="overrides of every corpus")
    classifiers: dict[str, dict[str, Any]] = Field(default_factory=dict, description="parameter overrides")
    recording_folds: int | None = Field(None, ge=2)
    snr_db: list[float] | None = None
    ablation_variants: (
        list[Literal["rigid_dry", "rigid_grease", "flexible_dry", "flexible_grease"]] | None
    ) = None
    split_classifiers: list[str] | None = Field(
        None, description="classifiers of the real splits under --quick"
    )
    split_targets: list[str] | None = Field(
        None, description="targets of the real splits under --quick (null: the splits' own)"
    )
    dann_classifiers: list[str] | None = Field(
        None, description="CNNs of sim_to_real_da_dann under --quick (null: da.dann_classifiers; [] skips it)"
    )
    background_classifiers: list[str] | None = Field(
        None,
        description="classifiers trained on the recorded background under --quick (null: the targets' "
        "background_classifiers; [] skips those corpora)",
    )


class BenchmarkConfig(_Strict):
    """A benchmark config (see the module docstring)."""

    name: str = Field("benchmark", pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    dataset: Literal["cwru"] = "cwru"
    root: str
    records: list[int] | None = None
    max_duration_s: float | None = Field(None, gt=0, description="use at most this much of each recording")
    window_s: float = Field(1.0, gt=0)
    resample_hz: float = Field(12_000.0, gt=0)
    seed: int = Field(0, ge=0)
    seeds: list[int] | None = Field(
        None, description="corpus and training seeds of every trained result (null: [seed])"
    )
    normal_part: tuple[float, float] | None = Field(
        None, description="part of every normal record that is tested, fractions of its length"
    )
    classifiers: dict[str, dict[str, Any]] = Field(default_factory=lambda: {n: {} for n in CLASSIFIER_NAMES})
    votes: dict[str, list[str]] = Field(
        default_factory=dict,
        description="soft votes in sim_to_real, name -> trained classifiers of `classifiers` (>= 2): "
        "the mean of the seed's own models' window probabilities, equal weights",
    )
    sim_to_real: CorpusConfig | None = None
    targets: dict[str, TargetConfig] | None = None
    da: DAConfig = Field(default_factory=DAConfig)
    ablation: AblationConfig = Field(default_factory=AblationConfig)
    splits: SplitsConfig = Field(default_factory=SplitsConfig)
    noise: NoiseConfig = Field(default_factory=NoiseConfig)
    physics: Literal["v1", "v2", "v2-kinematic-cage", "v2-ball-mass"] = Field(
        "v1",
        description="simulator physics of every corpus (frbd_data.physics.simulator.model_for; "
        "v1: the default model)",
    )
    cache: str | None = None
    workers: int | None = Field(None, ge=1)
    quick: QuickConfig = Field(default_factory=QuickConfig)


def _model_fields_at(loc: Sequence) -> list[str]:
    """Field names of the config model that holds location ``loc`` (for close matches)."""
    model: Any = BenchmarkConfig
    for part in loc[:-1]:
        f = model.model_fields.get(str(part)) if isinstance(model, type) else None
        ann = f.annotation if f is not None else None
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            model = ann
        else:
            return []
    return list(model.model_fields)


def _config_error(source: str, exc: ValidationError) -> FrbdError:
    problems = []
    for e in exc.errors():
        loc = tuple(e["loc"])
        where = ".".join(str(p) for p in loc) or "(top level)"
        if e["type"] == "extra_forbidden":
            known = _model_fields_at(loc)
            close = difflib.get_close_matches(str(loc[-1]), known, n=3, cutoff=0.4)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            problems.append(f"unknown key {where}{hint}")
        elif e["type"] == "missing":
            problems.append(f"{where}: missing (required)")
        else:
            problems.append(f"{where}: {e['msg']}")
    return FrbdError(f"{source}: " + "; ".join(problems))


def load_benchmark_config(config) -> tuple[BenchmarkConfig, Path, str]:
    """Read and validate a benchmark config.

    Parameters
    ----------
    config : path of a YAML file, or a mapping (relative paths then refer to the working folder)

    Returns
    -------
    (BenchmarkConfig, base folder of relative paths, source name for messages)

    Raises
    ------
    FrbdError
        Missing or invalid file, unknown keys (with close matches), bad values, unknown classifier
        names or parameters.
    """
    if isinstance(config, Mapping):
        data, base, source = dict(config), Path.cwd(), "benchmark config"
    else:
        from frbd_data.datasets.config import read_yaml

        p = Path(config)
        data = read_yaml(p, "benchmark config")
        base, source = p.resolve().parent, str(p)
    if not isinstance(data, Mapping):
        raise FrbdError(f"{source}: a benchmark config is a mapping, got {type(data).__name__}")
    try:
        cfg = BenchmarkConfig.model_validate(data)
    except ValidationError as exc:
        raise _config_error(source, exc) from None
    for where, names in (
        ("classifiers", list(cfg.classifiers)),
        ("ablation.classifiers", cfg.ablation.classifiers),
        ("quick.classifiers", list(cfg.quick.classifiers)),
        ("da.classifiers", cfg.da.classifiers),
        ("quick.split_classifiers", cfg.quick.split_classifiers or []),
        *(
            (f"splits.{k}.classifiers", getattr(cfg.splits, k).classifiers or [])
            for k in _SPLIT_KEYS.values()
        ),
    ):
        for n in names:
            if n not in CLASSIFIER_NAMES:
                raise FrbdError(f"{source}: {where}: {UnknownNameError('classifier', n, CLASSIFIER_NAMES)}")
    for v, members in cfg.votes.items():
        if v in CLASSIFIER_NAMES or not re.fullmatch(r"[A-Za-z0-9_+.-]+", v):
            raise FrbdError(f"{source}: votes: {v!r} must be a new name (letters, digits, _ + . -)")
        if len(set(members)) < 2:
            raise FrbdError(f"{source}: votes.{v}: a soft vote needs at least 2 different classifiers")
        for n in members:
            if n == "rules" or n not in cfg.classifiers:
                raise FrbdError(f"{source}: votes.{v}: {n!r} is not a trained classifier of `classifiers`")
    for n in cfg.ablation.classifiers:
        if n == "rules" or n in _TORCH_NAMES:
            raise FrbdError(f"{source}: ablation.classifiers: {n!r} is not a model on the physics features")
    for n, params in cfg.classifiers.items():
        _check_params(source, n, {**params, **cfg.quick.classifiers.get(n, {})})
    for k in _SPLIT_KEYS.values():
        split = getattr(cfg.splits, k)
        for n, params in split.params.items():
            if n not in CLASSIFIER_NAMES:
                unknown = UnknownNameError("classifier", n, CLASSIFIER_NAMES)
                raise FrbdError(f"{source}: splits.{k}.params: {unknown}")
            merged = {**cfg.classifiers.get(n, {}), **params, **cfg.quick.classifiers.get(n, {})}
            _check_params(source, n, merged, where=f"splits.{k}.params")
    for n, params in cfg.da.dann_params.items():
        if n not in cfg.da.dann_classifiers:
            raise FrbdError(f"{source}: da.dann_params: {n!r} is not in da.dann_classifiers")
        merged = {**cfg.classifiers.get(n, {}), **params, **cfg.quick.classifiers.get(n, {})}
        _check_params(source, n, merged, where="da.dann_params")
    if cfg.targets is None and cfg.sim_to_real is None:
        raise FrbdError(f"{source}: sim_to_real: missing (required without targets)")
    if cfg.targets is not None and not cfg.targets:
        raise FrbdError(f"{source}: targets: give at least one target")
    for t in cfg.quick.target_records:
        if t not in targets_of(cfg):
            raise FrbdError(f"{source}: quick.target_records: unknown target {t!r}")
    for k in _SPLIT_KEYS.values():
        for t in getattr(cfg.splits, k).targets or []:
            if t not in targets_of(cfg):
                unknown = UnknownNameError("target", t, list(targets_of(cfg)))
                raise FrbdError(f"{source}: splits.{k}.targets: {unknown}")
    for t in cfg.quick.split_targets or []:
        if t not in targets_of(cfg):
            unknown = UnknownNameError("target", t, list(targets_of(cfg)))
            raise FrbdError(f"{source}: quick.split_targets: {unknown}")
    if cfg.normal_part is not None and not (0.0 <= cfg.normal_part[0] < cfg.normal_part[1] <= 1.0):
        raise FrbdError(f"{source}: normal_part: (start, end) fractions with 0 <= start < end <= 1")
    for n in cfg.da.classifiers:
        if n not in CLASSIFIER_NAMES or n == "rules":
            raise FrbdError(f"{source}: da.classifiers: {n!r} is not a trained classifier")
    for where, names in (
        ("da.coral_classifiers", cfg.da.coral_classifiers),
        ("da.dann_classifiers", cfg.da.dann_classifiers),
        ("da.self_training_classifiers", cfg.da.self_training_classifiers),
        ("quick.dann_classifiers", cfg.quick.dann_classifiers or []),
    ):
        for n in names:
            if n not in _TORCH_NAMES:
                raise FrbdError(f"{source}: {where}: {n!r} is not a CNN ({', '.join(_TORCH_NAMES)})")
    corpora = [(f"targets.{k}.sim_to_real", t.sim_to_real) for k, t in targets_of(cfg).items()]
    for where, corpus in corpora:
        for n in corpus.background_classifiers:
            if n not in CLASSIFIER_NAMES or n == "rules":
                raise FrbdError(
                    f"{source}: {where}.background_classifiers: {n!r} is not a trained classifier"
                )
        if corpus.background_classifiers and corpus.calibration is None:
            raise FrbdError(
                f"{source}: {where}.background_classifiers: the recorded background is the calibration's "
                "record: give a calibration"
            )
    for where, corpus in (*corpora, ("ablation", cfg.ablation)):
        for key in ("config", "calibration"):
            value = getattr(corpus, key)
            if value is not None and not (base / value).is_file():
                what = "sweep config" if key == "config" else "calibration fragment"
                raise FrbdError(f"{source}: {where}.{key}: {what} '{base / value}' does not exist")
    return cfg, base, source


def targets_of(cfg: BenchmarkConfig) -> dict[str, TargetConfig]:
    """The targets of a config, the first one primary (``sim_to_real`` alone: target ``cwru_de``)."""
    if cfg.targets:
        return dict(cfg.targets)
    return {"cwru_de": TargetConfig(fault_end="DE", records=cfg.records, sim_to_real=cfg.sim_to_real)}


def _check_params(source: str, name: str, params: dict, where: str = "classifiers") -> None:
    from classify.models.classifiers import make_model

    if name in _TORCH_NAMES and not _torch_available():
        return
    try:
        make_model(name, **params)
    except (FrbdError, UnknownNameError) as exc:
        raise FrbdError(f"{source}: {where}.{name}: {exc}") from None


def _torch_available() -> bool:
    try:
        importlib.import_module("torch")
    except ImportError:
        return False
    return True


# ---- real recordings -----------------------------------------------------------------------
def _select_cwru(
    recs: list[Recording | LoadFailure], records: list[int] | None, fault_end: str = "DE"
) -> list[Recording | LoadFailure]:
    """The default selection (normal + the 12 kHz fault records of ``fault_end``) or ``records``; a
    file that failed to load is selected by its table labels."""

    def info(r):
        if isinstance(r, LoadFailure):
            return r.fault_type, r.extra.get("fault_end"), r.extra.get("fs_hz")
        return r.fault_type, r.extra.get("fault_end"), r.fs_hz

    by_number = {int(r.extra["file_number"]): r for r in recs}
    if records is None:
        return [
            r for r in recs if info(r)[0] == "normal" or (info(r)[1] == fault_end and info(r)[2] == 12_000.0)
        ]
    missing = [n for n in records if n not in by_number]
    if missing:
        raise FrbdError(
            f"records {', '.join(f'{n}.mat' for n in missing)} are not in the CWRU folder "
            f"({len(by_number)} files found)"
        )
    return [by_number[n] for n in dict.fromkeys(records)]


def load_real(
    root,
    records: list[int] | None,
    *,
    resample_hz: float,
    max_duration_s: float | None,
    progress: bool,
    window_s: float | None = None,
    fail_fast: bool = True,
    skipped: list[dict] | None = None,
    fault_end: str = "DE",
    channel: str = "auto",
    normal_part: tuple[float, float] | None = None,
) -> list[Recording]:
    """The real test recordings: CWRU files under ``root`` (default selection or ``records``),
    resampled to ``resample_hz`` and cut to ``max_duration_s`` when given.

    A file that cannot be loaded, resampled or (with ``window_s``) cut into one window of
    ``window_s`` is skipped when ``fail_fast`` is False: ``{"file", "recording_id", "truth",
    "error"}`` is appended to ``skipped``. With ``fail_fast`` the first one raises
    :class:`~frbd_data.recordings.loaders.RecordingFailedError`.

    ``fault_end`` selects the default records (normal + that end's 12 kHz faults), ``channel`` the
    accelerometer read from each file, and ``normal_part`` (start, end fractions) the part of each
    normal record kept: ``(0.5, 1)`` tests the second half of 97.mat when its first half calibrated
    the corpus.
    """
    from classify.features.windowing import recording_windows
    from frbd_data.recordings.loaders import load_cwru_dir

    # every file is read, but only a selected one that fails to load counts (with channel FE, the
    # drive-end-only files have no FE channel and are not selected)
    loaded = load_cwru_dir(root, channel=channel, progress=progress, errors="keep")
    out = []
    for r in _select_cwru(loaded, records, fault_end):
        if isinstance(r, LoadFailure):
            if fail_fast:
                raise RecordingFailedError(f"{r.file}: {r.error}", r.source_file)
            if skipped is not None:
                skipped.append(
                    {"file": r.file, "recording_id": r.recording_id, "truth": r.fault_type, "error": r.error}
                )
            continue
        try:
            if normal_part is not None and r.fault_type == "normal":
                n = r.n_samples
                a, b = int(round(normal_part[0] * n)), int(round(normal_part[1] * n))
                extra = {**r.extra, "part": [float(normal_part[0]), float(normal_part[1])]}
                r = dataclasses.replace(r, signal=r.signal[a:b], extra=extra)
            q = r.resample(resample_hz) if r.fs_hz != resample_hz else r
            if max_duration_s is not None:
                n = int(round(max_duration_s * q.fs_hz))
                if q.n_samples > n:
                    q = dataclasses.replace(q, signal=q.signal[:n])
            if window_s is not None:
                recording_windows(q, window_s)  # at least one window, or a one-line error
        except BATCH_ERRORS as exc:
            reason = failure_reason(exc)
            name = Path(r.source_file).name if r.source_file else r.recording_id
            if fail_fast:
                raise RecordingFailedError(f"{name}: {reason}", r.source_file) from exc
            if skipped is not None:
                skipped.append(
                    {"file": name, "recording_id": r.recording_id, "truth": r.fault_type, "error": reason}
                )
            continue
        out.append(q)
    return out


# ---- leak-free real-to-real splits -------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Fold:
    """One train/test split over the rows of a :class:`Windows`; iterates as (train_idx, test_idx)."""

    train_idx: np.ndarray
    test_idx: np.ndarray
    name: str
    #: windows of this fold's test side that are not tested: their class is not on the training
    #: side (a model cannot name a class it never saw; fault_size_split only)
    untested_idx: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.train_idx, self.test_idx))


def _close_to(values: np.ndarray, targets: Iterable[float], atol: float = 1e-3) -> np.ndarray:
    t = np.asarray(list(targets), dtype=float)
    return (
        np.any(np.isclose(values[:, None], t[None, :], atol=atol, rtol=0.0), axis=1)
        if t.size
        else (np.zeros(values.shape, dtype=bool))
    )


def real_splits(
    windows: Windows,
    scenario: str,
    *,
    fault_sizes_mm: Sequence[float] | None = None,
    train_loads_hp: Sequence[float] = (0.0, 1.0),
    test_loads_hp: Sequence[float] = (2.0, 3.0),
    n_folds: int = 4,
    seed: int = 0,
) -> list[Fold]:
    """Leak-free folds of a real-to-real scenario over the windows of real recordings.

    Windows of the normal class are in the training set of every fold (CWRU has one normal
    bearing); every fault window is grouped by its ``bearing_id`` (one physical seeded bearing:
    fault element, size and position, run at every load).

    Parameters
    ----------
    windows : Windows
        With metadata ``fault_type``, ``bearing_id``, ``recording_id``, ``fault_size_mm``, ``load``.
    scenario : 'fault_size_split', 'load_split' or 'recording_split'
        ``fault_size_split``: one fold per fault size (test: the fault windows of that size;
        train: the other sizes); test windows of a class that no other size has (on the fan end,
        inner race at 0.007 in only) are not tested (``Fold.untested_idx``): no model can name a
        class it was not trained on; a size with nothing left to test gives no fold.
        ``load_split``: the fault bearings of each class sorted by (size,
        id) and assigned alternately to two halves; 4 folds train on ``train_loads_hp`` of one half
        and test on ``test_loads_hp`` of the other, and the same with the loads swapped.
        ``recording_split``: stratified grouped k-fold over ``bearing_id`` (``n_folds``, at most
        the number of fault bearings), shuffled with ``seed``.
    fault_sizes_mm : sizes to use in fault_size_split (None: all); others are left out.

    Returns
    -------
    list of Fold
        Window indices; no bearing and no recording on both sides (:func:`check_no_leakage`).
    """
    meta = windows.meta
    ft = meta["fault_type"].astype(str).to_numpy()
    normal = np.flatnonzero(ft == "normal")
    fault = ft != "normal"
    folds: list[Fold] = []
    if scenario == "fault_size_split":
        size = meta["fault_size_mm"].astype(float).to_numpy()
        present = sorted({round(float(s), 4) for s in size[fault]})
        sizes = present if fault_sizes_mm is None else [float(s) for s in fault_sizes_mm]
        use = fault & _close_to(size, sizes)
        for s in sizes:
            te = use & _close_to(size, [s])
            tr = use & ~te
            # a class with no training window of another size cannot be predicted: not tested
            seen = np.isin(ft, sorted(set(ft[tr]) | {"normal"}))
            if not (te & seen).any():
                continue
            folds.append(
                Fold(
                    np.sort(np.concatenate([normal, np.flatnonzero(tr)])),
                    np.flatnonzero(te & seen),
                    f"test {s:g} mm",
                    np.flatnonzero(te & ~seen),
                )
            )
    elif scenario == "load_split":
        load = meta["load"].astype(float).to_numpy()
        bid = meta["bearing_id"].astype(str).to_numpy()
        half: dict[str, int] = {}
        table = meta.loc[fault, ["fault_type", "fault_size_mm", "bearing_id"]].drop_duplicates("bearing_id")
        for _, grp in table.groupby("fault_type", sort=True):
            for k, b in enumerate(grp.sort_values(["fault_size_mm", "bearing_id"])["bearing_id"]):
                half[str(b)] = k % 2
        h = np.array([half.get(b, -1) for b in bid])
        for a_loads, b_loads in ((train_loads_hp, test_loads_hp), (test_loads_hp, train_loads_hp)):
            for side in (0, 1):
                tr = fault & (h == side) & _close_to(load, a_loads)
                te = fault & (h == 1 - side) & _close_to(load, b_loads)
                if not te.any() or not tr.any():
                    continue
                name = (
                    f"train half {'AB'[side]} at {'/'.join(f'{x:g}' for x in a_loads)} hp, test half "
                    f"{'AB'[1 - side]} at {'/'.join(f'{x:g}' for x in b_loads)} hp"
                )
                folds.append(
                    Fold(np.sort(np.concatenate([normal, np.flatnonzero(tr)])), np.flatnonzero(te), name)
                )
    elif scenario == "recording_split":
        from sklearn.model_selection import StratifiedGroupKFold

        idx = np.flatnonzero(fault)
        groups = meta["bearing_id"].astype(str).to_numpy()[idx]
        n_groups = len(set(groups))
        k = min(int(n_folds), n_groups)
        if k < 2:
            raise FrbdError(f"recording_split needs at least 2 fault bearings, got {n_groups}")
        cv = StratifiedGroupKFold(n_splits=k, shuffle=True, random_state=int(seed))
        import warnings

        with warnings.catch_warnings():  # "the least populated class has only n members"
            warnings.simplefilter("ignore", UserWarning)
            for j, (tr, te) in enumerate(cv.split(idx, ft[idx], groups)):
                folds.append(Fold(np.sort(np.concatenate([normal, idx[tr]])), idx[te], f"fold {j + 1}/{k}"))
    else:
        raise UnknownNameError("real-to-real scenario", scenario, list(REAL_SPLITS))
    if not folds:
        raise FrbdError(f"{scenario}: no fold has both training and test windows with these recordings")
    check_no_leakage(windows, folds)
    return folds


def check_no_leakage(windows: Windows, folds: Iterable) -> None:
    """Raise :class:`FrbdError` if any fold has a window, a ``bearing_id`` or a ``recording_id`` on
    both its training and its test side."""
    bid = windows.meta["bearing_id"].astype(str).to_numpy()
    rid = windows.meta["recording_id"].astype(str).to_numpy()
    for j, (tr, te) in enumerate(folds):
        tr, te = np.asarray(tr), np.asarray(te)
        if np.intersect1d(tr, te).size:
            raise FrbdError(f"fold {j}: {np.intersect1d(tr, te).size} windows on both sides")
        for what, ids in (("bearing_id", bid), ("recording_id", rid)):
            both = sorted(set(ids[tr]) & set(ids[te]))
            if both:
                raise FrbdError(f"fold {j}: {what} {', '.join(both[:3])} on both sides (leakage)")


def unlabelled(windows: Windows) -> Windows:
    """The windows with only what an unlabelled target gives: samples, ``fs``, ``speed_rpm`` and
    ``recording_id`` (no fault type, location, size or bearing), for the domain adaptation."""
    keep = [c for c in ("recording_id", "fs", "speed_rpm") if c in windows.meta.columns]
    return Windows(X=windows.X, meta=windows.meta[keep].reset_index(drop=True))


def _subset(windows: Windows, idx: np.ndarray) -> Windows:
    meta = windows.meta.iloc[idx].reset_index(drop=True)
    meta.attrs = dict(windows.meta.attrs)
    return Windows(X=windows.X[idx], meta=meta)


# ---- noise ---------------------------------------------------------------------------------
def add_white_noise(recording: Recording, snr_db: float, window_s: float, seed: int = 0) -> Recording:
    """The recording with white Gaussian noise at ``snr_db`` relative to the power (mean square)
    of each window of ``window_s`` seconds (the windows the classifiers see; a shorter tail gets
    the noise of its own power). Reproducible: the noise depends only on ``seed``, the SNR and the
    recording id."""
    x = np.asarray(recording.signal, dtype=float)
    n = max(1, int(round(window_s * recording.fs_hz)))
    key = zlib.crc32(str(recording.recording_id).encode())
    rng = np.random.default_rng([int(seed), key, int(round(float(snr_db) * 1000)) + 10**6])
    noise = rng.standard_normal(x.size)
    out = x.copy()
    for a in range(0, x.size, n):
        seg = x[a : a + n]
        p = float(np.mean(seg * seg))
        out[a : a + n] += noise[a : a + n] * math.sqrt(p / 10.0 ** (float(snr_db) / 10.0))
    extra = {**recording.extra, "added_noise_snr_db": float(snr_db)}
    return dataclasses.replace(recording, signal=out, extra=extra)


# ---- scores --------------------------------------------------------------------------------
def scores(ev: Evaluation) -> dict:
    """Recording-level accuracy, macro-F1 (over the classes present in the truth), per-class
    precision / recall / F1 and support, and window-level accuracy of an evaluation (over the
    diagnosed recordings; ``n_failed`` counts the others)."""
    t = ev.scored_table
    cm = ev.confusion
    pc = per_class_scores(cm)
    per_class = {}
    f1s = []
    for c, row in pc.iterrows():
        p = 0.0 if not math.isfinite(row["precision"]) else float(row["precision"])
        r = float(row["recall"]) if math.isfinite(row["recall"]) else None
        f1 = None if r is None else (0.0 if p + r == 0 else 2 * p * r / (p + r))
        per_class[str(c)] = {
            "support": int(row["support"]),
            "predicted": int(cm[c].sum()),
            "precision": None if not math.isfinite(row["precision"]) else float(row["precision"]),
            "recall": r,
            "f1": f1,
        }
        if row["support"] > 0:
            f1s.append(f1)
    n_win = sum(r.diagnosis.n_windows for r in ev.results)
    ok_win = sum(r.diagnosis.votes.get(r.recording.fault_type, 0) for r in ev.results)
    return {
        "accuracy": float(t["correct"].mean()) if len(t) else None,
        "macro_f1": float(np.mean(f1s)) if f1s else None,
        "n_test": int(len(t)),
        "n_correct": int(t["correct"].sum()),
        "n_failed": int(ev.n_failed),
        "window_accuracy": ok_win / n_win if n_win else None,
        "n_test_windows": int(n_win),
        "per_class": per_class,
        "labels": [str(c) for c in cm.index],
        "confusion_matrix": cm.values.astype(int).tolist(),
    }


def _pool(evs: Sequence[Evaluation]) -> Evaluation:
    return Evaluation(
        tuple(r for ev in evs for r in ev.results),
        float(sum(ev.wall_time_s for ev in evs)),
        dict(evs[0].settings) if evs else {},
        tuple(dataclasses.replace(f, position=-1) for ev in evs for f in ev.failures),
    )


def _per_recording(ev: Evaluation, fold_of: Mapping[str, str] | None = None) -> list[dict]:
    rows = []
    for r in ev.results:
        rec, d = r.recording, r.diagnosis
        rows.append(
            {
                "file": Path(rec.source_file).name if rec.source_file else rec.recording_id,
                "recording_id": rec.recording_id,
                "bearing_id": rec.bearing_id,
                "truth": rec.fault_type,
                "prediction": d.prediction,
                "correct": rec.fault_type == d.prediction,
                "load_hp": rec.load_hp,
                "fault_size_mm": rec.fault_size_mm,
                "n_windows": int(d.n_windows),
                "window_accuracy": d.votes.get(rec.fault_type, 0) / d.n_windows if d.n_windows else None,
                "error": None,
                **({"fold": fold_of.get(rec.recording_id)} if fold_of is not None else {}),
            }
        )
    for f in ev.failures:
        rec = f.recording
        rows.append(
            {
                "file": f.file,
                "recording_id": f.recording_id,
                "bearing_id": None if rec is None else rec.bearing_id,
                "truth": f.truth,
                "prediction": None,
                "correct": None,
                "load_hp": None if rec is None else rec.load_hp,
                "fault_size_mm": None if rec is None else rec.fault_size_mm,
                "n_windows": 0,
                "window_accuracy": None,
                "error": f.error,
                **({"fold": fold_of.get(f.recording_id)} if fold_of is not None else {}),
            }
        )
    return rows


# ---- corpora --------------------------------------------------------------------------------
def _set_items(values: Mapping[str, Any]) -> list[str]:
    out = []
    for k, v in values.items():
        text = yaml.safe_dump(v, default_flow_style=True).strip()
        if text.endswith("\n...") or text.endswith("..."):
            text = text.removesuffix("...").strip()
        out.append(f"{k}={text}")
    return out


def _corpus_spec(
    config_path: Path,
    calibration: Path | None,
    overrides: Mapping[str, Any],
    source: str,
    background: Mapping[str, Any] | None = None,
):
    from frbd_data.datasets.config import apply_calibration, parse_config, read_yaml

    if not config_path.is_file():
        raise FrbdError(f"{source}: sweep config '{config_path}' does not exist")
    raw = read_yaml(config_path, "sweep config")
    if calibration is not None:
        if not calibration.is_file():
            raise FrbdError(f"{source}: calibration fragment '{calibration}' does not exist")
        raw = apply_calibration(raw, calibration)
    if background is not None:
        raw = {**raw, "background": dict(background)}
    _, spec = parse_config(
        raw, source=str(config_path), overrides=_set_items(overrides), base_dir=config_path.parent
    )
    return spec


def _reusable(spec, out: Path, *, overwrite: bool) -> bool:
    """``out`` holds ``spec``'s dataset, written by this frbd code, and verifies; a FrbdError when
    it holds it from other code or broken, unless ``overwrite`` (then it is simulated again)."""
    from frbd_data.datasets.store import code_sha256, verify

    man_file = out / "manifest.json"
    reused = False
    if man_file.is_file():
        try:
            man = json.loads(man_file.read_text(encoding="utf-8"))
            info = man.get("frbd", {})
            same = info.get("config_sha256") == spec.config_sha256
            code = (info.get("provenance") or {}).get("frbd_code_sha256")
        except (OSError, ValueError, AttributeError):
            same, code = False, None
        if same and code != code_sha256() and not overwrite:
            raise FrbdError(
                f"simulated corpus '{out}' was written by other frbd code (code sha256 {str(code)[:12]}, now "
                f"{code_sha256()[:12]}); pass --overwrite to simulate it again"
            )
        if same and code == code_sha256():
            rep = verify(out)
            if rep.ok:
                reused = True
            elif not overwrite:
                raise FrbdError(
                    f"simulated corpus '{out}' does not verify ({rep.problems[0]}); pass --overwrite to "
                    "simulate it again"
                )
    return reused


def _ensure_corpus(
    spec,
    out: Path,
    *,
    overwrite: bool,
    workers: int | None,
    progress: bool,
    twin: tuple[Any, Path] | None = None,
) -> list[dict]:
    """Simulate ``spec`` into ``out`` or reuse it when it holds this config, written by this frbd
    code, and verifies; with ``twin`` (spec, folder: the same sweep with another background) the
    twin too, from the same simulations when both are to be simulated. One info per corpus."""
    from frbd_data.datasets.sweep import run_sweep

    todo = [(spec, out), *([twin] if twin is not None else [])]
    reused = [_reusable(sp, o, overwrite=overwrite) for sp, o in todo]
    missing = [k for k, r in enumerate(reused) if not r]
    t0 = time.perf_counter()
    if missing:
        first, *others = (todo[k] for k in missing)
        for _, o in (first, *others):
            o.parent.mkdir(parents=True, exist_ok=True)
        run_sweep(first[0], first[1], workers=workers, overwrite=overwrite, progress=progress, twins=others)
    wall = time.perf_counter() - t0
    infos = []
    for k, (sp, o) in enumerate(todo):
        try:
            n_signals = json.loads((o / "manifest.json").read_text(encoding="utf-8")).get("n_signals")
        except (OSError, ValueError):
            n_signals = None
        info = {
            "path": str(o),
            "config_sha256": sp.config_sha256,
            "n_signals": n_signals,
            "reused": reused[k],
        }
        info["simulate_s"] = wall if missing and k == missing[0] else 0.0
        if missing and k in missing[1:]:  # the twin: written from the same integrations
            info["simulated_with"] = todo[missing[0]][1].name
        infos.append(info)
    return infos


# ---- the run ----------------------------------------------------------------------------------
class _FeatureCache:
    """Within the benchmark, :func:`classify.models.classifiers.physics_features` computes each window once.

    The physics features of a window depend only on its samples, rate, speed, bearing and the
    feature settings (not on the other windows), so the feature models of every scenario share
    them: the rows are keyed by a SHA-256 digest of the samples (three times faster than BLAKE2
    where the CPU has SHA instructions) and the operating point. Installed as
    ``classify.models.classifiers.physics_features`` for the duration of a ``with`` block.
    """

    def __init__(self) -> None:
        self.rows: dict[tuple, np.ndarray] = {}
        self.names: dict[tuple, list[str]] = {}
        self.hits = self.misses = 0

    def __enter__(self) -> _FeatureCache:
        from classify.models import classifiers as models

        self._module, self._original = models, models.physics_features
        models.physics_features = self
        return self

    def __exit__(self, *exc) -> None:
        self._module.physics_features = self._original

    def __call__(self, windows: Windows, **params) -> tuple[np.ndarray, list[str]]:
        import hashlib

        pkey = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in params.items()))
        m = windows.meta
        keys = [
            (
                pkey,
                float(fs),
                float(rpm),
                str(b),
                hashlib.sha256(memoryview(np.ascontiguousarray(x))).digest()[:16],
            )
            for x, fs, rpm, b in zip(windows.X, m["fs"], m["speed_rpm"], m["bearing_model"], strict=True)
        ]
        missing = [i for i, k in enumerate(keys) if k not in self.rows]
        self.hits += len(keys) - len(missing)
        self.misses += len(missing)
        if missing:
            F, names = self._original(_subset(windows, np.asarray(missing)), **params)
            self.names[pkey] = names
            for i, row in zip(missing, F, strict=True):
                self.rows[keys[i]] = row
        return np.vstack([self.rows[k] for k in keys]), list(self.names[pkey])


@contextlib.contextmanager
def _shared_network_inputs() -> Iterator[None]:
    """:func:`classify.models.neural.shared_inputs` when torch is installed: the CNNs' input
    features of identical windows computed once in this process (the same bits)."""
    if not _torch_available():
        yield
        return
    from classify.models.neural import shared_inputs

    with shared_inputs():
        yield


def aggregate_seeds(rows: Sequence[Mapping]) -> dict:
    """One result from the results of several seeds (same scenario, target and classifier).

    ``accuracy``, ``macro_f1`` and ``window_accuracy`` become the mean over the seeds, with
    ``<key>_mean``, ``<key>_std`` (sample standard deviation, ddof 1; 0 for one seed),
    ``<key>_per_seed`` and ``accuracy_min``; ``seeds`` lists the seeds, ``n_correct_per_seed`` the
    correct recordings of each. The per-recording table, confusion matrix, per-class scores and
    groups are those of the first seed (``detail_seed``); ``fit_s`` and ``test_s`` are summed.
    """
    rows = list(rows)
    out = {k: v for k, v in rows[0].items() if k != "seed"}
    seeds = [r["seed"] for r in rows]
    for key in ("accuracy", "macro_f1", "window_accuracy"):
        vals = [r.get(key) for r in rows]
        ok = [float(v) for v in vals if v is not None]
        mean = float(np.mean(ok)) if ok else None
        std = float(np.std(ok, ddof=1)) if len(ok) > 1 else (0.0 if ok else None)
        out[f"{key}_per_seed"] = vals
        out[f"{key}_mean"] = mean
        out[f"{key}_std"] = std
        out[key] = mean
    acc = [float(r["accuracy"]) for r in rows if r.get("accuracy") is not None]
    out["accuracy_min"] = min(acc) if acc else None
    out["n_correct_per_seed"] = [r.get("n_correct") for r in rows]
    out["seeds"] = seeds
    out["detail_seed"] = seeds[0]
    for key in ("fit_s", "test_s"):
        if key in rows[0]:
            out[key] = float(sum(float(r.get(key) or 0.0) for r in rows))
    return out


class _Runner:
    def __init__(self, cfg: BenchmarkConfig, base: Path, source: str, report_dir: Path, **kw) -> None:
        self.cfg, self.base, self.source, self.dir = cfg, base, source, report_dir
        self.quick: bool = kw["quick"]
        self.progress: bool = kw["progress"]
        self.overwrite: bool = kw["overwrite"]
        self.seed_rows: dict[tuple[str, str, str], list[dict]] = {}
        self.notes: list[str] = []
        self.timings: dict[str, float] = {}
        self.corpora: dict[str, dict] = {}
        self.folds: dict[str, list[dict]] = {}
        self.fail_fast: bool = kw.get("fail_fast", False)
        self.rules_cache: dict[str, Any] = {}
        self.rules_settings: dict = {}

    def for_worker(self) -> _Runner:
        """A copy to send to a worker process: the settings and the rules' decisions, no results yet
        and no progress bars (the workers' bars would interleave)."""
        other = copy.copy(self)
        other.seed_rows, other.timings, other.notes, other.corpora = {}, {}, [], {}
        other.progress = False
        return other

    # -- helpers
    def path(self, value: str) -> Path:
        p = Path(value)
        return p if p.is_absolute() else (self.base / p)

    def params(self, name: str, split: str | None = None, extra: Mapping | None = None) -> dict:
        """The parameters of classifier ``name``: ``classifiers``, then (in the real-to-real
        ``split``, e.g. ``fault_size``) that split's ``params``, then ``extra`` (a scenario's own,
        e.g. ``da.dann_params``), then ``quick.classifiers`` under --quick."""
        p = dict(self.cfg.classifiers.get(name, {}))
        if split is not None:
            p.update(getattr(self.cfg.splits, split).params.get(name, {}))
        p.update(extra or {})
        if self.quick:
            p.update(self.cfg.quick.classifiers.get(name, {}))
        return p

    def make(
        self, name: str, seed: int | None = None, split: str | None = None, extra: Mapping | None = None
    ):
        """A new classifier ``name`` with the config's parameters (those of the real-to-real
        ``split``, then ``extra``, when given) and, given ``seed``, that training seed
        (``random_state`` of the feature models, ``seed`` of the CNNs)."""
        from classify.models.classifiers import make_model

        p = self.params(name, split, extra)
        if seed is not None and name != "rules":
            p["seed" if name in _TORCH_NAMES else "random_state"] = int(seed)
        return make_model(name, **p)

    def bar(self, total: int, desc: str):
        from tqdm.auto import tqdm

        return tqdm(total=total, desc=desc, unit="fit", disable=not self.progress, leave=False)

    def evaluate(self, clf, recs: list[Recording], *, clean: bool = True) -> Evaluation:
        """``evaluate_recordings`` at the benchmark's window; the rules (nothing trained) decide
        each clean recording once for every scenario (a failed diagnosis is cached too)."""
        kw = {"window_s": self.cfg.window_s, "resample_hz": None, "fail_fast": self.fail_fast}
        if not (clf == "rules" and clean):
            return evaluate_recordings(recs, classifier=clf, **kw)
        todo = [r for r in recs if r.recording_id not in self.rules_cache]
        if todo:
            ev = evaluate_recordings(todo, classifier="rules", **kw)
            self.rules_cache.update({d.recording.recording_id: d for d in ev.results})
            self.rules_cache.update({f.recording_id: f for f in ev.failures})
            self.rules_settings = ev.settings
        done = [self.rules_cache[r.recording_id] for r in recs]
        return Evaluation(
            tuple(d for d in done if not isinstance(d, RecordingFailure)),
            0.0,
            dict(self.rules_settings),
            tuple(
                dataclasses.replace(d, position=i)
                for i, d in enumerate(done)
                if isinstance(d, RecordingFailure)
            ),
        )

    def add(
        self,
        scenario: str,
        classifier: str,
        ev: Evaluation,
        *,
        target: str,
        seed: int,
        fold_of=None,
        **extra,
    ) -> dict:
        """Record the result of one seed; :meth:`results_by_seed` aggregates them."""
        r = {
            "scenario": scenario,
            "target": target,
            "classifier": classifier,
            "seed": seed,
            **scores(ev),
            **extra,
        }
        r["groups"] = [
            {k: (v.item() if isinstance(v, np.generic) else v) for k, v in g.items()}
            for g in ev.groups().to_dict("records")
        ]
        r["per_recording"] = _per_recording(ev, fold_of)
        self.seed_rows.setdefault((scenario, target, classifier), []).append(r)
        return r

    def aggregated(self) -> list[dict]:
        """One result per (scenario, target, classifier): mean, std and per-seed values."""
        return [aggregate_seeds(rows) for rows in self.seed_rows.values()]

    # -- corpora
    def corpus(
        self,
        name: str,
        config: str,
        calibration: str | None,
        overrides: dict,
        background: Mapping[str, Any] | None = None,
    ) -> Path:
        """The folder of the corpus ``name`` (simulated, or reused from the cache)."""
        return self.corpora_of([(name, background)], config, calibration, overrides)[0]

    def corpora_of(
        self,
        named: Sequence[tuple[str, Mapping[str, Any] | None]],
        config: str,
        calibration: str | None,
        overrides: dict,
    ) -> list[Path]:
        """The folders of one corpus per (name, background) of ``named``: the same sweep with each
        background (None: the synthetic noise); those to be simulated are twins, integrated once
        (:func:`frbd_data.datasets.sweep.run_sweep`'s ``twins``), at most two of them."""
        over = {**physics_overrides(self.cfg.physics), **overrides}
        if self.quick:
            over.update(self.cfg.quick.set)
        cfg_path, cal_path = self.path(config), self.path(calibration) if calibration else None
        paths: list[Path | None] = []
        todo = []  # (index, name, spec, out)
        cache = self.path(self.cfg.cache) if self.cfg.cache else self.dir / "sims"
        for name, background in named:
            if self.cfg.physics != "v1":  # its own cache folder: a v1 corpus stays reusable
                name = f"{name}_{self.cfg.physics}"
            spec = _corpus_spec(cfg_path, cal_path, over, self.source, background)
            same = [o for o in self.corpora.values() if o["config_sha256"] == spec.config_sha256]
            if same:  # the same corpus under another name: simulate once
                other = same[0]
                self.corpora[name] = {**other, "same_as": other.get("same_as", other["name"]), "name": name}
                paths.append(Path(other["path"]))
                continue
            todo.append((len(paths), name, spec, cache / name))
            paths.append(None)
        if len(todo) > 2:  # pragma: no cover - the benchmark asks for a corpus and its twin at most
            raise FrbdError("at most a corpus and its twin are simulated together")
        if todo:
            (_, _, spec, out), *rest = todo
            twin = (rest[0][2], rest[0][3]) if rest else None
            infos = _ensure_corpus(
                spec,
                out,
                overwrite=self.overwrite,
                workers=self.cfg.workers,
                progress=self.progress,
                twin=twin,
            )
            for (i, name, sp, o), info in zip(todo, infos, strict=True):
                entry = {"name": name, "config": config, "calibration": calibration, "set": over, **info}
                if sp.background is not None:
                    b = sp.background
                    entry["background"] = {
                        "file": Path(b.path).name,
                        "sha256": b.sha256,
                        "channel": b.channel,
                        "part": list(b.part),
                    }
                self.corpora[name] = entry
                paths[i] = o
        return [p for p in paths if p is not None]

    def calibration_background(self, tname: str, target: TargetConfig, root: Path) -> dict:
        """The ``background`` section of a sweep that adds the calibration's healthy record: its
        one source file, found in the benchmark's data ``root`` by name and checked by checksum,
        the part it calibrated and the target's channel."""
        from frbd_data.datasets.config import load_fragment

        where = f"{self.source}: targets.{tname}.sim_to_real.background_classifiers"
        frag = load_fragment(self.path(target.sim_to_real.calibration))
        sources = [s for s in (frag.get("calibration") or {}).get("sources") or [] if s.get("file")]
        if len(sources) != 1:
            raise FrbdError(f"{where}: the calibration needs exactly one source file, it has {len(sources)}")
        src = sources[0]
        path = Path(root) / str(src["file"])
        if not path.is_file():
            raise FrbdError(f"{where}: the calibration's record '{src['file']}' is not in {root}")
        part = src.get("part") or (frag.get("calibration") or {}).get("part") or [0.0, 1.0]
        return {
            "file": str(path),
            "channel": target.channel,
            "part": [float(v) for v in part],
            **({"sha256": src["sha256"]} if src.get("sha256") else {}),
        }

    def corpus_windows(self, path: Path) -> Windows:
        from classify.features.windowing import dataset_windows

        return dataset_windows(path, self.cfg.window_s, resample_hz=self.cfg.resample_hz)


def physics_overrides(physics: str) -> dict[str, Any]:
    """The sweep overrides (``model.<field>``) that turn the default model into the named physics
    preset (:func:`frbd_data.physics.simulator.model_for`): the preset's fields that differ from
    the default model's, races and lubrication excepted (the ablation sets those)."""
    import dataclasses

    from frbd_data.physics.simulator import ModelOptions, model_for

    preset, default = model_for(physics), ModelOptions()
    return {
        f"model.{f.name}": getattr(preset, f.name)
        for f in dataclasses.fields(ModelOptions)
        if f.name not in ("races", "lubrication") and getattr(preset, f.name) != getattr(default, f.name)
    }


def _score_sim_model(
    run: _Runner,
    name: str,
    real: Sequence[Recording],
    target: str,
    seed: int,
    models_dir: Path | None,
    training: dict,
    n_train: int,
    scenario: str,
    model: Any,
    fit_s: float,
    **extra: Any,
) -> None:
    """One sim->real result: save the model file (when ``models_dir``; the first seed's), evaluate
    the model on the target's recordings and add the row."""
    from classify.models.classifiers import model_suffix, save_model

    if models_dir is not None and not isinstance(model, str):
        save_model(
            model,
            models_dir / f"{scenario}_{target}_{name}{model_suffix(model)}",
            overwrite=True,
            training=training,
        )
    ev = run.evaluate(model, real)
    run.add(
        scenario,
        name,
        ev,
        target=target,
        seed=seed,
        n_train_windows=n_train,
        fit_s=fit_s,
        test_s=ev.wall_time_s,
        **extra,
    )


def _sim_to_real_seed(
    run: _Runner,
    tname: str,
    seed: int,
    corpus_path: Path,
    background_path: Path | None = None,
    *,
    names: Sequence[str],
    real: Sequence[Recording],
    real_w: Windows,
    snrs: Sequence[float],
    rules_noisy: Mapping[float, Evaluation],
    da_names: Sequence[str],
    coral_names: Sequence[str],
    models_dir: Path,
    first_seed: int,
    dann_names: Sequence[str] = (),
    background_names: Sequence[str] = (),
    self_names: Sequence[str] = (),
) -> None:
    """The sim->real results of one target and seed: every classifier trained on the seed's corpus
    at ``corpus_path`` (those of ``background_names`` on its twin with the recorded background at
    ``background_path``), scored on the target's recordings (and, with ``snrs``, on their noisy
    copies), adapted (DA), self-trained on the target's pseudo-labels and trained with deep CORAL or
    DANN where asked; the first seed's models are saved (not the self-trained ones: their weights
    are the target's)."""
    t0 = time.perf_counter()
    win, nseed = run.cfg.window_s, run.cfg.noise.seed
    noisy = {snr: [add_white_noise(r, snr, win, nseed) for r in real] for snr in snrs}
    synthetic_w = run.corpus_windows(corpus_path)
    recorded_w = run.corpus_windows(background_path) if background_path is not None else None
    fitted: dict[str, tuple] = {}  # the seed's sim_to_real models, for the votes
    with run.bar(len(names), f"sim_to_real {tname} seed {seed}") as bar:
        for n in names:
            bar.set_postfix_str(n)
            on_recorded = recorded_w is not None and n in background_names
            sim_w = recorded_w if on_recorded else synthetic_w
            path = background_path if on_recorded else corpus_path
            training = {"dataset": str(path), "window_s": run.cfg.window_s, "target": tname, "seed": seed}
            n_train = 0 if n == "rules" else len(sim_w)
            first = models_dir if seed == first_seed else None
            ctx = (run, n, real, tname, seed, first, training, n_train)
            t1 = time.perf_counter()
            clf: Any = "rules" if n == "rules" else run.make(n, seed).fit(sim_w)
            fit_s = time.perf_counter() - t1 if n != "rules" else 0.0
            if any(n in members for members in run.cfg.votes.values()):
                fitted[n] = (clf, fit_s, n_train)
            _score_sim_model(*ctx, "sim_to_real", clf, fit_s)
            if n in da_names:
                t1 = time.perf_counter()
                ada = clf.adapted(real_w)
                _score_sim_model(
                    *ctx,
                    "sim_to_real_da",
                    ada,
                    fit_s + time.perf_counter() - t1,
                    n_target_windows_unlabelled=len(real_w),
                )
            if n in self_names:
                t1 = time.perf_counter()
                st = clf.self_trained(unlabelled(real_w))
                _score_sim_model(
                    run,
                    n,
                    real,
                    tname,
                    seed,
                    None,
                    training,
                    n_train,
                    "sim_to_real_da_self",
                    st,
                    fit_s + time.perf_counter() - t1,
                    n_target_windows_unlabelled=len(real_w),
                )
            # trained again on the target's windows without their labels (deep CORAL, DANN), then AdaBN
            for scenario, wanted, param, weight, extra in (
                ("sim_to_real_da_coral", coral_names, "coral_weight", run.cfg.da.coral_weight, None),
                (
                    "sim_to_real_da_dann",
                    dann_names,
                    "dann_weight",
                    run.cfg.da.dann_weight,
                    run.cfg.da.dann_params.get(n),
                ),
            ):
                if n not in wanted:
                    continue
                t1 = time.perf_counter()
                adapted = (
                    run.make(n, seed, extra=extra)
                    .set_params(**{param: float(weight)})
                    .fit(sim_w, target=unlabelled(real_w))
                    .adapted(unlabelled(real_w))
                )
                _score_sim_model(
                    *ctx,
                    scenario,
                    adapted,
                    time.perf_counter() - t1,
                    n_target_windows_unlabelled=len(real_w),
                )
            for snr, recs in noisy.items():
                ev = rules_noisy[snr] if n == "rules" else run.evaluate(clf, recs, clean=False)
                run.add(
                    f"noise_snr_{snr:g}",
                    n,
                    ev,
                    target=tname,
                    seed=seed,
                    snr_db=float(snr),
                    test_s=ev.wall_time_s,
                )
            bar.update()
    del synthetic_w, recorded_w
    for vname, members in run.cfg.votes.items():  # evaluated only: the members are the models above
        if all(m in fitted for m in members):
            vote = SoftVote([fitted[m][0] for m in members])
            fit_s = sum(fitted[m][1] for m in members)
            training = {"members": list(members), "target": tname, "seed": seed}
            n_train = max(fitted[m][2] for m in members)
            _score_sim_model(
                run, vname, real, tname, seed, None, training, n_train, "sim_to_real", vote, fit_s
            )
    run.timings[f"sim_to_real_{tname}_s{seed}"] = time.perf_counter() - t0


def _split_seed(
    run: _Runner,
    scen: str,
    seed: int,
    *,
    folds: Sequence[Fold],
    real_w: Windows,
    by_id: Mapping[str, Recording],
    snames: Sequence[str],
    target: str,
) -> None:
    """The results of one real->real split and seed on one target: every classifier (with the
    split's parameters) fitted on each fold's training windows and scored on its test recordings,
    pooled over the folds."""
    split = _SPLIT_KEYS[scen]
    rid = real_w.meta["recording_id"].astype(str).to_numpy()
    evs: dict[str, list[Evaluation]] = {n: [] for n in snames}
    fit_s = {n: 0.0 for n in snames}
    fold_of: dict[str, str] = {}
    with run.bar(len(folds) * len(snames), f"{scen} seed {seed}") as bar:
        for f in folds:
            train = _subset(real_w, f.train_idx)
            test_recs = [by_id[i] for i in dict.fromkeys(rid[f.test_idx])]
            fold_of.update({r.recording_id: f.name for r in test_recs})
            for n in snames:
                bar.set_postfix_str(f"{f.name}: {n}")
                if n == "rules":
                    evs[n].append(run.evaluate("rules", test_recs))
                else:
                    t1 = time.perf_counter()
                    clf = run.make(n, seed, split).fit(train)
                    fit_s[n] += time.perf_counter() - t1
                    evs[n].append(run.evaluate(clf, test_recs))
                bar.update()
    for n in snames:
        ev = _pool(evs[n])
        run.add(
            scen,
            n,
            ev,
            target=target,
            seed=seed,
            fold_of=fold_of,
            n_folds=len(folds),
            fit_s=fit_s[n],
            test_s=ev.wall_time_s,
        )


def _corpus_seed(
    run: _Runner,
    scenario: str,
    seed: int,
    corpus_path: Path,
    *,
    names: Sequence[str],
    real: Sequence[Recording],
    target: str,
    extra: Mapping[str, Any],
) -> None:
    """The results of ``scenario`` for one seed: every classifier of ``names`` trained on the seed's
    corpus at ``corpus_path`` and scored on ``real`` (the uncalibrated corpus, an ablation
    variant's); ``extra`` goes into each result."""
    t0 = time.perf_counter()
    w = run.corpus_windows(corpus_path)
    with run.bar(len(names), f"{scenario} seed {seed}") as bar:
        for n in names:
            bar.set_postfix_str(n)
            t1 = time.perf_counter()
            clf = run.make(n, seed).fit(w)
            fit_s = time.perf_counter() - t1
            ev = run.evaluate(clf, real)
            run.add(
                scenario,
                n,
                ev,
                target=target,
                seed=seed,
                **extra,
                n_train_windows=len(w),
                fit_s=fit_s,
                test_s=ev.wall_time_s,
            )
            bar.update()
    run.timings[f"{scenario}_s{seed}"] = time.perf_counter() - t0


def _in_worker(
    run: _Runner, fn, args: tuple, kwargs: dict, known: tuple[dict, dict] | None = None
) -> tuple[dict, dict, tuple[int, int]]:
    """``fn(run, *args, **kwargs)`` in a worker process, with a feature cache of its own (holding
    ``known``: rows and names of the calling process's cache); returns the seed rows and timings it
    recorded and the cache's counts."""
    with _FeatureCache() as cache, _shared_network_inputs():
        if known is not None:
            cache.rows.update(known[0])
            cache.names.update(known[1])
        fn(run, *args, **kwargs)
    return run.seed_rows, run.timings, (cache.hits, cache.misses)


def _map_seeds(
    run: _Runner,
    fn,
    tasks: Sequence[tuple],
    kwargs: Mapping | Sequence[Mapping],
    share_features: bool = False,
) -> None:
    """``fn(run, *task, **kwargs)`` for every task (a seed's training and scoring; ``kwargs`` one
    mapping for every task or one per task), in worker processes when there are several tasks and
    cores (the config's ``workers``; null: every core), else here in order; ``--quick`` runs here
    in order (its fits are too short to pay for starting the workers). Each worker fits with the
    same classifier settings (the CNNs' own ``n_threads``, the feature models' single job) as a run
    here, and its results are merged in task order, so the results are those of a serial run, bit
    for bit (tests/test_benchmark.py); only the wall time differs. With ``share_features`` the
    workers start with this process's physics features (the real records', computed here
    beforehand), instead of computing them again each."""
    each = [kwargs] * len(tasks) if isinstance(kwargs, Mapping) else list(kwargs)
    n_jobs = 1 if run.quick else min(len(tasks), run.cfg.workers or os.cpu_count() or 1)
    if n_jobs <= 1:
        for task, kw in zip(tasks, each, strict=True):
            fn(run, *task, **kw)
        return
    from joblib import Parallel, delayed

    from classify.models import classifiers as models

    worker = run.for_worker()
    here = models.physics_features
    known = (here.rows, here.names) if share_features and isinstance(here, _FeatureCache) else None
    # the CNNs' OpenMP threads would spin between their parallel regions and take the other
    # worker's core: passive waiting in the workers (their scheduling, not their arithmetic)
    old = os.environ.get("OMP_WAIT_POLICY")
    os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
    try:
        jobs = (delayed(_in_worker)(worker, fn, t, kw, known) for t, kw in zip(tasks, each, strict=True))
        done = Parallel(n_jobs=n_jobs, backend="loky")(jobs)
    finally:
        if old is None:
            os.environ.pop("OMP_WAIT_POLICY", None)
        else:
            os.environ["OMP_WAIT_POLICY"] = old
    cache = models.physics_features
    for rows, timings, (hits, misses) in done:
        for key, r in rows.items():
            run.seed_rows.setdefault(key, []).extend(r)
        run.timings.update(timings)
        if isinstance(cache, _FeatureCache):
            cache.hits += hits
            cache.misses += misses


def _available(cfg: BenchmarkConfig, only: Sequence[str] | None, notes: list[str]) -> list[str]:
    names = list(cfg.classifiers)
    if only is not None:
        for n in only:
            if n not in CLASSIFIER_NAMES:
                raise UnknownNameError("classifier", n, CLASSIFIER_NAMES)
            if n not in cfg.classifiers:
                raise FrbdError(f"classifier {n!r} is not in the benchmark config's classifiers")
        names = [n for n in names if n in only]
    out = []
    for n in names:
        if n in _TORCH_NAMES and not _torch_available():
            notes.append(
                f"{n} skipped: torch is not installed "
                "(pip install torch==2.13.0, then pip install -e '.[nn]')"
            )
            continue
        out.append(n)
    if not out:
        raise FrbdError("no classifier to benchmark")
    return out


def _check_report_dir(report_dir: Path, overwrite: bool) -> None:
    if report_dir.exists() and not report_dir.is_dir():
        raise FrbdError(f"report folder '{report_dir}' is a file")
    for name in ("results.json", "report.md"):
        if (report_dir / name).exists() and not overwrite:
            raise FrbdError(
                f"'{report_dir / name}' exists; not overwritten (pass --overwrite to replace the report)"
            )
    if not report_dir.parent.exists():
        raise FrbdError(f"folder '{report_dir.parent}' of the report does not exist")


def run_benchmark(
    config,
    report_dir,
    *,
    quick: bool = False,
    progress: bool = True,
    data_root=None,
    classifiers: Sequence[str] | None = None,
    overwrite: bool = False,
    fail_fast: bool = False,
    physics: str | None = None,
) -> dict:
    """Run the benchmark and write its report.

    Parameters
    ----------
    config : path of a benchmark YAML or a mapping (:class:`BenchmarkConfig`)
    report_dir : folder of the report (created); ``results.json`` and ``report.md`` in it are not
        replaced unless ``overwrite``
    quick : the config's ``quick`` settings (small corpora, a subset of the records, few epochs)
    progress : tqdm progress bars on stderr
    data_root : folder of the real recordings (default: the config's ``root``)
    classifiers : names to run (default: every classifier of the config)
    overwrite : replace an existing report, and re-simulate a cached corpus that is stale or broken
    fail_fast : stop at the first real recording that cannot be loaded or diagnosed
        (:class:`~frbd_data.recordings.loaders.RecordingFailedError`) instead of skipping and listing it
    physics : simulator physics of every corpus (``v1``, ``v2``, ``v2-kinematic-cage``,
        ``v2-ball-mass``; default: the config's ``physics``, itself ``v1`` by default); a corpus of
        another physics than v1 is cached under its name plus ``_<physics>``

    Returns
    -------
    dict
        The content of ``results.json``: ``results`` (one object per scenario and classifier:
        ``scenario``, ``classifier``, ``accuracy``, ``macro_f1``, ``n_test``, ``window_accuracy``,
        ``per_class``, ``confusion_matrix``, ``per_recording``, ``folds`` for real-to-real), and
        ``splits`` (the bearings and recordings of every fold), ``corpora``, ``notes``, ``timings_s``,
        ``skipped_records`` (real files left out, with the reason) and ``n_failed`` (those plus
        the failed diagnoses of every result).
    """
    with _FeatureCache() as cache, _shared_network_inputs():
        return _execute(
            config,
            Path(report_dir),
            cache,
            quick=quick,
            progress=progress,
            data_root=data_root,
            classifiers=classifiers,
            overwrite=overwrite,
            fail_fast=fail_fast,
            physics=physics,
        )


def _execute(
    config,
    report_dir: Path,
    cache: _FeatureCache,
    *,
    quick,
    progress,
    data_root,
    classifiers,
    overwrite,
    fail_fast=False,
    physics=None,
) -> dict:
    t_start = time.perf_counter()
    cfg, base, source = load_benchmark_config(config)
    if physics is not None:
        from frbd_data.physics.simulator import PHYSICS

        if physics not in PHYSICS:
            raise UnknownNameError("physics", physics, PHYSICS)
        cfg = cfg.model_copy(update={"physics": physics})
    report_dir = Path(report_dir)
    _check_report_dir(report_dir, overwrite)
    run = _Runner(
        cfg,
        base,
        source,
        report_dir,
        quick=quick,
        progress=progress,
        overwrite=overwrite,
        fail_fast=fail_fast,
    )
    names = _available(cfg, classifiers, run.notes)
    report_dir.mkdir(parents=True, exist_ok=True)

    # real recordings, per target
    from classify.features.windowing import recording_windows

    root = Path(data_root) if data_root is not None else run.path(cfg.root)
    max_s = cfg.quick.max_duration_s if quick and cfg.quick.max_duration_s is not None else cfg.max_duration_s
    targets = targets_of(cfg)
    primary = next(iter(targets))
    seeds = list(cfg.quick.seeds if quick and cfg.quick.seeds else (cfg.seeds or [cfg.seed]))
    skipped: list[dict] = []
    real_by: dict[str, list[Recording]] = {}
    real_w_by: dict[str, Windows] = {}
    for tname, t in targets.items():
        t0 = time.perf_counter()
        if quick and tname == primary and cfg.quick.records is not None:
            records = cfg.quick.records
        elif quick and tname in cfg.quick.target_records:
            records = cfg.quick.target_records[tname]
        else:
            records = t.records if t.records is not None else (cfg.records if tname == primary else None)
        tskip: list[dict] = []
        real = load_real(
            root,
            records,
            resample_hz=cfg.resample_hz,
            max_duration_s=max_s,
            progress=progress,
            window_s=cfg.window_s,
            fail_fast=fail_fast,
            skipped=tskip,
            fault_end=t.fault_end,
            channel=t.channel,
            normal_part=cfg.normal_part,
        )
        skipped += [{**x, "target": tname} for x in tskip]
        if tskip:
            run.notes.append(
                f"{tname}: skipped {len(tskip)} real recording(s) that could not be loaded or cut into "
                "windows: " + "; ".join(f"{x['file']}: {x['error']}" for x in tskip)
            )
        if not real:
            raise FrbdError(
                f"{tname}: none of the selected real recordings under '{root}' can be used"
                + (f"; first: {tskip[0]['file']}: {tskip[0]['error']}" if tskip else "")
            )
        real_by[tname] = real
        real_w_by[tname] = recording_windows(real, cfg.window_s)
        run.timings[f"load_real_{tname}"] = time.perf_counter() - t0
    if cfg.normal_part is not None:
        a_, b_ = cfg.normal_part
        run.notes.append(
            f"the normal record(s) are tested on the part {a_:g}-{b_:g} of their length only (97.mat: the "
            "second half); the calibration fragments of the simulated corpora read the other part "
            "(frbd calibrate --part 0 0.5), so no tested sample calibrated the corpus."
        )
    run.notes.append(
        f"every trained result is the mean over seeds {', '.join(map(str, seeds))} (corpus seed and training "
        "seed); per-seed values in accuracy_per_seed, std is the sample standard deviation; the rules "
        "learn nothing and are the same for every seed."
    )
    models_dir = report_dir / "models"
    models_dir.mkdir(exist_ok=True)

    da_names = [n for n in names if cfg.da.enabled and n in cfg.da.classifiers]
    if da_names:
        run.notes.append(
            "sim_to_real_da: the sim_to_real models adapted to the target's unlabelled windows (every "
            "window of the tested recordings was seen, without its label, before the test: feature "
            "standardisation on the target for the feature models, AdaBN for the CNNs); no test label is "
            "used."
        )
    self_names = [n for n in names if cfg.da.enabled and n in cfg.da.self_training_classifiers]
    if self_names:
        from classify.models.neural import SELF_TRAINING

        st = SELF_TRAINING
        run.notes.append(
            f"sim_to_real_da_self: {', '.join(self_names)} adapted with AdaBN, then self-trained on the "
            f"target's pseudo-labels ({len(st['portions'])} rounds: of the windows predicted as each class "
            f"the most confident {', then '.join(f'{p:g}' for p in st['portions'])}, {st['epochs']} epochs "
            f"each at {st['lr_factor']:g} x the learning rate), then AdaBN again (every window of the "
            "tested recordings was seen, without its label); no test label is used; no model file (its "
            "weights are the target's)."
        )
    coral_names = [n for n in names if cfg.da.enabled and n in cfg.da.coral_classifiers]
    if coral_names:
        run.notes.append(
            f"sim_to_real_da_coral: {', '.join(coral_names)} trained with deep CORAL (weight "
            f"{cfg.da.coral_weight:g}) on the target's unlabelled windows (every window of the tested "
            "recordings was seen, without its label, during training), then AdaBN on them; no test label "
            "is used."
        )
    dann_pool = cfg.quick.dann_classifiers if quick and cfg.quick.dann_classifiers is not None else None
    dann_names = [
        n
        for n in names
        if cfg.da.enabled and n in cfg.da.dann_classifiers and (dann_pool is None or n in dann_pool)
    ]
    if dann_names:
        own = "; ".join(
            f"{n} with {', '.join(f'{k} {v}' for k, v in run.params(n, extra=cfg.da.dann_params[n]).items())}"
            for n in dann_names
            if cfg.da.dann_params.get(n)
        )
        run.notes.append(
            f"sim_to_real_da_dann: {', '.join(dann_names)} trained with DANN (domain-adversarial, gradient "
            f"reversal; weight {cfg.da.dann_weight:g}) on the target's unlabelled windows (every window of "
            "the tested recordings was seen, without its label, during training), then AdaBN on them; no "
            "test label is used" + (f"; its own settings (da.dann_params): {own}." if own else ".")
        )
    for vname, members in cfg.votes.items():
        if all(m in names for m in members):
            run.notes.append(
                f"sim_to_real {vname}: the soft vote of {', '.join(members)} (the mean of the window "
                "probabilities of each seed's own sim_to_real models, equal weights; nothing is fitted "
                "for it and it has no model file: its members' are in models/)."
            )
    snrs = cfg.quick.snr_db if quick and cfg.quick.snr_db is not None else cfg.noise.snr_db

    # sim -> real, per target and seed (noise on the primary target's models); the seeds of every
    # target in one pool of workers, so that no core waits for the last seed of a target
    s2r_tasks, s2r_ctx = [], []
    for tname, t in targets.items():
        real, real_w = real_by[tname], real_w_by[tname]
        s2r = t.sim_to_real
        noisy = {}
        if tname == primary and cfg.noise.enabled:
            noisy = {
                snr: [add_white_noise(r, snr, cfg.window_s, cfg.noise.seed) for r in real] for snr in snrs
            }
        paths, bg_paths = {}, {}
        bg_pool = cfg.quick.background_classifiers if quick else None
        bg_names = [n for n in s2r.background_classifiers if n in names and (bg_pool is None or n in bg_pool)]
        bg = run.calibration_background(tname, t, root) if bg_names else None
        for seed in seeds:  # every seed's corpus first (parallel simulation), then the training
            t0 = time.perf_counter()
            named = [(f"sim_to_real_{tname}_s{seed}", None)]
            if bg is not None:  # and the same corpus with the recorded background (its twin)
                named.append((f"sim_to_real_{tname}_background_s{seed}", bg))
            got = run.corpora_of(named, s2r.config, s2r.calibration, {**s2r.set, "seed": seed})
            paths[seed] = got[0]
            if bg is not None:
                bg_paths[seed] = got[1]
            label = "" if bg is None else " + background"
            run.timings[f"simulate_sim_to_real_{tname}_s{seed}{label}"] = time.perf_counter() - t0
        if bg is not None:
            run.notes.append(
                f"{tname}: {', '.join(bg_names)} trained on the corpus with the recorded background (the "
                f"part {bg['part'][0]:g}-{bg['part'][1]:g} of {Path(bg['file']).name}, the calibration's "
                "healthy record, at a random offset and polarity per signal, in place of the synthetic "
                "noise), the other classifiers on the synthetic one; no tested sample is in it."
            )
        if "rules" in names:  # the rules learn nothing: decided once, here, for every seed
            run.evaluate("rules", real)
            rules_noisy = {snr: run.evaluate("rules", recs, clean=False) for snr, recs in noisy.items()}
        else:
            rules_noisy = {}
        ctx = dict(names=names, real=real, real_w=real_w, snrs=list(noisy), rules_noisy=rules_noisy)
        ctx.update(da_names=da_names, coral_names=coral_names, models_dir=models_dir, first_seed=seeds[0])
        ctx.update(dann_names=dann_names, background_names=bg_names, self_names=self_names)
        s2r_tasks += [(tname, seed, paths[seed], bg_paths.get(seed)) for seed in seeds]
        s2r_ctx += [ctx] * len(seeds)
    del noisy
    _map_seeds(run, _sim_to_real_seed, s2r_tasks, s2r_ctx)
    del s2r_ctx

    def with_whole_normal(tname: str) -> tuple[list[Recording], Windows]:
        """The target's recordings with the whole normal record: the real-to-real splits never test
        it (it is on the training side of every fold), so they train on the whole of it."""
        recs = real_by[tname]
        if cfg.normal_part is None:
            return recs, real_w_by[tname]
        t = targets[tname]
        whole = load_real(
            root,
            [int(r.extra["file_number"]) for r in recs if r.fault_type == "normal"],
            resample_hz=cfg.resample_hz,
            max_duration_s=max_s,
            progress=False,
            window_s=cfg.window_s,
            fail_fast=fail_fast,
            skipped=[],
            fault_end=t.fault_end,
            channel=t.channel,
        )
        recs = [r for r in recs if r.fault_type != "normal"] + whole
        return recs, recording_windows(recs, cfg.window_s)

    s2r = targets[primary].sim_to_real
    # the sim-to-real scenarios below (uncalibrated, ablation) test what sim_to_real tests: with
    # normal_part, only the part of the normal record that did not calibrate the corpora
    real = real_by[primary]
    # the same corpus without the calibration: what the calibration is worth (primary target)
    # (trained after the real splits, in one pool of workers with the ablation's seeds)
    unc = [n for n in s2r.uncalibrated if n in names and n != "rules"] if s2r.calibration else []
    corpus_tasks: list[tuple] = []  # (scenario, seed, corpus path) of _corpus_seed
    corpus_ctxs: list[dict] = []
    for seed in seeds if unc else []:
        t0 = time.perf_counter()
        unc_path = run.corpus(
            f"sim_to_real_uncalibrated_s{seed}",
            s2r.config,
            None,
            {**s2r.set, **s2r.uncalibrated_set, "seed": seed},
        )
        run.timings[f"simulate_sim_to_real_uncalibrated_s{seed}"] = time.perf_counter() - t0
        corpus_tasks.append(("sim_to_real_uncalibrated", seed, unc_path))
        corpus_ctxs.append(dict(names=unc, real=real, target=primary, extra={}))

    # real -> real (primary target)
    split_names = {
        "fault_size_split": cfg.splits.fault_size.classifiers,
        "load_split": cfg.splits.load.classifiers,
        "recording_split": cfg.splits.recording.classifiers,
    }
    split_cfg = {
        "fault_size_split": (
            cfg.splits.fault_size.enabled,
            {"fault_sizes_mm": cfg.splits.fault_size.sizes_mm},
        ),
        "load_split": (
            cfg.splits.load.enabled,
            {
                "train_loads_hp": cfg.splits.load.train_loads_hp,
                "test_loads_hp": cfg.splits.load.test_loads_hp,
            },
        ),
        "recording_split": (
            cfg.splits.recording.enabled,
            {
                "n_folds": cfg.quick.recording_folds
                if quick and cfg.quick.recording_folds
                else cfg.splits.recording.folds,
                "seed": cfg.seed,
            },
        ),
    }
    split_sets = {}
    for scen, (enabled, kw) in split_cfg.items():
        if not enabled:
            continue
        split_targets = getattr(cfg.splits, _SPLIT_KEYS[scen]).targets or [primary]
        if quick and cfg.quick.split_targets is not None:
            split_targets = [t for t in split_targets if t in cfg.quick.split_targets]
        t0 = time.perf_counter()
        tasks, ctxs = [], []  # the seeds of every target in one pool of workers
        for tname in split_targets:
            if tname not in split_sets:
                split_sets[tname] = with_whole_normal(tname)
            recs, w = split_sets[tname]
            label = scen if tname == primary else f"{scen} [{tname}]"  # results.json splits
            folds = real_splits(w, scen, **kw)
            run.folds[label] = [_fold_info(w, f) for f in folds]
            untested = [(f["name"], i) for f in run.folds[label] for i in f["untested_recording_ids"]]
            if untested:
                run.notes.append(
                    f"{scen} ({tname}): {len(untested)} recording(s) not tested, their class has no other "
                    "fault size to train on: " + ", ".join(f"{i} ({name})" for name, i in untested)
                )
            by_id = {r.recording_id: r for r in recs}
            rid = w.meta["recording_id"].astype(str).to_numpy()
            only = cfg.quick.split_classifiers if quick and cfg.quick.split_classifiers else split_names[scen]
            snames = [n for n in names if only is None or n in only]
            if "rules" in snames:  # decided once, here, for every seed and fold
                tested = dict.fromkeys(rid[np.concatenate([f.test_idx for f in folds])])
                run.evaluate("rules", [by_id[i] for i in tested])
            ctx = dict(folds=folds, real_w=w, by_id=by_id, snames=snames, target=tname)
            tasks += [(scen, seed) for seed in seeds]
            ctxs += [ctx] * len(seeds)
        _map_seeds(run, _split_seed, tasks, ctxs)
        del ctxs
        timing = scen if split_targets == [primary] else f"{scen} [{', '.join(split_targets)}]"
        run.timings[timing] = time.perf_counter() - t0

    # ablation of the model variant (primary target)
    if cfg.ablation.enabled:
        abl = cfg.ablation
        abl_names = [n for n in abl.classifiers if classifiers is None or n in classifiers]
        if not abl_names:
            run.notes.append("ablation skipped: none of its classifiers was asked for (--classifiers)")
        if abl_names:
            base_cfg = abl.config or s2r.config
            base_cal = abl.calibration if abl.config else (abl.calibration or s2r.calibration)
            base_set = abl.set if abl.config else {**s2r.set, **abl.set}
            variants = cfg.quick.ablation_variants if quick and cfg.quick.ablation_variants else abl.variants
            for variant in variants:
                races, lubrication = variant.split("_")
                extra = {"races": races, "lubrication": lubrication}
                for seed in seeds:
                    t0 = time.perf_counter()
                    path = run.corpus(
                        f"ablation_{variant}_s{seed}",
                        base_cfg,
                        base_cal,
                        {**base_set, "model.races": races, "model.lubrication": lubrication, "seed": seed},
                    )
                    run.timings[f"simulate_ablation_{variant}_s{seed}"] = time.perf_counter() - t0
                    corpus_tasks.append((f"ablation_{variant}", seed, path))
                    corpus_ctxs.append(dict(names=abl_names, real=real, target=primary, extra=extra))
    # the uncalibrated and ablation seeds: one pool, with the real records' features computed here
    # once (as a serial run computes them at its first score) and handed to every worker
    if corpus_tasks:
        t0 = time.perf_counter()
        from classify.models import classifiers as models

        params = {}
        for n in dict.fromkeys(n for ctx in corpus_ctxs for n in ctx["names"]):
            clf = run.make(n, seeds[0])
            if hasattr(clf, "_feature_params"):
                p = clf._feature_params()
                params[repr(sorted(p.items()))] = p
        for p in params.values():
            models.physics_features(real_w_by[primary], **p)
        _map_seeds(run, _corpus_seed, corpus_tasks, corpus_ctxs, share_features=True)
        run.timings["sim_to_real_uncalibrated + ablation"] = time.perf_counter() - t0
    if cfg.ablation.enabled and abl_names:
        run.notes.append(ablation_note(run.aggregated(), variants, abl_names, primary))

    run.timings["total"] = time.perf_counter() - t_start
    results = run.aggregated()
    out = {
        "format": RESULTS_FORMAT,
        "name": cfg.name,
        "config": str(config) if not isinstance(config, Mapping) else None,
        "quick": bool(quick),
        "dataset": cfg.dataset,
        "root": str(root),
        "window_s": cfg.window_s,
        "resample_hz": cfg.resample_hz,
        "classifiers": {n: run.params(n) for n in names},
        "dann_classifiers": {  # the DANN fits' own parameters (da.dann_params)
            n: run.params(n, extra=p) for n, p in cfg.da.dann_params.items() if n in names
        },
        "split_classifiers": {  # the real-to-real splits' own parameters (splits.<split>.params)
            scen: {n: run.params(n, key) for n in names if n in getattr(cfg.splits, key).params}
            for scen, key in _SPLIT_KEYS.items()
            if getattr(cfg.splits, key).params
        },
        "seeds": seeds,
        "physics": cfg.physics,
        "targets": {
            k: {
                "fault_end": t.fault_end,
                "channel": t.channel,
                "primary": k == primary,
                "n_records": len(real_by[k]),
            }
            for k, t in targets.items()
        },
        "normal_part": None if cfg.normal_part is None else list(cfg.normal_part),
        "records": [
            {
                "target": k,
                "file": Path(r.source_file).name,
                "recording_id": r.recording_id,
                "bearing_id": r.bearing_id,
                "truth": r.fault_type,
                "fault_size_mm": r.fault_size_mm,
                "load_hp": r.load_hp,
                "n_windows": int(
                    np.sum(real_w_by[k].meta["recording_id"].astype(str).to_numpy() == r.recording_id)
                ),
            }
            for k, recs in real_by.items()
            for r in recs
        ],
        "skipped_records": skipped,
        "n_failed": len(skipped) + sum(int(r.get("n_failed", 0)) for r in results),
        "notes": run.notes + [NORMAL_NOTE],
        "split_notes": SPLIT_NOTES,
        "corpora": run.corpora,
        "splits": run.folds,
        "timings_s": run.timings,
        "results": [_json_safe(r) for r in results],
    }
    out["feature_cache"] = {"windows_computed": cache.misses, "windows_reused": cache.hits}
    out["provenance"] = environment(torch=any(n in _TORCH_NAMES for n in names))
    write_report(out, report_dir, overwrite=overwrite)
    return out


def mean_std(r: Mapping, key: str = "accuracy") -> str:
    """``0.852 ± 0.020`` of a result (``-`` when missing)."""
    m, sd = r.get(f"{key}_mean", r.get(key)), r.get(f"{key}_std")
    if m is None:
        return "-"
    return f"{m:.3f}" if sd is None else f"{m:.3f} ± {sd:.3f}"


def ablation_note(
    results: Sequence[Mapping], variants: Sequence[str], classifiers: Sequence[str], target: str
) -> str:
    """Which ablation differences exceed the seed spread: for each classifier, the best variant
    against every other, a difference counted only when ``|mean_a - mean_b| > std_a + std_b``."""
    by = {(r["scenario"], r["classifier"]): r for r in results if r.get("target") == target}
    parts = []
    for n in classifiers:
        rows = [(v, by.get((f"ablation_{v}", n))) for v in variants]
        rows = [(v, r) for v, r in rows if r is not None and r.get("accuracy_mean") is not None]
        if len(rows) < 2:
            continue
        best_v, best = max(rows, key=lambda x: x[1]["accuracy_mean"])
        beyond = [
            v
            for v, r in rows
            if v != best_v
            and best["accuracy_mean"] - r["accuracy_mean"]
            > (best["accuracy_std"] or 0) + (r["accuracy_std"] or 0)
        ]
        cells = ", ".join(f"{v} {mean_std(r)}" for v, r in rows)
        verdict = (
            f"{best_v} beats {', '.join(beyond)} by more than the seed spread"
            if beyond
            else "no difference exceeds the seed spread"
        )
        parts.append(f"{n}: {cells} -> {verdict}")
    return (
        "ablation (mean ± std over seeds; a difference counts when it exceeds std_a + std_b): "
        + "; ".join(parts)
    )


def _fold_info(windows: Windows, fold: Fold) -> dict:
    m = windows.meta

    def ids(idx, col):
        return sorted(set(m[col].astype(str).to_numpy()[idx]))

    return {
        "name": fold.name,
        "train_bearing_ids": ids(fold.train_idx, "bearing_id"),
        "test_bearing_ids": ids(fold.test_idx, "bearing_id"),
        "train_recording_ids": ids(fold.train_idx, "recording_id"),
        "test_recording_ids": ids(fold.test_idx, "recording_id"),
        "n_train_windows": int(len(fold.train_idx)),
        "n_test_windows": int(len(fold.test_idx)),
        "untested_recording_ids": ids(fold.untested_idx, "recording_id"),
    }


def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ---- the report ------------------------------------------------------------------------------
def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _f(v, spec: str = ".3f") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def plot_confusion(result: Mapping, path: Path) -> Path:
    """A small PNG of the confusion matrix of one result (rows: truth, columns: prediction)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(result["labels"])
    cm = np.asarray(result["confusion_matrix"], dtype=int)
    short = {"normal": "N", "inner": "IR", "outer": "OR", "rolling_element": "B"}
    fig, ax = plt.subplots(figsize=(3.3, 3.0), dpi=90)
    ax.imshow(cm, cmap="Blues", vmin=0, vmax=max(1, int(cm.max())))
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(
                j,
                i,
                str(cm[i, j]),
                ha="center",
                va="center",
                color="white" if cm[i, j] > 0.6 * max(1, cm.max()) else "black",
                fontsize=9,
            )
    ticks = [short.get(c, c) for c in labels]
    ax.set_xticks(range(len(labels)), ticks)
    ax.set_yticks(range(len(labels)), ticks)
    ax.set_xlabel("prediction")
    ax.set_ylabel("truth")
    seed = result.get("detail_seed")
    ax.set_title(
        f"{result['scenario']} {result.get('target', '')}\n{result['classifier']}"
        + (f" seed {seed}" if seed is not None else "")
        + f": acc {_f(result.get('accuracy_per_seed', [result['accuracy']])[0], '.2f')}",
        fontsize=8,
    )
    fig.subplots_adjust(left=0.2, right=0.97, bottom=0.18, top=0.84)  # fixed: tight_layout costs 40 %
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_summary(out: Mapping, path: Path) -> Path:
    """PNG of the summary table: per-recording accuracy of every scenario (rows) and classifier
    (columns), coloured from 0 to 1, empty where a classifier was not run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = out["results"]
    scen = list(dict.fromkeys(_row_label(r) for r in res))
    clfs = [c for c in CLASSIFIER_NAMES if any(r["classifier"] == c for r in res)]
    clfs += list(dict.fromkeys(r["classifier"] for r in res if r["classifier"] not in clfs))  # votes
    acc = np.full((len(scen), len(clfs)), np.nan)
    for r in res:
        if r.get("accuracy") is not None:
            acc[scen.index(_row_label(r)), clfs.index(r["classifier"])] = float(r["accuracy"])
    fig, ax = plt.subplots(figsize=(1.0 * len(clfs) + 2.6, 0.32 * len(scen) + 1.2), dpi=100)
    ax.imshow(np.ma.masked_invalid(acc), cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    for i in range(len(scen)):
        for j in range(len(clfs)):
            if np.isfinite(acc[i, j]):
                ax.text(j, i, f"{acc[i, j]:.2f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(clfs)), clfs, fontsize=8)
    ax.set_yticks(range(len(scen)), scen, fontsize=8)
    ax.xaxis.tick_top()
    ax.set_title(
        f"{out.get('name', 'benchmark')}: accuracy per recording, mean over seeds", fontsize=9, pad=18
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _row_label(r: Mapping) -> str:
    """``scenario [target]`` of a result (the scenario alone without a target)."""
    return f"{r['scenario']} [{r['target']}]" if r.get("target") else r["scenario"]


def confusion_name(r: Mapping) -> str:
    """File name of a result's confusion matrix under ``confusion/``."""
    return f"{r['scenario']}__{r.get('target') or 'real'}__{r['classifier']}.png"


def _scenario_note(scen: str) -> str:
    if scen.startswith("noise_snr_"):
        return SPLIT_NOTES["noise"]
    if scen.startswith("ablation_"):
        return SPLIT_NOTES["ablation"]
    return SPLIT_NOTES.get(scen, "")


def _environment_line(env: Mapping | None) -> list[str]:
    """The report's line on what the numbers' bits depend on besides the code (``provenance``)."""
    if not env:
        return []
    libs = ", ".join(
        f"{k} {env[k]}" for k in ("numpy", "scipy", "numba", "scikit-learn", "torch") if env.get(k)
    )
    rev = env.get("git_revision")
    line = f"- environment: frbd {env.get('frbd')}" + (f" (git {rev[:12]})" if rev else "") + f"; {libs}"
    line += f"; Python {env.get('python')} on {env.get('cpu') or env.get('machine')}"
    if env.get("torch_cpu_capability"):
        switches = env.get("kernel_switches") or {}
        line += (
            f"; the networks ran torch's {env['torch_cpu_capability']} kernels"
            + (" (" + ", ".join(f"{k}={v}" for k, v in switches.items()) + ")" if switches else "")
            + ": their bits depend on the CPU's instruction set (classify.evaluation.environment)"
        )
    return [line]


def report_markdown(out: Mapping) -> str:
    """The Markdown report of a benchmark result (the content of ``results.json``)."""
    res = out["results"]
    rows_of = list(dict.fromkeys(_row_label(r) for r in res))
    clfs = list(dict.fromkeys(r["classifier"] for r in res))
    by = {(_row_label(r), r["classifier"]): r for r in res}
    recs = out["records"]
    per_target = {}
    for r in recs:
        per_target.setdefault(r.get("target", "real"), []).append(r)
    seeds = out.get("seeds") or []
    lines = [
        f"# frbd benchmark {out['name']}" + (" (quick)" if out["quick"] else ""),
        "",
        f"- real data: {out['dataset']} `{out['root']}`: "
        + "; ".join(
            f"{t} {len(v)} recordings ({sum(x['n_windows'] for x in v)} windows)"
            for t, v in per_target.items()
        )
        + f", windows of {out['window_s']:g} s at {out['resample_hz']:g} Hz",
        f"- classifiers: {', '.join(clfs)}; seeds {', '.join(map(str, seeds))} (corpus and training)",
        f"- simulator physics of the corpora: {out.get('physics', 'v1')}",
        f"- wall time: {out['timings_s'].get('total', float('nan')):.0f} s",
        *_environment_line(out.get("provenance")),
        "- accuracy is per recording (a model decides a recording by its mean window probability, the "
        "rules by their recording diagnosis, as `frbd evaluate`), mean ± sample std over the seeds; "
        "the per-class, per-recording tables and confusion matrices are of the first seed.",
    ]
    for note in out["notes"]:
        lines.append(f"- note: {note}")
    skipped = out.get("skipped_records") or []
    failed = [(_row_label(r), r["classifier"], p) for r in res for p in r["per_recording"] if p.get("error")]
    if skipped or failed:
        lines += [
            "",
            "## Recordings that failed",
            "",
            "Not diagnosed, not counted in any accuracy.",
            "",
            "| file | truth | where | reason |",
            "|---|---|---|---|",
        ]
        for s_ in skipped:
            lines.append(f"| {s_['file']} | {s_['truth']} | skipped (all scenarios) | {_md(s_['error'])} |")
        for scen, clf, p in failed:
            lines.append(f"| {p['file']} | {p['truth']} | {scen} / {clf} | {_md(p['error'])} |")
    lines += [
        "",
        "## Simulated corpora",
        "",
        "| corpus | signals | config sha256 | simulated / reused | path |",
        "|---|---:|---|---|---|",
    ]
    for name, c in out["corpora"].items():
        if c.get("same_as"):
            how = f"same as {c['same_as']}"
        elif c["reused"]:
            how = "reused"
        elif c.get("simulated_with"):
            how = f"simulated with {c['simulated_with']} (the same integrations, its own noise)"
        else:
            how = f"simulated in {c['simulate_s']:.0f} s"
        lines.append(f"| {name} | {c.get('n_signals')} | {c['config_sha256'][:12]} | {how} | `{c['path']}` |")
    lines += [
        "",
        "## Summary: accuracy per recording, mean ± std over seeds",
        "",
        "| scenario [target] | n | " + " | ".join(clfs) + " |",
        "|---|---:|" + "---|" * len(clfs),
    ]
    for s in rows_of:
        n = next(by[(s, c)]["n_test"] for c in clfs if (s, c) in by)
        cells = [mean_std(by[(s, c)]) if (s, c) in by else "" for c in clfs]
        lines.append(f"| {s} | {n} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Per seed (accuracy)",
        "",
        "| scenario [target] | classifier | " + " | ".join(f"seed {x}" for x in seeds) + " | min |",
        "|---|---|" + "---:|" * (len(seeds) + 1),
    ]
    for s in rows_of:
        for c in clfs:
            r = by.get((s, c))
            if r is None:
                continue
            vals = r.get("accuracy_per_seed") or [r.get("accuracy")]
            lines.append(
                f"| {s} | {c} | " + " | ".join(_f(v) for v in vals) + f" | {_f(r.get('accuracy_min'))} |"
            )
    for label in [x for x in rows_of if x.startswith("sim_to_real [") or x.startswith("sim_to_real_da [")]:
        s2r = [by[(label, c)] for c in clfs if (label, c) in by]
        groups = list(dict.fromkeys(g["group"] for r in s2r for g in r.get("groups", [])))
        if not groups:
            continue
        lines += [
            "",
            f"## {label} by CWRU group (correct / n, first seed)",
            "",
            "| group | " + " | ".join(r["classifier"] for r in s2r) + " |",
            "|---|" + "---:|" * len(s2r),
        ]
        for gname in groups:
            cells = []
            for r in s2r:
                g = next((g for g in r.get("groups", []) if g["group"] == gname), None)
                cells.append("" if g is None else f"{g['correct']}/{g['n']} = {100 * g['accuracy']:.1f} %")
            lines.append(f"| {gname} | " + " | ".join(cells) + " |")
    lines += ["", "## Scenarios", ""]
    grouped = {}
    for r in res:
        s = r["scenario"]
        key = (
            "noise_snr_<dB>"
            if s.startswith("noise_snr_")
            else ("ablation_<races>_<lubrication>" if s.startswith("ablation_") else s)
        )
        grouped.setdefault(key, _scenario_note(s))
    for key, note in grouped.items():
        lines.append(f"- **{key}**: {note}")
    for label in rows_of:
        rows = [by[(label, c)] for c in clfs if (label, c) in by]
        s = rows[0]["scenario"]
        classes = [c for c in CLASS_ORDER if any(r["per_class"].get(c, {}).get("support") for r in rows)]
        lines += ["", f"## {s} ({rows[0].get('target', '')})", "", _scenario_note(s), ""]
        fkey = label if label in out["splits"] else s  # a target other than the primary: its label
        if fkey in out["splits"]:
            lines.append(
                "Folds (test bearings; the training side has every other bearing of the split "
                "and the normal recording):"
            )
            lines.append("")
            for fd in out["splits"][fkey]:
                tested = ", ".join(b.removeprefix("cwru/") for b in fd["test_bearing_ids"])
                lines.append(
                    f"- {fd['name']}: test {tested} "
                    f"({len(fd['test_recording_ids'])} recordings, {fd['n_test_windows']} windows); train "
                    f"{len(fd['train_bearing_ids'])} bearings, {len(fd['train_recording_ids'])} recordings"
                    + (
                        "; not tested (class not on the training side): "
                        + ", ".join(fd["untested_recording_ids"])
                        if fd.get("untested_recording_ids")
                        else ""
                    )
                )
            lines.append("")
        head = (
            "| classifier | accuracy (mean ± std) | macro-F1 | window acc. | n | "
            + " | ".join(f"{c} P / R / F1" for c in classes)
            + " |"
        )
        lines += [head, "|---|---:|---:|---:|---:|" + "---|" * len(classes)]
        for r in rows:
            pcs = [
                " / ".join(_f(r["per_class"].get(c, {}).get(k), ".2f") for k in ("precision", "recall", "f1"))
                for c in classes
            ]
            lines.append(
                f"| {r['classifier']} | {mean_std(r)} | {mean_std(r, 'macro_f1')} | "
                f"{_f(r['window_accuracy'])} | {r['n_test']} | " + " | ".join(pcs) + " |"
            )
        lines += [
            "",
            "Confusion matrices (first seed): "
            + ", ".join(f"[{r['classifier']}](confusion/{confusion_name(r)})" for r in rows),
            "",
        ]
        # per recording: one row per file, the prediction of every classifier (ok = correct)
        files = list(dict.fromkeys(p["recording_id"] for r in rows for p in r["per_recording"]))
        pred = {(r["classifier"], p["recording_id"]): p for r in rows for p in r["per_recording"]}
        info = {p["recording_id"]: p for r in rows for p in r["per_recording"]}
        has_fold = any("fold" in p for p in info.values())
        lines += [
            "| file | truth | size mm | load hp | "
            + ("fold | " if has_fold else "")
            + " | ".join(r["classifier"] for r in rows)
            + " |",
            "|---|---|---:|---:|" + ("---|" if has_fold else "") + "---|" * len(rows),
        ]
        for f in files:
            p0 = info[f]
            cells = []
            for r in rows:
                p = pred.get((r["classifier"], f))
                if p is None:
                    cells.append("")
                elif p["prediction"] is None:
                    cells.append("FAILED")
                else:
                    cells.append("ok" if p["correct"] else p["prediction"])
            lines.append(
                f"| {p0['file']} | {p0['truth']} | {_f(p0['fault_size_mm'], '.4g')} | "
                f"{_f(p0['load_hp'], 'g')} | "
                + (f"{p0.get('fold', '')} | " if has_fold else "")
                + " | ".join(cells)
                + " |"
            )
    return "\n".join(lines) + "\n"


def _md(text) -> str:
    """A table cell: no '|' and no line break."""
    return str(text).replace("|", "/").replace("\n", " ")


def write_report(out: Mapping, report_dir: Path, *, overwrite: bool = False) -> None:
    """Write ``results.json``, ``report.md``, ``summary.png`` and ``confusion/*.png`` into ``report_dir``."""
    report_dir = Path(report_dir)
    _check_report_dir(report_dir, overwrite)
    cdir = report_dir / "confusion"
    cdir.mkdir(parents=True, exist_ok=True)
    for r in out["results"]:
        plot_confusion(r, cdir / confusion_name(r))
    plot_summary(out, report_dir / "summary.png")
    _atomic_write(report_dir / "results.json", json.dumps(_json_safe(dict(out)), indent=1) + "\n")
    _atomic_write(report_dir / "report.md", report_markdown(out))
