"""Sweeps: deterministic expansion and seeds; the same bytes from 1 worker, 2 workers and a Dask
LocalCluster; resume after kill -9; refusing another config; the paper's Table 1 sweep.

Signals are 0.1-0.5 s long; the module takes about half a minute, most of it process start-up
(the worker server, one Dask LocalCluster of two processes for the module).
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from frbd_data import FrbdError
from frbd_data.cli import main
from frbd_data.datasets.config import parse_config
from frbd_data.datasets.sweep import expand, run_sweep, signal_seed

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

SMALL = {
    "name": "small",
    "bearing": "6205-2RS",
    "duration_s": 0.1,
    "part_size": 3,
    "defect": {"edge_radius_mm": 0.1},
    "axes": {"variant": ["flexible_grease", "rigid_dry"]},
    "sweep": [
        {"name": "grid", "axes": {"location": ["none", "inner", "outer"], "speed_rpm": [1500, 1797]}},
        {
            "name": "lhs",
            "method": "lhs",
            "samples": 4,
            "axes": {
                "location": ["ball"],
                "length_mm": {"low": 0.3, "high": 0.7},
                "angle_deg": {"choices": [0, 90, 180]},
            },
        },
    ],
}


def write_config(path: Path, data=SMALL, **changes) -> Path:
    d = {**data, **changes}
    path.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    return path


def spec_of(data=SMALL, overrides=()):
    return parse_config(data, source="t.yaml", overrides=overrides)[1]


def snapshot(out: Path) -> dict[str, str]:
    """SHA-256 of metadata.parquet and of every part: the dataset's content, byte for byte."""
    files = [out / "metadata.parquet", *sorted((out / "signals").iterdir())]
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


@pytest.fixture(scope="module")
def small_cfg(tmp_path_factory) -> Path:
    return write_config(tmp_path_factory.mktemp("cfg") / "small.yaml")


@pytest.fixture(scope="module")
def reference(small_cfg, tmp_path_factory) -> Path:
    """The small sweep with one local worker."""
    out = tmp_path_factory.mktemp("ref") / "small"
    report = run_sweep(small_cfg, out, workers=1)
    assert report.status == "written" and report.n_signals == 20 and report.n_parts == 7
    return out


# ---- expansion --------------------------------------------------------------------------
def test_grid_order_last_axis_fastest():
    sims = expand(spec_of())
    grid = [s for s in sims if s.block == "grid"]
    key = [(s.case.model.variant, s.case.defects[0].location if s.case.defects else "none") for s in grid]
    assert key[:4] == [("flexible_grease", "none")] * 2 + [("flexible_grease", "inner")] * 2
    assert [s.case.operating.speed_rpm for s in grid[:4]] == [1500.0, 1797.0, 1500.0, 1797.0]
    assert [s.index for s in sims] == list(range(20))
    assert [s.case_index for s in sims[12:]] == list(range(8))


def test_zipped_lists_and_replicates():
    d = {**SMALL, "axes": {}, "replicates": 2}
    d["sweep"] = [{"axes": {"depth_mm,length_mm,edge_radius_mm": [[0.4, 0.6, 0.2], [0.5, 0.8, 0.25]]}}]
    sims = expand(spec_of(d))
    geom = [(s.case.defects[0].depth_mm, s.case.defects[0].length_mm, s.replicate) for s in sims]
    assert geom == [(0.4, 0.6, 0), (0.4, 0.6, 1), (0.5, 0.8, 0), (0.5, 0.8, 1)]
    assert len({s.seed for s in sims}) == 4


def test_latin_hypercube_is_stratified():
    d = {**SMALL, "axes": {}}
    d["sweep"] = [
        {
            "method": "lhs",
            "samples": 40,
            "axes": {
                "speed_rpm": {"low": 1000, "high": 2000},
                "base_viscosity_pa_s": {"low": 0.001, "high": 0.1, "scale": "log"},
                "sensor.angle_deg": {"choices": [90, 180]},
            },
        }
    ]
    sims = expand(spec_of(d))
    u = np.array([(s.case.operating.speed_rpm - 1000) / 1000 for s in sims])
    assert sorted(np.floor(u * 40).astype(int)) == list(range(40))  # one point per stratum
    visc = np.array([s.case.model.lubricant.base_viscosity_pa_s for s in sims])
    v = (np.log(visc) - np.log(0.001)) / (np.log(0.1) - np.log(0.001))
    assert sorted(np.floor(v * 40).astype(int)) == list(range(40))
    assert Counter(s.case.sensor.angle_deg for s in sims) == {90.0: 20, 180.0: 20}


def test_random_sampling_within_bounds_and_reproducible():
    d = {**SMALL, "axes": {}}
    d["sweep"] = [
        {
            "method": "random",
            "samples": 200,
            "axes": {
                "slip": {"low": 0.005, "high": 0.02},
                "noise_std_m_s2": {"low": 0.1, "high": 10, "scale": "log"},
            },
        }
    ]
    a, b = expand(spec_of(d)), expand(spec_of(d))
    slip = np.array([s.case.operating.slip for s in a])
    noise = np.array([s.case.sensor.noise_std_m_s2 for s in a])
    assert 0.005 <= slip.min() and slip.max() <= 0.02 and 0.1 <= noise.min() and noise.max() <= 10
    assert np.median(noise) == pytest.approx(1.0, rel=0.35)  # log-uniform: median at the geometric mean
    assert [s.overrides for s in a] == [s.overrides for s in b]
    other = expand(spec_of(d, ["seed=1"]))
    assert [s.overrides for s in other] != [s.overrides for s in a]


def test_seeds_come_from_the_config_alone():
    spec = spec_of()
    sims = expand(spec)
    assert [s.seed for s in sims] == [signal_seed(spec.config_sha256, i) for i in range(20)]
    ss = np.random.SeedSequence(int(spec.config_sha256, 16), spawn_key=(0, 7))
    assert sims[7].seed == int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))
    assert all(0 <= s.seed < 2**63 for s in sims) and len({s.seed for s in sims}) == 20
    assert [s.seed for s in expand(spec_of(SMALL, ["description=words"]))] == [s.seed for s in sims]
    assert expand(spec_of(SMALL, ["seed=3"]))[0].seed != sims[0].seed


# ---- same bytes whatever the executor ---------------------------------------------------
def test_two_workers_give_the_same_bytes(small_cfg, reference, tmp_path):
    report = run_sweep(small_cfg, tmp_path / "small", workers=2)
    assert report.parts_written == 7
    assert snapshot(tmp_path / "small") == snapshot(reference)


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    yield cluster
    cluster.close()


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_bytes(small_cfg, reference, dask_cluster, tmp_path):
    report = run_sweep(small_cfg, tmp_path / "small", scheduler=dask_cluster.scheduler_address)
    assert report.n_signals == 20
    assert snapshot(tmp_path / "small") == snapshot(reference)
    with distributed_client(dask_cluster) as client:  # the workers wrote the parts themselves
        pids = client.run(os.getpid)
        assert os.getpid() not in pids.values() and len(set(pids.values())) == 2


def distributed_client(cluster):
    from distributed import Client

    return Client(cluster)


@pytest.mark.slow
def test_cli_scheduler_local_n(small_cfg, reference, tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "small"
    res = CliRunner().invoke(main, ["sweep", str(small_cfg), "--out", str(out), "--scheduler", "local:1"])
    assert res.exit_code == 0, res.output
    assert snapshot(out) == snapshot(reference)


def test_scheduler_local_n_and_bad_addresses(small_cfg, tmp_path, monkeypatch):
    with pytest.raises(FrbdError, match="local:N needs a number of workers"):
        run_sweep(small_cfg, tmp_path / "a", scheduler="local:two")
    assert not (tmp_path / "a").exists()  # bad usage is found before any work
    with pytest.raises(FrbdError, match="either workers .* or scheduler"):
        run_sweep(small_cfg, tmp_path / "b", scheduler="local:1", workers=2)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as without the dist extra
    with pytest.raises(FrbdError, match=r"needs dask distributed: pip install 'frbd\[dist\]'"):
        run_sweep(small_cfg, tmp_path / "c", scheduler="local:1")


# ---- resume -----------------------------------------------------------------------------
KILL = {**SMALL, "duration_s": 0.5, "replicates": 3, "part_size": 2}  # 60 simulations, 30 parts


@pytest.mark.slow
def test_resume_after_kill_9_is_bit_identical(tmp_path):
    cfg = write_config(tmp_path / "kill.yaml", KILL)
    out = tmp_path / "killed"
    code = "import sys; from frbd_data.cli import main; sys.exit(main())"
    cmd = [sys.executable, "-c", code, "sweep", str(cfg), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    records = out / ".frbd-sweep" / "parts"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if records.is_dir() and len(list(records.glob("part-*.json"))) >= 3:
                break
            time.sleep(0.01)
        assert proc.poll() is None, proc.stderr.read().decode()
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, like a crash
    finally:
        proc.wait()
    n_done = len(list(records.glob("part-*.json")))
    assert 3 <= n_done < 30 and not (out / "manifest.json").exists()

    report = run_sweep(cfg, out, workers=2)  # the same command again (here another worker count)
    assert report.status == "resumed" and report.parts_reused >= 3
    assert report.parts_written + report.parts_reused == 30 and report.n_signals == 60
    assert not (out / ".frbd-sweep").exists()
    assert not list((out / "signals").glob(".*"))
    fresh = run_sweep(cfg, tmp_path / "fresh", workers=2)
    assert fresh.status == "written"
    assert snapshot(out) == snapshot(tmp_path / "fresh")


def test_rerun_of_a_complete_dataset_does_nothing(small_cfg, reference):
    before = snapshot(reference)
    report = run_sweep(small_cfg, reference, workers=1)
    assert report.status == "complete" and report.parts_written == 0
    assert snapshot(reference) == before


def test_another_config_is_refused_unless_overwrite(small_cfg, tmp_path):
    out = tmp_path / "d"
    run_sweep(small_cfg, out, overrides=["sweep.1.samples=1"], workers=2)
    with pytest.raises(FrbdError, match=r"holds the dataset of another config .*pass --overwrite"):
        run_sweep(small_cfg, out, workers=2)
    res = CliRunner().invoke(main, ["sweep", str(small_cfg), "--out", str(out), "--workers", "2"])
    assert res.exit_code == 2 and "pass --overwrite to replace it" in res.output
    report = run_sweep(small_cfg, out, workers=2, overwrite=True)
    assert report.status == "written" and report.n_signals == 20


def test_unfinished_sweep_of_another_config_is_refused(small_cfg, tmp_path):
    from frbd_data.datasets.store import DatasetWriter

    spec = spec_of(SMALL, ["seed=5"])
    out = tmp_path / "d"
    with DatasetWriter(out, spec, expand(spec)):
        pass  # a plan, no parts: as if killed at once
    with pytest.raises(FrbdError, match="an unfinished sweep of another config"):
        run_sweep(small_cfg, out, workers=1)


def test_resume_with_other_versions_is_refused(small_cfg, tmp_path):
    import json

    from frbd_data.datasets.store import DatasetWriter

    spec = spec_of()
    out = tmp_path / "d"
    with DatasetWriter(out, spec, expand(spec)):
        pass
    plan_file = out / ".frbd-sweep" / "plan.json"
    plan = json.loads(plan_file.read_text(encoding="utf-8"))
    plan["versions"]["frbd_code_sha256"] = "0" * 64  # as if frbd's source had been edited since
    plan_file.write_text(json.dumps(plan), encoding="utf-8")
    with pytest.raises(FrbdError, match="would not be bit-identical"):
        run_sweep(small_cfg, out, workers=1)


def test_foreign_folder_is_refused(small_cfg, tmp_path):
    (tmp_path / "notes.txt").write_text("mine", encoding="utf-8")
    for overwrite in (False, True):
        with pytest.raises(FrbdError, match="not empty and not an frbd dataset"):
            run_sweep(small_cfg, tmp_path, workers=1, overwrite=overwrite)
    assert (tmp_path / "notes.txt").read_text(encoding="utf-8") == "mine"


def test_worker_errors_name_the_simulation(tmp_path):
    d = {**SMALL, "axes": {}, "sweep": [{"axes": {"location": ["ball"], "length_mm": [13.0]}}]}
    with pytest.raises(
        FrbdError,
        match=r"simulation 0 \(block block0, case 0: .*length_mm=13.*\): ball-race defect .* longer",
    ):
        run_sweep(spec_of(d), tmp_path / "d", workers=1)


def test_progress_bar_quiet_off_a_terminal(small_cfg, tmp_path, capfd):
    run_sweep(small_cfg, tmp_path / "quiet", overrides=["sweep.1.samples=1"], workers=2)
    assert capfd.readouterr().err == ""
    run_sweep(small_cfg, tmp_path / "loud", overrides=["sweep.1.samples=1"], workers=2, progress=True)
    err = capfd.readouterr().err
    assert "14/14" in err and "signal/s" in err


# ---- the paper's Table 1 and the CLI ----------------------------------------------------
@pytest.mark.slow
def test_paper_table1_sweep_builds(tmp_path):
    out = tmp_path / "paper_table1"
    args = [
        "sweep",
        str(CONFIGS / "paper_table1.yaml"),
        "--out",
        str(out),
        "--set",
        "duration_s=0.1",
        "--json",
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    import json

    summary = json.loads(res.output)
    assert summary["signals"] == 72 and summary["status"] == "written"
    from frbd_data.datasets.store import open_dataset

    meta = open_dataset(out).metadata
    assert Counter(meta["sim_variant"]) == {
        v: 18 for v in ("flexible_grease", "flexible_dry", "rigid_grease", "rigid_dry")
    }
    assert Counter(meta["fault_type"]) == {"inner": 36, "outer": 36}
    cases = meta.groupby(["fault_type", "speed_rpm", "load", "sim_defect_depth_mm", "fault_size_mm"]).size()
    assert len(cases) == 18 and set(cases) == {4}
    assert set(meta["n_samples"]) == {1200} and set(meta["bearing_model"]) == {"6203-2RS"}


def test_cli_dry_run(small_cfg, tmp_path):
    res = CliRunner().invoke(main, ["sweep", str(small_cfg), "--out", str(tmp_path / "x"), "--dry-run"])
    assert res.exit_code == 0
    assert res.output.startswith("small: 20 signals of 1200 samples from 20 simulations in 7 parts")
    assert not (tmp_path / "x").exists()


def test_sweep_with_the_v2_model_options_runs_and_records_them(tmp_path):
    import json

    from frbd_data.datasets.store import open_dataset
    from frbd_data.physics.simulator import ModelOptions

    model = {"multirate": True, "unbalance_grade_mm_s": 6.3, "cage": "traction", "ball_mass": True}
    cfg = {"name": "v2", "bearing": "6205-2RS", "duration_s": 0.05, "model": model}
    cfg["sweep"] = {"axes": {"location": ["outer"], "speed_rpm": [1797]}}
    assert expand(spec_of(cfg))[0].case.model == ModelOptions.v2(ball_mass=True)
    out = tmp_path / "v2"
    report = run_sweep(write_config(tmp_path / "v2.yaml", cfg), out, workers=1)
    assert report.status == "written" and report.n_signals == 1
    ds = open_dataset(out)
    for k, v in model.items():
        assert ds.config["model"][k] == v, k
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["frbd"]["config"]["model"]["ball_mass"] is True


def test_every_module_the_fork_server_preloads_imports():
    """The fork server skips a preload module that fails to import without a word (each worker
    would then import it at its start again): every name must import."""
    import importlib

    from frbd_data.datasets.sweep import _FORKSERVER_PRELOAD

    for name in _FORKSERVER_PRELOAD:
        importlib.import_module(name)
    assert "frbd_data.datasets._warm" in _FORKSERVER_PRELOAD
