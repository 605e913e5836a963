"""Sweep configs: the shipped YAMLs, one-line errors naming the field, --set overrides, the hash.

No simulation runs here (expansion only): the whole module takes well under a second.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from frbd_data import FrbdError, UnknownNameError
from frbd_data.cli import main
from frbd_data.datasets.config import (
    ALIASES,
    DefectConfig,
    LubricantConfig,
    ModelConfig,
    OperatingConfig,
    RigConfig,
    SensorConfig,
    SweepSpec,
    apply_overrides,
    axis_paths,
    load_config,
    parse_config,
)
from frbd_data.datasets.sweep import expand
from frbd_data.physics.defects import Spall
from frbd_data.physics.simulator import Lubricant, ModelOptions, Operating, Rig, Sensor

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

BASE = {
    "name": "t",
    "bearing": "6205-2RS",
    "duration_s": 0.1,
    "sweep": {"axes": {"speed_rpm": [1397, 1797], "location": ["inner", "outer"]}},
}


def parse(data, overrides=()):
    return parse_config(data, source="x.yaml", overrides=overrides)


def error(data, overrides=()) -> str:
    with pytest.raises((FrbdError, UnknownNameError)) as exc:
        parse(data, overrides)
    msg = str(exc.value)
    assert "\n" not in msg, msg
    return msg


def with_(**changes):
    d = yaml.safe_load(yaml.safe_dump(BASE))
    d.update(changes)
    return d


# ---- the shipped configs ----------------------------------------------------------------
def test_paper_table1_has_18_cases_in_4_variants():
    _, spec = load_config(CONFIGS / "paper_table1.yaml")
    sims = expand(spec)
    assert len(sims) == 72 and spec.bearing.name == "6203-2RS"
    cases = Counter()
    for s in sims:
        c = s.case
        (d,) = c.defects
        cases[
            (d.location, c.operating.speed_rpm, c.operating.load_n, d.depth_mm, d.length_mm, d.edge_radius_mm)
        ] += 1
        assert d.angle_deg == 0.0
    assert len(cases) == 18 and set(cases.values()) == {4}
    expected = (
        [(rpm, 50.0, 0.3, 0.4, 0.15) for rpm in (1397.0, 1797.0, 2197.0, 2597.0)]
        + [(1797.0, f, 0.3, 0.4, 0.15) for f in (100.0, 150.0, 200.0)]
        + [(1797.0, 50.0, 0.4, 0.6, 0.2), (1797.0, 50.0, 0.5, 0.8, 0.25)]
    )
    assert set(cases) == {(loc, *e) for loc in ("inner", "outer") for e in expected}
    assert Counter(s.case.model.variant for s in sims) == {
        v: 18 for v in ("flexible_grease", "flexible_dry", "rigid_grease", "rigid_dry")
    }


def test_cwru_like_is_balanced_with_operating_spread():
    _, spec = load_config(CONFIGS / "cwru_like.yaml")
    sims = expand(spec)
    assert len(sims) == 1000 and spec.bearing.name == "6205-2RS"
    assert (spec.fs_hz, spec.duration_s, spec.base.sensor.angle_deg) == (12000.0, 1.0, 180.0)
    kinds = Counter(s.case.defects[0].location if s.case.defects else "normal" for s in sims)
    assert kinds == {"normal": 250, "inner": 250, "outer": 250, "ball": 250}
    angles = Counter(s.case.defects[0].angle_deg for s in sims if s.block == "outer")
    assert (
        set(angles) == {0.0, 90.0, 180.0} and max(angles.values()) - min(angles.values()) <= 2
    )  # 42, 42, 41 per LHS draw
    speeds = [s.case.operating.speed_rpm for s in sims]
    assert 1730 <= min(speeds) < 1740 and 1790 < max(speeds) <= 1797
    lengths = [s.case.defects[0].length_mm for s in sims if s.case.defects]
    assert 0.18 <= min(lengths) < 0.2 and 0.69 < max(lengths) <= 0.71
    assert len({s.seed for s in sims}) == 1000
    assert all(s.replicate in (0, 1) for s in sims)


def test_build_gives_frozen_frbd_dataclasses():
    _, spec = parse(BASE)
    assert isinstance(spec, SweepSpec)
    c = spec.base
    assert isinstance(c.operating, Operating) and isinstance(c.model, ModelOptions)
    assert isinstance(c.rig, Rig) and isinstance(c.sensor, Sensor) and isinstance(c.defects[0], Spall)
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.name = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.operating.speed_rpm = 1.0


@pytest.mark.parametrize(
    "model, cls",
    [
        (OperatingConfig, Operating),
        (LubricantConfig, Lubricant),
        (RigConfig, Rig),
        (SensorConfig, Sensor),
    ],
)
def test_section_defaults_are_the_simulators(model, cls):
    assert cls(**model().model_dump()) == cls()


def test_model_and_defect_defaults_are_the_simulators():
    m = ModelConfig().model_dump()
    m["lubricant"] = Lubricant(**m["lubricant"])
    assert ModelOptions(**m) == ModelOptions()
    assert Spall(**DefectConfig().model_dump()) == Spall()


def test_axis_names():
    assert axis_paths("speed_rpm") == ("operating.speed_rpm",)
    assert axis_paths("angle_deg") == ("defect.angle_deg",)
    assert axis_paths("sensor.angle_deg") == ("sensor.angle_deg",)
    assert axis_paths("variant") == ("model.races", "model.lubrication")
    assert axis_paths("depth_mm,length_mm") == ("defect.depth_mm", "defect.length_mm")
    assert axis_paths("sensor.resonances_hz.1") == ("sensor.resonances_hz.1",)
    assert "grease_film_factor" in ALIASES
    with pytest.raises(UnknownNameError, match="Did you mean 'speed_rpm'"):
        axis_paths("sped_rpm")


# ---- one-line errors naming the field ---------------------------------------------------
def test_impossible_value_names_the_field():
    d = with_(sweep={"method": "random", "samples": 3, "axes": {"speed_rpm": {"low": -5, "high": 10}}})
    assert error(d) == "x.yaml: sweep.axes.speed_rpm.low: Input should be greater than 0"


def test_unknown_key_with_close_match():
    d = with_(operating={"sped_rpm": 3})
    msg = error(d)
    assert msg.startswith("x.yaml: operating.sped_rpm: unknown key; did you mean 'speed_rpm'")
    d = with_(sweep=[{"methd": "grid"}])
    assert "sweep.0.methd: unknown key; did you mean 'method'?" in error(d)


def test_missing_fields_all_reported():
    d = with_()
    del d["name"], d["bearing"]
    assert error(d) == "x.yaml: name: missing field; bearing: missing field"
    d = with_(sweep={"method": "lhs", "samples": 2, "axes": {"load_n": {"low": 1}}})
    assert error(d) == "x.yaml: sweep.axes.load_n.high: missing field"


def test_several_problems_in_one_line():
    d = with_(duration_s=0, fs_hz="fast", defect={"location": "cage"})
    msg = error(d)
    assert msg.count(";") == 2
    assert "duration_s: Input should be greater than 0" in msg
    assert "fs_hz: Input should be a valid number" in msg
    assert "defect.location: Input should be 'outer', 'inner', 'ball' or 'none'" in msg


def test_frbd_dataclass_messages():
    d = with_(defect={"edge_radius_mm": 0.3})
    assert error(d) == ("x.yaml: defect: defect edge_radius_mm 0.3 must be at most half the length (0.2 mm)")
    d = with_(sensor={"resonances_hz": [2000, 4000]})
    assert "sensor: sensor resonances_hz, damping_ratios and weights must have the same length" in error(d)


def test_case_errors_name_block_case_and_values():
    d = with_(sweep=[{"name": "big", "axes": {"length_mm": [0.4, 0.2]}}])
    _, spec = parse(d)
    with pytest.raises(FrbdError) as exc:
        expand(spec)
    assert str(exc.value) == (
        "x.yaml: sweep.0 (big) case 1 (length_mm=0.2): defect edge_radius_mm 0.15 must be at most "
        "half the length (0.1 mm)"
    )


def test_axis_errors():
    d = with_(sweep={"axes": {"sped_rpm": [1], "speed_rpm": {"low": 1, "high": 2}}})
    msg = error(d)
    assert "sweep.axes.sped_rpm: unknown axis 'sped_rpm'. Did you mean 'speed_rpm'" in msg
    assert "sweep.axes.speed_rpm.num: a range in a grid block needs num" in msg
    d = with_(sweep={"axes": {"angle_deg": {"choices": [0, 90]}}})
    assert "choices are drawn in random/lhs blocks" in error(d)
    d = with_(sweep={"method": "lhs", "axes": {"length_mm": {"low": 0.3, "high": 0.5}}})
    assert error(d) == "x.yaml: sweep.samples: a lhs block needs samples"
    d = with_(sweep={"method": "lhs", "samples": 3, "axes": {"location": ["inner"]}})
    assert error(d) == "x.yaml: sweep.axes: a lhs block needs a range or choices axis"
    d = with_(sweep={"axes": {"depth_mm,length_mm": [[0.1, 0.4], [0.2]]}})
    assert (
        error(d)
        == "x.yaml: sweep.axes.depth_mm,length_mm.1: should be a list of 2 values (depth_mm,length_mm)"
    )
    d = with_(sweep={"axes": {"variant": ["flexible_oil"]}})
    assert "sweep.axes.variant.0: Input should be 'flexible_grease'" in error(d)
    d = with_(sweep={"method": "random", "samples": 2, "axes": {"ball_index": {"low": 0, "high": 3}}})
    assert "defect.ball_index is an integer: give a list or choices" in error(d)
    d = with_(sweep={"method": "random", "samples": 2, "axes": {"length_mm": {"low": 0.5, "high": 0.3}}})
    assert "sweep.axes.length_mm: high (0.3) must be greater than low (0.5)" in error(d)
    d = with_(sweep={"axes": {"length_mm": 0.5, "defect.length_mm": [0.6]}})
    assert "sets defect.length_mm, already set by axis 'length_mm'" in error(d)


def test_unknown_bearing_and_bad_yaml(tmp_path):
    assert error(with_(bearing="6205-3RS")).startswith(
        "x.yaml: bearing: unknown bearing '6205-3RS'. Did you mean"
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: t\nbearing: [6205\n", encoding="utf-8")
    with pytest.raises(FrbdError, match=r"bad.yaml: line \d+: not valid YAML"):
        load_config(bad)
    with pytest.raises(FrbdError, match="does not exist"):
        load_config(tmp_path / "none.yaml")


def test_cli_reports_config_errors_in_one_line(tmp_path):
    cfg = tmp_path / "x.yaml"
    cfg.write_text(yaml.safe_dump(with_(operating={"sped_rpm": 3})), encoding="utf-8")
    res = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"frbd: error: {cfg}: operating.sped_rpm: unknown key")
    res = CliRunner().invoke(main, ["sweep", str(cfg), "--out", "o", "--set", "duraton_s=1"])
    assert res.exit_code == 2 and "unknown config key 'duraton_s'. Did you mean 'duration_s'" in res.output
    assert not (tmp_path / "out").exists()


# ---- --set ------------------------------------------------------------------------------
def test_set_parses_yaml_scalars_and_lists():
    _, spec = parse(
        BASE,
        [
            "duration_s=0.25",
            "model.races=rigid",
            "operating.gravity=false",
            "model.dt_s=1e-6",
            "sensor.resonances_hz=[2000, 4000]",
            "sensor.damping_ratios=[0.05, 0.1]",
            "sensor.weights=[1, 0.5]",
            "model.lubricant.grease_film_factor=2",
            "segment_s=null",
        ],
    )
    c = spec.base
    assert spec.duration_s == 0.25 and c.model.races == "rigid" and c.operating.gravity is False
    assert c.model.dt_s == 1e-6 and c.sensor.resonances_hz == (2000.0, 4000.0)
    assert c.model.lubricant.grease_film_factor == 2.0 and spec.segment_s is None


def test_set_axes_and_blocks():
    _, spec = parse(BASE, ["sweep.axes.speed_rpm=[100, 200, 300]", "sweep.axes.location.1=ball"])
    axes = {a.name: a.values for a in spec.blocks[0].axes}
    assert axes == {"speed_rpm": ((100.0,), (200.0,), (300.0,)), "location": (("inner",), ("ball",))}
    d = with_(
        sweep=[
            BASE["sweep"],
            {"name": "b", "method": "lhs", "samples": 4, "axes": {"slip": {"low": 0, "high": 0.02}}},
        ]
    )
    _, spec = parse(d, ["sweep.1.samples=2", "sweep.1.axes.slip.high=0.05", "sweep.0.replicates=3"])
    assert spec.blocks[1].samples == 2 and spec.blocks[1].axes[0].high == 0.05
    assert len(expand(spec)) == 4 * 3 + 2


def test_set_errors():
    assert "unknown config key 'duraton_s'. Did you mean 'duration_s'" in error(BASE, ["duraton_s=1"])
    assert "Did you mean 'grease_film_factor'" in error(BASE, ["model.lubricant.grease_film=2"])
    assert error(BASE, ["duration_s"]) == "--set expects KEY=VALUE, got 'duration_s'"
    assert "unknown axis 'sped_rpm'" in error(BASE, ["sweep.axes.sped_rpm=[1]"])
    msg = error(BASE, ["operating.speed_rpm=1000"])
    assert msg.startswith(
        "--set operating.speed_rpm has no effect: operating.speed_rpm is swept by axis 'speed_rpm'"
    )
    d = with_(sweep=[BASE["sweep"]])
    assert "is not an index of the 1 blocks" in error(d, ["sweep.3.samples=2"])
    assert error(BASE, ["duration_s=-1"]) == "x.yaml: duration_s: Input should be greater than 0"


def test_apply_overrides_does_not_touch_the_input():
    raw = yaml.safe_load(yaml.safe_dump(BASE))
    out, touched = apply_overrides(raw, ["operating.load_n=80", "fs_hz=48000"])
    assert raw == BASE and out["operating"] == {"load_n": 80} and out["fs_hz"] == 48000
    assert touched == ["operating.load_n"]


# ---- the hash -----------------------------------------------------------------------------
def test_hash_is_canonical(tmp_path):
    a = tmp_path / "a.yaml"
    b = tmp_path / "b.yaml"
    a.write_text(yaml.safe_dump(BASE, sort_keys=True), encoding="utf-8")
    explicit = with_(fs_hz=12000.0, seed=0, description="other words", operating={"slip": 0.01})
    b.write_text("# a comment\n" + yaml.safe_dump(explicit, sort_keys=False, indent=4), encoding="utf-8")
    assert load_config(a)[1].config_sha256 == load_config(b)[1].config_sha256
    sha = load_config(a)[1].config_sha256
    for change in (["seed=1"], ["fs_hz=24000"], ["name=u"], ["rig.shaft_mass_kg=2"], ["part_size=5"]):
        assert load_config(a, change)[1].config_sha256 != sha, change
    assert load_config(a, ["bearing=6203-2RS"])[1].config_sha256 != sha


def test_v2_model_options_keep_existing_hashes_and_change_them_when_set():
    """The simulator v2 options joined the config after corpora were built: left at their
    defaults they stay out of the hash (so every existing config keeps its hash and its seeds);
    set, they change it and reach the simulations."""
    sha = parse(BASE)[1].config_sha256
    # the hash of BASE before the v2 options joined the config (commit b6f603f)
    assert sha == "0c2cb1c25d7ecbfbfb8e28e9ca6a96704b2491c6fd2aff56c6ed38c79f07c798"
    explicit = ["model.multirate=false", "model.cage=kinematic", "model.ball_mass=false"]
    explicit += ["model.unbalance_grade_mm_s=0", "rig.shaft_support_stiffness_n_m=0"]
    assert parse(BASE, explicit)[1].config_sha256 == sha
    for change in (
        "model.multirate=true",
        "model.ball_mass=true",
        "model.unbalance_grade_mm_s=6.3",
        "model.unbalance_mass_kg=5",
        "model.runout_um=2",
        "model.cage=traction",
        "model.traction_limit=0.05",
        "model.traction_slip_scale=0.01",
        "rig.shaft_support_stiffness_n_m=1e7",
    ):
        assert parse(BASE, [change])[1].config_sha256 != sha, change
    v2 = ["model.multirate=true", "model.unbalance_grade_mm_s=6.3", "model.cage=traction"]
    v2 += ["model.ball_mass=true"]
    spec = parse(BASE, v2)[1]
    assert {s.case.model for s in expand(spec)} == {ModelOptions.v2(ball_mass=True)}
    assert spec.config["model"]["ball_mass"] is True and spec.config["model"]["cage"] == "traction"
    assert "model.cage" in error(BASE, ["model.cage=floating"])
    assert "model.runout_um" in error(BASE, ["model.runout_um=-1"])
