"""A recorded background in place of the synthetic noise (issue 12): the simulator's
``recorded_noise`` against a slow reference, a sweep config's ``background`` section (path out of
the hash, checksum checked, one-line errors) and a sweep that uses it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from frbd_data import FrbdError, Sensor, simulate
from frbd_data.datasets.config import parse_config
from frbd_data.datasets.sweep import run_sweep
from frbd_data.physics.simulator import noise_shape_perturbation_db, recorded_noise

FS = 12_000.0


def _background(n=6000, seed=3):
    """A background with a shaft line, a tone and bursts, in g (a generic NPY file's default unit)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    x = 0.05 * np.sin(2 * np.pi * 29.9 * t) + 0.02 * np.sin(2 * np.pi * 1210 * t) + 0.01 * rng.normal(size=n)
    x[::997] += 0.3
    return x


def _reference(rng, sensor, n, bg):
    """``recorded_noise`` written the slow way: one sample at a time from the drawn offset."""
    off = int(rng.integers(0, len(bg)))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    x = np.array([sign * bg[(off + i) % len(bg)] for i in range(n)])
    if sensor.noise_tilt_db_per_octave or sensor.noise_ripple_db:
        f = np.fft.rfftfreq(n, 1 / FS)
        x = np.fft.irfft(np.fft.rfft(x) * 10 ** (noise_shape_perturbation_db(sensor, f) / 20), n)
    x = x - x.mean()
    return x * sensor.noise_std_m_s2 / np.sqrt(np.mean(x**2))


@pytest.mark.parametrize("n", [1000, 15000])  # shorter than the background, and wrapping round
def test_recorded_noise_matches_the_slow_reference(n):
    bg = _background()
    hz = (0.0, 1000.0, 6000.0)
    for sensor in (
        Sensor(noise_std_m_s2=0.7),
        Sensor(
            noise_std_m_s2=0.7,
            noise_shape_hz=hz,
            noise_shape_db=(0, -3, -6),
            noise_tilt_db_per_octave=1.5,
            noise_ripple_db=(1.0, -2.0, 0.5),
        ),
    ):
        got = recorded_noise(np.random.default_rng(5), sensor, n, FS, bg)
        want = _reference(np.random.default_rng(5), sensor, n, bg)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        assert np.sqrt(np.mean(got**2)) == pytest.approx(0.7, rel=1e-12)
        assert abs(got.mean()) < 1e-12


def test_recorded_noise_is_a_segment_of_the_recording():
    bg = _background()
    x = recorded_noise(np.random.default_rng(0), Sensor(noise_std_m_s2=1.0), 500, FS, bg)
    idx = (np.arange(len(bg))[:, None] + np.arange(500)[None, :]) % len(bg)
    corr = np.array([np.corrcoef(x, bg[row])[0, 1] for row in idx])
    assert np.max(np.abs(corr)) == pytest.approx(1.0, abs=1e-12)  # a run of it, either polarity
    assert np.sum(np.abs(corr) > 0.999) == 1


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.ones((3, 4)), "1-D array"),
        (np.array([1.0]), "at least 2 samples"),
        (np.array([0.0, np.nan, 1.0]), "NaN or infinite"),
        (np.full(100, 2.0), "constant"),
    ],
)
def test_recorded_noise_refuses_bad_backgrounds(bad, match):
    with pytest.raises(FrbdError, match=match):
        recorded_noise(np.random.default_rng(0), Sensor(), 50, FS, bad)


def test_simulate_with_a_background_is_reproducible_and_only_changes_the_noise():
    bg = 9.80665 * _background()
    sensor = Sensor(noise_std_m_s2=0.5)
    a = simulate("6205-2RS", duration_s=0.2, seed=4, sensor=sensor, background=bg).acceleration
    b = simulate("6205-2RS", duration_s=0.2, seed=4, sensor=sensor, background=bg).acceleration
    synthetic = simulate("6205-2RS", duration_s=0.2, seed=4, sensor=sensor).acceleration
    clean = simulate("6205-2RS", duration_s=0.2, seed=4, sensor=Sensor(noise_std_m_s2=0.0)).acceleration
    assert np.array_equal(a, b)
    assert not np.allclose(a, synthetic)
    added = a - clean
    assert np.sqrt(np.mean(added**2)) == pytest.approx(0.5, rel=1e-9)
    quiet = simulate("6205-2RS", duration_s=0.2, seed=4, sensor=Sensor(noise_std_m_s2=0.0), background=bg)
    assert np.array_equal(quiet.acceleration, clean)  # no noise level, no background


# ---- the sweep config's background section -------------------------------------------------
def _config(background, **changes):
    cfg = {
        "name": "bg",
        "bearing": "6205-2RS",
        "duration_s": 0.1,
        "sensor": {"noise_std_m_s2": 0.4},
        "background": background,
        "sweep": {"axes": {"location": ["none", "outer"], "speed_rpm": [1797]}},
    }
    return {**cfg, **changes}


@pytest.fixture
def npy(tmp_path) -> Path:
    p = tmp_path / "healthy.npy"
    np.save(p, _background(12000))
    return p


def test_the_background_path_is_not_in_the_hash_but_its_content_is(npy, tmp_path):
    bg = {"file": str(npy), "fs_hz": FS, "part": [0.0, 0.5]}
    _, spec = parse_config(_config(bg))
    moved = tmp_path / "elsewhere" / "copy.npy"
    moved.parent.mkdir()
    shutil.copy(npy, moved)
    _, spec2 = parse_config(_config({**bg, "file": str(moved)}))
    assert spec2.config_sha256 == spec.config_sha256
    assert spec.config["background"]["sha256"] == spec.background.sha256
    _, no_bg = parse_config({k: v for k, v in _config(bg).items() if k != "background"})
    assert "background" not in no_bg.config and no_bg.config_sha256 != spec.config_sha256
    _, other_part = parse_config(_config({**bg, "part": [0.5, 1.0]}))
    assert other_part.config_sha256 != spec.config_sha256
    np.save(moved, 2 * _background(12000))
    _, changed = parse_config(_config({**bg, "file": str(moved)}))
    assert changed.config_sha256 != spec.config_sha256
    # relative to the config's folder
    _, rel = parse_config(_config({**bg, "file": "healthy.npy"}), base_dir=npy.parent)
    assert rel.config_sha256 == spec.config_sha256


@pytest.mark.parametrize(
    "change, match",
    [
        ({"file": "missing.npy"}, "background.file: recording 'missing.npy' does not exist"),
        ({"sha256": "0" * 64}, "background.sha256: 'healthy.npy' has sha256"),
        ({"part": [0.6, 0.2]}, "background.part"),
        ({"part": [0.0, 0.01]}, "too short"),
        ({"fs_hz": None}, "fs_hz"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_bad_background_sections_are_one_line_errors(npy, change, match):
    bg = {"file": str(npy), "fs_hz": FS, **change}
    with pytest.raises(FrbdError, match=match) as err:
        parse_config(_config(bg), source="t.yaml")
    assert "\n" not in str(err.value)


def test_a_sweep_with_a_recorded_background(npy, tmp_path):
    bg = {"file": "healthy.npy", "fs_hz": FS, "part": [0.0, 0.5]}
    cfg = tmp_path / "bg.yaml"
    cfg.write_text(yaml.safe_dump(_config(bg)), encoding="utf-8")
    out = tmp_path / "out"
    report = run_sweep(cfg, out, workers=1)
    assert report.status == "written" and report.n_signals == 2
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    recorded = manifest["frbd"]["config"]["background"]
    assert recorded["sha256"] and recorded["part"] == [0.0, 0.5]
    # the same bits by two workers, and from the Python API with the same background
    out2 = tmp_path / "out2"
    run_sweep(cfg, out2, workers=2)
    from frbd_data.datasets.store import open_dataset

    a, b = open_dataset(out), open_dataset(out2)
    for i in range(2):
        assert np.array_equal(a.signal(i), b.signal(i))


# ---- twins: a corpus and its recorded-background twin from one integration -----------------
def test_twin_backgrounds_are_the_separate_simulations_bit_for_bit():
    bg = 9.80665 * _background()
    args = dict(duration_s=0.2, seed=4)
    sensors = (Sensor(noise_std_m_s2=0.5), Sensor(noise_std_m_s2=0.5, unit="g"), Sensor(noise_std_m_s2=0))
    for sensor in sensors:
        synthetic = simulate("6205-2RS", sensor=sensor, **args).acceleration
        recorded = simulate("6205-2RS", sensor=sensor, background=bg, **args).acceleration
        both = simulate("6205-2RS", sensor=sensor, twin_backgrounds=(bg, None), **args)
        assert np.array_equal(both.acceleration, synthetic)
        assert np.array_equal(both.twins[0], recorded) and np.array_equal(both.twins[1], synthetic)
        back = simulate("6205-2RS", sensor=sensor, background=bg, twin_backgrounds=(None,), **args)
        assert np.array_equal(back.acceleration, recorded) and np.array_equal(back.twins[0], synthetic)
    assert simulate("6205-2RS", **args).twins == ()


def _contents(path):
    from frbd_data.datasets.store import open_dataset, verify

    assert verify(path).ok
    man = json.loads((path / "manifest.json").read_text(encoding="utf-8"))
    ds = open_dataset(path)
    return (
        man["content_hash"],
        man["frbd"]["metadata_sha256"],
        [ds.signal(i).tobytes() for i in range(len(ds))],
    )


def test_a_sweep_and_its_twin_are_the_two_separate_sweeps(npy, tmp_path):
    bg = {"file": str(npy), "fs_hz": FS, "part": [0.0, 0.5]}
    _, plain = parse_config(_config(None))
    _, recorded = parse_config(_config(bg))
    run_sweep(plain, tmp_path / "plain", workers=1)
    run_sweep(recorded, tmp_path / "recorded", workers=1)
    report = run_sweep(plain, tmp_path / "p2", workers=2, twins=[(recorded, tmp_path / "r2")])
    assert report.status == "written" and [t.status for t in report.twins] == ["written"]
    assert _contents(tmp_path / "p2") == _contents(tmp_path / "plain")
    assert _contents(tmp_path / "r2") == _contents(tmp_path / "recorded")
    assert _contents(tmp_path / "r2") != _contents(tmp_path / "p2")
    # done: nothing to simulate; the twin lost: it alone is missing, written again, the same bits
    again = run_sweep(plain, tmp_path / "p2", workers=1, twins=[(recorded, tmp_path / "r2")])
    assert again.status == "complete" and again.twins[0].status == "complete"
    shutil.rmtree(tmp_path / "r2")
    redo = run_sweep(plain, tmp_path / "p2", workers=1, twins=[(recorded, tmp_path / "r2")])
    assert redo.status == "complete" and redo.twins[0].status == "written"
    assert redo.twins[0].parts_written == redo.n_parts
    assert _contents(tmp_path / "r2") == _contents(tmp_path / "recorded")
    assert _contents(tmp_path / "p2") == _contents(tmp_path / "plain")


def test_a_twin_must_differ_only_by_its_background(npy, tmp_path):
    bg = {"file": str(npy), "fs_hz": FS}
    _, plain = parse_config(_config(None))
    _, longer = parse_config(_config(bg, duration_s=0.2))
    with pytest.raises(FrbdError, match="only by its background section; it differs in duration_s"):
        run_sweep(plain, tmp_path / "a", workers=1, twins=[(longer, tmp_path / "b")])
    with pytest.raises(FrbdError, match="one output folder each"):
        run_sweep(plain, tmp_path / "a", workers=1, twins=[(plain, tmp_path / "a")])
    assert not (tmp_path / "b").exists()
