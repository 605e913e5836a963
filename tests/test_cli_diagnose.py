"""``frbd diagnose`` and ``frbd evaluate``: output, JSON, plot, report policy and bad input."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import scipy.io
from click.testing import CliRunner
from conftest import CWRU_DIR as CWRU
from conftest import cwru_files, needs_cwru

from frbd_data.bearings import catalogue
from frbd_data.cli import main

FS = 12_000


def run(args):
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def assert_one_line_error(args, match: str | None = None):
    code, out, err = run(args)
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("frbd: error: "), err
    assert "Traceback" not in err + out
    if match is not None:
        assert match.lower() in lines[0].lower(), lines[0]
    return lines[0]


def outer_fault(seconds=3.0, seed=0):
    rng = np.random.default_rng(seed)
    f = catalogue("6205-2RS").frequencies(1797)
    n = int(seconds * FS)
    x = 0.1 * rng.standard_normal(n)
    tb = np.arange(36) / FS
    burst = np.exp(-tb * 1200.0) * np.sin(2 * np.pi * 3000.0 * tb)
    ti = 0.0
    while ti * FS < n - 40:
        x[int(ti * FS) : int(ti * FS) + 36] += 0.5 * burst
        ti += (1 + 0.01 * rng.standard_normal()) / f.bpfo_hz
    return x


GENERIC = ["--fs", FS, "--rpm", 1797, "--bearing", "6205-2RS"]


# ---- bad input: one line, exit 2 ---------------------------------------------------------
def test_unreadable_mat(tmp_path):
    p = tmp_path / "105.mat"
    p.write_bytes(os.urandom(3000))
    assert_one_line_error(["diagnose", p], "cannot read")


def test_truncated_mat(tmp_path):
    p = tmp_path / "105.mat"
    x = np.random.default_rng(0).standard_normal((60_000, 1))
    scipy.io.savemat(p, {"X105_DE_time": x, "X105_FE_time": x, "X105RPM": np.array([[1797.0]])})
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    assert_one_line_error(["diagnose", p])


def test_mat_without_expected_variables(tmp_path):
    p = tmp_path / "105.mat"
    scipy.io.savemat(p, {"foo": np.arange(10.0)})
    line = assert_one_line_error(["diagnose", p])
    assert "foo" in line  # the variables found are listed
    assert_one_line_error(["diagnose", p, "--dataset", "cwru"], "foo")


@pytest.mark.parametrize(
    ("signal", "match"),
    [
        (np.zeros(0), "empty"),
        (np.ones(30_000), "constant"),
        (np.r_[np.random.default_rng(1).standard_normal(30_000), np.nan], "nan"),
        (np.random.default_rng(2).standard_normal(5_000), "shorter than one analysis window"),
    ],
    ids=["empty", "constant", "nan", "short"],
)
def test_bad_signals(tmp_path, signal, match):
    p = tmp_path / "signal.npy"
    np.save(p, signal)
    assert_one_line_error(["diagnose", p, *GENERIC], match)


def test_speed_of_zero(tmp_path):
    p = tmp_path / "signal.npy"
    np.save(p, outer_fault())
    assert_one_line_error(["diagnose", p, "--fs", FS, "--rpm", 0, "--bearing", "6205"], "speed_rpm")
    assert_one_line_error(["diagnose", p, "--fs", FS, "--rpm", -5, "--bearing", "6205"], "speed_rpm")


def test_other_bad_invocations(tmp_path):
    p = tmp_path / "signal.npy"
    np.save(p, outer_fault())
    assert_one_line_error(["diagnose", tmp_path / "missing.mat"], "does not exist")
    assert_one_line_error(["diagnose", tmp_path], "not a file")
    assert_one_line_error(["diagnose", p], "--rpm")  # generic file without its operating point
    assert_one_line_error(["diagnose", p, "--fs", FS, "--rpm", 1797, "--bearing", "6250"], "did you mean")
    assert_one_line_error(["diagnose", p, *GENERIC, "--dataset", "foo"], "unknown dataset")
    assert_one_line_error(["diagnose", p, *GENERIC, "--window-s", 0], "window_s")
    assert_one_line_error(["evaluate", "nasa", tmp_path], "unknown dataset")
    assert_one_line_error(["evaluate", "cwru", tmp_path / "nowhere"], "does not exist")
    assert_one_line_error(["evaluate", "cwru", tmp_path], "no cwru")
    assert_one_line_error(["evaluate", "cwru", tmp_path, "--classifier", "cnn"], "unknown classifier")


# ---- generic file: diagnosis, JSON, plot ---------------------------------------------------
def test_diagnose_generic_file_json_and_plot(tmp_path):
    p = tmp_path / "outer.npy"
    np.save(p, outer_fault())
    code, out, err = run(["diagnose", p, *GENERIC])
    assert code == 0, err
    assert "diagnosis: outer" in out and "BPFO harmonics" in out
    code, out, err = run(["diagnose", p, *GENERIC, "--json"])
    d = json.loads(out)
    assert d["prediction"] == "outer" and d["family"] == "bpfo"
    assert d["band"]["f_lo_hz"] < d["band"]["f_hi_hz"]
    assert {"frequency_hz", "amplitude", "db"} <= set(d["harmonics"][0])
    png = tmp_path / "ses.png"
    code, out, err = run(["diagnose", p, *GENERIC, "--plot", png])
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert_one_line_error(["diagnose", p, *GENERIC, "--plot", png], "exists")  # nothing is overwritten
    code, _, _ = run(["diagnose", p, *GENERIC, "--plot", png, "--overwrite"])
    assert code == 0


# ---- real CWRU files -----------------------------------------------------------------------
@needs_cwru(105, 294)
def test_diagnose_cwru_file():
    code, out, err = run(["diagnose", CWRU / "105.mat", "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["prediction"] == "inner" and d["truth"] == "inner"
    assert d["bearing"] == "6205-2RS" and d["fs_hz"] == 12_000 and d["channel"] == "DE"
    assert d["wall_time_s"] > 0  # speed: benchmarks/bench_cli.py
    assert any(s["significant"] for s in d["sidebands"])  # BPFI +/- fr
    code, out, err = run(["diagnose", CWRU / "294.mat", "--channel", "FE"])
    assert code == 0 and "diagnosis: outer" in out and "6203-2RS" in out
    assert_one_line_error(["diagnose", CWRU / "105.mat", "--fs", 48_000], "generic files only")
    assert_one_line_error(["diagnose", CWRU / "105.mat", "--channel", "XY"], "channel")


@needs_cwru(97, 105, 130, 222)
def test_evaluate_small_folder_json_and_report(tmp_path):
    root = tmp_path / "cwru"
    root.mkdir()
    for n in (97, 105, 130, 222):
        (root / f"{n}.mat").symlink_to(CWRU / f"{n}.mat")
    code, out, err = run(["evaluate", "cwru", root, "--channel", "auto", "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert {"per_recording", "accuracy"} <= set(d)
    rows = {r["file"]: r for r in d["per_recording"]}
    assert set(rows) == {"97.mat", "105.mat", "130.mat", "222.mat"}
    assert all({"file", "truth", "prediction"} <= set(r) for r in rows.values())
    assert rows["97.mat"]["fs_hz"] == 12_000  # the 48 kHz normal is resampled, rates never mixed
    assert rows["105.mat"]["prediction"] == "inner" and rows["130.mat"]["prediction"] == "outer"
    assert {r["prediction"] for r in rows.values()} <= {"normal", "inner", "outer", "rolling_element"}
    # the machine verdict: the faulty bearing, and every bearing's own verdict
    assert rows["105.mat"]["faulty_bearing"] == "DE" and rows["97.mat"]["faulty_bearing"] is None
    b105 = {b["channel"]: b for b in rows["105.mat"]["bearings"]}
    assert set(b105) == {"DE", "FE"} and b105["FE"]["verdict"] == "normal"
    assert (b105["DE"]["bearing_model"], b105["FE"]["bearing_model"]) == ("6205-2RS", "6203-2RS")
    assert all({"channel", "bearing_model", "verdict", "evidence"} <= set(b) for b in b105.values())
    assert [b["verdict"] for b in rows["97.mat"]["bearings"]] == ["normal", "normal"]
    report = tmp_path / "report.md"
    code, out, err = run(["evaluate", "cwru", root, "--report", report])
    assert code == 0, err
    assert "machine-level accuracy" in out and "confusion matrix" in out and "105.mat" in out
    text = report.read_text()
    assert text.startswith("# frbd evaluate cwru") and "| 105.mat |" in text
    before = report.read_bytes()
    assert_one_line_error(["evaluate", "cwru", root, "--report", report], "exists")
    assert report.read_bytes() == before
    code, _, _ = run(["evaluate", "cwru", root, "--report", report, "--overwrite"])
    assert code == 0


@needs_cwru()
def test_evaluate_all_cwru(cwru_evaluation):
    # the 30 s target is measured by benchmarks/bench_cli.py, not asserted here
    code, out, err = run(["evaluate", "cwru", CWRU, "--channel", "auto", "--json"])
    assert code == 0, err  # every file of the folder is readable and diagnosable
    d = json.loads(out)
    rows = d["per_recording"]
    assert sorted(r["file"] for r in rows) == sorted(cwru_files()["file"])  # one row per file
    assert all(r["prediction"] is not None for r in rows)
    machine_ok = [r["prediction"] == r["truth"] and r["faulty_bearing"] == r["truth_bearing"] for r in rows]
    assert d["accuracy"] == pytest.approx(np.mean(machine_ok))  # right bearing and right fault
    # the command's verdicts are the library's (whose accuracy tests/test_machine.py asserts per group)
    lib = {
        r["file"]: (r["truth"], r["prediction"], r["faulty_bearing"])
        for r in cwru_evaluation.to_dict()["per_recording"]
    }
    assert {r["file"]: (r["truth"], r["prediction"], r["faulty_bearing"]) for r in rows} == lib
    assert err == ""  # no progress bar when stderr is not a terminal


def test_evaluate_refuses_a_pickle_classifier_unless_trusted(tmp_path):
    import pickle

    marker = tmp_path / "payload_ran"

    class Payload:
        def __reduce__(self):
            return (os.mkdir, (str(marker),))

    evil = tmp_path / "model.joblib"
    evil.write_bytes(pickle.dumps({"frbd_model_format": 1, "x": Payload()}))
    (tmp_path / "data").mkdir()
    err = assert_one_line_error(
        ["evaluate", "generic", tmp_path / "data", "--classifier", evil], "--trust-pickle"
    )
    assert not marker.exists() and "refused" in err
