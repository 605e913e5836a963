"""The classifier registry, the WindowModel interface, model files, ``frbd train`` and
``frbd evaluate --classifier MODEL``.

One tiny simulated sweep (6205-2RS normal / inner / outer / ball, 1 s at 12 kHz, 3 replicates)
is built once for the module; the real CWRU part uses a symlinked subset and skips without it.
No accuracy target on real data is asserted here (that is the benchmark's job); on the sweep's
own windows every model is right (measured: 48/48 windows, 24/24 signals).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from conftest import CWRU_DIR as CWRU
from conftest import needs_cwru

from classify.evaluation.evaluate import evaluate_recordings
from classify.features.windowing import dataset_recordings, dataset_windows, recording_windows
from classify.models.classifiers import (
    CLASSIFIER_NAMES,
    FEATURE_MODELS,
    WindowModel,
    load_model,
    make_model,
    physics_features,
    save_model,
)
from frbd_data.cli import main
from frbd_data.errors import FrbdError, UnknownNameError

TINY = {
    "name": "tiny",
    "bearing": "6205-2RS",
    "duration_s": 1.0,
    "fs_hz": 12000,
    "replicates": 3,
    "defect": {"depth_mm": 0.28, "length_mm": 0.5, "edge_radius_mm": 0.08},
    "sensor": {"angle_deg": 180},
    "sweep": [
        {"name": "grid", "axes": {"location": ["none", "inner", "outer", "ball"], "speed_rpm": [1750, 1797]}}
    ],
}


def run(*args, ok: bool = True):
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    if ok:
        assert res.exit_code == 0, res.output
    return res


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    from frbd_data.datasets.sweep import run_sweep

    root = tmp_path_factory.mktemp("tiny")
    cfg = root / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY, sort_keys=False), encoding="utf-8")
    report = run_sweep(cfg, root / "tiny", workers=1, progress=False)
    assert report.n_signals == 24
    return root / "tiny"


@pytest.fixture(scope="module")
def windows(tiny):
    return dataset_windows(tiny, 0.5)


@pytest.fixture(scope="module")
def fitted(windows):
    return {name: make_model(name).fit(windows) for name in ("rules", *FEATURE_MODELS)}


def test_names_and_unknown_names():
    assert CLASSIFIER_NAMES == (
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
    with pytest.raises(UnknownNameError, match="Did you mean 'tree'"):
        make_model("trees")
    with pytest.raises(UnknownNameError, match="max_depth"):
        make_model("tree", max_dept=3)


def test_windows_of_a_dataset_keep_labels_and_operating_points(tiny, windows):
    assert len(windows) == 48 and windows.window == 6000
    assert set(windows.y) == {"normal", "inner", "outer", "rolling_element"}
    assert set(windows.meta["speed_rpm"]) == {1750.0, 1797.0}
    assert windows.meta["unit"].eq("m/s^2").all()
    assert "6205-2RS" in windows.meta.attrs["bearings"]
    # the same path from recordings gives the same windows
    again = recording_windows(dataset_recordings(tiny), 0.5)
    np.testing.assert_array_equal(again.X, windows.X)


def test_features_follow_each_windows_operating_point(windows):
    from classify.models.transformers import FeatureExtractor

    F, names = physics_features(windows)
    assert F.shape == (48, 46) and len(names) == 46 and np.isfinite(F).all()
    i = int(np.flatnonzero(windows.meta["speed_rpm"].to_numpy() == 1750.0)[0])
    one = FeatureExtractor(12000.0, 1750.0, "6205-2RS").fit_transform(windows.X[i : i + 1])
    np.testing.assert_allclose(F[i], one[0])


@pytest.mark.parametrize("name", ["rules", *FEATURE_MODELS])
def test_every_classical_model_fits_predicts_explains(name, fitted, windows):
    m = fitted[name]
    assert isinstance(m, WindowModel) and m.name == name
    pred = m.predict(windows)
    assert pred.shape == (48,) and list(m.classes_) == ["inner", "normal", "outer", "rolling_element"]
    np.testing.assert_array_equal(pred, windows.y)  # the sweep's own windows (measured: 48/48)
    p = m.predict_proba(windows)
    assert p.shape == (48, len(m.classes_))
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_array_equal(np.asarray(m.classes_)[p.argmax(axis=1)], pred)  # proba agrees
    text = m.explain()
    assert isinstance(text, str) and text
    if name == "tree":
        assert "|---" in text and any(f in text for f in m.feature_names_)
    if name == "logistic":
        assert all(c in text for c in m.classes_) and "intercept" in text
    if name in FEATURE_MODELS:
        assert m.training_["n_windows"] == 48 and m.training_["class_counts"]["inner"] == 12


@pytest.mark.parametrize("name", ["rules", *FEATURE_MODELS])
def test_save_load_gives_identical_predictions(name, fitted, windows, tmp_path):
    m = fitted[name]
    path = save_model(m, tmp_path / f"{name}.skops")
    back = load_model(path)
    assert type(back) is type(m) and back.name == name
    np.testing.assert_array_equal(back.predict(windows), m.predict(windows))
    np.testing.assert_array_equal(back.predict_proba(windows), m.predict_proba(windows))
    assert back.explain() == m.explain()


def test_training_is_deterministic(windows):
    for name in ("forest", "svm"):
        a, b = make_model(name).fit(windows), make_model(name).fit(windows)
        np.testing.assert_array_equal(a.predict_proba(windows), b.predict_proba(windows))


def test_model_file_errors(fitted, tmp_path):
    path = save_model(fitted["tree"], tmp_path / "m.skops")
    with pytest.raises(FrbdError, match="exists; not overwritten"):
        save_model(fitted["tree"], path)
    save_model(fitted["logistic"], path, overwrite=True)
    assert load_model(path).name == "logistic"
    with pytest.raises(FrbdError, match="saved as a .skops file"):
        save_model(fitted["tree"], tmp_path / "m.joblib")
    with pytest.raises(FrbdError, match="does not exist"):
        load_model(tmp_path / "missing.skops")
    junk = tmp_path / "junk.skops"
    junk.write_bytes(b"PK\x03\x04 not a zip at all")
    with pytest.raises(FrbdError, match="not a readable frbd model file"):
        load_model(junk)
    import skops.io as sio

    foreign = tmp_path / "foreign.skops"
    sio.dump({"some": "dict"}, foreign)
    with pytest.raises(FrbdError, match="not a readable frbd model file"):
        load_model(foreign)
    with pytest.raises(FrbdError, match="not trained"):
        make_model("tree").predict_proba(_one_window(fitted))
    with pytest.raises(FrbdError, match="folder"):
        save_model(fitted["tree"], tmp_path / "no" / "m.skops")


class _Payload:
    """Unpickling this calls ``pathlib.Path.touch`` on the marker: the code a crafted pickle runs."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def test_crafted_pickle_does_not_run_its_payload(fitted, tmp_path):
    import pickle

    marker = tmp_path / "payload_ran"
    evil = tmp_path / "evil.joblib"
    evil.write_bytes(pickle.dumps({"frbd_model_format": 1, "x": _Payload(marker)}))
    pickle.loads(evil.read_bytes())  # the payload works: unpickling runs it
    assert marker.exists()
    marker.unlink()
    for suffix in (".joblib", ".skops"):  # refused by its content, whatever its name
        path = evil.rename(evil.with_suffix(suffix))
        with pytest.raises(FrbdError, match="--trust-pickle") as exc:
            load_model(path)
        assert "\n" not in str(exc.value)
        assert not marker.exists()
        evil = path
    # a skops file holding a type frbd does not use is refused before anything is built
    import skops.io as sio

    odd = tmp_path / "odd.skops"
    sio.dump({"frbd_json": "{}", "estimator": _Payload(marker)}, odd)
    with pytest.raises(FrbdError, match="refused"):
        load_model(odd)
    assert not marker.exists()
    # trusted on purpose, an old format-1 pickle model still loads
    import joblib

    old = tmp_path / "old.joblib"
    m = fitted["tree"]
    joblib.dump(
        {
            "frbd_model_format": 1,
            "class": "classify.models.classifiers:TreeModel",
            "name": "tree",
            "state": m.get_state(),
            "versions": {},
            "training": {},
        },
        old,
    )
    with pytest.raises(FrbdError, match="refused"):
        load_model(old)
    back = load_model(old, trust_pickle=True)
    assert back.explain() == m.explain()


def _one_window(fitted):
    from frbd_data.bearings import catalogue
    from frbd_data.recordings.recording import Recording

    x = np.random.default_rng(0).standard_normal(6000)
    rec = Recording(x, 12000.0, 1797.0, catalogue("6205-2RS"), "normal", recording_id="t", unit="m/s^2")
    return recording_windows(rec, 0.5)


def test_evaluate_recordings_with_a_model(fitted, tiny):
    recs = dataset_recordings(tiny)
    ev = evaluate_recordings(recs, classifier=fitted["tree"], window_s=0.5)
    d = ev.to_dict()
    assert d["n_recordings"] == 24 and d["settings"]["classifier"] == "tree"
    r0 = d["per_recording"][0]
    assert {"file", "truth", "prediction"} <= set(r0) and r0["n_windows"] == 2
    with pytest.raises(FrbdError, match="must be trained first"):
        evaluate_recordings(recs, classifier="forest")
    with pytest.raises(UnknownNameError):
        evaluate_recordings(recs, classifier="forrest")


@pytest.mark.parametrize("name", ["tree", "forest", "svm", "hybrid", "logistic", "mlp"])
def test_batched_diagnosis_is_one_at_a_time_bit_for_bit(name, fitted, tiny):
    """evaluate_recordings diagnoses a batch of recordings with one model call (rowwise_exact
    models) or one call per recording's slice of one table of windows (the others): the same
    probabilities, bit for bit, as each recording alone; a recording shorter than a window in the
    batch is listed in its input position and the others are diagnosed."""
    from dataclasses import replace as dc_replace

    model = fitted[name]
    recs = dataset_recordings(tiny)
    short = dc_replace(recs[3], signal=recs[3].signal[:100], recording_id="too-short")
    batch = [*recs[:5], short, *recs[5:]]

    def rows(ev):
        return [
            (d.recording.recording_id, d.diagnosis.probabilities, d.diagnosis.window_labels)
            for d in ev.results
        ]

    alone = [rows(evaluate_recordings([r], classifier=model, window_s=0.5))[0] for r in recs]
    batched = evaluate_recordings(batch, classifier=model, window_s=0.5)
    assert rows(batched) == alone
    assert [(f.position, f.recording_id) for f in batched.failures] == [(5, "too-short")]
    assert type(model).rowwise_exact is (name in ("tree", "forest", "svm", "hybrid"))
    w = recording_windows(recs[:4], 0.5)  # one call on the windows of four recordings
    if model.rowwise_exact:
        single = np.vstack([model.predict_proba(recording_windows(r, 0.5)) for r in recs[:4]])
        assert np.array_equal(model.predict_proba(w), single)


def test_cli_train_evaluate_sim_and_errors(tiny, tmp_path):
    out = tmp_path / "tree.skops"
    res = run("train", "tree", tiny, "--out", out, "--window-s", 0.5, "--param", "max_depth=3", "--json")
    d = json.loads(res.output)
    assert d["n_windows"] == 48 and d["params"]["max_depth"] == 3 and d["class_counts"]["outer"] == 12
    assert out.is_file() and "|---" in d["explain"]
    res = run("train", "tree", tiny, "--out", out, ok=False)
    assert res.exit_code == 2 and "exists; not overwritten" in res.output
    res = run("train", "tre", tiny, "--out", tmp_path / "x.skops", ok=False)
    assert res.exit_code == 2 and "Did you mean 'tree'" in res.output
    res = run("train", "tree", tiny, "--out", tmp_path / "x.skops", "--param", "depth=3", ok=False)
    assert res.exit_code == 2 and "unknown tree parameter 'depth'" in res.output
    text = run("train", "logistic", tiny, "--out", tmp_path / "lr.skops", "--window-s", 0.5).output
    assert "training accuracy" in text and "intercept" in text
    ev = json.loads(run("evaluate", "sim", tiny, "--classifier", out, "--json").output)
    assert ev["n_recordings"] == 24 and ev["accuracy"] == 1.0  # its own training signals: 24/24
    assert all(r["prediction"] == r["truth"] for r in ev["per_recording"])
    # the window defaults to the model's training window (0.5 s: 2 windows per 1 s signal)
    assert ev["settings"]["window_s"] == 0.5 and ev["per_recording"][0]["n_windows"] == 2
    res = run("evaluate", "sim", tiny, "--classifier", "svm", ok=False)
    assert res.exit_code == 2 and "frbd train svm" in res.output
    res = run("evaluate", "sim", tiny, "--classifier", tmp_path / "nope.skops", ok=False)
    assert res.exit_code == 2 and "does not exist" in res.output
    junk = tmp_path / "junk.skops"
    junk.write_text("hello")
    res = run("evaluate", "sim", tiny, "--classifier", junk, ok=False)
    assert res.exit_code == 2 and "not a .skops or .safetensors model file" in res.output


@needs_cwru(97, 105, 118, 130)
def test_cli_evaluate_real_cwru_with_a_trained_model(tiny, tmp_path):
    root = tmp_path / "cwru"
    root.mkdir()
    for n in (97, 105, 118, 130):  # normal (48 kHz, resampled), IR007, B007, OR007@6
        (root / f"{n}.mat").symlink_to(CWRU / f"{n}.mat")
    model = tmp_path / "forest.skops"
    run("train", "forest", tiny, "--out", model, "--param", "n_estimators=20")
    d = json.loads(run("evaluate", "cwru", root, "--classifier", model, "--json").output)
    assert d["n_recordings"] == 4 and d["settings"]["classifier"] == "forest"
    assert [r["file"] for r in d["per_recording"]] == ["97.mat", "105.mat", "118.mat", "130.mat"]
    assert {r["truth"] for r in d["per_recording"]} == {"normal", "inner", "rolling_element", "outer"}
    assert d["settings"]["resample_hz"] == 12000.0
    # the command's verdicts are the library's with the same model file (no target: sim-to-real is
    # the benchmark's job)
    from classify.models.classifiers import load_model
    from frbd_data.recordings.loaders import load_cwru_dir

    lib = evaluate_recordings(load_cwru_dir(root), classifier=load_model(model)).to_dict()
    assert [(r["file"], r["prediction"]) for r in d["per_recording"]] == [
        (r["file"], r["prediction"]) for r in lib["per_recording"]
    ]
    assert (
        d["accuracy"]
        == lib["accuracy"]
        == np.mean([r["prediction"] == r["truth"] for r in d["per_recording"]])
    )


def test_cli_evaluate_generic_parquet_folder(tiny, tmp_path):
    root = tmp_path / "files"
    root.mkdir()
    for defect in ("none", "inner"):
        args = [
            "--bearing",
            "6205-2RS",
            "--rpm",
            1797,
            "--defect",
            defect,
            "--duration-s",
            1,
            "--fs-hz",
            12000,
        ]
        run("simulate", *args, "--out", root / f"{defect}.parquet")
    model = tmp_path / "logistic.skops"
    run("train", "logistic", tiny, "--out", model)
    d = json.loads(run("evaluate", "generic", root, "--classifier", model, "--json").output)
    assert [r["file"] for r in d["per_recording"]] == ["inner.parquet", "none.parquet"]
    assert [r["truth"] for r in d["per_recording"]] == ["inner", "normal"]
    assert [r["prediction"] for r in d["per_recording"]] == ["inner", "normal"] and d["accuracy"] == 1.0
    res = run("evaluate", "generic", tmp_path / "empty_missing", "--classifier", model, ok=False)
    assert res.exit_code == 2 and "does not exist" in res.output


@pytest.mark.parametrize("name", FEATURE_MODELS)
def test_feature_standardisation_on_the_target(name, fitted, windows, tmp_path):
    """adapted(): target features are standardised with the target's own mean and std and moved to
    the training set's, so a target whose features are shifted and scaled is seen as the source."""
    from classify.models.classifiers import physics_features
    from frbd_data.recordings.recording import Windows

    m = fitted[name]
    F, _ = physics_features(windows, **m._feature_params())
    a = m.adapted(Windows(X=windows.X, meta=windows.meta.drop(columns=["fault_type"])))
    assert a.needs_target_windows and not m.needs_target_windows
    mu_s, sd_s = (np.asarray(v) for v in m.source_stats_)
    np.testing.assert_allclose(mu_s, F.mean(axis=0))
    np.testing.assert_allclose(sd_s, np.maximum(F.std(axis=0), 1e-9))
    # adapted to its own training windows, the mapping is the identity
    np.testing.assert_allclose(a.features(windows), F, rtol=1e-9, atol=1e-9)
    # the feature mapping on a shifted, scaled copy of the training features is the inverse map
    Ft = (F - mu_s) / sd_s * 2.0 + 5.0
    a.target_stats_ = (Ft.mean(axis=0).tolist(), Ft.std(axis=0).tolist())
    moved = (Ft - np.asarray(a.target_stats_[0])) / np.asarray(a.target_stats_[1]) * sd_s + mu_s
    np.testing.assert_allclose(moved, F, rtol=1e-9, atol=1e-9)
    assert "unlabelled windows" in a.explain()
    back = load_model(save_model(a, tmp_path / f"{name}.skops"))
    assert back.needs_target_windows
    np.testing.assert_allclose(np.asarray(back.target_stats_), np.asarray(a.target_stats_))


# ---- the hybrid: forest + the rules' verdict ---------------------------------------------------
def test_hybrid_reads_the_rules_window_decision_from_the_features(windows, fitted):
    """rules_window_verdicts on the physics features is the rules' own window decision."""
    from classify.models.classifiers import rules_window_verdicts

    F, names = physics_features(windows)
    v = rules_window_verdicts(F, names)
    as_label = np.where(v == "impulsive", "rolling_element", v)
    np.testing.assert_array_equal(as_label, fitted["rules"].predict(windows))
    with pytest.raises(FrbdError, match="envelope features"):
        rules_window_verdicts(F[:, :9], names[:9])


def test_hybrid_prior_is_the_forest_times_the_rules_likelihood(windows, fitted):
    """The forest of the hybrid is the forest (same seed, same features); its probabilities are the
    forest's times the likelihood of its recording's rules verdict, renormalised: ``prior`` (the
    default) 0.01 for the classes other than a confirmed family's, 1 otherwise; ``learned_prior``
    the training counts (+1)."""
    from classify.models.classifiers import (
        CONFIRMED_FALSE_ALARM,
        RULE_VERDICTS,
        _recording_groups,
        rules_recording_verdict,
    )

    h, f = fitted["hybrid"], fitted["forest"]
    counts = np.asarray(h.verdict_counts_, dtype=float)
    assert counts.sum() == len(windows)
    groups = _recording_groups(windows.meta)
    assert len(groups) == 24 and all(len(idx) == 2 for _, idx in groups)  # 24 signals of 2 windows
    p = f.predict_proba(windows)
    verdicts = np.empty(len(windows), dtype=object)
    for (fs, rpm, model, _), idx in groups:
        verdicts[idx] = rules_recording_verdict(windows.X[idx], fs, rpm, model)
    assert {"inner", "outer", "normal"} <= set(verdicts)

    def fused(table):
        want = p * np.asarray(table)[:, [RULE_VERDICTS.index(v) for v in verdicts]].T
        return want / want.sum(axis=1, keepdims=True)

    conf = np.asarray(h.confirmed_likelihood())
    assert conf[list(h.classes_).index("inner"), RULE_VERDICTS.index("outer")] == CONFIRMED_FALSE_ALARM
    assert conf[:, RULE_VERDICTS.index("normal")].tolist() == [1.0] * 4
    np.testing.assert_allclose(h.predict_proba(windows), fused(conf), rtol=1e-12)
    assert "0.01" in h.explain() and "trees" in h.explain()
    learned = make_model("hybrid", combine="learned_prior").fit(windows)
    lik = np.asarray(learned.likelihood_)
    np.testing.assert_allclose(lik, (counts + 1) / (counts.sum(1, keepdims=True) + len(RULE_VERDICTS)))
    np.testing.assert_allclose(learned.predict_proba(windows), fused(lik), rtol=1e-12)
    assert "P(rules verdict | class)" in learned.explain()
    # one window at a time: its own verdict from its features
    w1 = make_model("hybrid", evidence="window").fit(windows)
    assert w1.predict_proba(windows).shape == p.shape


def test_hybrid_features_and_bad_settings(windows, tmp_path):
    m = make_model("hybrid", combine="features", n_estimators=20).fit(windows)
    assert len(m.feature_names_) == 46 + 5 and m.feature_names_[-1] == "rules_impulsive"
    assert "one-hot" in m.explain()
    assert load_model(save_model(m, tmp_path / "h.skops")).feature_names_ == m.feature_names_
    with pytest.raises(FrbdError, match="combine must be"):
        make_model("hybrid", combine="vote")
    with pytest.raises(FrbdError, match="evidence must be"):
        make_model("hybrid", evidence="file")


# ---- soft voting ---------------------------------------------------------------------------------
def test_soft_vote_is_the_mean_of_its_members_probabilities(fitted, windows):
    from classify.models.classifiers import SoftVote

    forest, tree, svm = fitted["forest"], fitted["tree"], fitted["svm"]
    vote = SoftVote([forest, tree, svm])
    p = vote.predict_proba(windows)
    want = (forest.predict_proba(windows) + tree.predict_proba(windows) + svm.predict_proba(windows)) / 3
    assert list(vote.classes_) == list(forest.classes_)  # all three know the four classes
    np.testing.assert_allclose(p, want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert list(vote.predict(windows)) == list(np.asarray(vote.classes_)[np.argmax(want, axis=1)])
    assert "soft vote of 3 models" in vote.explain() and "[3]" in vote.explain()
    # a member that knows fewer classes counts 0 for the others
    few = make_model("tree").fit(windows, np.where(windows.y == "rolling_element", "inner", windows.y))
    half = SoftVote([few, tree]).predict_proba(windows)
    col = list(tree.classes_)
    np.testing.assert_allclose(
        half[:, col.index("rolling_element")],
        tree.predict_proba(windows)[:, col.index("rolling_element")] / 2,
    )


def test_soft_vote_errors(fitted, windows):
    from classify.models.classifiers import SoftVote

    with pytest.raises(FrbdError, match="at least 2"):
        SoftVote([fitted["forest"]])
    with pytest.raises(FrbdError, match="trained models, got str"):
        SoftVote([fitted["forest"], "rules"])
    with pytest.raises(FrbdError, match="trained models, got TreeModel"):
        SoftVote([fitted["forest"], make_model("tree")])
    adapted = fitted["forest"].adapted(windows)
    with pytest.raises(FrbdError, match="adapted to target windows cannot vote"):
        SoftVote([fitted["tree"], adapted])
    vote = SoftVote([fitted["forest"], fitted["tree"]])
    with pytest.raises(FrbdError, match="not trained"):
        vote.fit(windows)
    with pytest.raises(FrbdError, match="not saved"):
        save_model(vote, Path("never.skops"))
