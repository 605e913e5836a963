"""``frbd benchmark``: the quick run on the real CWRU data (schema, scenarios, report files, no
leakage in the real-to-real splits), the split generator and the noise on synthetic data, and bad
configs (one-line errors, exit 2)."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner
from conftest import CWRU_DIR as CWRU
from conftest import cwru_select, cwru_skip_reason, needs_cwru
from sklearn.metrics import f1_score

from classify.evaluation.benchmark import (
    REAL_SPLITS,
    add_white_noise,
    check_no_leakage,
    load_benchmark_config,
    load_real,
    real_splits,
)
from frbd_data.bearings import catalogue
from frbd_data.cli import main
from frbd_data.errors import FrbdError
from frbd_data.recordings.recording import Recording, Windows

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "benchmark_cwru.yaml"
QUICK_RECORDS = yaml.safe_load(CONFIG.read_text())["quick"]["records"]
needs_quick = needs_cwru(*QUICK_RECORDS)  # the quick run's 19 records must be in the CWRU folder
FEATURE_MODELS = ("tree", "logistic", "forest", "svm")
SCENARIOS = {
    "sim_to_real",
    "sim_to_real_uncalibrated",
    "fault_size_split",
    "load_split",
    "recording_split",
    *(f"noise_snr_{s}" for s in (10, 5, 0, -5)),
    *(f"ablation_{v}" for v in ("rigid_dry", "rigid_grease", "flexible_dry", "flexible_grease")),
}


def run(args):
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def assert_one_line_error(args, match: str):
    code, out, err = run(args)
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("frbd: error: "), err
    assert match.lower() in lines[0].lower(), lines[0]
    return lines[0]


# ---- the quick run on CWRU (once for the module) ---------------------------------------------
@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    reason = cwru_skip_reason(*QUICK_RECORDS)
    if reason:
        pytest.skip(reason)
    out = tmp_path_factory.mktemp("bench") / "report"
    code, stdout, stderr = run(["benchmark", CONFIG, "--report", out, "--quick", "--data", CWRU])
    assert code == 0, stderr
    return out, json.loads((out / "results.json").read_text()), stdout


@needs_quick
def test_quick_results_schema(quick):
    out, res, stdout = quick
    rows = res["results"]
    assert {r["scenario"] for r in rows} == SCENARIOS
    clfs = {r["classifier"] for r in rows}
    assert {"rules", "tree", "logistic", "forest", "svm"} <= clfs
    quick_records = QUICK_RECORDS
    for r in rows:
        for key in (
            "scenario",
            "classifier",
            "accuracy",
            "macro_f1",
            "n_test",
            "per_recording",
            "window_accuracy",
        ):
            assert key in r, (key, r["scenario"], r["classifier"])
        assert r["n_test"] == len(r["per_recording"]) > 0
        truth = [p["truth"] for p in r["per_recording"]]
        pred = [p["prediction"] for p in r["per_recording"]]
        assert math.isclose(r["accuracy"], float(np.mean(np.equal(truth, pred))))
        # macro-F1 over the classes of the test recordings (a class never predicted scores 0)
        f1 = f1_score(truth, pred, labels=sorted(set(truth)), average="macro", zero_division=0)
        assert math.isclose(r["macro_f1"], f1, rel_tol=1e-9), (r["scenario"], r["classifier"])
        assert all({"file", "truth", "prediction"} <= set(p) for p in r["per_recording"])
        assert int(np.sum(r["confusion_matrix"])) == r["n_test"]
        if r["scenario"] in REAL_SPLITS:
            # each fault recording is tested exactly once, the normal one never
            files = [p["file"] for p in r["per_recording"]]
            assert len(files) == len(set(files)) == len(quick_records) - 1
            assert "97.mat" not in files
        else:
            assert r["n_test"] == len(quick_records)
    # the rules need no training: the same verdicts in every clean scenario
    rules = {
        r["scenario"]: {p["file"]: p["prediction"] for p in r["per_recording"]}
        for r in rows
        if r["classifier"] == "rules"
    }
    for scen in REAL_SPLITS:
        assert all(rules["sim_to_real"][f] == p for f, p in rules[scen].items())
    assert "accuracy / macro-F1" in stdout and "sim_to_real" in stdout
    # the CWRU reporting groups of evaluation.reporting_groups, e.g. the drive-end 12 kHz fault records
    s2r = next(r for r in rows if r["scenario"] == "sim_to_real" and r["classifier"] == "rules")
    de12 = next(g for g in s2r["groups"] if g["group"].startswith("DE 12 kHz all fault records"))
    assert de12["n"] == len(quick_records) - 1
    assert de12["correct"] == sum(p["correct"] for p in s2r["per_recording"] if p["truth"] != "normal")


# Measured with `frbd benchmark configs/benchmark_cwru.yaml --quick` on the 19 quick records (twice,
# identical results.json): correct recordings per scenario and classifier.
#                   sim_to_real  uncalibrated  snr 10  snr 5  snr 0  snr -5  real splits (of 18)
#   rules              13/19          -          13      13     10      6       12 (each split)
#   tree               13/19        13/19        10       8      7      6
#   logistic           11/19         8/19         9       9      6      1
#   forest             12/19        11/19        12      12     11      3
#   svm                10/19         9/19         9       9      5      1
# The rules learn nothing and their noise is seeded: exact. The sim-trained feature models are
# deterministic too (seeded), but a change of the simulator or of the calibration moves them: at
# least the measured number minus 2 recordings.
RULES_CORRECT = {
    "sim_to_real": 13,
    "noise_snr_10": 13,
    "noise_snr_5": 13,
    "noise_snr_0": 10,
    "noise_snr_-5": 6,
    **dict.fromkeys(REAL_SPLITS, 12),
}
FEATURE_SIM_TO_REAL_CORRECT = {"tree": 13, "logistic": 11, "forest": 12, "svm": 10}
NOISE_ORDER = ("sim_to_real", "noise_snr_10", "noise_snr_5", "noise_snr_0", "noise_snr_-5")


def _correct(r) -> int:
    return sum(p["prediction"] == p["truth"] for p in r["per_recording"])


@needs_quick
def test_quick_results_are_the_measured_ones(quick):
    _, res, _ = quick
    by = {(r["scenario"], r["classifier"]): r for r in res["results"]}
    for scen, n in RULES_CORRECT.items():
        assert _correct(by[scen, "rules"]) == n, scen
    for clf, n in FEATURE_SIM_TO_REAL_CORRECT.items():
        assert _correct(by["sim_to_real", clf]) >= n - 2, clf
    # the calibration helps the feature models as a whole (measured 46 against 41 of 4 x 19)
    calibrated = sum(_correct(by["sim_to_real", c]) for c in FEATURE_MODELS)
    uncalibrated = sum(_correct(by["sim_to_real_uncalibrated", c]) for c in FEATURE_MODELS)
    assert calibrated > uncalibrated, (calibrated, uncalibrated)
    # more noise, fewer right: summed over the rules and the feature models (measured 59, 53, 51,
    # 39, 17), and every one of them below its clean score at -5 dB
    totals = [sum(_correct(by[s, c]) for c in ("rules", *FEATURE_MODELS)) for s in NOISE_ORDER]
    assert totals == sorted(totals, reverse=True) and totals[-1] < totals[0] / 2, totals
    for c in ("rules", *FEATURE_MODELS):
        assert _correct(by["noise_snr_-5", c]) < _correct(by["sim_to_real", c]), c


@needs_quick
def test_quick_rules_are_the_rules_of_frbd_evaluate(quick):
    """The benchmark's rules column is the library's diagnosis of the same (5 s) recordings."""
    from classify.evaluation.evaluate import evaluate_recordings

    _, res, _ = quick
    cfg, _, _ = load_benchmark_config(CONFIG)
    recs = load_real(CWRU, cfg.quick.records, resample_hz=12_000, max_duration_s=5, progress=False)
    lib = {
        r["file"]: r["prediction"]
        for r in evaluate_recordings(recs, window_s=cfg.window_s).to_dict()["per_recording"]
    }
    s2r = next(r for r in res["results"] if r["scenario"] == "sim_to_real" and r["classifier"] == "rules")
    assert {p["file"]: p["prediction"] for p in s2r["per_recording"]} == lib


@needs_quick
def test_quick_report_files(quick):
    out, res, _ = quick
    text = (out / "report.md").read_text()
    assert "## Summary: accuracy / macro-F1 per recording" in text
    for scen in SCENARIOS:
        assert f"## {scen}" in text
    assert "| file | truth |" in text and "97.mat" in text
    for r in res["results"]:
        png = out / "confusion" / f"{r['scenario']}__{r['classifier']}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    assert (out / "models" / "sim_to_real_tree.skops").is_file()
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the uncalibrated comparison trains the feature models only, on a corpus of its own
    unc = {r["classifier"] for r in res["results"] if r["scenario"] == "sim_to_real_uncalibrated"}
    assert unc == {"tree", "logistic", "forest", "svm"}
    corpora = res["corpora"]
    names = {c["name"]: c for c in (corpora.values() if isinstance(corpora, dict) else corpora)}
    assert names["sim_to_real"]["config_sha256"] != names["sim_to_real_uncalibrated"]["config_sha256"]


@needs_quick
def test_quick_splits_do_not_leak(quick):
    """No bearing_id and no recording on both sides of any fold, in the folds the run used (from
    results.json) and in the folds real_splits() gives on the same real windows."""
    out, res, _ = quick
    for scen in REAL_SPLITS:
        folds = res["splits"][scen]
        # leave one fault size out (0.007, 0.014, 0.021 in), the two load halves both ways, k folds
        assert len(folds) == {"fault_size_split": 3, "load_split": 4, "recording_split": 3}[scen], scen
        for f in folds:
            assert not set(f["train_bearing_ids"]) & set(f["test_bearing_ids"]), (scen, f["name"])
            assert not set(f["train_recording_ids"]) & set(f["test_recording_ids"]), (scen, f["name"])
            assert "cwru/normal" in f["train_bearing_ids"]
        # and every tested recording's bearing is absent from the training side of its fold
        fold_of = {f["name"]: f for f in folds}
        for r in (r for r in res["results"] if r["scenario"] == scen):
            for p in r["per_recording"]:
                assert p["bearing_id"] not in fold_of[p["fold"]]["train_bearing_ids"]
    cfg, _, _ = load_benchmark_config(CONFIG)
    from classify.features.windowing import recording_windows

    recs = load_real(CWRU, cfg.quick.records, resample_hz=12_000, max_duration_s=5, progress=False)
    w = recording_windows(recs, 1.0)
    kw = {
        "load_split": {"train_loads_hp": [0, 1], "test_loads_hp": [2, 3]},
        "recording_split": {"n_folds": 3},
    }
    for scen in REAL_SPLITS:
        folds = real_splits(w, scen, **kw.get(scen, {}))
        got = [(sorted(set(w.meta["bearing_id"].iloc[te])), f.name) for f in folds for _, te in [tuple(f)]]
        used = [(f["test_bearing_ids"], f["name"]) for f in res["splits"][scen]]
        assert got == used, scen
        for tr, te in folds:
            b, r = w.meta["bearing_id"].to_numpy(), w.meta["recording_id"].to_numpy()
            assert not set(b[tr]) & set(b[te])
            assert not set(r[tr]) & set(r[te])


@needs_cwru()
def test_default_records_are_the_de_12k_faults_and_normal():
    cfg, _, _ = load_benchmark_config(CONFIG)
    recs = load_real(CWRU, cfg.records, resample_hz=12_000, max_duration_s=0.1, progress=False)
    faults = [r for r in recs if r.fault_type != "normal"]
    de12 = cwru_select(fault_end="DE", fs_hz=12_000.0, element=lambda e: e != "normal")
    assert sorted(r.extra["file_number"] for r in faults) == sorted(de12["number"])  # 60 of the 86
    assert all(r.extra["fault_end"] == "DE" for r in faults)
    normal = cwru_select(element="normal")
    assert [r.extra["file_number"] for r in recs if r.fault_type == "normal"] == list(normal["number"])
    assert {r.fs_hz for r in recs} == {12_000.0}
    # one physical bearing = element, size and position, at its loads (15 bearings x 4 loads)
    per_bearing = pd.Series([r.bearing_id for r in faults]).value_counts()
    expected = de12.groupby(["element", "fault_size_in", "or_position"]).size()
    assert sorted(per_bearing) == sorted(expected)


@needs_cwru(105, 130, 118)
def test_evaluate_accepts_the_benchmark_model_file(quick, tmp_path):
    out, _, _ = quick
    root = tmp_path / "cwru"
    root.mkdir()
    for n in (105, 130, 118):
        shutil.copy(CWRU / f"{n}.mat", root / f"{n}.mat")
    code, stdout, stderr = run(
        ["evaluate", "cwru", root, "--classifier", out / "models" / "sim_to_real_logistic.skops", "--json"]
    )
    assert code == 0, stderr
    d = json.loads(stdout)
    assert d["n_recordings"] == 3 and d["settings"]["classifier"] == "logistic"


@needs_quick
def test_existing_report_is_kept(quick):
    out, _, _ = quick
    before = (out / "results.json").read_bytes()
    assert_one_line_error(["benchmark", CONFIG, "--report", out, "--quick", "--data", CWRU], "--overwrite")
    assert (out / "results.json").read_bytes() == before


# ---- splits and noise on synthetic windows ---------------------------------------------------
def synthetic_windows() -> Windows:
    """3 windows per recording: normal at load 0, and per class 2-3 bearings of different sizes
    at loads 0-3 (CWRU-like ids)."""
    rows = []
    bearings = [("normal", 0.0, "cwru/normal", [0])]
    for ft, tag in (("inner", "IR"), ("rolling_element", "B"), ("outer", "OR")):
        for size in (0.1778, 0.3556, 0.5334):
            bearings.append((ft, size, f"cwru/DE/{tag}{size:g}", [0, 1, 2, 3]))
    k = 0
    for ft, size, bid, loads in bearings:
        for load in loads:
            k += 1
            for w in range(3):
                rows.append(
                    {
                        "fault_type": ft,
                        "fault_size_mm": size,
                        "bearing_id": bid,
                        "load": float(load),
                        "recording_id": f"rec{k}",
                        "window_index": w,
                    }
                )
    meta = pd.DataFrame(rows)
    return Windows(X=np.zeros((len(meta), 32)), meta=meta)


@pytest.mark.parametrize("scenario", REAL_SPLITS)
def test_real_splits_are_leak_free_and_cover_every_fault_window_once(scenario):
    w = synthetic_windows()
    folds = real_splits(w, scenario, n_folds=3)
    m = w.meta
    normal = np.flatnonzero(m["fault_type"] == "normal")
    tested = np.concatenate([te for _, te in folds])
    assert len(tested) == len(set(tested))
    assert not set(tested) & set(normal)
    for tr, te in folds:
        assert set(normal) <= set(tr)
        assert not set(m["bearing_id"].iloc[tr]) & set(m["bearing_id"].iloc[te])
        assert not set(m["recording_id"].iloc[tr]) & set(m["recording_id"].iloc[te])
        assert set(m["fault_type"].iloc[te]) - {"normal"}
    if scenario == "fault_size_split":
        assert len(folds) == 3
        for tr, te in folds:
            (size,) = set(m["fault_size_mm"].iloc[te])
            assert size not in set(m["fault_size_mm"].iloc[tr])
    elif scenario == "load_split":
        assert len(folds) == 4
        for tr, te in folds:
            tr_f = [i for i in tr if i not in set(normal)]
            assert not set(m["load"].iloc[tr_f]) & set(m["load"].iloc[te])
    assert len(set(tested)) == int((m["fault_type"] != "normal").sum())


def test_check_no_leakage_catches_a_shared_bearing_or_recording():
    w = synthetic_windows()
    b = w.meta["bearing_id"].to_numpy()
    one = np.flatnonzero(b == "cwru/DE/IR0.1778")
    with pytest.raises(FrbdError, match="bearing_id"):
        check_no_leakage(w, [(one[:3], one[3:])])
    with pytest.raises(FrbdError, match="both sides"):
        check_no_leakage(w, [(one[:3], one[2:6])])
    check_no_leakage(w, [(one, np.flatnonzero(b == "cwru/DE/B0.1778"))])


def test_white_noise_snr_per_window_and_seeded():
    rng = np.random.default_rng(1)
    fs = 12_000.0
    x = np.concatenate([np.sin(np.arange(12_000) * 0.3), 5 * rng.standard_normal(12_000), np.ones(500)])
    rec = Recording(
        signal=x,
        fs_hz=fs,
        speed_rpm=1797.0,
        bearing=catalogue("6205-2RS"),
        fault_type="normal",
        recording_id="t/1",
        bearing_id="t",
    )
    for snr in (10.0, 0.0, -5.0):
        y = add_white_noise(rec, snr, 1.0, seed=3)
        n = y.signal - x
        for a in (0, 12_000):
            seg, nn = x[a : a + 12_000], n[a : a + 12_000]
            got = 10 * np.log10(np.mean(seg**2) / np.mean(nn**2))
            assert abs(got - snr) < 0.15, (snr, a, got)
        assert np.array_equal(y.signal, add_white_noise(rec, snr, 1.0, seed=3).signal)
        assert not np.array_equal(y.signal, add_white_noise(rec, snr, 1.0, seed=4).signal)
        assert y.extra["added_noise_snr_db"] == snr


# ---- bad configs ----------------------------------------------------------------------------
def write_config(tmp_path, **changes) -> Path:
    data = yaml.safe_load(CONFIG.read_text())
    data["root"] = str(CWRU)
    data["sim_to_real"]["config"] = str(REPO / "configs" / "cwru_like.yaml")
    if data["sim_to_real"].get("calibration"):
        data["sim_to_real"]["calibration"] = str(REPO / "configs" / data["sim_to_real"]["calibration"])
    for k, v in changes.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    p = tmp_path / "bench.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_unknown_key_is_one_line_with_close_match(tmp_path):
    p = write_config(tmp_path, sim_to_rael={"config": "x.yaml"})
    line = assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "unknown key sim_to_rael")
    assert "sim_to_real" in line
    p = write_config(tmp_path, splits={"lod": {}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "did you mean load")
    assert not (tmp_path / "r").exists()


def test_bad_classifier_and_values_are_one_line(tmp_path):
    p = write_config(tmp_path, classifiers={"tre": {}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "did you mean 'tree'")
    p = write_config(tmp_path, classifiers={"tree": {"max_dept": 3}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "max_depth")
    p = write_config(tmp_path, window_s=-1)
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "window_s")
    assert_one_line_error(["benchmark", tmp_path / "none.yaml", "--report", tmp_path / "r"], "does not exist")
    p = write_config(tmp_path)
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r", "--classifiers", "rulez"], "rules")


def test_missing_calibration_fragment_is_one_line(tmp_path):
    data = yaml.safe_load(CONFIG.read_text())
    data["sim_to_real"] = {"config": str(REPO / "configs" / "cwru_like.yaml"), "calibration": "nowhere.yaml"}
    data["root"] = str(CWRU)
    p = tmp_path / "bench.yaml"
    p.write_text(yaml.safe_dump(data))
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "calibration fragment")


def test_corpus_spec_applies_the_overrides(tmp_path):
    from classify.evaluation.benchmark import _corpus_spec

    spec = _corpus_spec(REPO / "configs" / "cwru_like.yaml", None, {"model.races": "rigid"}, "bench.yaml")
    assert spec.config["model"]["races"] == "rigid"
