"""``frbd benchmark``: the quick run on the real CWRU data (schema, scenarios, report files, no
leakage in the real-to-real splits), the split generator and the noise on synthetic data, and bad
configs (one-line errors, exit 2)."""

from __future__ import annotations

import importlib.util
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
QUICK = yaml.safe_load(CONFIG.read_text())["quick"]
QUICK_RECORDS = QUICK["records"]
QUICK_FE_RECORDS = QUICK["target_records"]["cwru_fe"]
QUICK_SEEDS = QUICK["seeds"]
# the quick run's records (drive end and fan end) must be in the CWRU folder
needs_quick = needs_cwru(*sorted(set(QUICK_RECORDS) | set(QUICK_FE_RECORDS)))
FEATURE_MODELS = ("tree", "logistic", "forest", "svm")
TARGETS = ("cwru_de", "cwru_fe")
SCENARIOS = {  # (scenario, target) of the quick run
    *((s, t) for s in ("sim_to_real", "sim_to_real_da") for t in TARGETS),
    ("sim_to_real_uncalibrated", "cwru_de"),
    *((s, "cwru_de") for s in ("fault_size_split", "load_split", "recording_split")),
    *((f"noise_snr_{s:g}", "cwru_de") for s in QUICK["snr_db"]),
    *((f"ablation_{v}", "cwru_de") for v in QUICK["ablation_variants"]),
}
if importlib.util.find_spec("torch") is not None:  # the CNNs' deep CORAL scenario
    SCENARIOS |= {("sim_to_real_da_coral", t) for t in TARGETS}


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
    reason = cwru_skip_reason(*sorted(set(QUICK_RECORDS) | set(QUICK_FE_RECORDS)))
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
    assert {(r["scenario"], r["target"]) for r in rows} == SCENARIOS
    assert res["seeds"] == QUICK_SEEDS
    clfs = {r["classifier"] for r in rows}
    assert {"rules", "tree", "logistic", "forest", "svm"} <= clfs
    n_records = {"cwru_de": len(QUICK_RECORDS), "cwru_fe": len(QUICK_FE_RECORDS)}
    for r in rows:
        for key in (
            "scenario",
            "target",
            "classifier",
            "seeds",
            "accuracy",
            "accuracy_mean",
            "accuracy_std",
            "accuracy_per_seed",
            "macro_f1",
            "n_test",
            "per_recording",
            "window_accuracy",
        ):
            assert key in r, (key, r["scenario"], r["classifier"])
        assert r["seeds"] == QUICK_SEEDS and len(r["accuracy_per_seed"]) == len(QUICK_SEEDS)
        # accuracy is the mean over the seeds, std the sample standard deviation
        assert math.isclose(r["accuracy"], float(np.mean(r["accuracy_per_seed"])))
        assert r["accuracy"] == r["accuracy_mean"]
        assert math.isclose(r["accuracy_std"], float(np.std(r["accuracy_per_seed"], ddof=1)), abs_tol=1e-12)
        assert r["accuracy_min"] == min(r["accuracy_per_seed"])
        assert r["n_test"] == len(r["per_recording"]) > 0
        # the per-recording table is the first seed's: its accuracy and macro-F1
        truth = [p["truth"] for p in r["per_recording"]]
        pred = [p["prediction"] for p in r["per_recording"]]
        assert r["detail_seed"] == QUICK_SEEDS[0]
        assert math.isclose(r["accuracy_per_seed"][0], float(np.mean(np.equal(truth, pred))))
        assert r["n_correct_per_seed"][0] == int(np.sum(np.equal(truth, pred)))
        # macro-F1 over the classes of the test recordings (a class never predicted scores 0)
        f1 = f1_score(truth, pred, labels=sorted(set(truth)), average="macro", zero_division=0)
        assert math.isclose(r["macro_f1_per_seed"][0], f1, rel_tol=1e-9), (r["scenario"], r["classifier"])
        assert all({"file", "truth", "prediction"} <= set(p) for p in r["per_recording"])
        assert int(np.sum(r["confusion_matrix"])) == r["n_test"]
        if r["scenario"] in REAL_SPLITS:
            # each fault recording is tested exactly once, the normal one never
            files = [p["file"] for p in r["per_recording"]]
            assert len(files) == len(set(files)) == len(QUICK_RECORDS) - 1
            assert "97.mat" not in files
        else:
            assert r["n_test"] == n_records[r["target"]]
        if r["classifier"] == "rules":  # nothing trained: the same for every seed
            assert len(set(r["accuracy_per_seed"])) == 1 and r["accuracy_std"] == 0
    # the rules need no training: the same verdicts in every clean scenario
    rules = {
        r["scenario"]: {p["file"]: p["prediction"] for p in r["per_recording"]}
        for r in rows
        if r["classifier"] == "rules" and r["target"] == "cwru_de"
    }
    for scen in REAL_SPLITS:
        assert all(rules["sim_to_real"][f] == p for f, p in rules[scen].items())
    assert "mean ± std" in stdout and "sim_to_real [cwru_fe]" in stdout
    # the CWRU reporting groups of evaluation.reporting_groups, e.g. the drive-end 12 kHz fault records
    s2r = next(
        r
        for r in rows
        if r["scenario"] == "sim_to_real" and r["classifier"] == "rules" and r["target"] == "cwru_de"
    )
    de12 = next(g for g in s2r["groups"] if g["group"].startswith("DE 12 kHz all fault records"))
    assert de12["n"] == len(QUICK_RECORDS) - 1
    assert de12["correct"] == sum(p["correct"] for p in s2r["per_recording"] if p["truth"] != "normal")


@needs_quick
def test_quick_targets_normal_half_and_da(quick):
    """Both targets (drive end 6205, fan end 6203 on the FE channel); the normal record tested on
    the second half of 97.mat only; sim_to_real_da says the target windows were seen unlabelled."""
    _, res, _ = quick
    assert res["targets"]["cwru_de"]["primary"] and not res["targets"]["cwru_fe"]["primary"]
    recs = {(r["target"], r["file"]): r for r in res["records"]}
    assert {f for t, f in recs if t == "cwru_fe"} == {f"{n}.mat" for n in QUICK_FE_RECORDS}
    assert recs["cwru_fe", "97.mat"]["recording_id"] == "cwru/97/FE"
    assert recs["cwru_de", "97.mat"]["recording_id"] == "cwru/97/DE"
    assert all(
        r["bearing_id"].startswith("cwru/FE/")
        for (t, f), r in recs.items()
        if t == "cwru_fe" and f != "97.mat"
    )
    # 97.mat has 243,938 samples at 48 kHz (5.08 s): its second half gives two 1 s windows
    assert res["normal_part"] == [0.5, 1.0]
    assert recs["cwru_de", "97.mat"]["n_windows"] == recs["cwru_fe", "97.mat"]["n_windows"] == 2
    # every sim-to-real scenario (ablation and uncalibrated corpus included) tests that half only;
    # the real-to-real splits never test the normal record
    tested_normal = {
        r["scenario"]: p["n_windows"]
        for r in res["results"]
        for p in r["per_recording"]
        if p["file"] == "97.mat"
    }
    assert any(s.startswith("ablation_") for s in tested_normal)
    assert not any(s.endswith("_split") for s in tested_normal)
    assert set(tested_normal.values()) == {2}, tested_normal
    assert any("second half" in n for n in res["notes"])
    assert any("unlabelled" in n for n in res["notes"])
    da = [r for r in res["results"] if r["scenario"] == "sim_to_real_da"]
    assert {r["classifier"] for r in da} >= set(FEATURE_MODELS)
    coral = [r for r in res["results"] if r["scenario"] == "sim_to_real_da_coral"]
    assert {r["classifier"] for r in coral} <= {"cnn_raw", "cnn_envelope"}
    if coral:
        assert any("deep CORAL" in n and "without its label" in n for n in res["notes"])
    for r in da + coral:
        n_windows = sum(x["n_windows"] for x in res["records"] if x["target"] == r["target"])
        assert r["n_target_windows_unlabelled"] == n_windows
    # the corpora: one per target and seed, each seeded differently
    names = set(res["corpora"])
    assert {f"sim_to_real_{t}_s{s}" for t in TARGETS for s in QUICK_SEEDS} <= names
    shas = {res["corpora"][f"sim_to_real_cwru_de_s{s}"]["config_sha256"] for s in QUICK_SEEDS}
    assert len(shas) == len(QUICK_SEEDS)
    assert any(n.startswith("ablation (mean ± std over seeds") for n in res["notes"])


# Measured with `frbd benchmark configs/benchmark_cwru.yaml --quick` (19 drive-end and 8 fan-end
# records, seeds 0 and 1): correct recordings per scenario and classifier, per seed.
#                   sim_to_real  uncalibrated  snr 10   snr -5   real splits (of 18)   fan end (of 8)
#   rules             13, 13          -        13, 13    6, 6      12 (each split)         6, 6
#   tree              13, 11       13, 11      13, 11    4, 6
#   logistic          12, 12       11, 10      12, 10    4, 4
#   forest            11, 13       11, 11      11, 13    5, 7
#   svm               11, 10        9, 11      11,  9    5, 1
# The rules learn nothing and their noise is seeded: exact. The sim-trained feature models are
# deterministic too (seeded), but a change of the simulator or of the calibration moves them: at
# least the measured number minus 2 recordings over the two seeds.
RULES_CORRECT = {
    ("sim_to_real", "cwru_de"): 13,
    ("noise_snr_10", "cwru_de"): 13,
    ("noise_snr_-5", "cwru_de"): 6,
    ("sim_to_real", "cwru_fe"): 6,
    **{(s, "cwru_de"): 12 for s in REAL_SPLITS},
}
FEATURE_SIM_TO_REAL_CORRECT = {"tree": 25, "logistic": 21, "forest": 26, "svm": 22}  # both seeds
NOISE_ORDER = ("sim_to_real", "noise_snr_10", "noise_snr_-5")


def _correct(r) -> int:
    """Correct recordings summed over the seeds."""
    return int(sum(r["n_correct_per_seed"]))


@needs_quick
def test_quick_results_are_the_measured_ones(quick):
    _, res, _ = quick
    by = {(r["scenario"], r["target"], r["classifier"]): r for r in res["results"]}
    for (scen, target), n in RULES_CORRECT.items():
        assert by[scen, target, "rules"]["n_correct_per_seed"] == [n] * len(QUICK_SEEDS), (scen, target)
    for clf, n in FEATURE_SIM_TO_REAL_CORRECT.items():
        assert _correct(by["sim_to_real", "cwru_de", clf]) >= n - 2, clf
    # the calibration helps the feature models as a whole (measured 94 against 87 of 4 x 2 x 19)
    calibrated = sum(_correct(by["sim_to_real", "cwru_de", c]) for c in FEATURE_MODELS)
    uncalibrated = sum(_correct(by["sim_to_real_uncalibrated", "cwru_de", c]) for c in FEATURE_MODELS)
    assert calibrated > uncalibrated, (calibrated, uncalibrated)
    # more noise, fewer right: summed over the rules and the feature models (measured 120, 118, 42),
    # and every one of them below its clean score at -5 dB
    totals = [sum(_correct(by[s, "cwru_de", c]) for c in ("rules", *FEATURE_MODELS)) for s in NOISE_ORDER]
    assert totals == sorted(totals, reverse=True) and totals[-1] < totals[0] / 2, totals
    for c in ("rules", *FEATURE_MODELS):
        assert _correct(by["noise_snr_-5", "cwru_de", c]) < _correct(by["sim_to_real", "cwru_de", c]), c


@needs_quick
def test_quick_rules_are_the_rules_of_frbd_evaluate(quick):
    """The benchmark's rules column is the library's diagnosis of the same (5 s) recordings."""
    from classify.evaluation.evaluate import evaluate_recordings

    _, res, _ = quick
    cfg, _, _ = load_benchmark_config(CONFIG)
    recs = load_real(
        CWRU,
        cfg.quick.records,
        resample_hz=12_000,
        max_duration_s=cfg.quick.max_duration_s,
        progress=False,
        normal_part=tuple(cfg.normal_part),
    )
    lib = {
        r["file"]: r["prediction"]
        for r in evaluate_recordings(recs, window_s=cfg.window_s).to_dict()["per_recording"]
    }
    s2r = next(
        r
        for r in res["results"]
        if r["scenario"] == "sim_to_real" and r["classifier"] == "rules" and r["target"] == "cwru_de"
    )
    assert {p["file"]: p["prediction"] for p in s2r["per_recording"]} == lib


@needs_quick
def test_quick_report_files(quick):
    out, res, _ = quick
    text = (out / "report.md").read_text()
    assert "## Summary: accuracy per recording, mean ± std over seeds" in text
    assert "## Per seed (accuracy)" in text
    for scen, target in SCENARIOS:
        assert f"## {scen} ({target})" in text
    assert "| file | truth |" in text and "97.mat" in text
    from classify.evaluation.benchmark import confusion_name

    for r in res["results"]:
        png = out / "confusion" / confusion_name(r)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    # one sim_to_real model file per target and classifier (the first seed's), and the DA models
    for t in TARGETS:
        assert (out / "models" / f"sim_to_real_{t}_tree.skops").is_file()
        assert (out / "models" / f"sim_to_real_da_{t}_forest.skops").is_file()
        if any(r["classifier"] == "cnn_raw" for r in res["results"]):
            assert (out / "models" / f"sim_to_real_{t}_cnn_raw.safetensors").is_file()
    assert not list((out / "models").glob("*.joblib"))
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the uncalibrated comparison trains the feature models only, on corpora of their own
    unc = {r["classifier"] for r in res["results"] if r["scenario"] == "sim_to_real_uncalibrated"}
    assert unc == {"tree", "logistic", "forest", "svm", "mlp"}
    names = res["corpora"]
    assert (
        names["sim_to_real_cwru_de_s0"]["config_sha256"]
        != names["sim_to_real_uncalibrated_s0"]["config_sha256"]
    )


@needs_quick
def test_quick_results_record_the_environment(quick):
    """results.json says what the bits depend on besides the code: versions, git, CPU, torch's kernels."""
    import numpy
    import sklearn

    from classify.evaluation.environment import KERNEL_SWITCHES, cpu_name
    from frbd_data.datasets.store import code_sha256

    out, res, _ = quick
    env = res["provenance"]
    assert env["numpy"] == numpy.__version__ and env["scikit-learn"] == sklearn.__version__
    assert env["frbd_code_sha256"] == code_sha256() and env["cpu"] == cpu_name()
    assert set(env["kernel_switches"]) <= set(KERNEL_SWITCHES)
    text = (out / "report.md").read_text()
    assert f"- environment: frbd {env['frbd']}" in text
    if any(r["classifier"] in ("cnn_raw", "cnn_envelope") for r in res["results"]):
        import torch

        assert env["torch"] == torch.__version__
        assert env["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
        assert f"torch's {env['torch_cpu_capability']} kernels" in text
    else:
        assert "torch" not in env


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

    # the splits train on the whole normal record (it is never tested there)
    recs = load_real(
        CWRU, cfg.quick.records, resample_hz=12_000, max_duration_s=cfg.quick.max_duration_s, progress=False
    )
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


@needs_cwru()
def test_fan_end_target_is_the_25_fe_records_and_97_on_its_fe_channel():
    cfg, _, _ = load_benchmark_config(CONFIG)
    t = cfg.targets["cwru_fe"]
    recs = load_real(
        CWRU,
        None,
        resample_hz=12_000,
        max_duration_s=0.1,
        progress=False,
        fault_end=t.fault_end,
        channel=t.channel,
    )
    faults = [r for r in recs if r.fault_type != "normal"]
    fe12 = cwru_select(fault_end="FE", fs_hz=12_000.0, element=lambda e: e != "normal")
    assert sorted(r.extra["file_number"] for r in faults) == sorted(fe12["number"])  # the 25
    assert {r.bearing.name for r in recs} == {"6203-2RS"}
    assert [r.recording_id for r in recs if r.fault_type == "normal"] == ["cwru/97/FE"]


@needs_cwru(97)
def test_normal_part_keeps_that_part_of_the_normal_record_only():
    whole = load_real(CWRU, [97], resample_hz=12_000, max_duration_s=None, progress=False)[0]
    half = load_real(
        CWRU, [97], resample_hz=12_000, max_duration_s=None, progress=False, normal_part=(0.5, 1.0)
    )[0]
    assert half.extra["part"] == [0.5, 1.0]
    assert abs(half.n_samples - whole.n_samples / 2) <= 2


@needs_cwru(105, 130, 118)
def test_evaluate_accepts_the_benchmark_model_file(quick, tmp_path):
    out, _, _ = quick
    root = tmp_path / "cwru"
    root.mkdir()
    for n in (105, 130, 118):
        shutil.copy(CWRU / f"{n}.mat", root / f"{n}.mat")
    code, stdout, stderr = run(
        [
            "evaluate",
            "cwru",
            root,
            "--classifier",
            out / "models" / "sim_to_real_cwru_de_logistic.skops",
            "--json",
        ]
    )
    assert code == 0, stderr
    d = json.loads(stdout)
    assert d["n_recordings"] == 3 and d["settings"]["classifier"] == "logistic"


def _config_on_quick_corpora(out: Path) -> dict:
    """The benchmark config as a dict that runs on the real CWRU records and the quick run's cached
    corpora (``out``: nothing simulates), its corpus paths absolute, no uncalibrated corpus."""
    data = yaml.safe_load(CONFIG.read_text())
    for t in data["targets"].values():
        for key in ("config", "calibration"):
            t["sim_to_real"][key] = str(REPO / "configs" / t["sim_to_real"][key])
        t["sim_to_real"]["uncalibrated"] = []
    data.update(root=str(CWRU), cache=str(out / "sims"))
    return data


@needs_quick
def test_recorded_background_corpus_on_the_quick_records(quick, tmp_path):
    """targets.<t>.sim_to_real.background_classifiers (skipped by --quick itself, for its time):
    the named classifiers train on a twin of the quick corpus whose noise is the calibration's
    healthy record (its calibrated first half, found in the data root and checked by checksum),
    the others on the cached synthetic corpus; the corpus, the note and the model file say so.
    And a soft vote of the two (``votes``), scored in sim_to_real without a model file."""
    from classify.models.classifiers import load_classifier
    from frbd_data.datasets.config import load_fragment

    out, res, _ = quick
    data = _config_on_quick_corpora(out)
    t = data["targets"]["cwru_de"]
    t["sim_to_real"]["background_classifiers"] = ["tree"]
    data.update(
        classifiers={"tree": {}, "logistic": {}},
        votes={"tree+logistic": ["tree", "logistic"]},
        targets={"cwru_de": t},
        da={"classifiers": ["tree"], "coral_classifiers": [], "dann_classifiers": []},
        ablation={"enabled": False},
        splits={k: {"enabled": False} for k in ("fault_size", "load", "recording")},
        noise={"enabled": False},
    )
    data["quick"]["background_classifiers"] = None
    data["quick"].pop("target_records")
    p = tmp_path / "bg.yaml"
    p.write_text(yaml.safe_dump(data))
    code, _, err = run(["benchmark", p, "--report", tmp_path / "r", "--quick", "--json"])
    assert code == 0, err
    got = json.loads((tmp_path / "r" / "results.json").read_text())
    source = load_fragment(REPO / "configs" / "cwru_dr_calibration_de.yaml")["calibration"]["sources"][0]
    for seed in QUICK_SEEDS:
        plain = got["corpora"][f"sim_to_real_cwru_de_s{seed}"]
        recorded = got["corpora"][f"sim_to_real_cwru_de_background_s{seed}"]
        assert "background" not in plain
        assert recorded["background"] == {
            "file": source["file"],
            "sha256": source["sha256"],
            "channel": "auto",
            "part": source["part"],
        }
        assert recorded["config_sha256"] != plain["config_sha256"]
        # the synthetic corpus is the quick run's own (reused from its cache)
        assert plain["config_sha256"] == res["corpora"][f"sim_to_real_cwru_de_s{seed}"]["config_sha256"]
        # the twin simulates the same cases with the same seeds: only its noise differs
        seeds = [
            json.loads((Path(c["path"]) / "manifest.json").read_text())["frbd"]["seeds"]
            for c in (plain, recorded)
        ]
        assert seeds[0]["by_sim_index"] == seeds[1]["by_sim_index"]
    trees = load_classifier(tmp_path / "r" / "models" / "sim_to_real_cwru_de_tree.skops")
    logistic = load_classifier(tmp_path / "r" / "models" / "sim_to_real_cwru_de_logistic.skops")
    assert trees.training_["dataset"].endswith(f"sim_to_real_cwru_de_background_s{QUICK_SEEDS[0]}")
    assert logistic.training_["dataset"].endswith(f"sim_to_real_cwru_de_s{QUICK_SEEDS[0]}")
    assert any("tree trained on the corpus with the recorded background" in n for n in got["notes"])
    assert {(r["scenario"], r["classifier"]) for r in got["results"]} >= {
        ("sim_to_real", "tree"),
        ("sim_to_real_da", "tree"),
        ("sim_to_real", "logistic"),
    }
    # the soft vote of the two (each seed's own models, nothing saved for it)
    (vote,) = [r for r in got["results"] if r["classifier"] == "tree+logistic"]
    assert vote["scenario"] == "sim_to_real" and len(vote["accuracy_per_seed"]) == len(QUICK_SEEDS)
    assert not list((tmp_path / "r" / "models").glob("*tree+logistic*"))
    assert any("soft vote of tree, logistic" in n for n in got["notes"])
    # the quick run itself has no recorded-background corpus (quick.background_classifiers: [])
    assert not [k for k in res["corpora"] if "background" in k]


@needs_quick
def test_dann_and_self_training_scenarios_on_the_quick_corpora(quick, tmp_path):
    """sim_to_real_da_dann (skipped by --quick itself, for its time): the config's cnn_envelope on the
    quick run's cached corpora (drive end only), trained with DANN on the target's unlabelled
    windows, then AdaBN, with settings of its own (da.dann_params, here an ensemble of two): the
    results.json contract, the note, and model files that say so. In the same run,
    sim_to_real_da_self (the sim_to_real network self-trained on its pseudo-labels): its rows and
    note, and no model file (its weights are the target's)."""
    pytest.importorskip("torch")
    from classify.models.classifiers import load_classifier

    out, res, _ = quick
    data = _config_on_quick_corpora(out)
    data.update(
        classifiers={"cnn_envelope": data["classifiers"]["cnn_envelope"]},
        targets={"cwru_de": data["targets"]["cwru_de"]},
        da={
            "classifiers": [],
            "dann_classifiers": ["cnn_envelope"],
            "dann_weight": 0.5,
            "dann_params": {"cnn_envelope": {"n_members": 2, "mixup": 0.2}},
            "self_training_classifiers": ["cnn_envelope"],
        },
        ablation={"enabled": False},
        splits={k: {"enabled": False} for k in ("fault_size", "load", "recording")},
        noise={"enabled": False},
    )
    data["quick"]["dann_classifiers"] = None
    data["quick"]["classifiers"]["cnn_envelope"].pop("n_members", None)  # --quick's settings would win
    data["quick"].pop("target_records")  # the fan end is not a target here
    p = tmp_path / "dann.yaml"
    p.write_text(yaml.safe_dump(data))
    code, _, err = run(["benchmark", p, "--report", tmp_path / "r", "--quick", "--json"])
    assert code == 0, err
    got = json.loads((tmp_path / "r" / "results.json").read_text())
    assert {(r["scenario"], r["classifier"]) for r in got["results"]} == {
        ("sim_to_real", "cnn_envelope"),
        ("sim_to_real_da_dann", "cnn_envelope"),
        ("sim_to_real_da_self", "cnn_envelope"),
    }
    (st,) = [r for r in got["results"] if r["scenario"] == "sim_to_real_da_self"]
    assert st["seeds"] == QUICK_SEEDS and len(st["accuracy_per_seed"]) == len(QUICK_SEEDS)
    assert any(
        n.startswith("sim_to_real_da_self: cnn_envelope") and "pseudo-labels" in n for n in got["notes"]
    )
    assert "sim_to_real_da_self" in got["split_notes"]
    assert not list((tmp_path / "r" / "models").glob("sim_to_real_da_self_*"))
    (row,) = [r for r in got["results"] if r["scenario"] == "sim_to_real_da_dann"]
    assert row["target"] == "cwru_de" and row["seeds"] == QUICK_SEEDS
    assert len(row["accuracy_per_seed"]) == len(QUICK_SEEDS) and row["accuracy"] == row["accuracy_mean"]
    assert "accuracy_std" in row
    n_windows = sum(x["n_windows"] for x in got["records"] if x["target"] == "cwru_de")
    assert row["n_target_windows_unlabelled"] == n_windows
    assert any("DANN" in n and "weight 0.5" in n and "without its label" in n for n in got["notes"])
    assert "sim_to_real_da_dann" in got["split_notes"]
    model = load_classifier(
        tmp_path / "r" / "models" / "sim_to_real_da_dann_cwru_de_cnn_envelope.safetensors"
    )
    assert model.needs_target_windows and model.dann_["n_target_windows"] == n_windows
    assert model.n_members == 2 and model.mixup == 0.2 and len(model.members_) == 2
    plain = load_classifier(tmp_path / "r" / "models" / "sim_to_real_cwru_de_cnn_envelope.safetensors")
    assert plain.n_members == 1 and plain.mixup == 0.0  # the unadapted network keeps its settings
    assert got["dann_classifiers"]["cnn_envelope"]["n_members"] == 2
    assert any("da.dann_params" in n and "n_members 2" in n for n in got["notes"])
    assert f"DANN during training (domain-adversarial, gradient reversal): weight 0.5, {n_windows}" in (
        model.explain()
    )
    # the quick run itself skips the scenario (quick.dann_classifiers: [])
    assert not [r for r in res["results"] if r["scenario"] == "sim_to_real_da_dann"]


@needs_quick
def test_fan_end_fault_size_split_on_the_quick_records(quick, tmp_path):
    """The fault-size split on both targets (skipped by --quick itself, for its time): the config's
    splits on the quick records and the quick run's cached corpora, rules and tree only."""
    out, quick_res, _ = quick
    assert {r["target"] for r in quick_res["results"] if r["scenario"] == "fault_size_split"} == {"cwru_de"}
    data = _config_on_quick_corpora(out)
    assert data["splits"]["fault_size"]["targets"] == ["cwru_de", "cwru_fe"]
    data.update(
        classifiers={"rules": {}, "tree": {}},
        da={"enabled": False},
        ablation={"enabled": False},
        noise={"enabled": False},
    )
    data["splits"]["load"]["enabled"] = data["splits"]["recording"]["enabled"] = False
    data["quick"]["split_targets"] = None
    p = tmp_path / "fe.yaml"
    p.write_text(yaml.safe_dump(data))
    code, _, err = run(["benchmark", p, "--report", tmp_path / "r", "--quick", "--json"])
    assert code == 0, err
    res = json.loads((tmp_path / "r" / "results.json").read_text())
    rows = [r for r in res["results"] if r["scenario"] == "fault_size_split"]
    assert {(r["target"], r["classifier"]) for r in rows} == {
        (t, c) for t in TARGETS for c in ("rules", "tree")
    }
    # the drive end's folds are those of the quick run
    assert res["splits"]["fault_size_split"] == quick_res["splits"]["fault_size_split"]
    # the fan end's fault-size split: one fold per size of its quick records; a record whose element
    # has no other size there (inner race) is not tested, and listed
    fe = cwru_select(number=list(QUICK_FE_RECORDS), element=lambda e: e != "normal")
    folds = res["splits"]["fault_size_split [cwru_fe]"]
    assert len(folds) == fe["fault_size_in"].nunique()
    untested = set()
    for f, (size, here) in zip(folds, fe.groupby("fault_size_in"), strict=True):
        others = set(fe["element"][fe["fault_size_in"] != size])
        want = {f"cwru/{n}/FE" for n in here["number"][~here["element"].isin(others)]}
        assert set(f["untested_recording_ids"]) == want, f["name"]
        assert not want & set(f["test_recording_ids"]) and "cwru/normal" in f["train_bearing_ids"]
        assert not set(f["train_bearing_ids"]) & set(f["test_bearing_ids"])
        untested |= want
    assert untested  # the quick records include the fan end's inner race (one size)
    fold_of = {f["name"]: f for f in folds}
    for r in (r for r in res["results"] if r["scenario"] == "fault_size_split" and r["target"] == "cwru_fe"):
        assert r["n_test"] == len(fe) - len(untested)
        for p in r["per_recording"]:
            assert p["bearing_id"] not in fold_of[p["fold"]]["train_bearing_ids"]
    assert any(n.startswith("fault_size_split (cwru_fe):") for n in res["notes"])
    assert "fault_size_split [cwru_fe]" in (tmp_path / "r" / "report.md").read_text()


def _union_script():
    spec = importlib.util.spec_from_file_location("union_corpus", REPO / "benchmarks" / "union_corpus.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@needs_quick
def test_union_corpus_script_on_the_quick_report(quick):
    """benchmarks/union_corpus.py: its own-corpus models give the run's sim_to_real accuracies (it
    raises otherwise), and the union model is tested on both targets, seed by seed."""
    out, res, _ = quick
    got = _union_script().run(out, ["forest"])
    assert got["seeds"] == QUICK_SEEDS
    rows = {(r["target"], r["train"]): r for r in got["rows"]}
    assert set(rows) == {(t, k) for t in TARGETS for k in ("own", "union")}
    logged = {
        r["target"]: r
        for r in res["results"]
        if r["scenario"] == "sim_to_real" and r["classifier"] == "forest"
    }
    for t in TARGETS:
        assert rows[t, "own"]["accuracy_per_seed"] == pytest.approx(logged[t]["accuracy_per_seed"])
        assert len(rows[t, "union"]["accuracy_per_seed"]) == len(QUICK_SEEDS)
    for d in got["decisions"]:
        m = {k: rows[d["target"], k] for k in ("own", "union")}
        assert d["gain"] == pytest.approx(m["union"]["accuracy_mean"] - m["own"]["accuracy_mean"])
        assert d["beyond_spread"] == (abs(d["gain"]) > m["own"]["accuracy_std"] + m["union"]["accuracy_std"])


def test_union_corpus_script_without_a_report_is_one_line(tmp_path, capsys):
    assert _union_script().main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "results.json" in err[0]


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
    for t in data["targets"].values():
        t["sim_to_real"]["config"] = str(REPO / "configs" / "cwru_like.yaml")
        if t["sim_to_real"].get("calibration"):
            t["sim_to_real"]["calibration"] = str(REPO / "configs" / t["sim_to_real"]["calibration"])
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
    p = write_config(
        tmp_path,
        targets={"cwru_de": {"fault_end": "DE", "sim_to_real": {"config": "x.yaml"}, "chanel": "DE"}},
    )
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "unknown key targets.cwru_de.chanel")
    p = write_config(tmp_path, targets=None)
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "sim_to_real: missing")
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
    p = write_config(tmp_path, da={"coral_classifiers": ["forest"]})
    assert_one_line_error(
        ["benchmark", p, "--report", tmp_path / "r"], "da.coral_classifiers: 'forest' is not a CNN"
    )
    p = write_config(tmp_path, da={"dann_classifiers": ["forest"]})
    assert_one_line_error(
        ["benchmark", p, "--report", tmp_path / "r"], "da.dann_classifiers: 'forest' is not a CNN"
    )
    p = write_config(tmp_path, da={"self_training_classifiers": ["svm"]})
    assert_one_line_error(
        ["benchmark", p, "--report", tmp_path / "r"], "da.self_training_classifiers: 'svm' is not a CNN"
    )
    p = write_config(tmp_path, da={"dann_classifiers": ["cnn_envelope"], "dann_weight": 0})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "dann_weight")
    p = write_config(tmp_path, da={"dann_classifiers": [], "dann_params": {"cnn_envelope": {"n_members": 2}}})
    assert_one_line_error(
        ["benchmark", p, "--report", tmp_path / "r"],
        "da.dann_params: 'cnn_envelope' is not in da.dann_classifiers",
    )
    if importlib.util.find_spec("torch") is not None:  # the CNNs' settings are checked with torch only
        p = write_config(
            tmp_path,
            da={"dann_classifiers": ["cnn_envelope"], "dann_params": {"cnn_envelope": {"n_member": 2}}},
        )
        assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "n_member")
    assert_one_line_error(["benchmark", tmp_path / "none.yaml", "--report", tmp_path / "r"], "does not exist")
    p = write_config(tmp_path)
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r", "--classifiers", "rulez"], "rules")
    for votes, message in (
        ({"forest": ["forest", "tree"]}, "votes: 'forest' must be a new name"),
        ({"v": ["forest", "forest"]}, "votes.v: a soft vote needs at least 2 different classifiers"),
        ({"v": ["forest", "rules"]}, "votes.v: 'rules' is not a trained classifier"),
        ({"v": ["forest", "forrest"]}, "votes.v: 'forrest' is not a trained classifier"),
    ):
        p = write_config(tmp_path, votes=votes)
        assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], message)
    t = yaml.safe_load(CONFIG.read_text())["targets"]
    t["cwru_de"]["sim_to_real"]["background_classifiers"] = ["rules"]
    p = write_config(tmp_path, targets=t)
    assert_one_line_error(
        ["benchmark", p, "--report", tmp_path / "r"],
        "targets.cwru_de.sim_to_real.background_classifiers: 'rules' is not a trained classifier",
    )


def test_missing_calibration_fragment_is_one_line(tmp_path):
    data = yaml.safe_load(CONFIG.read_text())
    data["targets"]["cwru_de"]["sim_to_real"] = {
        "config": str(REPO / "configs" / "cwru_like.yaml"),
        "calibration": "nowhere.yaml",
    }
    data["root"] = str(CWRU)
    p = tmp_path / "bench.yaml"
    p.write_text(yaml.safe_dump(data))
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "calibration fragment")


def test_corpus_spec_applies_the_overrides(tmp_path):
    from classify.evaluation.benchmark import _corpus_spec

    spec = _corpus_spec(REPO / "configs" / "cwru_like.yaml", None, {"model.races": "rigid"}, "bench.yaml")
    assert spec.config["model"]["races"] == "rigid"


# ---- the simulator physics of the corpora (issue 13: sim->real with the v2 options) ----------
def test_physics_presets_are_sweep_overrides_of_the_default_model():
    from classify.evaluation.benchmark import _corpus_spec, physics_overrides
    from frbd_data.physics.simulator import ModelOptions

    assert physics_overrides("v1") == {}
    v2 = physics_overrides("v2")
    assert v2 == {"model.multirate": True, "model.unbalance_grade_mm_s": 6.3, "model.cage": "traction"}
    assert physics_overrides("v2-kinematic-cage") == {
        "model.multirate": True,
        "model.unbalance_grade_mm_s": 6.3,
    }
    assert physics_overrides("v2-ball-mass") == {**v2, "model.ball_mass": True}
    # the overrides turn a shipped corpus config into a v2 sweep, and change its hash
    cfg = REPO / "configs" / "cwru_dr.yaml"
    cal = REPO / "configs" / "cwru_dr_calibration_de.yaml"
    base = _corpus_spec(cfg, cal, {}, "test")
    spec = _corpus_spec(cfg, cal, v2, "test")
    assert spec.config_sha256 != base.config_sha256
    assert _corpus_spec(cfg, cal, physics_overrides("v1"), "test").config_sha256 == base.config_sha256
    model = dict(spec.config["model"])  # the parsed sweep carries the v2 options
    assert (model["multirate"], model["unbalance_grade_mm_s"], model["cage"]) == (True, 6.3, "traction")
    assert ModelOptions(**{k: v for k, v in model.items() if k in ModelOptions.__dataclass_fields__}).uses_v2


def test_bad_physics_is_one_line(tmp_path):
    p = write_config(tmp_path, physics="v3")
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "physics")
    p = write_config(tmp_path)
    code, out, err = run(["benchmark", p, "--report", tmp_path / "r", "--physics", "v3"])
    assert code == 2 and "v3" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()


class _FakeRun:
    """What _map_seeds needs of a benchmark run (picklable: defined at module level)."""

    def __init__(self, quick: bool, workers: int | None) -> None:
        self.quick = quick
        self.cfg = type("Cfg", (), {"workers": workers})()
        self.seed_rows: dict = {}
        self.timings: dict = {}

    def for_worker(self) -> _FakeRun:
        other = _FakeRun(self.quick, self.cfg.workers)
        other.cfg = None  # the worker must not need it
        return other


def _one_seed(run, scen: str, seed: int, *, k: int) -> None:
    import os

    for c in ("b", "a"):  # first-insertion order of the keys must survive the merge
        run.seed_rows.setdefault((scen, "t", c), []).append({"seed": seed, "v": seed * k, "pid": os.getpid()})
    run.timings[f"{scen}_s{seed}"] = float(seed)


def test_seeds_in_worker_processes_merge_as_a_serial_run():
    import os

    from classify.evaluation.benchmark import _map_seeds

    tasks = [("x", s) for s in (3, 0, 1)]
    serial, par = _FakeRun(quick=True, workers=2), _FakeRun(quick=False, workers=2)
    _map_seeds(serial, _one_seed, tasks, {"k": 10})
    _map_seeds(par, _one_seed, tasks, {"k": 10})
    assert {r["pid"] for rows in serial.seed_rows.values() for r in rows} == {os.getpid()}  # --quick: here
    assert os.getpid() not in {r["pid"] for rows in par.seed_rows.values() for r in rows}  # in workers

    def strip(run):
        return {k: [(r["seed"], r["v"]) for r in rows] for k, rows in run.seed_rows.items()}

    assert list(par.seed_rows) == [("x", "t", "b"), ("x", "t", "a")]
    assert strip(par) == strip(serial) == {key: [(3, 30), (0, 0), (1, 10)] for key in par.seed_rows}
    assert par.timings == serial.timings == {"x_s3": 3.0, "x_s0": 0.0, "x_s1": 1.0}


def test_seeds_of_several_targets_in_one_pool_keep_their_own_arguments():
    """The sim->real seeds of every target run in one pool (no core waits for a target's last
    seed): each task with its own keyword arguments, merged in task order as a serial run."""
    from classify.evaluation.benchmark import _map_seeds

    tasks = [("x", 0), ("x", 1), ("y", 2)]
    kws = [{"k": 10}, {"k": 10}, {"k": 100}]
    serial, par = _FakeRun(quick=True, workers=2), _FakeRun(quick=False, workers=2)
    _map_seeds(serial, _one_seed, tasks, kws)
    _map_seeds(par, _one_seed, tasks, kws)
    rows = {k: [(r["seed"], r["v"]) for r in v] for k, v in par.seed_rows.items()}
    assert rows == {k: [(r["seed"], r["v"]) for r in v] for k, v in serial.seed_rows.items()}
    assert list(rows) == [("x", "t", "b"), ("x", "t", "a"), ("y", "t", "b"), ("y", "t", "a")]
    assert rows[("x", "t", "a")] == [(0, 0), (1, 10)] and rows[("y", "t", "b")] == [(2, 200)]
    with pytest.raises(ValueError):  # one mapping per task, or one for all
        _map_seeds(serial, _one_seed, tasks, kws[:2])


# ---- per-target real splits and their own classifier parameters -------------------------------
def _one_size_only(w: Windows, fault_type: str, size: float) -> Windows:
    """``w`` with ``fault_type`` at ``size`` only (as inner race at 0.007 in on the CWRU fan end)."""
    m = w.meta
    keep = ~((m["fault_type"] == fault_type) & ~np.isclose(m["fault_size_mm"], size)).to_numpy()
    return Windows(X=w.X[keep], meta=m[keep].reset_index(drop=True))


def test_fault_size_split_does_not_test_a_class_without_another_size():
    w = _one_size_only(synthetic_windows(), "inner", 0.1778)
    m = w.meta
    folds = real_splits(w, "fault_size_split")
    assert [f.name for f in folds] == ["test 0.1778 mm", "test 0.3556 mm", "test 0.5334 mm"]
    inner = np.flatnonzero(m["fault_type"] == "inner")
    assert sorted(folds[0].untested_idx) == sorted(inner)  # nothing of another size to learn inner from
    assert set(m["fault_type"].iloc[folds[0].test_idx]) == {"outer", "rolling_element"}
    for f in folds:
        assert set(m["fault_type"].iloc[f.test_idx]) <= set(m["fault_type"].iloc[f.train_idx])
        assert not set(f.untested_idx) & (set(f.test_idx) | set(f.train_idx))
    assert all(f.untested_idx.size == 0 for f in folds[1:])
    # every class at every size (the drive end): every fault window tested, as before
    assert all(f.untested_idx.size == 0 for f in real_splits(synthetic_windows(), "fault_size_split"))
    # a size whose only class has no other size (inner at 0.5334 mm only): no fold for that size
    w = synthetic_windows()
    ft, size = w.meta["fault_type"], w.meta["fault_size_mm"]
    at = np.isclose(size, 0.5334)
    keep = ~(((ft == "inner") & ~at) | (ft.isin(["outer", "rolling_element"]) & at)).to_numpy()
    w = Windows(X=w.X[keep], meta=w.meta[keep].reset_index(drop=True))
    assert [f.name for f in real_splits(w, "fault_size_split")] == ["test 0.1778 mm", "test 0.3556 mm"]


@needs_cwru()
def test_fan_end_fault_size_split_from_the_files_table():
    """The fan end's leave-one-size-out folds: one per size in FILES.csv; each tests that size's
    records whose element has another size, the others are listed as not tested; no leakage."""
    from classify.features.windowing import recording_windows

    cfg, _, _ = load_benchmark_config(CONFIG)
    t = cfg.targets["cwru_fe"]
    recs = load_real(
        CWRU, None, resample_hz=12_000, max_duration_s=1.0, progress=False, fault_end="FE", channel=t.channel
    )
    w = recording_windows(recs, 1.0)
    folds = real_splits(w, "fault_size_split")
    fe = cwru_select(fault_end="FE", fs_hz=12_000.0, element=lambda e: e != "normal")
    number = w.meta["recording_id"].str.split("/").str[1].astype(int).to_numpy()
    sizes = sorted(set(fe["fault_size_in"]))
    assert len(folds) == len(sizes)
    for f, s in zip(folds, sizes, strict=True):
        here, others = fe[fe["fault_size_in"] == s], fe[fe["fault_size_in"] != s]
        learnable = here["element"].isin(set(others["element"]))
        assert f.name == f"test {round(s * 25.4, 4):g} mm"
        assert sorted(set(number[f.test_idx])) == sorted(here["number"][learnable])
        assert sorted(set(number[f.untested_idx])) == sorted(here["number"][~learnable])
        assert sorted(set(number[f.train_idx]) - {97}) == sorted(others["number"])
        assert 97 in set(number[f.train_idx])
    check_no_leakage(w, folds)
    tested = np.concatenate([f.test_idx for f in folds])
    untested = np.concatenate([f.untested_idx for f in folds])
    assert len(set(number[tested]) | set(number[untested])) == len(fe)  # every fault record once


def test_split_targets_and_params_are_checked(tmp_path):
    p = write_config(tmp_path, splits={"fault_size": {"targets": ["cwru_de", "cwru_fee"]}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "splits.fault_size.targets")
    p = write_config(tmp_path, splits={"fault_size": {"params": {"forest": {"n_estimator": 5}}}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "splits.fault_size.params.forest")
    p = write_config(tmp_path, splits={"load": {"params": {"forset": {}}}})
    assert_one_line_error(["benchmark", p, "--report", tmp_path / "r"], "did you mean 'forest'")
    assert not (tmp_path / "r").exists()


def test_split_params_merge_over_classifiers_and_under_quick(tmp_path):
    from classify.evaluation.benchmark import _Runner

    data = yaml.safe_load(write_config(tmp_path).read_text())
    data["classifiers"] = {"forest": {"n_estimators": 200}, "tree": {"max_depth": 3}}
    data["splits"] = {"fault_size": {"params": {"forest": {"n_estimators": 500, "min_samples_leaf": 5}}}}
    data["quick"]["classifiers"] = {"forest": {"n_estimators": 30}}
    cfg, base, src = load_benchmark_config(data)
    full, quick = (
        _Runner(cfg, base, src, tmp_path, quick=q, progress=False, overwrite=False) for q in (False, True)
    )
    assert full.params("forest") == {"n_estimators": 200}
    assert full.params("forest", "fault_size") == {"n_estimators": 500, "min_samples_leaf": 5}
    assert full.params("forest", "load") == {"n_estimators": 200}
    assert full.params("tree", "fault_size") == {"max_depth": 3}
    assert quick.params("forest", "fault_size") == {"n_estimators": 30, "min_samples_leaf": 5}
    clf = full.make("forest", 3, "fault_size")
    assert (clf.params["n_estimators"], clf.params["min_samples_leaf"], clf.params["random_state"]) == (
        500,
        5,
        3,
    )


def test_quick_real_splits_train_no_cnn_ensemble():
    """--quick must stay under a minute: its real splits train no CNN, and no classifier there is
    an ensemble (whatever the full run's split parameters)."""
    from classify.evaluation.benchmark import _Runner

    cfg, base, src = load_benchmark_config(CONFIG)
    run = _Runner(cfg, base, src, REPO, quick=True, progress=False, overwrite=False)
    assert cfg.quick.split_classifiers and not {"cnn_raw", "cnn_envelope"} & set(cfg.quick.split_classifiers)
    for split in ("fault_size", "load", "recording"):
        for n in [*cfg.quick.split_classifiers, "cnn_raw", "cnn_envelope"]:
            assert run.params(n, split).get("n_members", 1) == 1, (split, n)
    # the full run's fault-size split has its own cnn_envelope (the ensemble); sim->real has not
    full = _Runner(cfg, base, src, REPO, quick=False, progress=False, overwrite=False)
    assert full.params("cnn_envelope", "fault_size")["n_members"] == 5
    assert full.params("cnn_envelope").get("n_members", 1) == 1


def _cache_seed(run, scen: str, seed: int) -> None:
    from classify.models import classifiers as models

    known = sorted(map(str, models.physics_features.rows))
    run.seed_rows.setdefault((scen, "t", "c"), []).append({"seed": seed, "known": known})


def test_workers_can_start_with_the_callers_physics_features():
    """share_features: the workers' feature caches start with the rows of the calling process's
    (the real records' features, computed once there); without it each worker starts empty."""
    from classify.evaluation.benchmark import _FeatureCache, _map_seeds

    tasks = [("x", 0), ("x", 1)]
    with _FeatureCache() as cache:
        cache.rows[("k",)] = np.zeros(2)
        cache.names[("p",)] = ["a", "b"]
        shared, alone = _FakeRun(quick=False, workers=2), _FakeRun(quick=False, workers=2)
        _map_seeds(shared, _cache_seed, tasks, {}, share_features=True)
        _map_seeds(alone, _cache_seed, tasks, {})
    assert [r["known"] for r in shared.seed_rows[("x", "t", "c")]] == [["('k',)"], ["('k',)"]]
    assert [r["known"] for r in alone.seed_rows[("x", "t", "c")]] == [[], []]


def test_a_corpus_and_its_background_twin_are_simulated_together(tmp_path):
    """_ensure_corpus with a twin: both missing, one sweep writes both (the twin 'simulated_with'
    the first, 0 s of its own); both there, both reused; one lost, it alone is simulated again,
    with the same bits."""
    from classify.evaluation.benchmark import _ensure_corpus
    from frbd_data.datasets.config import parse_config

    x = np.random.default_rng(0).standard_normal(12000)
    np.save(tmp_path / "healthy.npy", x)
    cfg = {
        "name": "twin",
        "bearing": "6205-2RS",
        "duration_s": 0.1,
        "sensor": {"noise_std_m_s2": 0.4},
        "sweep": {"axes": {"location": ["none", "outer"], "speed_rpm": [1797]}},
    }
    _, plain = parse_config(cfg)
    _, recorded = parse_config({**cfg, "background": {"file": str(tmp_path / "healthy.npy"), "fs_hz": 12000}})
    kw = dict(overwrite=False, workers=1, progress=False)
    a, b = _ensure_corpus(plain, tmp_path / "a", twin=(recorded, tmp_path / "b"), **kw)
    assert not a["reused"] and not b["reused"] and b["simulated_with"] == "a" and b["simulate_s"] == 0.0
    digest = json.loads((tmp_path / "b" / "manifest.json").read_text())["content_hash"]
    a2, b2 = _ensure_corpus(plain, tmp_path / "a", twin=(recorded, tmp_path / "b"), **kw)
    assert a2["reused"] and b2["reused"]
    shutil.rmtree(tmp_path / "b")
    a3, b3 = _ensure_corpus(plain, tmp_path / "a", twin=(recorded, tmp_path / "b"), **kw)
    assert a3["reused"] and not b3["reused"] and "simulated_with" not in b3
    assert json.loads((tmp_path / "b" / "manifest.json").read_text())["content_hash"] == digest


def test_feature_cache_computes_each_window_once_and_again_when_its_samples_change(monkeypatch):
    """The benchmark's feature cache keys a window by its samples' digest, rate, speed, bearing and
    the feature settings: the same samples in a new Windows object are reused, one changed sample
    or other settings are computed again, and the original function is back after the block."""
    from classify.evaluation.benchmark import _FeatureCache
    from classify.models import classifiers as models

    calls = []

    def fake(windows, **params):
        calls.append(len(windows))
        return windows.X[:, :2] * params.get("scale", 1), ["a", "b"]

    monkeypatch.setattr(models, "physics_features", fake)
    X = np.random.default_rng(0).normal(size=(4, 16))
    meta = pd.DataFrame({"fs": [12_000.0] * 4, "speed_rpm": [1797.0] * 4, "bearing_model": ["6205-2RS"] * 4})
    X3 = X.copy()
    X3[2, 5] += 1e-12
    with _FeatureCache() as cache:
        F1, names = models.physics_features(Windows(X=X, meta=meta))
        F2, _ = models.physics_features(Windows(X=X.copy(), meta=meta.copy()))
        F3, _ = models.physics_features(Windows(X=X3, meta=meta))
        F4, _ = models.physics_features(Windows(X=X, meta=meta), scale=2)
    assert calls == [4, 1, 4] and names == ["a", "b"]
    np.testing.assert_array_equal(F1, X[:, :2])
    np.testing.assert_array_equal(F2, X[:, :2])
    np.testing.assert_array_equal(F3, X3[:, :2])
    np.testing.assert_array_equal(F4, 2 * X[:, :2])
    assert (cache.hits, cache.misses) == (4 + 3, 4 + 1 + 4)
    assert models.physics_features is fake
