"""frbd simulate / frbd quickstart through the command line, and the signal files they write."""

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from frbd_data.cli import main


def run(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    out = capsys.readouterr()
    return e.value.code, out.out, out.err


def test_simulate_writes_npy_csv_parquet(tmp_path, capsys):
    base = ["simulate", "--duration-s", "0.25", "--seed", "3"]
    code, out, _ = run([*base, "--out", str(tmp_path / "s.npy"), "--json"], capsys)
    assert code == 0
    summary = json.loads(out)
    x = np.load(tmp_path / "s.npy")
    assert x.shape == (3000,) and x.dtype == np.float64
    assert summary["rms"] == pytest.approx(float(np.sqrt(np.mean(x * x))))
    code, _, _ = run([*base, "--out", str(tmp_path / "s.csv")], capsys)
    assert code == 0
    csv = pd.read_csv(tmp_path / "s.csv")
    assert list(csv.columns) == ["acceleration_m_s2"]
    np.testing.assert_allclose(csv["acceleration_m_s2"].to_numpy(), x, rtol=1e-8, atol=1e-9)
    code, _, _ = run([*base, "--out", str(tmp_path / "s.parquet")], capsys)
    assert code == 0
    t = pq.read_table(tmp_path / "s.parquet")
    row = t.to_pandas().iloc[0]
    assert row["fault_type"] == "outer" and row["fs"] == 12000 and row["bearing_model"] == "6203-2RS"
    assert row["sim_races"] == "flexible" and row["sim_lubrication"] == "grease"
    np.testing.assert_array_equal(np.asarray(row["signal"]), x)  # same seed, same bits
    prov = json.loads(t.schema.metadata[b"frbd"])
    assert "numba" in prov["provenance"] and prov["model"]["races"] == "flexible"


def test_simulate_refuses_to_overwrite(tmp_path, capsys):
    p = tmp_path / "s.npy"
    p.write_bytes(b"user data")
    code, _, err = run(["simulate", "--duration-s", "0.1", "--out", str(p)], capsys)
    assert code == 2 and "not overwritten" in err
    assert p.read_bytes() == b"user data"
    code, _, _ = run(["simulate", "--duration-s", "0.1", "--out", str(p), "--overwrite"], capsys)
    assert code == 0 and np.load(p).size == 1200


def test_simulate_plot(tmp_path, capsys):
    png = tmp_path / "sim.png"
    code, _, _ = run(["simulate", "--duration-s", "1", "--defect", "inner", "--plot", str(png)], capsys)
    assert code == 0 and png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--rpm", "-5"], "speed_rpm"),
        (["--rpm", "nan"], "speed_rpm"),
        (["--bearing", "6209-2RS"], "unknown bearing"),
        (["--length-mm", "90"], "longer than half the race"),
        (["--edge-radius-mm", "0.5"], "at most half"),
        (["--duration-s", "0"], "duration_s"),
        (["--out", "x.txt"], "must end in"),
        (["--fs-hz", "-1"], "fs_hz"),
    ],
)
def test_simulate_bad_input_exits_2_with_one_line(args, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(["simulate", "--duration-s", "0.1", *args], capsys)
    assert code == 2
    assert err.startswith("frbd: error:") and err.count("\n") == 1 and needle in err
    assert "Traceback" not in err


def test_bearing_from_yaml(tmp_path, capsys):
    y = tmp_path / "mine.yaml"
    y.write_text(
        "name: mine\nn_balls: 9\nball_diameter_m: 7.94e-3\npitch_diameter_m: 39.04e-3\nbore_m: 25e-3\n"
        "outer_diameter_m: 52e-3\nwidth_m: 15e-3\n"
        "outer_ring_thickness_m: 2.5e-3\ninner_ring_thickness_m: 3e-3\n"
    )
    code, out, _ = run(["simulate", "--bearing", str(y), "--duration-s", "0.1", "--json"], capsys)
    assert code == 0 and json.loads(out)["bearing"] == "mine"


def test_quickstart(tmp_path, capsys):
    out_dir = tmp_path / "qs"
    code, out, _ = run(["quickstart", "--out", str(out_dir), "--duration-s", "2"], capsys)
    assert code == 0
    assert (out_dir / "envelope_spectra.png").stat().st_size > 20_000
    lines = [ln for ln in out.splitlines() if "truth" in ln]
    assert len(lines) == 3 and all("[ok]" in ln for ln in lines), out
    code, _, err = run(["quickstart", "--out", str(out_dir)], capsys)
    assert code == 2 and "not overwritten" in err


def test_simulated_parquet_diagnoses_without_flags(tmp_path, capsys):
    p = tmp_path / "s.parquet"
    code, _, _ = run(["simulate", "--duration-s", "2", "--defect", "inner", "--out", str(p)], capsys)
    assert code == 0
    code, out, err = run(["diagnose", str(p), "--json"], capsys)  # rate, speed, bearing from the file
    assert code == 0, err
    d = json.loads(out)
    assert (d["truth"], d["prediction"], d["fs_hz"], d["bearing"]) == ("inner", "inner", 12000, "6203-2RS")


def test_to_recording_any_outer_angle_and_combined_faults():
    from frbd_data import Spall, simulate

    for angle, clock in ((0, "6:00"), (90, "3:00"), (180, "12:00"), (5.7, ""), (270, "")):
        rec = simulate(defects=Spall("outer", angle_deg=angle), duration_s=0.1).to_recording()
        assert rec.fault_type == "outer" and rec.or_position == clock
        assert rec.extra["simulation"]["defects"][0]["angle_deg"] == angle
    rec = simulate(defects=[Spall("outer"), Spall("inner")], duration_s=0.1).to_recording()
    assert rec.fault_type == "inner+outer" and rec.or_position == ""


def test_simulate_physics_presets(tmp_path, capsys):
    """--physics v1 is the default model bit for bit; v2-ball-mass runs the v2 kernel with balls
    with mass (its metadata in the Parquet file), here under an axial preload."""
    base = ["simulate", "--duration-s", "0.1", "--seed", "2", "--axial-load-n", "40"]
    code, _, _ = run([*base, "--out", str(tmp_path / "a.npy")], capsys)
    assert code == 0
    code, _, _ = run([*base, "--physics", "v1", "--out", str(tmp_path / "b.npy")], capsys)
    assert code == 0
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy"))
    c = tmp_path / "c.parquet"
    code, out, _ = run([*base, "--physics", "v2-ball-mass", "--out", str(c), "--json"], capsys)
    assert code == 0 and json.loads(out)["physics"] == "v2-ball-mass"
    prov = json.loads(pq.read_table(c).schema.metadata[b"frbd"])
    assert prov["model"]["ball_mass"] is True and prov["model"]["multirate"] is True
    code, _, err = run([*base, "--physics", "v3"], capsys)
    assert code == 2 and "v3" in err
