"""Loaders: the CWRU table and .mat quirks, MFPT structs, generic files, bad input, real CWRU data.

Synthetic files are written to tmp_path; the real-data tests read ../shared/data/cwru (see
conftest.py) and skip when it is absent. No real data is copied into the repository.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pandas as pd
import pytest
from conftest import cwru_count, cwru_files, needs_cwru
from scipy.io import savemat, wavfile

from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.recordings.loaders import (
    cwru_table,
    load_cwru,
    load_cwru_dir,
    load_generic,
    load_mfpt,
    load_recording,
)
from frbd_data.recordings.recording import segment

RNG = np.random.default_rng(42)
N = 4096


def _sig(n: int = N) -> np.ndarray:
    return RNG.standard_normal(n)


def _write_cwru(path, prefixes=None, channels=("DE", "FE", "BA"), rpm=1790.0, extra=None):
    """A .mat file laid out like CWRU's: X<prefix>_<ch>_time column vectors and X<prefix>RPM."""
    number = int(path.stem)
    prefixes = [f"{number:03d}"] if prefixes is None else prefixes
    data = {}
    for pre in prefixes:
        for ch in channels:
            data[f"X{pre}_{ch}_time"] = _sig()[:, None]
        if rpm is not None:
            data[f"X{pre}RPM"] = np.array([[rpm]])
    data.update(extra or {})
    savemat(path, data)
    return path


# ---- the built-in table ------------------------------------------------------------------
def test_table_has_the_161_official_files():
    t = cwru_table()
    assert len(t) == 161 and t["file_number"].is_unique
    assert (t["fs_hz"] == 48_000).sum() == 56 and (t["fs_hz"] == 12_000).sum() == 105
    groups = t.groupby(["fs_hz", "fault_end"]).size().to_dict()
    assert groups == {(12_000.0, "DE"): 60, (12_000.0, "FE"): 45, (48_000.0, "DE"): 52, (48_000.0, "none"): 4}
    normal = t[t["element"] == "normal"]
    assert normal["file_number"].tolist() == [97, 98, 99, 100]
    for missing in (157, 216, 303, 304, 308, 314):
        assert missing not in t.index
    assert t.loc[309, "label"] == "OR014@3_1" and t.loc[310, "label"] == "OR014@3_0"
    assert t.loc[318, "label"] == "OR021@3_3" and t.loc[217, "label"] == "IR021_3"
    assert t.loc[3005, "fault_size_mm"] == pytest.approx(0.7112)
    # labels are consistent with the other columns
    for _, r in t.iterrows():
        code = {"inner_race": "IR", "rolling_element": "B", "outer_race": "OR", "normal": "Normal"}[r.element]
        assert r.label.startswith(code) and r.label.endswith(f"_{int(r.load_hp)}")
        assert r.rpm == {0: 1797, 1: 1772, 2: 1750, 3: 1730}[int(r.load_hp)]
        assert (r.or_position != "") == (r.element == "outer_race")
        if r.element == "outer_race":
            assert f"@{r.or_position.split(':')[0]}_" in r.label
    # one physical bearing per (end, element, size, position): 4 loads, 12 and 48 kHz together
    assert t.loc[105, "bearing_id"] == t.loc[108, "bearing_id"] == t.loc[109, "bearing_id"] == "cwru/DE/IR007"
    assert t.loc[130, "bearing_id"] != t.loc[144, "bearing_id"]
    assert t.loc[278, "bearing_id"] == "cwru/FE/IR007" and t.loc[97, "bearing_id"] == "cwru/normal"
    assert cwru_table() is not cwru_table()  # copies: callers cannot change the package's table


def test_table_matches_bearing_datasets_table():
    """An independent transcription of the four CWRU pages (bearing-datasets 0.3.0, MIT)."""
    from importlib import resources

    pytest.importorskip("bearing_datasets")
    try:
        ref_file = resources.files("bearing_datasets").joinpath("datasets/cwru/files.csv")
        ref = pd.read_csv(ref_file.open("r", encoding="utf-8"), dtype=str, keep_default_na=False)
    except (FileNotFoundError, ModuleNotFoundError):
        pytest.skip("bearing-datasets ships no CWRU files.csv")
    t = cwru_table().set_index("file")
    assert sorted(ref["file"]) == sorted(t.index)
    for _, r in ref.iterrows():
        ours = t.loc[r.file]
        assert ours.label == r.native_label and ours.fs_hz == float(r.fs)
        assert ours.fault_end == (r.fault_end or "none") and ours.element == (r.sub_element or "normal")
        assert ours.or_position == r.or_position and ours.load_hp == float(r.load_hp)
        assert ours.rpm == float(r.rpm)
        assert ours.fault_size_in == (float(r.fault_size_in) if r.fault_size_in else 0.0)


# ---- CWRU .mat quirks (synthetic) --------------------------------------------------------
def test_cwru_own_prefix_channels_and_measured_speed(tmp_path):
    p = _write_cwru(tmp_path / "130.mat", rpm=1795.0, extra={"i": np.arange(10)[None, :]})
    r = load_cwru(p)
    assert (r.fault_type, r.or_position, r.label, r.fs_hz) == ("outer", "6:00", "OR007@6_0", 12_000.0)
    assert r.speed_rpm == 1795.0 and r.extra["speed_source"] == "measured"
    assert r.bearing.name == "6205-2RS" and r.unit == "g" and r.dataset == "cwru"
    assert r.recording_id == "cwru/130/DE" and r.bearing_id == "cwru/DE/OR007@6"
    assert r.fault_size_mm == pytest.approx(0.1778) and r.load_hp == 0.0
    assert r.fault_location == r.sensor_location == "motor_bearing_de"
    assert r.extra["cwru_variable"] == "X130" and not r.extra["cwru_prefix_fallback"]
    fe = load_cwru(p, "fe")
    assert fe.bearing.name == "6203-2RS" and fe.sensor_location == "motor_bearing_nde"
    assert fe.recording_id == "cwru/130/FE" and fe.bearing_id == r.bearing_id
    ba = load_cwru(p, "BA")
    assert ba.bearing.name == "6205-2RS" and ba.sensor_location == "base"
    assert not np.array_equal(fe.signal, r.signal)


def test_cwru_auto_channel_never_reads_the_label(tmp_path):
    fe_fault = _write_cwru(tmp_path / "294.mat")
    r = load_cwru(fe_fault, "auto")  # a fan-end fault: auto is still the drive-end sensor
    assert r.channel == "DE" and r.bearing.name == "6205-2RS" and r.fault_location == "motor_bearing_nde"
    assert load_cwru(_write_cwru(tmp_path / "105.mat"), "auto").channel == "DE"
    ba = load_cwru(fe_fault, "BA")  # an explicit BA keeps its single-channel meaning: the tested bearing
    assert ba.bearing.name == "6203-2RS"


def test_cwru_machine_has_every_sensor_at_its_bearing(tmp_path):
    from frbd_data.recordings.machine import load_cwru_machine

    for name, end in (("294.mat", "FE"), ("105.mat", "DE")):
        m = load_cwru_machine(_write_cwru(tmp_path / name))
        assert m.channels == ("DE", "FE", "BA") and m.at_bearing == (True, True, False)
        assert [s.bearing.name for s in m.bearing_sensors] == ["6205-2RS", "6203-2RS"]
        assert m.fault_channel == end and m.machine_id == f"cwru/{name[:-4]}"
        other = "DE" if end == "FE" else "FE"
        assert m.truth_for(end) == m.fault_type != "normal" and m.truth_for(other) == "normal"
        assert m.witnesses[0].channel == "BA" and m.witnesses[0].bearing.name == "6205-2RS"


def test_cwru_fallback_prefix_is_recorded(tmp_path):
    # 174.mat holds X173_* arrays
    r = load_cwru(_write_cwru(tmp_path / "174.mat", prefixes=["173"]))
    assert r.extra["cwru_variable"] == "X173" and r.extra["cwru_prefix_fallback"]
    assert r.fs_hz == 48_000.0 and r.label == "IR014_0" and r.extra["speed_source"] == "measured"
    # 3001-3008 hold X048-X059 DE arrays only, and no RPM: nominal speed
    r = load_cwru(_write_cwru(tmp_path / "3002.mat", prefixes=["057"], channels=("DE",), rpm=None))
    assert r.extra["cwru_variable"] == "X057" and r.speed_rpm == 1772.0
    assert r.extra["speed_source"] == "nominal" and r.extra["channels_present"] == ("DE",)
    with pytest.raises(FrbdError, match=r"no FE channel \(X057_FE_time\); channels present: DE"):
        load_cwru(tmp_path / "3002.mat", "FE")


def test_cwru_own_prefix_wins_over_other(tmp_path):
    # 99.mat also holds X098 arrays
    p = _write_cwru(tmp_path / "99.mat", prefixes=["098", "099"], channels=("DE", "FE"))
    r = load_cwru(p)
    assert r.extra["cwru_variable"] == "X099" and r.fault_type == "normal" and r.bearing_id == "cwru/normal"
    assert r.fault_location == "none" and r.fault_size_mm == 0.0
    with pytest.raises(FrbdError, match="no BA channel"):
        load_cwru(p, "BA")


def test_cwru_errors(tmp_path):
    with pytest.raises(FrbdError, match="several other files .*X056, X057"):
        load_cwru(_write_cwru(tmp_path / "3001.mat", prefixes=["056", "057"]))
    savemat(tmp_path / "105.mat", {"foo": np.arange(3.0), "bar": np.ones(2)})
    with pytest.raises(FrbdError, match="no CWRU signal .* variables found: bar, foo"):
        load_cwru(tmp_path / "105.mat")
    with pytest.raises(FrbdError, match="file number 999 is not in the table of the 161"):
        load_cwru(_write_cwru(tmp_path / "999.mat"))
    with pytest.raises(FrbdError, match="cannot tell the CWRU file number of 'IR007_0.mat'"):
        load_cwru(_write_cwru(tmp_path / "106.mat").rename(tmp_path / "IR007_0.mat"))
    r = load_cwru(tmp_path / "IR007_0.mat", file_number=106)
    assert r.label == "IR007_1" and r.extra["cwru_variable"] == "X106"
    with pytest.raises(FrbdError, match="does not exist"):
        load_cwru(tmp_path / "118.mat")
    with pytest.raises(UnknownNameError, match="unknown CWRU channel 'DF'.*Did you mean"):
        load_cwru(_write_cwru(tmp_path / "119.mat"), "DF")
    with pytest.raises(FrbdError, match="speed_rpm"):
        load_cwru(_write_cwru(tmp_path / "120.mat", rpm=0.0))
    savemat(tmp_path / "121.mat", {"X121_DE_time": np.full((100, 1), 0.25), "X121RPM": [[1730.0]]})
    with pytest.raises(FrbdError, match="cwru/121/DE: signal is constant"):
        load_cwru(tmp_path / "121.mat")
    bad = _sig()
    bad[5] = np.nan
    savemat(tmp_path / "122.mat", {"X122_DE_time": bad[:, None]})
    with pytest.raises(FrbdError, match=r"1 of 4096 samples are NaN .*first at sample 5"):
        load_cwru(tmp_path / "122.mat")
    savemat(tmp_path / "123.mat", {"X123_DE_time": np.zeros((0, 1))})
    with pytest.raises(FrbdError, match="empty"):
        load_cwru(tmp_path / "123.mat")


@pytest.mark.parametrize(
    "content", [b"", b"not a mat file at all " * 50, b"MATLAB 5.0 MAT-file" + b"\0" * 20]
)
def test_unreadable_mat_files(tmp_path, content):
    p = tmp_path / "105.mat"
    p.write_bytes(content)
    with pytest.raises(FrbdError, match="cannot read .*105.mat' as a MATLAB .mat file") as info:
        load_cwru(p)
    assert "\n" not in str(info.value)
    with pytest.raises(FrbdError, match="cannot read"):
        load_recording(p)


def test_truncated_mat_file(tmp_path):
    full = _write_cwru(tmp_path / "105.mat")
    raw = full.read_bytes()
    for n in (200, len(raw) // 2, len(raw) - 8):
        p = tmp_path / "trunc" / str(n) / "105.mat"
        p.parent.mkdir(parents=True)
        p.write_bytes(raw[:n])
        with pytest.raises(FrbdError, match="unreadable or truncated"):
            load_cwru(p)


def test_load_cwru_dir_sorts_and_skips_unknown_files(tmp_path):
    for n in (3001, 105, 97):
        _write_cwru(tmp_path / f"{n}.mat")
    (tmp_path / "sub").mkdir()
    _write_cwru(tmp_path / "sub" / "282.mat")
    savemat(tmp_path / "notes.mat", {"x": np.arange(3.0)})
    _write_cwru(tmp_path / "999.mat")
    recs = load_cwru_dir(tmp_path)
    assert [r.extra["file_number"] for r in recs] == [97, 105, 282, 3001]
    assert [r.channel for r in recs] == ["DE", "DE", "DE", "DE"]  # auto never reads the label
    assert [r.channel for r in load_cwru_dir(tmp_path, "FE", errors="keep")][2] == "FE"
    from frbd_data.recordings.machine import load_cwru_machines

    machines = load_cwru_machines(tmp_path)
    assert [m.machine_id for m in machines] == ["cwru/97", "cwru/105", "cwru/282", "cwru/3001"]
    _write_cwru(tmp_path / "sub" / "3002.mat", prefixes=["049"], channels=("DE",), rpm=None)
    m = load_cwru_machines(tmp_path)[-1]  # 3001-3008 have the DE sensor only
    assert m.machine_id == "cwru/3002" and m.channels == ("DE",) and m.fault_channel == "DE"
    with pytest.raises(FrbdError, match="does not exist or is not a folder"):
        load_cwru_dir(tmp_path / "does_not_exist")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FrbdError, match="no CWRU .mat file of the table"):
        load_cwru_dir(tmp_path / "empty")
    _write_cwru(tmp_path / "sub" / "105.mat")
    with pytest.raises(FrbdError, match="CWRU file 105 is twice"):
        load_cwru_dir(tmp_path)


# ---- MFPT --------------------------------------------------------------------------------
def _mfpt_struct(n=8192, sr=48828, rate=25, load=50):
    return {
        "gs": _sig(n)[:, None],
        "sr": np.array([[sr]]),
        "rate": np.array([[rate]]),
        "load": np.array([[load]]),
    }


def test_mfpt_struct_layout_and_labels(tmp_path):
    folder = tmp_path / "4 - Seven Inner Race Fault Conditions"
    folder.mkdir()
    p = folder / "InnerRaceFault_vload_1.mat"
    savemat(p, {"bearing": _mfpt_struct()})
    r = load_mfpt(p)
    assert (r.fault_type, r.fs_hz, r.speed_rpm, r.dataset) == ("inner", 48_828.0, 1500.0, "mfpt")
    assert r.bearing.name == "MFPT-NICE" and r.unit == "g" and r.extra["load"] == 50.0
    assert r.extra["load_unit"] == "lbs" and r.fault_location == "test_bearing"
    assert math.isnan(r.fault_size_mm) and r.recording_id == "mfpt/InnerRaceFault_vload_1"
    base = tmp_path / "baseline_2.mat"
    savemat(base, {"bearing": _mfpt_struct(sr=97656, rate="25")})  # numbers stored as text too
    b = load_mfpt(base)
    assert b.fault_type == "normal" and b.fs_hz == 97_656.0 and b.fault_size_mm == 0.0
    o = tmp_path / "OuterRaceFault_3.mat"
    savemat(o, {"bearing": _mfpt_struct()})
    assert load_mfpt(o).fault_type == "outer"
    assert load_recording(o).fault_type == "outer"  # auto: struct 'bearing' -> MFPT


def test_mfpt_plain_layout_folder_label_and_errors(tmp_path):
    folder = tmp_path / "1 - Three Baseline Conditions"
    folder.mkdir()
    p = folder / "rec1.mat"
    savemat(p, {k: v for k, v in _mfpt_struct().items() if k != "load"})  # top-level gs, sr, rate
    r = load_mfpt(p)
    assert r.fault_type == "normal" and "load" not in r.extra
    other = tmp_path / "rec2.mat"  # a name that tells nothing: label unknown, NICE bearing
    savemat(other, {"bearing": _mfpt_struct()})
    assert load_mfpt(other).fault_type == "unknown"
    assert load_mfpt(other, fault_type="inner", speed_rpm=900).speed_rpm == 900.0
    savemat(tmp_path / "OuterRaceFault_1.mat", {"bearing": {"gs": _sig()[:, None], "load": [[1]]}})
    with pytest.raises(FrbdError, match="lacks field\\(s\\) sr, rate; fields found: gs, load"):
        load_mfpt(tmp_path / "OuterRaceFault_1.mat")
    savemat(tmp_path / "x.mat", {"y": np.arange(4.0)})
    with pytest.raises(FrbdError, match="no MFPT struct 'bearing' .* variables found: y"):
        load_mfpt(tmp_path / "x.mat")
    savemat(tmp_path / "baseline_9.mat", {"bearing": _mfpt_struct(rate=0)})
    with pytest.raises(FrbdError, match="speed_rpm must be a finite number > 0"):
        load_mfpt(tmp_path / "baseline_9.mat")


# ---- generic files -----------------------------------------------------------------------
KW = dict(fs_hz=10_000, speed_rpm=1500, bearing="6205-2RS")


def test_generic_csv(tmp_path):
    x = _sig(1000)
    p = tmp_path / "one.csv"
    np.savetxt(p, x)
    r = load_generic(p, **KW)
    np.testing.assert_allclose(r.signal, x)
    assert r.dataset == "generic" and r.fault_type == "unknown" and r.bearing.name == "6205-2RS"
    assert r.fault_location == "unknown" and r.recording_id == "generic/one"
    h = tmp_path / "two.csv"
    pd.DataFrame({"time_s": np.arange(1000) / 1e4, "accel": x}).to_csv(h, index=False)
    with pytest.raises(FrbdError, match="has 2 columns \\(time_s, accel\\): choose one with column="):
        load_generic(h, **KW)
    r = load_generic(h, column="accel", unit="m/s2", fault_type="normal", **KW)
    np.testing.assert_allclose(r.signal, x)
    assert r.unit == "m/s^2" and r.channel == "accel" and r.fault_size_mm == 0.0
    assert load_generic(h, column=1, **KW).channel == "accel"
    with pytest.raises(UnknownNameError, match="Did you mean 'accel'"):
        load_generic(h, column="acel", **KW)
    nohead = tmp_path / "nohead.csv"
    np.savetxt(nohead, np.c_[x, 2 * x], delimiter=";")
    np.testing.assert_allclose(load_generic(nohead, column=1, **KW).signal, 2 * x)
    euro = tmp_path / "euro.csv"
    euro.write_text("zeit;beschl\n0,0;1,5\n0,1;-2,25\n0,2;0,5\n")
    np.testing.assert_allclose(load_generic(euro, column="beschl", **KW).signal, [1.5, -2.25, 0.5])
    ws = tmp_path / "ws.txt"
    ws.write_text("# exported by a logger\n1.0  2.0\n3.0  -4.0\n5.0 6.5\n")
    np.testing.assert_allclose(load_generic(ws, column=1, **KW).signal, [2.0, -4.0, 6.5])
    bad = tmp_path / "bad.csv"
    bad.write_text("a\n1\n2\nthree\n4\n")
    with pytest.raises(FrbdError, match="non-numeric value.*first at row 2: 'three'"):
        load_generic(bad, **KW)
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(FrbdError, match="empty"):
        load_generic(tmp_path / "empty.csv", **KW)
    nan = tmp_path / "nan.csv"
    nan.write_text("v\n1\n\n2\nnan\n3\n")
    with pytest.raises(FrbdError, match=r"1 of 4 samples are NaN or infinite \(first at sample 2: nan\)"):
        load_generic(nan, **KW)


def test_generic_npy(tmp_path):
    x = _sig(2000)
    np.save(tmp_path / "a.npy", x)
    np.testing.assert_array_equal(load_generic(tmp_path / "a.npy", **KW).signal, x)
    np.save(tmp_path / "b.npy", np.c_[x, -x])
    with pytest.raises(FrbdError, match="2-D of shape \\(2000, 2\\)"):
        load_generic(tmp_path / "b.npy", **KW)
    np.testing.assert_array_equal(load_generic(tmp_path / "b.npy", column=1, **KW).signal, -x)
    with pytest.raises(FrbdError, match="out of range"):
        load_generic(tmp_path / "b.npy", column=2, **KW)
    (tmp_path / "c.npy").write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(FrbdError, match="cannot read .* .npy"):
        load_generic(tmp_path / "c.npy", **KW)


def test_generic_wav(tmp_path):
    x = (0.5 * np.sin(2 * np.pi * 50 * np.arange(8000) / 8000)).astype(np.float32)
    p = tmp_path / "s.wav"
    wavfile.write(p, 8000, x)
    r = load_generic(p, speed_rpm=1500, bearing="6203")
    assert r.fs_hz == 8000.0 and r.bearing.name == "6203-2RS"
    np.testing.assert_allclose(r.signal, x)
    assert load_generic(p, fs_hz=8000, speed_rpm=1500, bearing="6203").fs_hz == 8000.0
    with pytest.raises(FrbdError, match="fs_hz=12000 Hz does not match the WAV file's rate 8000 Hz"):
        load_generic(p, fs_hz=12_000, speed_rpm=1500, bearing="6203")
    st = tmp_path / "st.wav"
    wavfile.write(st, 8000, np.c_[x, 2 * x])
    with pytest.raises(FrbdError, match="2 channels"):
        load_generic(st, speed_rpm=1500, bearing="6203")
    np.testing.assert_allclose(load_generic(st, column=1, speed_rpm=1500, bearing="6203").signal, 2 * x)
    pcm = tmp_path / "pcm.wav"
    wavfile.write(pcm, 8000, (x * 20_000).astype(np.int16))
    with pytest.warns(UserWarning, match="integer PCM samples"):
        r = load_generic(pcm, speed_rpm=1500, bearing="6203")
    assert r.signal.max() > 9000  # kept as stored
    assert load_generic(pcm, speed_rpm=1500, bearing="6203", unit="counts").unit == "counts"


def test_generic_parquet(tmp_path):
    x = _sig(3000)
    flat = tmp_path / "flat.parquet"
    pd.DataFrame({"t": np.arange(3000.0), "acc": x}).to_parquet(flat)
    np.testing.assert_allclose(load_generic(flat, column="acc", **KW).signal, x)
    with pytest.raises(FrbdError, match="choose one with column="):
        load_generic(flat, **KW)
    # a bearing-datasets signals/ file: one list<float> row per signal
    bd = tmp_path / "part-float64.parquet"
    pd.DataFrame({"signal_id": ["a", "b"], "signal": [x, -x[:100]]}).to_parquet(bd)
    np.testing.assert_allclose(load_generic(bd, **KW).signal, x)
    np.testing.assert_allclose(load_generic(bd, row=1, **KW).signal, -x[:100])
    with pytest.raises(FrbdError, match="row 5 does not exist"):
        load_generic(bd, row=5, **KW)
    (tmp_path / "junk.parquet").write_bytes(b"PAR1 nope")
    with pytest.raises(FrbdError, match="cannot read .* as Parquet"):
        load_generic(tmp_path / "junk.parquet", **KW)


def test_generic_errors(tmp_path):
    np.save(tmp_path / "a.npy", _sig(100))
    with pytest.raises(FrbdError, match="give the sampling rate fs_hz"):
        load_generic(tmp_path / "a.npy", speed_rpm=1500, bearing="6205")
    for fs in (0, -1, float("nan")):
        with pytest.raises(FrbdError, match="fs_hz must be a finite number > 0 Hz"):
            load_generic(tmp_path / "a.npy", fs_hz=fs, speed_rpm=1500, bearing="6205")
    for rpm in (0, -5, float("nan")):
        with pytest.raises(FrbdError, match="speed_rpm"):
            load_generic(tmp_path / "a.npy", fs_hz=1000, speed_rpm=rpm, bearing="6205")
    with pytest.raises(UnknownNameError, match="bearing"):
        load_generic(tmp_path / "a.npy", fs_hz=1000, speed_rpm=1500, bearing="6250-ZZ")
    (tmp_path / "a.xlsx").write_bytes(b"x")
    with pytest.raises(FrbdError, match="unsupported file type '.xlsx'"):
        load_generic(tmp_path / "a.xlsx", **KW)
    with pytest.raises(FrbdError, match="does not exist"):
        load_generic(tmp_path / "nope.csv", **KW)


# ---- dispatch ----------------------------------------------------------------------------
def test_load_recording_dispatch(tmp_path):
    p = _write_cwru(tmp_path / "282.mat")
    r = load_recording(p)
    assert r.dataset == "cwru" and r.channel == "DE"  # auto: the drive-end sensor, not the label
    assert load_recording(p, "cwru", "DE", speed_rpm=None).channel == "DE"  # None kwargs are dropped
    assert load_recording(p, channel="BA", speed_rpm=1700).extra["speed_source"] == "user"
    np.save(tmp_path / "g.npy", np.c_[_sig(500), _sig(500)])
    g = load_recording(tmp_path / "g.npy", channel="1", **KW)
    assert g.dataset == "generic" and g.channel == "1"
    with pytest.raises(UnknownNameError, match="unknown dataset 'cwr'.*Did you mean 'cwru'"):
        load_recording(p, dataset="cwr")
    savemat(tmp_path / "other.mat", {"q": np.arange(3.0)})
    with pytest.raises(FrbdError, match="cannot tell the dataset .* variables found: q"):
        load_recording(tmp_path / "other.mat")
    with pytest.raises(FrbdError, match="does not exist"):
        load_recording(tmp_path / "missing.mat")
    with pytest.raises(FrbdError, match="option\\(s\\) bearing, fs_hz do not apply to cwru files"):
        load_recording(p, fs_hz=12_000, bearing="6205")


# ---- real CWRU data ----------------------------------------------------------------------
# Counts and expectations come from the folder's FILES.csv (conftest.cwru_files); the folder is
# ../shared/data/cwru or $FRBD_CWRU_ROOT, and these tests skip without it.
ELEMENT_TO_TYPE = {
    "normal": "normal",
    "inner_race": "inner",
    "outer_race": "outer",
    "rolling_element": "rolling_element",
}

# Known CWRU quirk: 279.mat (fan-end IR007 at 1 hp) stores X279RPM = 1732 rpm (the value of the 3 hp
# record 281.mat), while the Bearing Data Center gives 1772 rpm for 1 hp (https://engineering.case.edu/
# bearingdatacenter, page "12k Fan End Bearing Fault Data", transcribed in frbd_data/data/cwru_files.csv)
# and the recording's own shaft line is at 1774 rpm (29.6 Hz; checked below): the RPM variable is
# wrong, not the speed. The loader reports what the file says (speed_source 'measured',
# nominal_rpm beside it); the tests compare the loader with the file's own RPM variable, and the
# RPM variable with the nominal speed for every other file. file: (X###RPM, nominal rpm)
CWRU_SPEED_QUIRKS = {279: (1732.0, 1772.0)}


def _rpm_variable(path, prefix: str) -> float | None:
    """The file's own X<prefix>RPM, read apart from the loader (None when it has none)."""
    from scipy.io import loadmat

    v = loadmat(path, variable_names=[f"X{prefix}RPM"]).get(f"X{prefix}RPM")
    return None if v is None else float(np.asarray(v).ravel()[0])


def _shaft_line_rpm(r) -> float:
    """The speed of the largest spectral line between 0.9 and 1.1 x the nominal shaft rate (rpm)."""
    x = r.signal - r.signal.mean()
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    f = np.fft.rfftfreq(x.size, 1.0 / r.fs_hz)
    fr = r.extra["nominal_rpm"] / 60.0
    band = (f > 0.9 * fr) & (f < 1.1 * fr)
    return float(f[band][np.argmax(spec[band])] * 60.0)


@pytest.fixture(scope="module")
def real(cwru_dir):
    files = cwru_files()
    recs = {r.extra["file_number"]: r for r in load_cwru_dir(cwru_dir, channel="auto")}
    return files, recs


def test_real_files_csv_matches_builtin_table(cwru_dir):
    files = cwru_files()
    t = cwru_table().set_index("file")
    assert files["file"].is_unique and len(files) >= 1
    # FILES.csv lists exactly the .mat files of the folder
    assert sorted(files["file"]) == sorted(p.name for p in cwru_dir.glob("*.mat"))
    assert set(files["file"]) <= set(t.index)
    for _, f in files.iterrows():
        r = t.loc[f.file]
        assert r.label == f.label and r.fs_hz == f.fs_hz and r.fault_end == f.fault_end, f.file
        assert r.element == f.element and r.fault_size_in == f.fault_size_in, f.file
        assert r.or_position == f.or_position and r.load_hp == f.load_hp and r.rpm == f.rpm, f.file


def test_real_files_are_the_expected_ones(cwru_dir):
    for _, f in cwru_files().iterrows():
        data = (cwru_dir / f.file).read_bytes()
        assert len(data) == f.bytes and hashlib.sha256(data).hexdigest() == f.sha256, f.file


def test_real_every_file_loads_with_its_labels(real):
    files, recs = real
    assert sorted(recs) == sorted(files["number"])
    for _, f in files.iterrows():
        r = recs[f.number]
        assert r.label == f.label and r.fault_type == ELEMENT_TO_TYPE[f.element]
        assert r.fs_hz == f.fs_hz and r.or_position == f.or_position
        assert r.fault_size_mm == pytest.approx(f.fault_size_in * 25.4)
        assert r.load_hp == f.load_hp and r.unit == "g" and r.extra["nominal_rpm"] == f.rpm
        assert r.channel == "DE" and r.bearing.name == "6205-2RS"  # auto: the drive-end sensor
        assert r.n_samples > 100_000 and r.duration_s() >= 2.5
    if 97 in recs:
        assert recs[97].fs_hz == 48_000.0 and recs[97].fault_type == "normal"


def test_real_channels_and_speeds(real, cwru_dir):
    _, recs = real
    for n, r in recs.items():
        present = r.extra["channels_present"]
        if n == 97:
            assert present == ("DE", "FE")  # the normal baseline has no base-plate channel
        elif 3001 <= n <= 3008:
            assert present == ("DE",)  # drive-end only, and no RPM variable: nominal speed
            assert r.extra["cwru_prefix_fallback"]
        else:
            assert present == ("DE", "FE", "BA")
        own = _rpm_variable(cwru_dir / f"{n}.mat", r.extra["cwru_variable"][1:])
        if own is None:
            assert r.extra["speed_source"] == "nominal" and r.speed_rpm == r.extra["nominal_rpm"], n
            assert 3001 <= n <= 3008, n  # the only files without an RPM variable
        else:
            # the loader takes the file's own RPM variable as it is
            assert r.extra["speed_source"] == "measured" and r.speed_rpm == own, n
            assert not r.extra["cwru_prefix_fallback"]
        if n in CWRU_SPEED_QUIRKS:
            assert (r.speed_rpm, r.extra["nominal_rpm"]) == CWRU_SPEED_QUIRKS[n], n  # still there
        else:
            # the measured speed is within 15 rpm (< 1 %) of the table's nominal one (1797-1730 rpm)
            assert abs(r.speed_rpm - r.extra["nominal_rpm"]) <= 15.0, n
    if {3001, 3005} <= set(recs):
        assert {recs[n].extra["cwru_variable"] for n in (3001, 3005)} == {"X056", "X048"}


@needs_cwru(*CWRU_SPEED_QUIRKS)
def test_real_speed_quirk_the_signal_runs_at_the_nominal_speed(real):
    """Where the RPM variable disagrees with the nominal speed, the shaft line of the recording
    decides: at 279.mat it is at the nominal speed, so the quirk is a wrong RPM variable."""
    _, recs = real
    for n, (stored, nominal) in CWRU_SPEED_QUIRKS.items():
        line = _shaft_line_rpm(recs[n])
        assert abs(line - nominal) <= 6.0 and abs(line - stored) > 30.0, (n, line)
    # the same estimate agrees with the RPM variable where that is right (1 hp and 3 hp, fan end)
    for n in {280, 281, 106} & set(recs):
        assert abs(_shaft_line_rpm(recs[n]) - recs[n].speed_rpm) <= 6.0, n


@needs_cwru(97, 105, 3001)
def test_real_missing_channel_errors(cwru_dir):
    with pytest.raises(FrbdError, match="97.mat' has no BA channel .*channels present: DE, FE"):
        load_cwru(cwru_dir / "97.mat", "BA")
    with pytest.raises(FrbdError, match="no FE channel"):
        load_cwru(cwru_dir / "3001.mat", "FE")
    assert load_cwru(cwru_dir / "105.mat", "BA").sensor_location == "base"


@needs_cwru(97, 105)
def test_real_normal_resampled_to_12k(cwru_dir):
    r = load_cwru(cwru_dir / "97.mat")
    assert r.n_samples == 243_938
    r12 = r.resample(12_000)
    assert r12.fs_hz == 12_000.0 and r12.n_samples == math.ceil(243_938 / 4) == 60_985
    assert r12.recording_id == "cwru/97/DE" and r12.bearing_id == "cwru/normal"
    assert np.std(r12.signal) == pytest.approx(np.std(r.signal), rel=0.1)  # energy is below 6 kHz
    w = segment([r12, load_cwru(cwru_dir / "105.mat")], 4096)
    assert w.fs_hz == 12_000.0


@needs_cwru(105)
def test_real_truncated_copy(cwru_dir, tmp_path):
    raw = (cwru_dir / "105.mat").read_bytes()
    p = tmp_path / "105.mat"
    p.write_bytes(raw[: len(raw) // 3])
    with pytest.raises(FrbdError, match="105.mat' as a MATLAB .mat file \\(unreadable or truncated\\)"):
        load_cwru(p)


def test_real_windows_metadata_validate(real):
    schema = pytest.importorskip("bearing_datasets.schema")
    from frbd_data.recordings.recording import COLUMN_NOTES

    files, recs = real
    w = segment(list(recs.values()), 12_000)
    meta = w.meta.assign(signal_file="signals/x.parquet", signal_row_group=0, signal_row=range(len(w)))
    schema.validate(meta, COLUMN_NOTES)
    # one physical bearing per (end, element, size, position): the loads of a fault share it; as
    # many bearings, each with as many recordings, as FILES.csv has such groups
    per_bearing = w.meta.groupby("bearing_id")["recording_id"].nunique()
    expected = files.groupby(["fault_end", "element", "fault_size_in", "or_position"]).size()
    assert sorted(per_bearing) == sorted(expected) and per_bearing.sum() == len(files)
    if {105, 106, 107, 108} <= set(recs):
        assert per_bearing["cwru/DE/IR007"] == 4
    if 97 in recs:
        assert per_bearing["cwru/normal"] == cwru_count(element="normal")
    for a, b in ((130, 144), (130, 156)):  # OR007 at 6, 3 and 12 o'clock: three bearings
        if {a, b} <= set(recs):
            assert recs[a].bearing_id != recs[b].bearing_id
