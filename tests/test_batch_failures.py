"""Batch runs survive bad recordings: ``frbd evaluate``, ``frbd calibrate``, the benchmark's real
recordings and ``frbd sweep``.

A file that cannot be loaded (truncated, a text file renamed .mat, no such channel) or diagnosed
(shorter than one window) is a row with ``prediction`` null and its one-line ``error``, the batch
goes on, the summary says how many failed and the exit code is 1; bad usage stays exit 2; and
``--fail-fast`` stops at the first failure. All files are small synthetic ones in tmp_path (the
CWRU layout: ``X105_DE_time`` ..., labels from the built-in table).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from scipy.io import savemat

from classify.evaluation.benchmark import _per_recording, load_real, report_markdown, scores
from classify.evaluation.evaluate import RecordingFailure, evaluate_recordings
from frbd_data.bearings import catalogue
from frbd_data.calibration import calibrate
from frbd_data.cli import main
from frbd_data.errors import FrbdError
from frbd_data.recordings.loaders import LoadFailure, RecordingFailedError, load_cwru_dir
from frbd_data.recordings.recording import Recording

FS = 12_000.0


def run(args):
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("frbd: error: "), err
    return lines[0]


def write_cwru(path: Path, duration_s: float = 1.2, channels=("DE", "FE", "BA"), seed: int = 0) -> Path:
    """A .mat file in the CWRU layout (X<number>_<ch>_time columns in g, X<number>RPM)."""
    rng = np.random.default_rng(seed)
    pre = f"{int(path.stem):03d}"
    data = {f"X{pre}_{ch}_time": 0.1 * rng.standard_normal((int(duration_s * FS), 1)) for ch in channels}
    data[f"X{pre}RPM"] = np.array([[1790.0]])
    savemat(path, data)
    return path


def truncate(src: Path, dst: Path) -> Path:
    data = src.read_bytes()
    dst.write_bytes(data[: len(data) // 3])
    return dst


@pytest.fixture()
def cwru_root(tmp_path) -> Path:
    """105 good; 106 loads but is 0.5 s (shorter than a 1 s window); 118 truncated; 130 a text file."""
    root = tmp_path / "cwru"
    root.mkdir()
    write_cwru(root / "105.mat", channels=("DE", "FE"))
    write_cwru(root / "106.mat", duration_s=0.5, seed=1)
    truncate(write_cwru(tmp_path / "118.mat", seed=2), root / "118.mat")
    (root / "130.mat").write_text("this is not a MATLAB file\n", encoding="utf-8")
    return root


# ---- frbd evaluate -----------------------------------------------------------------------
def test_evaluate_lists_failed_recordings_and_exits_1(cwru_root, tmp_path):
    report = tmp_path / "report.md"
    code, out, err = run(["evaluate", "cwru", cwru_root, "--json", "--report", report])
    assert code == 1, err
    d = json.loads(out)
    rows = d["per_recording"]
    assert [r["file"] for r in rows] == ["105.mat", "106.mat", "118.mat", "130.mat"]  # file order kept
    assert all({"file", "truth", "prediction", "error"} <= set(r) for r in rows)
    assert [r["truth"] for r in rows] == ["inner", "inner", "rolling_element", "outer"]  # from the table
    ok, short, trunc, text = rows
    assert ok["prediction"] is not None and ok["error"] is None
    assert short["prediction"] is None and short["stage"] == "diagnose"
    assert "shorter than one analysis window" in short["error"]
    assert trunc["stage"] == text["stage"] == "load" and trunc["prediction"] is text["prediction"] is None
    assert "unreadable or truncated" in trunc["error"] and "unreadable or truncated" in text["error"]
    assert all("\n" not in r["error"] for r in rows[1:])
    assert (d["n_recordings"], d["n_diagnosed"], d["n_scored"], d["n_failed"]) == (4, 1, 1, 3)
    assert d["accuracy"] == float(ok["prediction"] == "inner")  # over the diagnosed recording only
    assert [f["file"] for f in d["failed"]] == ["106.mat", "118.mat", "130.mat"] and d["exit_code"] == 1
    md = report.read_text(encoding="utf-8")
    assert "## Failed recordings (3)" in md and "| 118.mat | rolling_element | load |" in md
    assert "3 failed (listed above)" in md


def test_evaluate_table_summary_and_fail_fast(cwru_root):
    code, out, err = run(["evaluate", "cwru", cwru_root])
    assert code == 1 and err == ""
    assert "machine-level accuracy" in out and out.count("3 failed (listed above)") == 1
    assert "failed recordings (3):" in out and "  130.mat: cannot read" in out
    table = {ln.split()[0]: ln for ln in out.splitlines()[1:5]}
    assert "FAILED" in table["118.mat"] and "diagnose error:" in table["106.mat"]
    assert "FAILED" not in table["105.mat"]
    code, out, err = run(["evaluate", "cwru", cwru_root, "--fail-fast"])
    assert code == 1 and out == ""
    line = one_line_error(err)
    # machines are read one at a time: the run stops at the first bad file in order (106.mat, too short)
    assert "106.mat" in line and "shorter than one analysis window" in line
    code, out, err = run(["evaluate", "cwru", cwru_root, "--channel", "DE", "--fail-fast"])
    assert code == 1 and out == ""
    line = one_line_error(err)  # one channel: every file is loaded first, so loading stops at 118.mat
    assert "118.mat" in line and "unreadable or truncated" in line


def test_missing_channel_is_a_failed_recording(tmp_path):
    root = tmp_path / "cwru"
    root.mkdir()
    write_cwru(root / "105.mat", channels=("DE", "FE"))
    write_cwru(root / "118.mat", seed=3)
    code, out, err = run(["evaluate", "cwru", root, "--channel", "BA", "--json"])
    assert code == 1, err
    rows = {r["file"]: r for r in json.loads(out)["per_recording"]}
    assert rows["105.mat"]["prediction"] is None and "has no BA channel" in rows["105.mat"]["error"]
    assert rows["118.mat"]["prediction"] is not None and rows["118.mat"]["channel"] == "BA"
    code, out, err = run(["evaluate", "cwru", root, "--channel", "DE", "--json"])
    assert code == 0 and json.loads(out)["n_failed"] == 0  # every recording diagnosed: exit 0


def test_bad_usage_stays_exit_2(tmp_path, cwru_root):
    (tmp_path / "empty").mkdir()
    for args, match in (
        (["evaluate", "cwru", tmp_path / "empty"], "no cwru .mat file"),
        (["evaluate", "cwru", tmp_path / "missing"], "does not exist"),
        (["evaluate", "nasa", cwru_root], "unknown dataset"),
        (["evaluate", "cwru", cwru_root, "--resample", "fast"], "--resample must be"),
        (["evaluate", "cwru", cwru_root, "--channel", "XY"], "unknown cwru channel"),
        (["evaluate", "generic", tmp_path / "empty"], "no .parquet file"),
    ):
        code, out, err = run(args)
        assert code == 2 and out == "", (args, code, out, err)
        assert match in one_line_error(err).lower(), err


def test_evaluate_recordings_keeps_input_order_and_fail_fast(tmp_path):
    b = catalogue("6205-2RS")
    rng = np.random.default_rng(5)

    def rec(name, seconds, truth):
        return Recording(
            signal=rng.standard_normal(int(seconds * FS)),
            fs_hz=FS,
            speed_rpm=1797.0,
            bearing=b,
            fault_type=truth,
            recording_id=name,
            source_file=str(tmp_path / f"{name}.mat"),
        )

    items = [
        rec("a", 1.0, "normal"),
        LoadFailure(str(tmp_path / "b.mat"), "cannot read it", "cwru", "cwru/b", fault_type="outer"),
        rec("c", 0.2, "inner"),
        rec("d", 1.0, "unknown"),
    ]
    ev = evaluate_recordings(items)
    assert [type(f) for f in ev.failures] == [RecordingFailure, RecordingFailure]
    assert [(f.position, f.stage, f.truth) for f in ev.failures] == [
        (1, "load", "outer"),
        (2, "diagnose", "inner"),
    ]
    assert [r["file"] for r in ev.rows()] == ["a.mat", "b.mat", "c.mat", "d.mat"]
    assert [r["prediction"] is None for r in ev.rows()] == [False, True, True, False]
    # 'unknown' is diagnosed and listed, not scored: the accuracy is over a.mat alone
    assert len(ev.table) == 2 and len(ev.scored_table) == 1
    assert ev.accuracy == float(ev.results[0].prediction == "normal")
    assert ev.summary().endswith("1 diagnosed, not scored (label unknown/bearing); 2 failed (listed above)")
    assert int(ev.confusion.values.sum()) == 1
    with pytest.raises(RecordingFailedError, match="cannot read it"):
        evaluate_recordings(items, fail_fast=True)
    with pytest.raises(RecordingFailedError, match=r"c\.mat: .*shorter than one analysis window"):
        evaluate_recordings([items[0], items[2]], fail_fast=True)


def test_evaluate_recordings_streams_a_generator_without_keeping_the_samples(tmp_path):
    b = catalogue("6205-2RS")
    rng = np.random.default_rng(7)
    recs = [
        Recording(
            signal=rng.standard_normal(int(1.0 * FS)), fs_hz=FS, speed_rpm=1797.0, bearing=b,
            fault_type="normal", recording_id=f"r{i}",
        )
        for i in range(3)
    ]  # fmt: skip
    pulled = []

    def lazily():
        for r in recs:
            pulled.append(r.recording_id)
            yield r

    kept = evaluate_recordings(recs, resample_hz=None)
    lean = evaluate_recordings(lazily(), resample_hz=None, keep_signals=False)
    assert pulled == ["r0", "r1", "r2"]  # a generator is read (not needed as a list: no 'auto' rates)
    assert [r.prediction for r in lean.results] == [r.prediction for r in kept.results]
    assert lean.table.equals(kept.table)
    assert all(r.recording.n_samples == 0 for r in lean.results)
    assert all(r.recording.n_samples == FS for r in kept.results)
    stripped = recs[0].without_samples()
    assert (stripped.recording_id, stripped.fs_hz, stripped.bearing) == ("r0", FS, b)
    assert stripped.n_samples == 0 and recs[0].n_samples == FS  # the original keeps its samples
    with pytest.raises(FrbdError, match="no recordings to evaluate"):
        evaluate_recordings(iter(()), resample_hz=None)


def test_cwru_dir_keep_labels_failures_from_the_table(cwru_root):
    items = load_cwru_dir(cwru_root, errors="keep")
    fails = [i for i in items if isinstance(i, LoadFailure)]
    assert [(f.file, f.fault_type, f.label, f.recording_id) for f in fails] == [
        ("118.mat", "rolling_element", "B007_0", "cwru/118/DE"),
        ("130.mat", "outer", "OR007@6_0", "cwru/130/DE"),
    ]
    assert fails[0].extra == {
        "file_number": 118,
        "fault_end": "DE",
        "fs_hz": 12000.0,
        "fault_size_in": 0.007,
        "channel": "DE",
    }
    with pytest.raises(RecordingFailedError, match="118.mat"):
        load_cwru_dir(cwru_root)


# ---- frbd calibrate ----------------------------------------------------------------------
def test_calibrate_skips_a_bad_file_and_records_it(tmp_path):
    good = write_cwru(tmp_path / "105.mat", duration_s=1.0)
    (tmp_path / "src").mkdir()
    bad = truncate(write_cwru(tmp_path / "src" / "118.mat"), tmp_path / "118.mat")
    out = tmp_path / "frag.yaml"
    code, stdout, err = run(["calibrate", good, bad, "--out", out, "--resonances", "0"])
    assert code == 1, err
    assert "frbd: skipped 118.mat: cannot read" in err and "1/2 recordings used; 1 skipped" in stdout
    frag = yaml.safe_load(out.read_text(encoding="utf-8"))
    rec = frag["calibration"]
    assert [s["file"] for s in rec["sources"]] == ["105.mat"]
    assert [s["file"] for s in rec["skipped"]] == ["118.mat"] and "truncated" in rec["skipped"][0]["error"]
    assert any(n.startswith("skipped 1 recording(s)") and "118.mat" in n for n in rec["notes"])
    # no usable file: exit 2, nothing written
    code, stdout, err = run(["calibrate", bad, "--out", tmp_path / "none.yaml"])
    assert code == 2 and "none of the 1 recording(s) can be used" in one_line_error(err)
    assert not (tmp_path / "none.yaml").exists()
    # --fail-fast: the first bad file stops it, exit 1, nothing written
    code, stdout, err = run(["calibrate", good, bad, "--out", tmp_path / "ff.yaml", "--fail-fast"])
    assert code == 1 and "118.mat" in one_line_error(err) and not (tmp_path / "ff.yaml").exists()
    # a good file only: exit 0
    code, stdout, err = run(["calibrate", good, "--out", tmp_path / "ok.yaml", "--resonances", "0"])
    assert code == 0 and not yaml.safe_load((tmp_path / "ok.yaml").read_text())["calibration"]["skipped"]


def test_calibrate_api_skip_or_raise():
    rng = np.random.default_rng(0)
    kw = {
        "fs_hz": FS,
        "speed_rpm": 1797,
        "bearing": catalogue("6205-2RS"),
        "unit": "m/s^2",
        "fault_type": "normal",
    }
    long = Recording(signal=rng.normal(0, 0.7, 12_000), recording_id="long", **kw)
    short = Recording(signal=rng.normal(0, 0.7, 1_000), recording_id="short", **kw)
    cal = calibrate([short, long], n_resonances=0, reference=False, on_error="skip")
    assert [s["recording_id"] for s in cal.sources] == ["long"]
    assert cal.skipped == ({"file": None, "recording_id": "short", "error": cal.skipped[0]["error"]},)
    assert "too short to calibrate" in cal.skipped[0]["error"]
    assert cal.to_fragment()["calibration"]["skipped"][0]["recording_id"] == "short"
    assert round(cal.background_rms_m_s2, 1) == 0.7
    with pytest.raises(RecordingFailedError, match="short: 1000 samples are too short"):
        calibrate([short, long], n_resonances=0, reference=False)
    with pytest.raises(FrbdError, match="none of the 1 recording"):
        calibrate([short], n_resonances=0, reference=False, on_error="skip")


# ---- the benchmark's real recordings ------------------------------------------------------
def test_benchmark_real_recordings_skip_bad_files(cwru_root):
    skipped: list[dict] = []
    recs = load_real(
        cwru_root,
        [105, 106, 118, 130],
        resample_hz=FS,
        max_duration_s=None,
        progress=False,
        window_s=1.0,
        fail_fast=False,
        skipped=skipped,
    )
    assert [r.recording_id for r in recs] == ["cwru/105/DE"]
    assert [(s["file"], s["truth"]) for s in skipped] == [
        ("106.mat", "inner"),
        ("118.mat", "rolling_element"),
        ("130.mat", "outer"),
    ]
    assert "shorter than" in skipped[0]["error"] and "unreadable or truncated" in skipped[1]["error"]
    with pytest.raises(RecordingFailedError, match="118.mat"):
        load_real(cwru_root, [105, 118], resample_hz=FS, max_duration_s=None, progress=False, window_s=1.0)


def test_benchmark_scores_and_report_list_failures(tmp_path):
    b = catalogue("6205-2RS")
    rng = np.random.default_rng(2)
    recs = [
        Recording(signal=rng.standard_normal(int(s * FS)), fs_hz=FS, speed_rpm=1797.0, bearing=b,
                  fault_type="outer", recording_id=f"cwru/{n}/DE", source_file=str(tmp_path / f"{n}.mat"))
        for n, s in ((130, 1.0), (131, 0.3))
    ]  # fmt: skip
    ev = evaluate_recordings(recs, resample_hz=None)
    sc = scores(ev)
    assert (sc["n_test"], sc["n_failed"]) == (1, 1) and sc["accuracy"] in (0.0, 1.0)
    per = _per_recording(ev)
    assert [p["file"] for p in per] == ["130.mat", "131.mat"]
    assert per[1]["prediction"] is None and "shorter than" in per[1]["error"]
    result = {"scenario": "sim_to_real", "classifier": "rules", **sc, "groups": [], "per_recording": per}
    skipped = [
        {"file": "118.mat", "recording_id": "cwru/118/DE", "truth": "rolling_element", "error": "truncated"}
    ]
    out = {
        "name": "t", "quick": False, "dataset": "cwru", "root": "r", "records": [], "window_s": 1.0,
        "resample_hz": FS, "timings_s": {"total": 1.0}, "notes": [], "corpora": {}, "splits": {},
        "skipped_records": skipped, "results": [result],
    }  # fmt: skip
    md = report_markdown(out)
    section = md.split("## Recordings that failed")[1].split("## Simulated corpora")[0]
    assert "| 118.mat | rolling_element | skipped (all scenarios) | truncated |" in section
    assert "| 131.mat | outer | sim_to_real / rules |" in section
    assert (
        "| 131.mat | outer |" in md.split("## sim_to_real")[-1] and "FAILED" in md.split("## sim_to_real")[-1]
    )


# ---- frbd sweep --------------------------------------------------------------------------
SWEEP = {
    "name": "failing",
    "bearing": "6205-2RS",
    "duration_s": 0.1,
    "part_size": 1,
    "defect": {"edge_radius_mm": 0.1},
    # 100 mm is longer than half the outer race (73.8 mm): simulation 1 raises, 0 and 2 do not
    "sweep": [{"axes": {"location": ["outer"], "length_mm": [0.5, 100.0, 0.8]}}],
}


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def failed_sweep(tmp_path_factory):
    base = tmp_path_factory.mktemp("sweep")
    cfg = base / "failing.yaml"
    cfg.write_text(yaml.safe_dump(SWEEP, sort_keys=False), encoding="utf-8")
    out = base / "ds"
    code, stdout, err = run(["sweep", cfg, "--out", out, "--workers", "1"])
    return cfg, out, code, stdout, err


def test_sweep_records_a_failed_simulation_and_keeps_the_rest(failed_sweep):
    cfg, out, code, stdout, err = failed_sweep
    assert code == 1, err
    assert "failed: simulation 1 (block block0, case 1: length_mm=100, location=outer)" in stdout
    assert "2/3 simulations written; 1 failed" in stdout
    man = json.loads((out / "manifest.json").read_text())
    (f,) = man["frbd"]["failed_simulations"]
    assert (f["sim_index"], f["block"], f["case_index"], f["replicate"]) == (1, "block0", 1, 0)
    assert f["overrides"] == {"defect.location": "outer", "defect.length_mm": 100.0}
    assert "longer than half the race" in f["error"] and f["seed"] == man["frbd"]["seeds"]["by_sim_index"][1]
    assert man["n_signals"] == 2 and man["frbd"]["n_failed_simulations"] == 1
    bd = pytest.importorskip("bearing_datasets")
    meta = bd.open(out.name, root=out.parent).metadata()
    assert sorted(meta["sim_index"]) == [0, 2]
    code, stdout, _ = run(["dataset", "verify", out])
    assert code == 0 and "ok (2 parts, 2 signals)" in stdout
    assert (out / ".frbd-sweep" / "plan.json").is_file()  # kept for a rerun to retry the failure


def test_sweep_rerun_retries_only_the_failed_part(failed_sweep):
    from frbd_data.datasets.sweep import run_sweep

    cfg, out, *_ = failed_sweep
    before = {p.name: sha(p) for p in (out / "signals").iterdir()} | {"meta": sha(out / "metadata.parquet")}
    report = run_sweep(cfg, out, workers=1)
    assert (report.status, report.parts_written, report.parts_reused) == ("resumed", 1, 2)
    assert [f["sim_index"] for f in report.failed] == [1]  # the same case fails the same way
    after = {p.name: sha(p) for p in (out / "signals").iterdir()} | {"meta": sha(out / "metadata.parquet")}
    assert after == before  # the simulations that succeeded keep their bytes


def test_sweep_retry_of_a_transient_failure_is_bit_identical(failed_sweep, tmp_path):
    """A part recorded as failed (as after a transient error: no rows, no file) is redone on the
    rerun; its simulation now succeeds, with the very bytes of the run where it did not fail."""
    from frbd_data.datasets.sweep import run_sweep

    cfg, *_ = failed_sweep
    out = tmp_path / "ds"
    assert run_sweep(cfg, out, workers=1).n_failed == 1
    clean = {"part": sha(out / "signals" / "part-00000.parquet"), "meta": sha(out / "metadata.parquet")}
    record_file = out / ".frbd-sweep" / "parts" / "part-00000.json"
    record = json.loads(record_file.read_text())
    fake = {"sim_index": 0, "block": "block0", "case_index": 0, "replicate": 0, "seed": 0, "overrides": {},
            "where": "simulation 0 (block block0, case 0: ...)", "error": "MemoryError"}  # fmt: skip
    record.update(file=None, sha256=None, bytes=0, n_rows=0, row_groups=0, digests=[], rows=[], failed=[fake])
    record_file.write_text(json.dumps(record))
    (out / "signals" / "part-00000.parquet").unlink()
    retried = run_sweep(cfg, out, workers=1)
    assert (retried.parts_written, retried.parts_reused) == (2, 1)  # parts 0 and 1 redone, 2 kept
    assert [f["sim_index"] for f in retried.failed] == [1]
    assert sha(out / "signals" / "part-00000.parquet") == clean["part"]
    assert sha(out / "metadata.parquet") == clean["meta"]
    # without its work folder a dataset with failures cannot be resumed bit for bit: --overwrite
    shutil.rmtree(out / ".frbd-sweep")
    with pytest.raises(FrbdError, match=r"work folder \.frbd-sweep/ is gone: pass --overwrite"):
        run_sweep(cfg, out, workers=1)
    assert (out / "manifest.json").is_file()  # the refused rerun left the dataset as it was
    assert run_sweep(cfg, out, workers=1, overwrite=True).status == "written"


def test_sweep_all_failed_and_fail_fast(tmp_path, failed_sweep):
    cfg, *_ = failed_sweep
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump({**SWEEP, "sweep": [{"axes": {"location": ["outer"], "length_mm": [100.0]}}]})
    )
    code, stdout, err = run(["sweep", bad, "--out", tmp_path / "all", "--workers", "1"])
    assert code == 1 and not (tmp_path / "all" / "manifest.json").exists()
    assert "every one of the 1 simulations failed; first: simulation 0" in one_line_error(err)
    code, stdout, err = run(["sweep", cfg, "--out", tmp_path / "ff", "--workers", "1", "--fail-fast"])
    assert code == 1 and not (tmp_path / "ff" / "manifest.json").exists()
    assert "simulation 1 (block block0, case 1: length_mm=100" in one_line_error(err)
