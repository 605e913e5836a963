"""``frbd reproduce paper --quick``: files, claims.json schema, Table 3, the report, bad input."""

import json
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import CWRU_DIR as CWRU
from conftest import cwru_select, cwru_skip_reason

from frbd_data.cli import main

# Table 4 and Figs. 11/13 read the fan-end OR007 records at 6, 3 and 12 o'clock and IR007
HAVE_CWRU = cwru_skip_reason(294, 298, 302, 278) is None

FIGURES = [
    "fig5_time_histories.png",
    "fig6_envelope_spectra.png",
    "fig7_cage_speed.png",
    "fig9_inner_speeds.png",
    "fig10_outer_speeds.png",
    "fig11_angles.png",
    "fig12_load.png",
    "fig13_size.png",
]
TABLES = [
    "table3_frequencies.csv",
    "fig7_cage_speed.csv",
    "fig5_6_variants.csv",
    "fig9_10_speeds.csv",
    "fig11_angles.csv",
    "fig12_load.csv",
    "fig12_linear_fit.csv",
    "fig13_size_sim.csv",
]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "out"
    args = ["reproduce", "paper", "--out", str(out), "--quick"]
    if HAVE_CWRU:
        args += ["--cwru", str(CWRU)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    return out, res.output


def test_files_written(run):
    out, _ = run
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    for name in TABLES:
        assert len(pd.read_csv(out / name)) > 0, name
    assert (out / "report.md").read_text().startswith("#")
    if HAVE_CWRU:
        for name in ("table4_peaks.csv", "table4_envelope_spectra.png", "fig13_size_cwru.csv"):
            assert (out / name).is_file(), name


def test_claims_schema(run):
    out, _ = run
    claims = json.loads((out / "claims.json").read_text())
    assert isinstance(claims, list) and len(claims) == 23  # with and without CWRU (then "not run")
    assert len({c["claim"] for c in claims}) == len(claims)  # each stated once
    for c in claims:
        assert {"claim", "paper", "frbd", "holds"} <= set(c)
        assert isinstance(c["holds"], bool)
        assert all(isinstance(c[k], str) and c[k] for k in ("claim", "paper", "frbd"))
        # evidence against the claim itself, only on a claim that does not hold
        assert isinstance(c["contradicted_by"], str)
        if c["contradicted_by"]:
            assert not c["holds"]
            assert c["contradicted_by"].startswith(("the paper's own numbers: ", "the real records: "))
    by = Counter(c["claim"].split(":")[0] for c in claims)
    assert (by["Fig. 6"], by["Fig. 12"], by["Table 4"], by["Sec. 3.3"]) == (4, 3, 2, 3)
    for item in (
        "Table 3",
        "Fig. 7",
        "Fig. 5",
        "Fig. 6",
        "Fig. 9",
        "Fig. 10",
        "Fig. 11",
        "Fig. 12",
        "Fig. 13",
        "Table 4",
        "Sec. 3.3",
    ):
        assert item in by, item


def test_known_results(run):
    out, _ = run
    claims = {c["claim"]: c for c in json.loads((out / "claims.json").read_text())}
    # documented differences from the paper (README, Known differences) must be reported as failures
    shift = next(c for k, c in claims.items() if k.startswith("Fig. 6: the BPFO peak moves"))
    assert shift["holds"] is False
    size = next(c for k, c in claims.items() if k.startswith("Fig. 13: RMS and MAX increase"))
    assert size["holds"] is False
    # no benchmark folder given: the Sec. 3.3 claims say how to run it
    for c in claims.values():
        if c["claim"].startswith("Sec. 3.3"):
            assert c["holds"] is False and c["frbd"].startswith("not run: pass --benchmark DIR")
    assert next(c for k, c in claims.items() if k.startswith("Table 3"))["holds"] is True
    assert next(c for k, c in claims.items() if k.startswith("Fig. 7"))["holds"] is True


def test_report_counts_the_contradicted_claims(run):
    out, output = run
    claims = json.loads((out / "claims.json").read_text())
    n_ok = sum(c["holds"] for c in claims)
    n_con = sum(bool(c["contradicted_by"]) for c in claims)
    assert n_con >= 1  # the paper's own Fig. 6 peaks, with or without CWRU
    assert f"{n_ok} of {len(claims)} claims hold, {n_con} more contradicted" in output
    assert (
        f"of the {len(claims) - n_ok} that do not, {n_con} are contradicted"
        in (out / "report.md").read_text()
    )
    assert output.count("[FAILS, contradicted]") == n_con


def _claim(out, prefix: str) -> dict:
    return next(c for c in json.loads((out / "claims.json").read_text()) if c["claim"].startswith(prefix))


def _present(rows: pd.DataFrame) -> list[str]:
    return sorted(f for f in rows["file"] if (CWRU / f).is_file())


def test_harmonics_contradicted_rule():
    """Contradicted when fewer than half of the real records decay steadily (half is not fewer)."""
    from classify.reproduce.paper import _decays, _harmonics_contradicted

    assert _decays([5, 4, 3, 2, 1]) and not _decays([4, 5, 3, 2, 1]) and not _decays([5, 4, 4, 2, 1])

    def frame(flags):
        return pd.DataFrame(
            {
                "fault_end": ["DE", "FE"] * (len(flags) // 2) + ["DE"] * (len(flags) % 2),
                "decays": flags,
                "largest_harmonic": [1] * len(flags),
            }
        )

    assert _harmonics_contradicted(frame([True, True, False, False, False])).startswith(
        "the real records: by the same test only 2 of the 5 "
    )
    assert _harmonics_contradicted(frame([True, True, True, False, False])) == ""
    assert _harmonics_contradicted(frame([True, False, True, False])) == ""


@pytest.mark.skipif(not HAVE_CWRU, reason=cwru_skip_reason(294, 298, 302, 278) or "CWRU records present")
def test_cwru_outer_race_harmonics(run):
    """Fig. 6 decay: every 12 kHz outer-race record of FILES.csv (both ends) measured, the steady
    decay recomputed from the lines, and the claim contradicted exactly when fewer than half decay."""
    out, _ = run
    expect = _present(cwru_select(fs_hz=12000.0, element="outer_race", fault_end=["DE", "FE"]))
    df = pd.read_csv(out / "fig6_cwru_harmonics.csv")
    assert sorted(df["file"]) == expect
    amps = df[[f"h{h}_amplitude_m2_s4" for h in range(1, 6)]].to_numpy(dtype=float)
    assert np.all(amps > 0)
    assert list(df["decays"]) == [bool(np.all(np.diff(a) < 0)) for a in amps]
    assert list(df["largest_harmonic"]) == [int(np.argmax(a)) + 1 for a in amps]
    c = _claim(out, "Fig. 6: the BPFO harmonics decay")
    k, n = int(df["decays"].sum()), len(df)
    assert bool(c["contradicted_by"]) == (not c["holds"] and 2 * k < n)
    if c["contradicted_by"]:
        assert f"only {k} of the {n} CWRU" in c["contradicted_by"]


def test_fig11_position_rule_by_hand():
    """Largest at the load-zone centre and non-increasing within 5 % away from it."""
    from classify.reproduce.paper import _falls_away_from_load_zone

    assert _falls_away_from_load_zone([6.0, 3.0, 1.0])
    assert _falls_away_from_load_zone([6.0, 6.2, 1.0]) is False  # rises, and not largest at the centre
    assert _falls_away_from_load_zone([6.0, 3.0, 3.1])  # within 5 %
    assert not _falls_away_from_load_zone([6.0, 3.0, 3.2])


@pytest.mark.skipif(not HAVE_CWRU, reason=cwru_skip_reason(294, 298, 302, 278) or "CWRU records present")
def test_cwru_outer_race_positions(run):
    """Fig. 11: every (end, size, motor load) of FILES.csv's 12 kHz outer-race records present at 6,
    3 and 12 o'clock is a row, the test recomputed from its RMS, and the claim contradicted exactly
    when it fails and fewer than half of the groups pass."""
    from classify.reproduce.paper import _falls_away_from_load_zone

    out, _ = run
    sel = cwru_select(fs_hz=12000.0, element="outer_race", fault_end=["DE", "FE"])
    sel = sel[[(CWRU / f).is_file() for f in sel["file"]]]
    n_pos = sel.groupby(["fault_end", "fault_size_in", "load_hp"])["or_position"].nunique()
    df = pd.read_csv(out / "fig11_cwru_positions.csv")
    assert len(df) == int((n_pos == 3).sum()) > 0
    rms = df[["rms_0deg_m_s2", "rms_90deg_m_s2", "rms_180deg_m_s2"]].to_numpy(dtype=float)
    assert list(df["falls_away"]) == [_falls_away_from_load_zone(r) for r in rms]
    c = _claim(out, "Fig. 11: the vibration amplitude decreases")
    k, n = int(df["falls_away"].sum()), len(df)
    assert bool(c["contradicted_by"]) == (not c["holds"] and 2 * k < n)


@pytest.mark.skipif(not HAVE_CWRU, reason=cwru_skip_reason(294, 298, 302, 278) or "CWRU records present")
def test_cwru_motor_load_is_not_a_radial_load(run):
    """Fig. 12: the CWRU inner/outer records of FILES.csv against their motor load, the Fig. 12 test
    per faulty bearing recomputed; reported in the claim but never counted as a contradiction."""
    out, _ = run
    sel = cwru_select(fs_hz=12000.0, element=["inner_race", "outer_race"], fault_end=["DE", "FE"])
    files = pd.read_csv(out / "fig12_load_cwru_files.csv")
    assert sorted(files["file"]) == _present(sel)
    fits = pd.read_csv(out / "fig12_load_cwru_fit.csv")
    sel = sel[[(CWRU / f).is_file() for f in sel["file"]]]
    bearing = sel["fault_end"] + "/" + sel["label"].str.rsplit("_", n=1).str[0]
    assert len(fits) == int((sel.groupby(bearing)["load_hp"].nunique() == 4).sum())
    for r in fits.itertuples():
        g = files[files.bearing_id == r.bearing_id].sort_values("load_hp")
        for st, r2 in (("rms_m_s2", r.rms_r2), ("max_m_s2", r.max_r2)):
            y = g[st].to_numpy()
            pred = np.polyval(np.polyfit(g["load_hp"], y, 1), g["load_hp"])
            assert r2 == pytest.approx(1 - np.sum((y - pred) ** 2) / np.sum((y - y.mean()) ** 2), abs=1e-3)
    c = _claim(out, "Fig. 12: RMS and MAX grow with the radial load")
    assert c["contradicted_by"] == ""
    if not c["holds"]:
        assert "cannot contradict" in c["why"] and f"of the {len(fits)} faulty bearings" in c["why"]


@pytest.mark.skipif(not HAVE_CWRU, reason=cwru_skip_reason(294, 298, 302, 278) or "CWRU records present")
def test_fig13_dip_against_the_cwru_sizes(run):
    """Fig. 13 (simulation): contradicted by the records exactly when every location that is not
    monotone in the simulation is not monotone in the CWRU statistics by fault size either."""
    out, _ = run
    sim = pd.read_csv(out / "fig13_size_sim.csv")
    real = pd.read_csv(out / "fig13_size_cwru.csv")

    def mono(df, loc):
        sub = df[df.location == loc]
        return all(bool(np.all(np.diff(sub[st].to_numpy()) > 0)) for st in ("rms_m_s2", "max_m_s2"))

    failing = [loc for loc in ("inner", "outer") if not mono(sim, loc)]
    c = _claim(out, "Fig. 13: RMS and MAX increase with the defect length")
    assert bool(c["contradicted_by"]) == bool(failing and not any(mono(real, loc) for loc in failing))
    cd = _claim(out, "Fig. 13c,d:")
    assert bool(cd["contradicted_by"]) == (not cd["holds"])


def test_table3_values(run):
    out, _ = run
    t = pd.read_csv(out / "table3_frequencies.csv").set_index("frequency")
    assert t.loc["shaft frequency fr", "frbd_hz"] == pytest.approx(29.950, abs=1e-3)
    assert t.loc["BPFO fo", "frbd_hz"] == pytest.approx(91.443, abs=1e-3)
    assert t.loc["cage frequency fc (FTF)", "frbd_hz"] == pytest.approx(11.430, abs=1e-3)
    assert t.loc["BPFO fo", "paper_hz"] == 91.445


def test_report_states_each_claim(run):
    out, output = run
    report = (out / "report.md").read_text()
    claims = json.loads((out / "claims.json").read_text())
    for c in claims:
        assert c["claim"] in report
        assert c["claim"] in output
    assert report.count("| yes |") + report.count("| **no** |") == len(claims)
    for png in FIGURES:
        assert f"]({png})" in report


def test_existing_out_dir_refused(run):
    out, _ = run
    res = CliRunner().invoke(main, ["reproduce", "paper", "--out", str(out), "--quick"])
    assert res.exit_code == 2
    assert "not empty" in res.output and "--overwrite" in res.output
    assert "Traceback" not in res.output


def test_bad_cwru_and_benchmark_folders(tmp_path):
    res = CliRunner().invoke(
        main,
        ["reproduce", "paper", "--out", str(tmp_path / "a"), "--quick", "--cwru", str(tmp_path / "nope")],
    )
    assert res.exit_code == 2 and "frbd: error:" in res.output and "CWRU folder" in res.output
    res = CliRunner().invoke(
        main, ["reproduce", "paper", "--out", str(tmp_path / "b"), "--quick", "--benchmark", str(tmp_path)]
    )
    assert res.exit_code == 2 and "results.json" in res.output
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_benchmark_results_give_the_comparison(tmp_path):
    from classify.reproduce.paper import diagnosis_comparison

    acc = {
        ("sim_to_real", "rules"): 0.77,
        ("sim_to_real", "logistic"): 0.5,
        ("sim_to_real", "cnn_raw"): 0.6,
        ("ablation_flexible_grease", "logistic"): 0.55,
        ("ablation_flexible_dry", "logistic"): 0.45,
        ("ablation_rigid_grease", "logistic"): 0.4,
    }
    rows = [
        {"scenario": sc, "classifier": c, "accuracy": a, "macro_f1": 0.5, "n_test": 61}
        for (sc, c), a in acc.items()
    ]
    (tmp_path / "results.json").write_text(json.dumps({"results": rows}))
    it = diagnosis_comparison(tmp_path)
    assert [c.holds for c in it.claims] == [True, False, True]
    assert "rules" in it.claims[0].frbd and "cnn_raw" in it.claims[0].frbd
    assert set(it.tables) == {"sec3_3_benchmark", "sec3_3_accuracy"}
    it.figures["sec3_3_benchmark.png"](tmp_path / "b.png")
    assert (tmp_path / "b.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_comparison_counts_a_difference_only_beyond_the_seed_spread(tmp_path):
    """With seeds (accuracy_std), a neural network whose mean is higher within the summed spread
    does not beat the rules, and grease helps only when its gain exceeds the summed spread."""
    from classify.reproduce.paper import diagnosis_comparison

    def run(nn_acc, nn_std, grease, g_std):
        rows = [
            ("sim_to_real", "rules", 0.77, 0.0),
            ("sim_to_real", "forest", 0.80, 0.02),
            ("sim_to_real", "cnn_envelope", nn_acc, nn_std),
            ("ablation_flexible_grease", "forest", grease, g_std),
            ("ablation_flexible_dry", "forest", 0.754, 0.02),
        ]
        res = [{"scenario": sc, "classifier": c, "accuracy": a, "accuracy_std": sd} for sc, c, a, sd in rows]
        (tmp_path / "results.json").write_text(json.dumps({"results": res}))
        return diagnosis_comparison(tmp_path).claims

    within = run(0.774, 0.048, 0.787, 0.016)  # the full run of 5b5690d
    assert [c.holds for c in within] == [True, True, False]
    assert "within the seed spread" in within[0].why and "0.774 ± 0.048" in within[0].frbd
    assert "not by more than the seed spread" in within[2].why
    beyond = run(0.85, 0.01, 0.80, 0.01)
    assert [c.holds for c in beyond] == [False, False, True]
    assert "by more than the seed spread" in beyond[0].why


def test_bad_physics_is_bad_usage(tmp_path):
    res = CliRunner().invoke(main, ["reproduce", "paper", "--out", str(tmp_path / "a"), "--physics", "v3"])
    assert res.exit_code == 2 and "Traceback" not in res.output and not (tmp_path / "a").exists()
    from classify.reproduce.paper import settings_for
    from frbd_data import FrbdError

    with pytest.raises(FrbdError, match="physics must be one of v1, v2"):
        settings_for(True, "v3")


@pytest.mark.skipif(not HAVE_CWRU, reason=cwru_skip_reason(294, 278) or "CWRU records present")
def test_physics_v2_puts_the_shaft_line_into_the_outer_race_envelope():
    """Table 4 with physics v2 (issue 13): the unbalance gives the fr line of the outer-race
    envelope (>= 6 dB above the local floor, the claim's own threshold), every peak within 7 %."""
    from classify.reproduce.paper import settings_for, table4

    it = table4(settings_for(True, "v2-kinematic-cage"), CWRU)
    df = it.tables["table4_peaks"]
    fr = df[(df.location == "outer") & (df.peak == "fr")].iloc[0]
    assert fr.frbd_sim_db >= 6.0 and fr.error_pct < 7.0
    assert it.claims[0].holds, it.claims[0].frbd
