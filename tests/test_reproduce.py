"""``frbd reproduce paper --quick``: files, claims.json schema, Table 3, the report, bad input."""

import json
from collections import Counter

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import CWRU_DIR as CWRU
from conftest import cwru_skip_reason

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
