"""Sweeps over speed and load profiles (tachometer and speed channels) and run-to-failure series
(a spall growing with machine time): config forms, hashes, hand-calculated growth, datasets that
bearing-datasets opens.

The simulations are short (0.05-0.1 s at 12 kHz, one worker): the module takes about 15 s.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from frbd_data import FrbdError, UnknownNameError
from frbd_data.datasets.config import load_config, parse_config
from frbd_data.datasets.sweep import expand, run_sweep, speed_shape
from frbd_data.physics.growth import SpallGrowth
from frbd_data.physics.profiles import SpeedProfile

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

#: config_sha256 of the shipped configs before speed/load profiles and run-to-failure series
#: joined the config (issue 14): a config that does not use them keeps its hash and its seeds
SHIPPED_HASHES = {
    "cwru_dr.yaml": "7ea09f4ad03c31dd17fb614d5586fb97f62cac6f8dfbc9cc86926428cc603d7d",
    "cwru_like.yaml": "42ccecb9d3dbaf15b6e8af99b89ddc5dded1b6cff2cf9f46e997a9633e39199e",
    "cwru_rig.yaml": "c9d181f9fc3bd3616a3c31d9fee6a3be4af01acb56121155d7c916686290878b",
    "paper_table1.yaml": "a94098f7e36c92d45fb822167f12bdc1f68e6f0e030fc6bd54fc618ab4598639",
}

BASE = {
    "name": "p",
    "bearing": "6205-2RS",
    "duration_s": 0.1,
    "fs_hz": 12000,
    "defect": {"location": "outer"},
    "sweep": {"axes": {}},
}

RAMP = {"ramp": {"start_rpm": 600, "end_rpm": 1800, "duration_s": 0.1}}

RTF = {
    "snapshots": 5,
    "interval_s": 600,
    "growth": {"initial_length_mm": 0.2, "final_length_mm": 2.0, "final_depth_mm": 0.5},
}


def cfg(**changes) -> dict:
    d = yaml.safe_load(yaml.safe_dump(BASE))
    d.update(changes)
    return d


def parse(data, overrides=(), base_dir=None):
    return parse_config(data, source="x.yaml", overrides=overrides, base_dir=base_dir)


def error(data, base_dir=None) -> str:
    with pytest.raises((FrbdError, UnknownNameError)) as exc:
        parse(data, base_dir=base_dir)
    msg = str(exc.value)
    assert "\n" not in msg, msg
    return msg


def rtf_cfg(**rtf) -> dict:
    r = yaml.safe_load(yaml.safe_dump(RTF))
    for k, v in rtf.items():
        if k in (
            "law",
            "exponent",
            "initial_length_mm",
            "final_length_mm",
            "initial_depth_mm",
            "final_depth_mm",
        ):
            r["growth"][k] = v
        else:
            r[k] = v
    return cfg(defect={"location": "outer", "edge_radius_mm": 0.05, "depth_mm": 0.1}, run_to_failure=r)


# ---- hashes -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(SHIPPED_HASHES))
def test_shipped_configs_keep_their_hashes(name):
    assert load_config(CONFIGS / name)[1].config_sha256 == SHIPPED_HASHES[name]


def test_new_sections_left_out_keep_the_hash_and_change_it_when_used():
    sha = parse(cfg())[1].config_sha256
    assert (
        parse(cfg(), ["operating.speed_profile=null", "operating.load_profile=null"])[1].config_sha256 == sha
    )
    assert parse(cfg(operating={"speed_profile": RAMP}))[1].config_sha256 != sha
    assert parse(rtf_cfg())[1].config_sha256 != parse(rtf_cfg(snapshots=6))[1].config_sha256


def test_a_csv_profile_enters_the_hash_by_its_content_not_its_path(tmp_path):
    text = "time_s,speed_rpm\n0,900\n0.05,1500\n0.1,1200\n"
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "run_up.csv").write_text(text)
    data = cfg(sweep={"axes": {"speed_profile": [None, {"csv": "run_up.csv"}]}})
    _, a = parse(data, base_dir=tmp_path / "a")
    _, b = parse(data, base_dir=tmp_path / "b")
    assert a.config_sha256 == b.config_sha256
    stored = a.config["sweep"][0]["axes"]["speed_profile"]["values"][1]
    assert Path(stored["csv"]).is_absolute() and len(stored["sha256"]) == 64
    (tmp_path / "b" / "run_up.csv").write_text(text.replace("1500", "1600"))
    assert parse(data, base_dir=tmp_path / "b")[1].config_sha256 != a.config_sha256
    # the checksum recorded in the config refuses a changed file
    pinned = cfg(operating={"speed_profile": {"csv": "run_up.csv", "sha256": stored["sha256"]}})
    msg = error(pinned, base_dir=tmp_path / "b")
    assert "operating.speed_profile.sha256" in msg and "run_up.csv" in msg
    msg = error(cfg(operating={"speed_profile": {"csv": "nowhere.csv"}}), base_dir=tmp_path)
    assert msg == "x.yaml: operating.speed_profile.csv: profile 'nowhere.csv' does not exist"


# ---- profile configs ----------------------------------------------------------------------
def test_profile_forms_build_the_profiles_of_the_simulator():
    sine = {"sinusoidal": {"mean_rpm": 1500, "amplitude_fraction": 0.1, "frequency_hz": 5}}
    table = {"table": {"time_s": [0, 0.1], "speed_rpm": [1000, 2000]}}
    load = {"ramp": {"start_n": 50, "end_n": 200, "duration_s": 0.05, "start_s": 0.05}}
    data = cfg(sweep={"axes": {"speed_profile": [None, RAMP, sine, table], "load_profile": [load]}})
    _, spec = parse(data)
    sims = expand(spec)
    assert spec.channels == ("acc", "tacho", "speed") and len(sims) == 4
    ops = [s.case.operating for s in sims]
    assert ops[0].speed_profile is None and ops[0].speed_rpm == 1797.0
    assert ops[1].speed_profile == SpeedProfile.ramp(600, 1800, 0.1)
    assert ops[2].speed_profile == SpeedProfile.sinusoidal(1500, 0.1, 5, 0.1)  # the signal's duration
    assert ops[3].speed_profile.speed_rpm_at(0.05) == pytest.approx(1500.0)
    lp = ops[0].load_profile
    assert lp.time_s == (0.0, 0.05, 0.1) and lp.load_n == (50.0, 50.0, 200.0)
    assert parse(cfg())[1].channels == ("acc",)  # no speed profile: no new channels


@pytest.mark.parametrize(
    "operating, expected",
    [
        ({"speed_profile": {**RAMP, "csv": "x.csv"}}, "exactly one of ramp, sinusoidal, table or csv"),
        ({"speed_profile": {}}, "exactly one of ramp, sinusoidal, table or csv"),
        ({"speed_profile": {"ramp": {"start_rpm": 600, "end_rpm": 1800}}}, "duration_s: missing field"),
        ({"speed_profile": {"ramp": {**RAMP["ramp"], "start_rpm": float("nan")}}}, "finite number"),
        ({"speed_profile": {"ramp": {**RAMP["ramp"], "stop_rpm": 1}}}, "stop_rpm: unknown key"),
        ({"speed_profile": {"table": {"time_s": [0, 0], "speed_rpm": [1, 2]}}}, "strictly increasing"),
        ({"speed_profile": RAMP, "ramp_s": 0.1}, "either ramp_s or a speed_profile"),
        (
            {"load_profile": {"table": {"time_s": [0], "load_n": [-5]}}},
            "operating: load_n profile: load_n must be >= 0 N",
        ),
    ],
)
def test_bad_profiles_are_one_line_errors(operating, expected):
    msg = error(cfg(operating=operating))
    assert expected in msg and msg.startswith("x.yaml: "), msg


def test_a_swept_speed_with_a_speed_profile_is_refused():
    data = cfg(sweep={"axes": {"speed_rpm": [1000, 1500], "speed_profile": [None, RAMP]}})
    with pytest.raises(FrbdError, match="speed_rpm is swept but the speed_profile sets it"):
        expand(parse(data)[1])
    data = cfg(operating={"load_profile": {"table": {"time_s": [0], "load_n": [80]}}})
    data["sweep"] = {"axes": {"load_n": [10, 20]}}
    with pytest.raises(FrbdError, match="load_n is swept but the load_profile sets it"):
        expand(parse(data)[1])


def test_profiles_with_v2_physics_are_refused_before_simulating():
    msg = error(cfg(operating={"speed_profile": RAMP}, model={"multirate": True}))
    assert "profiles run with the v1 physics" in msg


def test_speed_shape_names_the_bearing_datasets_vocabulary():
    up = SpeedProfile.ramp(600, 1800, 1.0)
    assert speed_shape(up, 0, 1) == "increasing" and speed_shape(up, 1.0, 2.0) == "constant"
    assert speed_shape(SpeedProfile.ramp(1800, 600, 1.0), 0, 1) == "decreasing"
    hill = SpeedProfile((0, 0.5, 1), (1000, 1500, 1000))
    assert speed_shape(hill, 0, 1) == "inc_dec" and speed_shape(hill, 0.6, 1) == "decreasing"
    assert speed_shape(SpeedProfile((0, 0.5, 1), (1500, 1000, 1500)), 0, 1) == "dec_inc"
    assert speed_shape(SpeedProfile.sinusoidal(1500, 0.1, 2, 1.0), 0, 1) == "varying"


# ---- a sweep with profiles ----------------------------------------------------------------
def test_profile_sweep_has_tacho_and_speed_channels_that_bearing_datasets_opens(tmp_path):
    bd = pytest.importorskip("bearing_datasets")
    import frbd_data as fd

    data = cfg(duration_s=0.1, sweep={"axes": {"speed_profile": [None, RAMP]}})
    rep = run_sweep(parse(data)[1], tmp_path / "prof", workers=1, progress=False)
    assert rep.n_signals == 6 and rep.n_simulations == 2
    m = bd.open("prof", root=tmp_path).metadata().set_index("signal_id")
    assert list(m.index) == [f"sim0000{i}/{c}" for i in (0, 1) for c in ("acc", "tacho", "speed")]
    tacho, speed = m.loc["sim00001/tacho"], m.loc["sim00001/speed"]
    assert (tacho.quantity, tacho.unit, tacho.sensor_location, tacho.sensor_mounting) == (
        "tachometer",
        "V",
        "rig_shaft",
        "shaft",
    )
    assert (speed.quantity, speed.unit, speed.sensor_location) == ("speed", "rpm", "rig_shaft")
    assert m.loc["sim00001/acc"].sensor_mounting == "pedestal" and not tacho.sensor_at_fault
    assert list(m.speed_profile) == ["constant"] * 3 + ["increasing"] * 3
    assert m.loc["sim00001/acc"].speed_rpm == pytest.approx(1200.0)  # (600 + 1800) / 2
    assert m.loc["sim00000/acc"].sim_speed_profile == "none"
    assert m.loc["sim00001/speed"].sim_speed_profile == "ramp(600-1800 rpm in 0.1 s from 0 s)"
    ds = fd.open_dataset(tmp_path / "prof")
    n = 1200
    t = np.arange(n) / 12000.0
    # hand calculation: 600 rpm + 1200 rpm / 0.1 s
    np.testing.assert_allclose(ds.signal("sim00001/speed"), 600 + 12000 * t, rtol=1e-6)
    np.testing.assert_allclose(ds.signal("sim00000/speed"), 1797.0, rtol=1e-7)
    # the tachometer: a rising edge per revolution. Between the first and the last sample the
    # shaft turns 1797 / 60 x 1199 / 12000 = 2.992 revolutions at 1797 rpm, and 1.9998 on the ramp
    # (600 rpm x 0.09992 s + 12000 rpm/s x 0.09992^2 / 2, / 60), so 2-3 and 1-2 rising edges
    for sid, revs in (("sim00000/tacho", 2.992), ("sim00001/tacho", 1.9998)):
        x = ds.signal(sid)
        assert set(np.unique(x)) <= {0.0, 5.0}
        edges = np.flatnonzero((x[1:] > 2.5) & (x[:-1] <= 2.5))
        assert math.ceil(revs) - 1 <= len(edges) <= math.ceil(revs), (sid, edges)
    # at 1797 rpm the edges are 60 / 1797 s = 400.67 samples apart
    edges = np.flatnonzero(np.diff((ds.signal("sim00000/tacho") > 2.5).astype(int)) == 1)
    assert np.all(np.abs(np.diff(edges) - 12000 * 60 / 1797) <= 1.0), edges


def test_sweep_without_profiles_has_no_new_channels_or_columns(tmp_path):
    rep = run_sweep(parse(cfg(duration_s=0.05))[1], tmp_path / "plain", workers=1, progress=False)
    import pandas as pd

    meta = pd.read_parquet(tmp_path / "plain" / "metadata.parquet")
    assert rep.n_signals == 1 and list(meta.channel) == ["acc"]
    new = {
        "sensor_mounting",
        "sim_speed_profile",
        "sim_load_profile",
        "run_id",
        "time_s",
        "rul_s",
        "sim_snapshot",
    }
    assert not new & set(meta.columns)


# ---- the growth law -----------------------------------------------------------------------
def test_exponential_growth_against_a_hand_calculation():
    g = SpallGrowth(0.2, 2.0, 1000.0, 0.1, 0.5)
    # L(t) = 0.2 * 10^(t / 1000): at 500 s 0.2 sqrt(10) = 0.632456 mm; tau = 1000 / ln 10 = 434.294 s
    assert g.length_mm(500.0) == pytest.approx(0.632456, rel=1e-6)
    assert g.time_constant_s == pytest.approx(434.2945, rel=1e-6)
    assert g.length_mm(0.0) == pytest.approx(0.2) and g.length_mm(1000.0) == pytest.approx(2.0)
    # depth linear in the length: 0.1 + 0.4 (0.632456 - 0.2) / 1.8 = 0.196101 mm
    assert g.depth_mm(500.0) == pytest.approx(0.196101, rel=1e-5)
    # the rate: dL/dt = L / tau
    h = 1e-3
    rate = (g.length_mm(500 + h) - g.length_mm(500 - h)) / (2 * h)
    assert rate == pytest.approx(0.632456 / 434.2945, rel=1e-6)


def test_power_growth_against_a_hand_calculation():
    g = SpallGrowth(0.2, 2.0, 1000.0, 0.3, 0.3, law="power", exponent=2.0)
    # n = 2: 1/L(t) = 1/0.2 + (1/2 - 1/0.2) t / 1000 -> at 500 s 1 / 2.75 = 0.363636 mm
    assert g.length_mm(500.0) == pytest.approx(1 / 2.75, rel=1e-9)
    # C = (Lf^-1 - L0^-1) / (-1 * T) = 4.5 / 1000 per mm per s, and dL/dt = C L^2
    assert g.rate_constant == pytest.approx(4.5e-3)
    h = 1e-3
    rate = (g.length_mm(500 + h) - g.length_mm(500 - h)) / (2 * h)
    assert rate == pytest.approx(4.5e-3 * (1 / 2.75) ** 2, rel=1e-6)
    assert g.depth_mm(500.0) == pytest.approx(0.3)  # the same depth by default


@pytest.mark.parametrize(
    "kwargs, expected",
    [
        ({"final_length_mm": 0.2}, "must be greater than initial_length_mm"),
        ({"law": "power"}, "needs exponent"),
        ({"law": "power", "exponent": 1.0}, "other than 1"),
        ({"exponent": 2.0}, "exponent is for law power"),
        ({"final_depth_mm": 0.05}, "a spall does not heal"),
    ],
)
def test_bad_growth_laws_raise(kwargs, expected):
    args = {"initial_length_mm": 0.2, "final_length_mm": 2.0, "life_s": 1.0, "initial_depth_mm": 0.1}
    args["final_depth_mm"] = 0.5
    with pytest.raises(FrbdError, match=expected):
        SpallGrowth(**{**args, **kwargs})


# ---- run-to-failure configs ---------------------------------------------------------------
def test_run_to_failure_expands_into_growing_snapshots():
    _, spec = parse({**rtf_cfg(), "replicates": 2})
    sims = expand(spec)
    assert len(sims) == 10 and spec.run_to_failure.life_s == 2400.0  # the last snapshot's time
    assert [s.run for s in sims] == [0] * 5 + [1] * 5
    assert [s.time_s for s in sims[:5]] == [0.0, 600.0, 1200.0, 1800.0, 2400.0]
    lengths = [s.case.defects[0].length_mm for s in sims[:5]]
    assert lengths == pytest.approx([0.2 * 10 ** (k / 4) for k in range(5)])
    assert all(np.diff(lengths) > 0) and all(np.diff([s.case.defects[0].depth_mm for s in sims[:5]]) > 0)
    assert len({s.seed for s in sims}) == 10


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"life_s": 1000}, "run_to_failure.life_s: the end of life 1000 s comes before the last snapshot"),
        ({"final_length_mm": 0.1}, "run_to_failure.growth: spall growth final_length_mm"),
        ({"law": "power"}, "run_to_failure.growth: spall growth law power needs exponent"),
        ({"law": "linear"}, "run_to_failure.growth.law: Input should be 'exponential' or 'power'"),
        ({"snapshots": 1}, "run_to_failure.snapshots: Input should be greater than or equal to 2"),
        ({"interval_s": float("nan")}, "run_to_failure.interval_s: Input should be a finite number"),
        ({"initial_length_mm": 0.05}, "edge_radius_mm 0.05 must be at most half the length"),
    ],
)
def test_bad_run_to_failure_configs_are_one_line_errors(changes, expected):
    msg = error(rtf_cfg(**changes))
    assert expected in msg, msg


def test_run_to_failure_refuses_axes_it_grows_and_healthy_bearings():
    data = rtf_cfg()
    data["sweep"] = {"axes": {"length_mm": [0.3, 0.4]}}
    assert "sweep.axes.length_mm: run_to_failure grows defect.length_mm itself" in error(data)
    data = rtf_cfg()
    data["defect"]["location"] = "none"
    assert "defect.location: run_to_failure grows a spall" in error(data)
    data = rtf_cfg()
    data["defect"]["length_mm"] = 0.5
    assert "defect.length_mm: run_to_failure grows the spall from growth.initial_length_mm" in error(data)


def test_shipped_run_to_failure_config_is_a_100_snapshot_series():
    _, spec = load_config(CONFIGS / "run_to_failure.yaml")
    sims = expand(spec)
    rtf = spec.run_to_failure
    assert len(sims) == rtf.snapshots == 100 and rtf.interval_s == 600.0
    sizes = [s.case.defects[0].length_mm for s in sims]
    assert sizes[0] == pytest.approx(rtf.growth.initial_length_mm)
    assert sizes[-1] == pytest.approx(rtf.growth.final_length_mm) and all(np.diff(sizes) > 0)


def test_run_to_failure_series_opens_with_bearing_datasets(tmp_path):
    bd = pytest.importorskip("bearing_datasets")
    rep = run_sweep(parse(rtf_cfg())[1], tmp_path / "rtf", workers=1, progress=False)
    assert rep.n_signals == 5 and not rep.failed
    d = bd.open("rtf", root=tmp_path)
    m = d.metadata()
    assert list(m.time_s) == [0.0, 600.0, 1200.0, 1800.0, 2400.0]
    assert list(m.rul_s) == [2400.0, 1800.0, 1200.0, 600.0, 0.0]
    assert set(m.run_id) == {"run000"} and list(m.sim_snapshot) == [0, 1, 2, 3, 4]
    assert list(m.fault_size_mm) == pytest.approx([0.2 * 10 ** (k / 4) for k in range(5)])
    assert list(m.sim_defect_length_mm) == list(m.fault_size_mm)
    assert np.all(np.diff(m.sim_defect_depth_mm) > 0)
    assert d.signal(m.signal_id[4]).shape == (1200,)
    # resumable as every sweep: a rerun finds it complete
    assert run_sweep(parse(rtf_cfg())[1], tmp_path / "rtf", workers=1, progress=False).status == "complete"
    shutil.rmtree(tmp_path / "rtf")
