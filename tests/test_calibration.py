"""frbd calibrate: transfer path and background of a machine from its recordings (issue 5)."""

from pathlib import Path

import numpy as np
import pytest
import scipy.signal
import yaml
from click.testing import CliRunner
from conftest import needs_cwru

from frbd_data.bearings import catalogue
from frbd_data.calibration import calibrate, write_fragment
from frbd_data.datasets.config import apply_calibration, load_fragment, parse_config
from frbd_data.errors import FrbdError
from frbd_data.recordings.recording import Recording

ROOT = Path(__file__).resolve().parents[1]
FS = 12_000.0


def _resonant_recording(f0=3200.0, zeta=0.03, rms=0.8, seed=0, n=60_000) -> Recording:
    """White noise through a mount resonance (known f0, zeta) plus a weak white floor."""
    rng = np.random.default_rng(seed)
    wn = 2 * FS * np.tan(np.pi * f0 / FS)  # prewarped: the digital resonance is at f0
    b, a = scipy.signal.bilinear([2 * zeta * wn, wn * wn], [1, 2 * zeta * wn, wn * wn], fs=FS)
    x = scipy.signal.lfilter(b, a, rng.normal(size=n)) + 0.05 * rng.normal(size=n)
    x *= rms / np.sqrt(np.mean(x**2))
    return Recording(signal=x, fs_hz=FS, speed_rpm=1797, bearing=catalogue("6205-2RS"), unit="m/s^2",
                     fault_type="normal", recording_id="synthetic/healthy")  # fmt: skip


def test_finds_resonance_damping_and_level():
    cal = calibrate(_resonant_recording(), n_resonances=1, reference=False)
    assert cal.background_rms_m_s2 == pytest.approx(0.8, rel=1e-6)
    assert cal.resonances_hz[0] == pytest.approx(3200, rel=0.03)
    # half-power width of a 0.03 resonance, read on 62.5 Hz bands: right to within a factor 1.6
    assert 0.03 / 1.6 < cal.damping_ratios[0] < 0.03 * 1.6
    assert cal.weights == (1.0,)
    # the background shape peaks at the resonance
    assert cal.noise_shape_hz[int(np.argmax(cal.noise_shape_db))] == pytest.approx(3200, rel=0.03)
    assert max(cal.noise_shape_db) == 0.0


def test_reference_fault_sets_the_gain_axis():
    cal = calibrate(_resonant_recording(), n_resonances=1, fault_to_background_db=(-6, 20))
    lo, hi = cal.gain_range
    assert hi / lo == pytest.approx(10 ** (26 / 20), rel=1e-9)
    # at the geometric centre of the axis the reference fault is +7 dB above the background
    r = cal.reference_response_rms_m_s2
    assert r > 0 and np.sqrt(lo * hi) * r / cal.background_rms_m_s2 == pytest.approx(10 ** (7 / 20), rel=1e-9)
    frag = cal.to_fragment()
    assert frag["axes"]["gain"]["scale"] == "log"
    assert set(frag["drop_axes"]) == {"resonance_hz", "noise_std_m_s2", "gain"}


def test_fragment_merges_into_a_sweep_config(tmp_path):
    cal = calibrate(_resonant_recording(), n_resonances=1)
    path = write_fragment(cal, tmp_path / "cal.yaml")
    with pytest.raises(FrbdError, match="exists"):
        write_fragment(cal, path)
    frag = load_fragment(path)
    raw = yaml.safe_load((ROOT / "configs" / "cwru_like.yaml").read_text())
    merged = apply_calibration(raw, frag)
    assert "resonance_hz" in raw["sweep"][0]["axes"]  # the input is not modified
    for block in merged["sweep"]:
        assert "resonance_hz" not in block["axes"] and "gain" in block["axes"]
        assert (
            block["axes"]["noise_std_m_s2"]["low"]
            < cal.background_rms_m_s2
            < block["axes"]["noise_std_m_s2"]["high"]
        )
    assert merged["sensor"]["angle_deg"] == 180  # the config's own sensor fields stay
    assert merged["sensor"]["resonances_hz"] == [pytest.approx(cal.resonances_hz[0], rel=1e-4)]
    small = [f"sweep.{i}.samples=2" for i in range(4)]
    _, spec = parse_config(merged, source="merged", overrides=small)
    assert spec.name == "cwru_like"


def test_calibrated_healthy_simulation_looks_like_the_recording():
    from frbd_data.physics.simulator import Operating, Sensor, simulate

    rec = _resonant_recording(seed=1)
    cal = calibrate(rec, n_resonances=1)
    s = cal.to_fragment()["sensor"]
    gain = float(np.sqrt(np.prod(cal.gain_range)))  # the centre of the gain axis
    sensor = Sensor(gain=gain, **{k: tuple(v) if isinstance(v, list) else v for k, v in s.items()})
    x = simulate(
        "6205-2RS", Operating(speed_rpm=1797), None, duration_s=2.0, fs_hz=FS, seed=0, sensor=sensor
    ).acceleration
    assert np.sqrt(np.mean(x**2)) == pytest.approx(0.8, rel=0.05)
    f, p_sim = scipy.signal.welch(x, fs=FS, nperseg=1024)
    _, p_rec = scipy.signal.welch(rec.signal, fs=FS, nperseg=1024)
    assert f[np.argmax(p_sim)] == pytest.approx(f[np.argmax(p_rec)], rel=0.05)
    # band levels agree within 3 dB where the recording has energy
    band = (f > 1000) & (f < 5500)
    err = 10 * np.log10(p_sim[band] / p_rec[band])
    assert np.median(np.abs(err)) < 3.0


def test_config_calibration_key_and_bad_input(tmp_path):
    from frbd_data.datasets.config import load_config

    cal = calibrate(_resonant_recording(), n_resonances=1)
    write_fragment(cal, tmp_path / "machine.yaml")
    cfg = (ROOT / "configs" / "cwru_like.yaml").read_text() + "\ncalibration: machine.yaml\n"
    (tmp_path / "sweep.yaml").write_text(cfg)
    _, spec = load_config(tmp_path / "sweep.yaml")
    _, plain = load_config(ROOT / "configs" / "cwru_like.yaml")
    assert spec.name == plain.name == "cwru_like"
    assert spec.description == plain.description + " [calibrated to synthetic/healthy]"
    assert spec.config_sha256 != plain.config_sha256  # a calibrated corpus is another corpus
    # the key merges the fragment as apply_calibration does: its resonance, gain and noise axes
    assert spec.config["sensor"]["resonances_hz"] == [pytest.approx(cal.resonances_hz[0], rel=1e-4)]
    assert spec.config["sensor"]["noise_std_m_s2"] == pytest.approx(cal.background_rms_m_s2, rel=1e-4)
    gain = load_fragment(tmp_path / "machine.yaml")["axes"]["gain"]
    for block, before in zip(spec.blocks, plain.blocks, strict=True):
        axes = {a.name: a for a in block.axes}
        assert "resonance_hz" in {a.name for a in before.axes} and "resonance_hz" not in axes
        assert (axes["gain"].low, axes["gain"].high) == (gain["low"], gain["high"])
    (tmp_path / "bad.yaml").write_text("sensor: {noise_std_m_s2: 1}\nwhatever: 1\n")
    with pytest.raises(KeyError, match="whatever"):
        load_fragment(tmp_path / "bad.yaml")
    with pytest.raises(FrbdError, match="does not exist"):
        load_fragment(tmp_path / "missing.yaml")
    with pytest.raises(FrbdError, match="at least one"):
        calibrate([])
    with pytest.raises(FrbdError, match="not an acceleration"):
        calibrate(Recording(signal=np.ones(12_000) + np.arange(12_000) % 3, fs_hz=FS, speed_rpm=1797,
                            bearing=catalogue("6205-2RS"), unit="V", fault_type="normal"))  # fmt: skip


@needs_cwru(97)
def test_cli_calibrate_cwru_healthy(cwru_dir, tmp_path):
    from frbd_data.cli import main

    out = tmp_path / "cwru.yaml"
    args = ["calibrate", str(cwru_dir / "97.mat"), "--target-fs", "12000", "--out", str(out)]
    res = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "fit.png")])
    assert res.exit_code == 0, res.output
    assert "resonance" in res.output and out.is_file() and (tmp_path / "fit.png").stat().st_size > 10_000
    frag = load_fragment(out)
    src = frag["calibration"]["sources"][0]
    assert src["file"] == "97.mat" and len(src["sha256"]) == 64
    # the background level is the RMS of the healthy DE record at 12 kHz (0.0707 g = 0.693 m/s^2)
    from frbd_data.recordings.loaders import load_cwru

    x = load_cwru(cwru_dir / "97.mat").resample(12_000).signal
    assert frag["sensor"]["noise_std_m_s2"] == pytest.approx(9.80665 * np.std(x), rel=1e-4)
    assert all(1000 <= f <= 5400 for f in frag["sensor"]["resonances_hz"])
    again = CliRunner().invoke(main, ["calibrate", str(cwru_dir / "97.mat"), "--out", str(out)])
    assert again.exit_code == 2 and "exists" in again.output
    missing = CliRunner().invoke(
        main, ["calibrate", str(tmp_path / "nope.mat"), "--out", str(tmp_path / "x.yaml")]
    )
    assert missing.exit_code == 2 and "does not exist" in missing.output and "Traceback" not in missing.output


def test_shipped_rig_config_and_calibration_build():
    from frbd_data.datasets.config import load_config
    from frbd_data.datasets.sweep import expand

    _, spec = load_config(
        ROOT / "configs" / "cwru_rig.yaml", calibration=ROOT / "configs" / "cwru_calibration.yaml"
    )
    sims = expand(spec)
    assert len(sims) == 1000
    frag = load_fragment(ROOT / "configs" / "cwru_calibration.yaml")
    assert frag["calibration"]["sources"][0]["file"] == "97.mat"
    lo, hi = frag["axes"]["gain"]["low"], frag["axes"]["gain"]["high"]
    for block in spec.blocks:
        names = {a.name for a in block.axes}
        assert {"gain", "noise_std_m_s2", "axial_load_n"} <= names and "resonance_hz" not in names
    for sim in sims[::97]:
        assert sim.case.sensor.resonances_hz == tuple(frag["sensor"]["resonances_hz"])
        assert lo <= sim.case.sensor.gain <= hi
        assert 50 <= sim.case.operating.axial_load_n <= 300


def test_part_uses_only_that_part_of_each_recording():
    rec = _resonant_recording(n=60_000)
    half = calibrate(rec, n_resonances=1, reference=False, part=(0.0, 0.5))
    x = rec.signal[:30_000]
    assert half.background_rms_m_s2 == pytest.approx(float(np.std(x)), rel=1e-9)
    assert half.sources[0]["part"] == [0.0, 0.5]
    assert half.to_fragment()["calibration"]["part"] == [0.0, 0.5]
    other = calibrate(rec, n_resonances=1, reference=False, part=(0.5, 1.0))
    assert other.background_rms_m_s2 == pytest.approx(float(np.std(rec.signal[30_000:])), rel=1e-9)
    assert "part" not in calibrate(rec, n_resonances=1, reference=False).sources[0]
    for bad in ((0.5, 0.5), (-0.1, 0.5), (0.2, 1.5)):
        with pytest.raises(FrbdError, match="part must be"):
            calibrate(rec, part=bad)


def test_randomise_writes_transfer_path_axes_around_the_fit(tmp_path):
    from frbd_data.calibration import RANDOMISE_SPREADS
    from frbd_data.datasets.sweep import expand

    cal = calibrate(_resonant_recording(), n_resonances=1, randomise=True)
    axes = cal.to_fragment()["axes"]
    f0, z0, w0 = cal.resonances_hz[0], cal.damping_ratios[0], cal.weights[0]
    s = RANDOMISE_SPREADS
    assert axes["sensor.resonances_hz.0"]["low"] == pytest.approx(f0 / s["resonances_hz"], rel=1e-4)
    assert axes["sensor.resonances_hz.0"]["high"] == pytest.approx(f0 * s["resonances_hz"], rel=1e-4)
    assert axes["sensor.damping_ratios.0"]["low"] == pytest.approx(z0 / s["damping_ratios"], rel=1e-4)
    assert axes["sensor.weights.0"]["high"] == pytest.approx(w0 * s["weights"], rel=1e-4)
    assert (
        "sensor.resonances_hz.0" not in calibrate(_resonant_recording(), n_resonances=1).to_fragment()["axes"]
    )
    # merged into a sweep, every simulated case draws its own transfer path inside those ranges
    raw = yaml.safe_load((ROOT / "configs" / "cwru_dr.yaml").read_text())
    merged = apply_calibration(raw, write_fragment(cal, tmp_path / "dr.yaml"))
    _, spec = parse_config(merged, source="merged", overrides=[f"sweep.{i}.samples=5" for i in range(4)])
    freqs = [sim.case.sensor.resonances_hz[0] for sim in expand(spec)]
    assert len(set(freqs)) == len(freqs) == 20
    assert all(f0 / 1.25 * 0.9999 <= f <= f0 * 1.25 * 1.0001 for f in freqs)


def test_shipped_domain_randomised_fragments_are_from_the_first_half_of_97():
    """configs/cwru_dr_calibration_{de,fe}.yaml: `frbd calibrate 97.mat --channel DE|FE --part 0 0.5
    --randomise`: the healthy record's first half only; its second half is the benchmark's normal test."""
    for ch in ("de", "fe"):
        frag = load_fragment(ROOT / "configs" / f"cwru_dr_calibration_{ch}.yaml")
        (src,) = frag["calibration"]["sources"]
        assert src["file"] == "97.mat" and src["part"] == [0.0, 0.5]
        assert src["recording_id"] == f"cwru/97/{ch.upper()}"
        assert any(k.startswith("sensor.resonances_hz.") for k in frag["axes"])
        assert {"sensor.noise_tilt_db_per_octave", "sensor.noise_ripple_db.8"} <= set(frag["axes"])


def test_randomise_background_shape_tilt_and_ripple_axes(tmp_path):
    """--randomise also randomises the background spectrum's shape: a tilt (dB/octave above 1 kHz)
    and a smooth ripple (one knot per octave), each within RANDOMISE_BACKGROUND, seeded."""
    from frbd_data.calibration import RANDOMISE_BACKGROUND
    from frbd_data.datasets.sweep import expand

    cal = calibrate(_resonant_recording(), n_resonances=1, randomise=True)
    frag = cal.to_fragment()
    tilt, ripple = RANDOMISE_BACKGROUND["noise_tilt_db_per_octave"], RANDOMISE_BACKGROUND["noise_ripple_db"]
    k = cal.n_ripple_knots
    assert k == round(np.log2(cal.noise_shape_hz[-1] / cal.noise_shape_hz[0])) + 1
    assert frag["axes"]["sensor.noise_tilt_db_per_octave"] == {"low": -tilt, "high": tilt}
    assert [frag["axes"][f"sensor.noise_ripple_db.{i}"]["high"] for i in range(k)] == [ripple] * k
    assert frag["sensor"]["noise_ripple_db"] == [0.0] * k
    assert frag["calibration"]["randomise_background"] == RANDOMISE_BACKGROUND
    plain = calibrate(_resonant_recording(), n_resonances=1).to_fragment()
    assert not any("noise_tilt" in a or "noise_ripple" in a for a in plain["axes"])
    assert "noise_ripple_db" not in plain["sensor"] and "randomise_background" not in plain["calibration"]

    raw = yaml.safe_load((ROOT / "configs" / "cwru_dr.yaml").read_text())
    merged = apply_calibration(raw, write_fragment(cal, tmp_path / "dr.yaml"))
    over = [f"sweep.{i}.samples=5" for i in range(4)]

    def draws():
        _, spec = parse_config(merged, source="merged", overrides=over)
        return [(s.case.sensor.noise_tilt_db_per_octave, s.case.sensor.noise_ripple_db) for s in expand(spec)]

    got = draws()
    assert got == draws()  # seeded: the same corpus every time
    tilts = [t for t, _ in got]
    assert len(set(tilts)) == 20 and all(-tilt <= t <= tilt for t in tilts)
    assert min(tilts) < -tilt / 2 and max(tilts) > tilt / 2  # the range is covered (lhs)
    assert all(len(r) == k and all(-ripple <= v <= ripple for v in r) for _, r in got)


def test_background_tilt_and_ripple_shape_the_noise_spectrum():
    from frbd_data.physics.simulator import Sensor, _noise, noise_shape_perturbation_db

    hz = tuple(np.linspace(31.25, 5968.75, 96))
    db = tuple(np.random.default_rng(1).normal(0, 3, 96))
    base = Sensor(noise_shape_hz=hz, noise_shape_db=db, noise_std_m_s2=0.7)
    tilted = Sensor(noise_shape_hz=hz, noise_shape_db=db, noise_std_m_s2=0.7, noise_tilt_db_per_octave=1.5)
    f = np.array([100.0, 1000.0, 2000.0, 4000.0])
    assert noise_shape_perturbation_db(tilted, f) == pytest.approx([0.0, 0.0, 1.5, 3.0])
    rip = Sensor(noise_shape_hz=hz, noise_shape_db=db, noise_ripple_db=(1.0, -2.0, 3.0))
    mid = 31.25 * np.sqrt(5968.75 / 31.25)  # the middle knot, in log-frequency
    assert noise_shape_perturbation_db(rip, [31.25, mid, 5968.75, 9000.0]) == pytest.approx([1, -2, 3, 3])
    # the noise: same white draw, its spectrum changed by exactly the perturbation (then rescaled)
    n = 12_000
    x0 = _noise(np.random.default_rng(0), base, n, 12_000.0)
    x1 = _noise(np.random.default_rng(0), tilted, n, 12_000.0)
    assert np.sqrt(np.mean(x1**2)) == pytest.approx(0.7, rel=1e-9)
    fr = np.fft.rfftfreq(n, 1 / 12_000.0)
    ratio_db = 20 * np.log10(np.abs(np.fft.rfft(x1))[1:] / np.abs(np.fft.rfft(x0))[1:])
    expect = noise_shape_perturbation_db(tilted, fr[1:])
    assert np.ptp(ratio_db - expect) < 1e-6  # a constant: the RMS rescaling
    # off: zero tilt and an all-zero ripple give the measured shape's noise bit for bit
    zeros = Sensor(noise_shape_hz=hz, noise_shape_db=db, noise_std_m_s2=0.7, noise_ripple_db=(0.0,) * 9)
    assert np.array_equal(_noise(np.random.default_rng(0), zeros, n, 12_000.0), x0)
    with pytest.raises(FrbdError, match="give a noise shape"):
        Sensor(noise_tilt_db_per_octave=1.0)
    with pytest.raises(FrbdError, match="at least 2 knot"):
        Sensor(noise_shape_hz=hz, noise_shape_db=db, noise_ripple_db=(1.0,))


def test_configs_without_background_randomisation_keep_their_hash():
    """The new sensor fields are left out of the config hash at their defaults: a corpus that does
    not use them keeps its seeds and signals (hash of configs/cwru_dr.yaml as before the change)."""
    from frbd_data.datasets.config import load_config

    _, spec = load_config(ROOT / "configs" / "cwru_dr.yaml")
    assert spec.config_sha256 == "7ea09f4ad03c31dd17fb614d5586fb97f62cac6f8dfbc9cc86926428cc603d7d"
    assert "noise_ripple_db" not in spec.config["sensor"]


def test_cli_calibrate_background_writes_the_recording_into_the_fragment(tmp_path):
    """--background: the fragment names the recording (relative to the fragment), its part and
    checksum; a sweep merged with it reads that file as its recorded background, wherever the
    fragment is merged from; more than one recording is a one-line error."""
    from frbd_data.cli import main
    from frbd_data.recordings.loaders import file_sha256

    rng = np.random.default_rng(1)
    data = tmp_path / "data"
    data.mkdir()
    for name in ("a", "b"):
        np.save(data / f"{name}.npy", 0.05 * rng.normal(size=24000) + 0.02 * np.sin(np.arange(24000) * 0.3))
    frag = tmp_path / "frags" / "machine.yaml"
    frag.parent.mkdir()
    args = ["calibrate", str(data / "a.npy"), "--fs", "12000", "--rpm", "1797", "--bearing", "6205-2RS"]
    res = CliRunner().invoke(main, [*args, "--part", "0", "0.5", "--background", "--out", str(frag)])
    assert res.exit_code == 0, res.output
    bg = load_fragment(frag)["background"]
    assert bg == {
        "file": "../data/a.npy",
        "channel": "auto",
        "part": [0.0, 0.5],
        "sha256": file_sha256(data / "a.npy"),
        "fs_hz": 12000.0,
        "unit": "g",
    }
    raw = {"name": "t", "bearing": "6205-2RS", "duration_s": 0.1, "sweep": {"axes": {"location": ["none"]}}}
    _, spec = parse_config(apply_calibration(raw, frag), base_dir=tmp_path / "elsewhere")
    assert spec.background.path == str((data / "a.npy").resolve()) and spec.background.part == (0.0, 0.5)
    x = spec.background.signal(12000.0)
    assert len(x) == 12000 and abs(float(np.mean(x))) < 1e-12
    two = CliRunner().invoke(
        main, [*args[:2], str(data / "b.npy"), *args[2:], "--background", "--out", str(tmp_path / "two.yaml")]
    )
    assert two.exit_code == 2 and "--background takes exactly one usable recording, got 2" in two.output
    assert "Traceback" not in two.output and not (tmp_path / "two.yaml").exists()
