"""Machine-level diagnosis: every sensor, every bearing's geometry, one verdict; no label read."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import CWRU_DIR, cwru_files, needs_cwru

from classify.evaluation.machines import evaluate_machines
from classify.models.machine import BY_EXCLUSION, EVIDENCE, MachineDiagnoser
from classify.models.rules import EnvelopeRuleClassifier
from frbd_data.bearings import catalogue
from frbd_data.errors import FrbdError
from frbd_data.recordings import Recording
from frbd_data.recordings.machine import Machine, machine_of

FS, RPM = 12_000.0, 1797.0
B6205, B6203 = catalogue("6205-2RS"), catalogue("6203-2RS")


def impacts(rate_hz: float, seconds: float, seed: int, amp: float = 0.5) -> np.ndarray:
    """Bursts of a 3 kHz resonance at ``rate_hz`` with 1 % random slip (no noise)."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    x = np.zeros(n)
    tb = np.arange(36) / FS
    burst = np.exp(-tb * 1200.0) * np.sin(2 * np.pi * 3000.0 * tb)
    ti = rng.uniform(0, 1 / rate_hz)
    while ti * FS < n - 40:
        x[int(ti * FS) : int(ti * FS) + 36] += amp * burst
        ti += (1 + 0.01 * rng.standard_normal()) / rate_hz
    return x


def noise(seconds: float, seed: int) -> np.ndarray:
    return 0.1 * np.random.default_rng(seed).standard_normal(int(seconds * FS))


def sensor(x, channel: str, bearing, fault_type: str) -> Recording:
    return Recording(x, FS, RPM, bearing, fault_type, channel=channel, recording_id=f"syn/{channel}")


def two_bearing_machine(de_signal, fe_signal, ba_signal, fault_type="outer", fault_channel="DE") -> Machine:
    return Machine(
        sensors=(
            sensor(de_signal, "DE", B6205, fault_type),
            sensor(fe_signal, "FE", B6203, fault_type),
            sensor(ba_signal, "BA", B6205, fault_type),
        ),
        at_bearing=(True, True, False),
        machine_id="syn",
        fault_type=fault_type,
        fault_channel=fault_channel,
    )


def test_the_comb_is_blamed_on_the_bearing_whose_geometry_it_matches():
    """A 6205 BPFO impact train seen strongly on DE and weakly on FE and the base: the DE bearing is
    faulty, the FE bearing healthy, although its sensor sees impacts too; and the reverse."""
    s = 5.0
    de_imp = impacts(B6205.frequencies(RPM).bpfo_hz, s, 1)
    m = two_bearing_machine(de_imp + noise(s, 2), 0.5 * de_imp + noise(s, 3), 0.3 * de_imp + noise(s, 4))
    d = MachineDiagnoser().diagnose(m)
    assert (d.prediction, d.faulty_bearing, d.confidence) == ("outer", "DE", EVIDENCE)
    assert d.bearing("FE").verdict == "normal" and d.bearing("DE").family == "bpfo"
    assert "FE" in d.bearing("DE").seen_on  # the far sensor's comb also went to the DE bearing
    # the 6203's inner-race comb on the fan end
    fe_imp = impacts(B6203.frequencies(RPM).bpfi_hz, s, 5)
    m = two_bearing_machine(
        0.4 * fe_imp + noise(s, 6), fe_imp + noise(s, 7), 0.3 * fe_imp + noise(s, 8), "inner", "FE"
    )
    d = MachineDiagnoser().diagnose(m)
    assert (d.prediction, d.faulty_bearing) == ("inner", "FE") and d.bearing("DE").verdict == "normal"
    js = d.to_dict()
    assert {b["channel"] for b in js["bearings"]} == {"DE", "FE"}
    assert all({"channel", "bearing_model", "verdict", "evidence"} <= set(b) for b in js["bearings"])


def test_impulsiveness_without_a_family_blames_only_the_most_impulsive_bearing():
    rng = np.random.default_rng(0)
    s = 5.0
    # aperiodic impacts (random times, no comb) seen on FE, weaker on DE
    x = np.zeros(int(s * FS))
    tb = np.arange(36) / FS
    burst = np.exp(-tb * 1200.0) * np.sin(2 * np.pi * 3000.0 * tb)
    for t0 in np.sort(rng.uniform(0, s - 0.01, 60)):
        x[int(t0 * FS) : int(t0 * FS) + 36] += 1.5 * burst
    m = two_bearing_machine(
        0.3 * x + noise(s, 1), x + noise(s, 2), 0.2 * x + noise(s, 3), "rolling_element", "FE"
    )
    d = MachineDiagnoser().diagnose(m)
    assert (d.prediction, d.faulty_bearing, d.confidence) == ("rolling_element", "FE", BY_EXCLUSION)
    assert d.bearing("DE").verdict == "normal"  # impulsive too, but less: not blamed
    # a healthy machine: every bearing normal
    h = two_bearing_machine(noise(s, 4), noise(s, 5), noise(s, 6), "normal", None)
    d = MachineDiagnoser().diagnose(h)
    assert d.prediction == "normal" and d.faulty_bearing is None and not any(b.faulty for b in d.bearings)


def test_a_machine_of_one_sensor_is_the_rules_alone():
    s = 5.0
    x = impacts(B6205.frequencies(RPM).bpfi_hz, s, 9) + noise(s, 10)
    rec = sensor(x, "DE", B6205, "inner")
    d = MachineDiagnoser().diagnose(machine_of(rec))
    windows = x[: int(s * FS)].reshape(5, -1)
    rules = EnvelopeRuleClassifier(fs_hz=FS, speed_rpm=RPM, bearing=B6205).fit(windows).diagnose(windows)
    assert d.prediction == rules.prediction == "inner" and d.faulty_bearing == "DE"


def test_machine_checks_its_sensors():
    r = sensor(noise(2.0, 0), "DE", B6205, "normal")
    with pytest.raises(FrbdError, match="no sensor sits at a bearing"):
        Machine((r,), (False,), "m", "normal")
    with pytest.raises(FrbdError, match="channel names repeat"):
        Machine((r, r), (True, True), "m", "normal")
    with pytest.raises(FrbdError, match="at_bearing"):
        Machine((r,), (True, False), "m", "normal")


def test_evaluation_scores_machine_bearings_and_false_alarms():
    s = 5.0
    de_imp = impacts(B6205.frequencies(RPM).bpfo_hz, s, 1)
    fault = two_bearing_machine(de_imp + noise(s, 2), 0.5 * de_imp + noise(s, 3), noise(s, 4))
    healthy = two_bearing_machine(noise(s, 5), noise(s, 6), noise(s, 7), "normal", None)
    ev = evaluate_machines([fault, healthy])
    d = ev.to_dict()
    assert d["accuracy"] == 1.0 and d["n_healthy_bearings"] == 3 and d["false_alarms"] == 0
    row = d["per_recording"][0]
    assert (row["truth"], row["prediction"], row["faulty_bearing"], row["truth_bearing"]) == (
        "outer",
        "outer",
        "DE",
        "DE",
    )
    # a wrong bearing is a machine-level miss even with the right fault type
    swapped = two_bearing_machine(de_imp + noise(s, 2), noise(s, 3), noise(s, 4), "outer", "FE")
    ev = evaluate_machines([swapped])
    assert ev.accuracy == 0.0 and ev.bearing_scores()["false_alarms"] == 1
    json.dumps(ev.to_dict())  # JSON-ready


# ---- real CWRU data (skipped where absent) -------------------------------------------------
# Measured on the 86-file folder with `frbd evaluate cwru ../shared/data/cwru --json` (channel
# auto: every sensor, no label read; deterministic):
#   machine level, all 85 fault records   65/85  (76 %)
#   DE 12 kHz inner+outer 0.007-0.021 in  36/40  (OR014@6 197-200 missed)
#   DE 12 kHz all 60 fault records        46/60
#   fan-end fault records                 19/25  (285 blamed on DE by exclusion, 298-302)
#   healthy bearings called faulty         1/79  (285: the DE bearing, by exclusion)
#   97.mat: both bearings healthy
MEASURED = {"machine": (65, 85), "de_race": (36, 40), "de_all": (46, 60), "fe": (19, 25), "false_alarms": 1}


@needs_cwru()
def test_cwru_machine_level_accuracy_and_false_alarms(cwru_evaluation):
    ev = cwru_evaluation
    d = ev.to_dict()
    rows = d["per_recording"]
    assert sorted(r["file"] for r in rows) == sorted(cwru_files()["file"])
    t = cwru_files().set_index("file")
    for r in rows:  # the truth bearing is the file's fault end, from FILES.csv
        end = t.loc[r["file"], "fault_end"]
        assert r["truth_bearing"] == (end if end != "none" else None), r["file"]
    bs = ev.bearing_scores()
    n_files = len(t)
    # healthy bearings: every bearing of a normal record, and all but the faulty one of a fault record
    assert bs["n_healthy_bearings"] == sum(len(r["bearings"]) - (r["truth"] != "normal") for r in rows)
    measured_folder = n_files == 86
    # at most one more false alarm than measured, and never more than 2 of them in all
    assert bs["false_alarms"] <= (
        MEASURED["false_alarms"] + 1 if measured_folder else max(2, bs["n_healthy_bearings"] // 30)
    )
    for r in rows:
        if r["truth"] == "normal":
            assert r["prediction"] == "normal" and all(b["verdict"] == "normal" for b in r["bearings"]), r[
                "file"
            ]
    g = {x["group"]: x for x in d["groups"]}
    if measured_folder:
        for key, name in (
            ("machine", "machine: all fault records (right bearing and fault)"),
            ("de_race", "machine: DE 12 kHz inner+outer 0.007-0.021 in"),
            ("de_all", "machine: DE 12 kHz all fault records"),
            ("fe", "machine: fan-end fault records"),
        ):
            correct, n = MEASURED[key]
            assert g[name]["n"] == n and g[name]["correct"] >= correct - 1, (name, g[name])


@needs_cwru(105, 294)
def test_cwru_diagnose_names_the_faulty_bearing_without_the_label(tmp_path):
    from click.testing import CliRunner

    from frbd_data.cli import main

    def run(args):
        res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
        return res.exit_code, res.stdout, res.stderr

    for f, end, fault in (("105.mat", "DE", "inner"), ("294.mat", "FE", "outer")):
        code, out, err = run(["diagnose", CWRU_DIR / f, "--json"])
        assert code == 0, err
        d = json.loads(out)
        assert (d["prediction"], d["faulty_bearing"]) == (fault, end)
        other = "FE" if end == "DE" else "DE"
        assert {b["channel"]: b["verdict"] for b in d["bearings"]}[other] == "normal"
        code, out, err = run(["diagnose", CWRU_DIR / f])
        assert code == 0 and f"machine: {fault} at {end}" in out


@needs_cwru()
def test_rules_constants_sit_on_a_plateau(cwru_dir):
    """The per-channel accuracy of the rules stays on its plateau when each constant moves over the
    range the README gives (sk_threshold 0.8-1.5, threshold_db 12-14): chosen on the drive-end
    records, checked on the fan-end records."""
    from classify.evaluation.evaluate import evaluate_recordings
    from frbd_data.recordings.loaders import load_cwru

    t = cwru_files()
    sel = t[(t["fs_hz"] == 12_000.0) & t["fault_end"].isin(["DE", "FE"])]
    recs = [load_cwru(cwru_dir / f, end) for f, end in zip(sel["file"], sel["fault_end"], strict=True)]
    ends = sel["fault_end"].tolist()

    def correct(**kw):
        ev = evaluate_recordings(recs, classifier=EnvelopeRuleClassifier(**kw), resample_hz=None)
        ok = ev.table["correct"].tolist()
        return tuple(sum(o for o, e in zip(ok, ends, strict=True) if e == end) for end in ("DE", "FE"))

    base = correct()
    for kw in ({"sk_threshold": 0.8}, {"sk_threshold": 1.5}, {"threshold_db": 13.0}, {"threshold_db": 14.0}):
        de, fe = correct(**kw)
        assert abs(de - base[0]) <= 1 and abs(fe - base[1]) <= 1, (kw, (de, fe), base)


def test_simulated_machine_blames_the_simulated_fault_and_not_the_healthy_bearing():
    """Physics signals: a 6205 with an outer-race spall at the drive end, a healthy 6203 at the fan
    end whose sensor also picks up a third of the drive end's vibration; and a healthy machine."""
    from dataclasses import replace

    from frbd_data.physics.defects import Spall
    from frbd_data.physics.simulator import simulate

    s = 3.0
    de = simulate("6205-2RS", defects=Spall("outer", 0.3, 0.4, 0.15), duration_s=s, seed=1).to_recording(
        "sim/de"
    )
    fe = simulate("6203-2RS", duration_s=s, seed=2).to_recording("sim/fe")
    de_h = simulate("6205-2RS", duration_s=s, seed=3).to_recording("sim/de_h")
    assert de.speed_rpm == fe.speed_rpm and de.fs_hz == fe.fs_hz

    def machine(a, b, fault_type, fault_channel):
        a, b = replace(a, channel="DE"), replace(b, channel="FE")
        return Machine((a, b), (True, True), "sim", fault_type, fault_channel)

    mixed = replace(fe, signal=fe.signal + de.signal / 3.0)
    d = MachineDiagnoser().diagnose(machine(de, mixed, "outer", "DE"))
    assert (d.prediction, d.faulty_bearing) == ("outer", "DE") and d.bearing("FE").verdict == "normal"
    d = MachineDiagnoser().diagnose(machine(de_h, fe, "normal", None))
    assert d.prediction == "normal" and not any(b.faulty for b in d.bearings)


def test_two_sensors_at_one_bearing_are_one_bearing():
    """Horizontal and vertical accelerometers at one bearing (XJTU-SY, IMS style): one bearing entry,
    the verdict named by its first sensor, and no false alarm from its second sensor."""
    from dataclasses import replace

    s = 5.0
    imp = impacts(B6205.frequencies(RPM).bpfo_hz, s, 11)
    h = replace(sensor(imp + noise(s, 12), "H", B6205, "outer"), sensor_location="test_bearing")
    v = replace(sensor(0.7 * imp + noise(s, 13), "V", B6205, "outer"), sensor_location="test_bearing")
    other = replace(sensor(noise(s, 14), "S", B6203, "outer"), sensor_location="support_bearing")
    m = Machine((h, v, other), (True, True, True), "xy", "outer", "V")  # the label names the second sensor
    assert m.bearing_channel("V") == "H" and [r.channel for r in m.sensors_at("V")] == ["H", "V"]
    assert m.truth_for("H") == m.truth_for("V") == "outer" and m.truth_for("S") == "normal"
    d = MachineDiagnoser().diagnose(m)
    assert [b.channel for b in d.bearings] == ["H", "S"] and d.bearing("H").channels == ("H", "V")
    assert (d.prediction, d.faulty_bearing) == ("outer", "H")
    ev = evaluate_machines([m])
    assert ev.accuracy == 1.0 and ev.bearing_scores()["false_alarms"] == 0


def test_a_trained_classifier_diagnoses_each_bearing_on_its_own_sensor():
    """A WindowModel-like classifier: each bearing's sensor gets the model's verdict, and the machine's
    faulty bearing is the one with the largest mean fault probability."""

    class Loud:  # calls a window faulty (outer) when its RMS is large
        name = "loud"
        classes_ = np.array(["normal", "outer"])

        def predict_proba(self, w):
            x = np.asarray(w.X if hasattr(w, "X") else w, dtype=float)
            rms = np.sqrt((x**2).mean(axis=1))
            p = 1.0 / (1.0 + np.exp(-(rms - 20.0)))  # m/s^2: DE 49, FE 4.9, BA 1
            return np.column_stack([1 - p, p])

    s = 3.0
    m = two_bearing_machine(noise(s, 1) * 50, noise(s, 2) * 5, noise(s, 3), "outer", "DE")
    d = MachineDiagnoser(Loud()).diagnose(m)
    assert (d.prediction, d.faulty_bearing) == ("outer", "DE") and d.bearing("FE").verdict == "normal"
    assert d.bearing("DE").probabilities["outer"] > 0.5 and d.rule == "loud"


def test_a_model_that_needs_target_windows_adapts_to_what_it_evaluates():
    """The contract of the DA models (frbd benchmark's sim_to_real_da): adapted again, without labels,
    to the windows of the recordings (or the bearings' sensors) it is evaluated on."""
    from classify.evaluation.evaluate import evaluate_recordings

    seen = []

    class NeedsTarget:
        name = "da"
        classes_ = np.array(["normal", "outer"])
        needs_target_windows = True

        def __init__(self, offset=None):
            self.offset = offset

        def adapted(self, windows):
            seen.append(len(windows.X))
            return NeedsTarget(offset=float(np.sqrt((windows.X**2).mean())))

        def predict_proba(self, w):
            assert self.offset is not None, "used without adaptation"
            rms = np.sqrt((np.asarray(w.X) ** 2).mean(axis=1))
            p = (rms > self.offset).astype(float)
            return np.column_stack([1 - p, p])

    s = 3.0
    m = two_bearing_machine(noise(s, 1) * 50, noise(s, 2), noise(s, 3), "outer", "DE")
    d = evaluate_machines([m], classifier=NeedsTarget()).results[0]
    assert seen == [6]  # the 3 windows of each of the two bearings' sensors, not the witness
    assert (d.prediction, d.faulty_bearing) == ("outer", "DE")
    ev = evaluate_recordings([m.sensors[0], m.sensors[1]], classifier=NeedsTarget())
    assert seen[-1] == 6 and ev.table["prediction"].tolist() == ["outer", "normal"]
