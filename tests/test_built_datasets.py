"""Datasets built by bearing-datasets, read as Recordings: selection, fault orders, the truth of each
sensor's own bearing, units, per-signal errors, ``frbd diagnose`` on one signal of a build.

Two private builds, both made offline by bearing-datasets' own ``build()`` from a ``dataset.yaml``
with a ``type: local`` source: a tiny synthetic rig (always) and a few real CWRU files (skipped when
``../shared/data/cwru`` is absent). The network is switched off while they are built.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import socket
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from frbd_data.bearings import KinematicBearing, catalogue
from frbd_data.cli import main
from frbd_data.errors import FrbdError, UnknownNameError
from frbd_data.recordings.built import (
    AT_FAULT,
    HEALTHY_BEARING,
    HEALTHY_MACHINE,
    OFF_BEARING,
    BuiltDataset,
    SignalError,
    local_cwru_spec,
    open_built,
    parse_where,
)

bd = pytest.importorskip("bearing_datasets")

G = 9.80665
FS = 12_000.0
RPM = 1797.0
# fault orders CWRU publishes (bsf = its rolling-element column / 2): the two rig bearings below
ORDERS_6205 = {"bpfo": 3.5848, "bpfi": 5.4152, "bsf": 4.7135 / 2, "ftf": 0.39828}
ORDERS_6203 = {"bpfo": 3.0530, "bpfi": 4.9469, "bsf": 3.9874 / 2, "ftf": 0.3817}


def run(args):
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def one_line_error(args) -> str:
    code, out, err = run(args)
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("frbd: error: "), err
    assert "Traceback" not in out + err
    return lines[0]


@contextlib.contextmanager
def offline():
    """No network while bearing-datasets builds: a connection to a host fails the test."""
    real = socket.socket.connect

    def connect(sock, address):
        if sock.family in (socket.AF_INET, socket.AF_INET6):
            raise AssertionError(f"bearing-datasets tried to use the network: {address}")
        return real(sock, address)

    def resolve(host, *args, **kwargs):
        raise AssertionError(f"bearing-datasets tried to use the network: looked up {host}")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(socket.socket, "connect", connect)
        mp.setattr(socket, "getaddrinfo", resolve)
        yield


def build_offline(spec: Path, root: Path) -> Path:
    with offline():
        return bd.build(spec, root=root)


# ---- a tiny synthetic rig ---------------------------------------------------------------------
SYN_BUILDER = textwrap.dedent(
    '''
    """A synthetic rig: one .npz per recording, its labels in the entry 'info' (JSON)."""
    import json
    from pathlib import Path

    import numpy as np

    CHANNELS = {
        "tb": {"sensor_location": "test_bearing", "quantity": "acceleration", "unit": "g",
               "sensitivity": "none"},
        "sb": {"sensor_location": "support_bearing", "quantity": "acceleration", "unit": "m/s^2",
               "sensitivity": "none"},
        "base": {"sensor_location": "base", "quantity": "acceleration", "unit": "V",
                 "sensitivity": "100 mV/g"},
        "cur": {"sensor_location": "motor_supply", "quantity": "current", "unit": "A",
                "sensitivity": "none"},
    }


    def recordings(raw_dir):
        for f in sorted(Path(raw_dir).glob("*.npz")):
            z = np.load(f)
            yield {**json.loads(str(z["info"])), "signals": {c: z[c] for c in CHANNELS}}
    '''
)


def outer_race_g(seconds: float, seed: int) -> np.ndarray:
    """Outer-race impacts of the 6205 at 1797 rpm in noise, in g."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    x = 0.02 * rng.standard_normal(n)
    tb = np.arange(36) / FS
    burst = np.exp(-tb * 1200.0) * np.sin(2 * np.pi * 3000.0 * tb)
    bpfo_hz = ORDERS_6205["bpfo"] * RPM / 60
    t = 0.0
    while t * FS < n - 40:
        x[int(t * FS) : int(t * FS) + 36] += 0.1 * burst
        t += (1 + 0.01 * rng.standard_normal()) / bpfo_hz
    return x


def _per_channel(tb, sb, base, cur):
    return {"tb": tb, "sb": sb, "base": base, "cur": cur}


def _synthetic_raw(raw: Path) -> dict[str, dict[str, np.ndarray]]:
    """Three recordings (healthy, outer, inner at a varying speed); returns the stored samples."""
    raw.mkdir()
    rng = np.random.default_rng(1)
    stored = {}
    recs = [
        ("healthy", "normal", "none", 0.0, "constant", "6205"),
        ("outer", "outer", "test_bearing", 0.5, "constant", "6205"),
        ("inner_vs", "inner", "test_bearing", 0.3, "varying", "6203"),  # its base carries the 6203's orders
    ]
    for i, (rid, ft, loc, size, profile, base_bearing) in enumerate(recs):
        n = int(2 * FS)
        tb = outer_race_g(2.0, i) if ft == "outer" else 0.02 * rng.standard_normal(n)
        signals = {
            "tb": tb,
            "sb": 0.2 * rng.standard_normal(n),
            "base": 0.1 * 0.5 * tb,  # volts of a 100 mV/g sensor seeing half the test bearing's g
            "cur": np.sin(np.arange(n) * 2 * np.pi * 50 / FS),
        }
        orders_base = ORDERS_6205 if base_bearing == "6205" else ORDERS_6203
        info = {
            "recording_id": rid,
            "native_label": rid.upper(),
            "fault_type": ft,
            "fault_location": loc,
            "fault_origin": "none" if ft == "normal" else "artificial",
            "fault_size_mm": size,
            "speed_rpm": RPM,
            "speed_profile": profile,
            "load": 100.0,
            "load_unit": "N",
            "bearing_id": f"tb-{rid}",
            "fs": FS,
            "bearing_model": _per_channel("6205-2RS", "6203-2RS", f"{base_bearing}-2RS", "6205-2RS"),
            **{
                k: _per_channel(ORDERS_6205[k], ORDERS_6203[k], orders_base[k], ORDERS_6205[k])
                for k in ORDERS_6205
            },
        }
        np.savez(raw / f"{rid}.npz", info=np.array(json.dumps(info)), **signals)
        stored[rid] = signals
    return stored


def _private_spec(spec_dir: Path, name: str, source: dict, builder: str, **more) -> Path:
    spec_dir.mkdir(parents=True)
    spec = {
        "name": name,
        "license": "test data",
        "citation": "frbd tests",
        "sources": [{"type": "local", **source}],
        **more,
    }
    (spec_dir / "dataset.yaml").write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    (spec_dir / "builder.py").write_text(builder, encoding="utf-8")
    return spec_dir


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """(root, stored samples): the synthetic rig built by bearing-datasets into root/syn_rig."""
    base = tmp_path_factory.mktemp("syn")
    stored = _synthetic_raw(base / "raw")
    spec = _private_spec(
        base / "spec", "syn_rig", {"path": str(base / "raw"), "include": "*.npz"}, SYN_BUILDER
    )
    root = base / "root"
    out = build_offline(spec, root)
    assert out == root / "syn_rig" and (out / "manifest.json").is_file()
    return root, stored


@pytest.fixture(scope="module")
def syn(synthetic) -> BuiltDataset:
    return open_built("syn_rig", root=synthetic[0])


def test_opened_by_name_folder_and_the_bearing_datasets_root(synthetic, monkeypatch):
    root, _ = synthetic
    by_folder = open_built(root / "syn_rig")
    assert by_folder.name == "syn_rig" and by_folder.path == root / "syn_rig"
    monkeypatch.setenv("BEARING_DATASETS_ROOT", str(root))
    by_env = open_built("syn_rig")
    assert by_env.signal_ids == by_folder.signal_ids == open_built("syn_rig", root=root).signal_ids


def test_default_selection_is_the_vibration_signals(syn):
    # 3 recordings x 3 acceleration channels; the motor current is left out, and counted
    assert len(syn) == 9 and syn.n_signals_total == 12
    assert syn.excluded == {"current": 1 * 3}
    assert set(syn.metadata["channel"]) == {"tb", "sb", "base"}


def test_labels_are_those_of_each_sensors_own_bearing(syn):
    lab = syn.labels
    expected = {
        # signal: (truth, group)
        "healthy/tb": ("normal", HEALTHY_MACHINE),
        "healthy/sb": ("normal", HEALTHY_MACHINE),
        "healthy/base": ("normal", HEALTHY_MACHINE),
        "outer/tb": ("outer", AT_FAULT),
        "outer/sb": ("normal", HEALTHY_BEARING),  # the support bearing is healthy
        "outer/base": ("outer", OFF_BEARING),  # the base plate carries the test bearing's orders
        "inner_vs/tb": ("inner", AT_FAULT),
        "inner_vs/sb": ("normal", HEALTHY_BEARING),
        "inner_vs/base": ("normal", OFF_BEARING),  # ... here the 6203's: not the faulty bearing
    }
    got = {sid: (lab.loc[sid, "truth"], lab.loc[sid, "scoring_group"]) for sid in lab.index}
    assert got == expected
    assert (lab["machine_fault_type"] == syn.metadata.set_index("signal_id")["fault_type"]).all()
    assert syn.group_counts() == {AT_FAULT: 2, HEALTHY_BEARING: 2, OFF_BEARING: 2, HEALTHY_MACHINE: 3}


def test_a_recording_carries_its_own_orders_units_and_both_labels(syn, synthetic):
    _, stored = synthetic
    tb = syn.recording("outer/tb")
    assert isinstance(tb.bearing, KinematicBearing) and tb.bearing.name == "6205-2RS"
    assert tb.bearing.fault_orders() == pytest.approx({k: ORDERS_6205[k] for k in tb.bearing.fault_orders()})
    assert (tb.fs_hz, tb.speed_rpm, tb.unit, tb.fault_type, tb.fault_location) == (
        FS,
        RPM,
        "m/s^2",
        "outer",
        "test_bearing",
    )
    np.testing.assert_allclose(tb.signal, stored["outer"]["tb"] * G, rtol=1e-12)  # g -> m/s^2
    assert tb.extra["stored_unit"] == "g" and tb.extra["sensor_at_fault"] is True
    assert tb.recording_id == "syn_rig/outer/tb" and tb.extra["signal_id"] == "outer/tb"
    assert (tb.label, tb.bearing_id, tb.fault_size_mm, tb.load_hp) == ("OUTER", "tb-outer", 0.5, None)
    assert (tb.extra["load"], tb.extra["load_unit"]) == (100.0, "N")

    sb = syn.recording("outer/sb")
    assert sb.bearing.name == "6203-2RS" and sb.bearing.bpfo == pytest.approx(ORDERS_6203["bpfo"])
    assert (sb.fault_type, sb.fault_location, sb.fault_size_mm) == ("normal", "none", 0.0)
    assert sb.extra["machine_fault_type"] == "outer" and sb.extra["machine_fault_location"] == "test_bearing"
    assert sb.extra["scoring_group"] == HEALTHY_BEARING and sb.extra["sensor_at_fault"] is False
    np.testing.assert_allclose(sb.signal, stored["outer"]["sb"], rtol=0)  # stored in m/s^2 already

    base = syn.recording("outer/base")  # volts of a 100 mV/g sensor: V / 0.1 V/g * 9.80665
    np.testing.assert_allclose(base.signal, stored["outer"]["base"] / 0.1 * G, rtol=1e-12)
    np.testing.assert_allclose(base.signal, 0.5 * tb.signal, rtol=1e-12)
    assert base.unit == "m/s^2" and base.extra["stored_unit"] == "V"
    # the metadata of frbd's windows keep the relabelled truth
    assert sb.metadata()["fault_type"] == "normal" and sb.metadata()["bpfo"] == pytest.approx(3.053)


def test_where_terms_compare_as_the_columns_type(synthetic):
    root, _ = synthetic

    def ids(*where):
        return open_built("syn_rig", root=root, where=list(where)).signal_ids

    assert ids("fault_type=outer") == ["outer/tb", "outer/sb", "outer/base"]
    assert ids("fault_type=outer", "channel=tb") == ["outer/tb"]  # AND-ed
    assert ids("fs=12000", "channel=sb") == ["healthy/sb", "inner_vs/sb", "outer/sb"]  # 12000 == 12000.0
    assert ids("sensor_at_fault=true") == ["inner_vs/tb", "outer/tb"]
    assert ids("sensor_at_fault=False", "fault_type!=normal", "channel!=base") == ["inner_vs/sb", "outer/sb"]
    assert ids("fault_type=outer,inner", "channel=tb") == ["inner_vs/tb", "outer/tb"]
    assert ids("fault_size_mm=0.3", "channel=base") == ["inner_vs/base"]
    assert ids("quantity=current") == ["healthy/cur", "inner_vs/cur", "outer/cur"]  # named: no default
    assert parse_where({"channel": ["tb", "sb"]})[0].values == ("tb", "sb")


def test_bad_where_terms(synthetic):
    root, _ = synthetic
    with pytest.raises(UnknownNameError, match=r"'fault_typ'.*Did you mean 'fault_type'.*Known: dataset, "):
        open_built("syn_rig", root=root, where=["fault_typ=outer"])
    with pytest.raises(UnknownNameError, match=r"fault_type value 'outr'.*'outer'"):
        open_built("syn_rig", root=root, where=["fault_type=outr"])
    with pytest.raises(FrbdError, match=r"speed_rpm holds numbers, 'fast' is not one"):
        open_built("syn_rig", root=root, where=["speed_rpm=fast"])
    with pytest.raises(FrbdError, match=r"sensor_at_fault is True/False, 'maybe'"):
        open_built("syn_rig", root=root, where=["sensor_at_fault=maybe"])
    with pytest.raises(FrbdError, match=r"matches fs=48000: fs is 12000"):
        open_built("syn_rig", root=root, where=["fs=48000"])
    with pytest.raises(FrbdError, match=r"fault_type=normal: 4; sensor_at_fault=true: 2"):
        open_built("syn_rig", root=root, where=["fault_type=normal", "sensor_at_fault=true"])
    with pytest.raises(FrbdError, match="must be COLUMN=VALUE"):
        parse_where(["fault_type"])


def test_bad_names_and_folders(synthetic, tmp_path, monkeypatch):
    root, _ = synthetic
    with pytest.raises(UnknownNameError, match=r"build 'syn_rg' in .*Did you mean 'syn_rig'"):
        open_built("syn_rg", root=root)
    with pytest.raises(FrbdError, match="does not exist"):
        open_built(tmp_path / "missing")
    with pytest.raises(FrbdError, match="holds builds syn_rig"):
        open_built(root)  # the root itself, not a build
    (tmp_path / "empty").mkdir()
    with pytest.raises(FrbdError, match="no manifest.json"):
        open_built(tmp_path / "empty")
    monkeypatch.delenv("BEARING_DATASETS_ROOT", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))  # no saved root either
    monkeypatch.delenv("APPDATA", raising=False)
    with pytest.raises(FrbdError, match="no datasets root"):
        open_built("syn_rig")
    with pytest.raises(FrbdError, match="no dataset is built"):
        open_built("syn_rig", root=tmp_path / "empty")


def test_unknown_and_ambiguous_signal_names(syn):
    with pytest.raises(UnknownNameError, match=r"'outer/tbb'.*Did you mean 'outer/tb'"):
        syn.recording("outer/tbb")
    with pytest.raises(UnknownNameError, match=r"'outer/tbb'.*Did you mean 'outer/tb'"):
        syn.find_signal("outer/tbb")
    assert syn.find_signal("outer") == "outer/tb"  # a recording id: its sensor at the fault
    assert syn.find_signal("outer", "sb") == "outer/sb"
    with pytest.raises(UnknownNameError, match=r"channel of recording 'outer' 'bs'.*'sb'"):
        syn.find_signal("outer", "bs")
    with pytest.raises(FrbdError, match="recording 'healthy' has 3 signals"):
        syn.find_signal("healthy")  # no sensor at a fault to pick
    with pytest.raises(FrbdError, match="9 signals of syn_rig are selected"):
        syn.find_signal()
    with pytest.raises(FrbdError, match="not selected by the default quantity selection"):
        syn.find_signal("outer/cur")


def _without_outer_speed(root: Path, tmp_path: Path) -> tuple[Path, pd.DataFrame]:
    """A copy of the synthetic build whose metadata lost the speed of recording 'outer' (NaN), as
    a hand-edited or older build may; returns the folder and its metadata."""
    copy = tmp_path / "syn_nan"
    shutil.copytree(root / "syn_rig", copy)
    meta = pd.read_parquet(copy / "metadata.parquet")
    meta.loc[meta["recording_id"] == "outer", "speed_rpm"] = np.nan
    meta.to_parquet(copy / "metadata.parquet", index=False)
    return copy, meta


def test_undiagnosable_signals_are_listed_not_fatal(synthetic, tmp_path):
    root, _ = synthetic
    copy, meta = _without_outer_speed(root, tmp_path)
    ds = open_built(copy, where=["quantity=acceleration,current"])
    items = list(ds.iter_signals())
    assert [s.signal_id for s in items] == ds.signal_ids and len(items) == 12
    errors = {s.signal_id: s.error for s in items if not s.ok}
    assert set(errors) == {
        "healthy/cur",
        *(f"outer/{c}" for c in ("tb", "sb", "base", "cur")),
        *(f"inner_vs/{c}" for c in ("tb", "sb", "base", "cur")),
    }
    assert "quantity 'current' (A) is not a vibration" in errors["healthy/cur"]
    assert errors["outer/tb"] == "speed_rpm is not known (NaN in the metadata): give it to diagnose it"
    assert "speed_profile 'varying'" in errors["inner_vs/tb"]
    failed = next(s for s in items if s.signal_id == "outer/sb")
    assert (failed.recording, failed.truth, failed.scoring_group) == (None, "normal", HEALTHY_BEARING)
    assert (failed.recording_id, failed.label, failed.file) == (
        "syn_rig/outer/sb",
        "OUTER",
        "outer/sb",
    )  # the manifest names it
    assert failed.extra["machine_fault_type"] == "outer" and failed.extra["sensor_at_fault"] is False
    good = next(s for s in items if s.signal_id == "healthy/sb")
    assert good.recording.recording_id == good.recording_id
    assert good.extra.items() <= good.recording.extra.items()
    assert all(s.recording is not None and s.recording.fault_type == s.truth for s in items if s.ok)
    with pytest.raises(SignalError, match="outer/tb: speed_rpm is not known"):
        ds.recording("outer/tb")
    assert ds.recording("outer/tb", speed_rpm=1790).speed_rpm == 1790.0  # a given speed replaces it
    with pytest.raises(SignalError, match="healthy/cur: quantity 'current'"):
        list(ds.recordings())  # fail-fast iteration raises at the first one
    # a build without fault orders
    meta.drop(columns=["bpfo"]).to_parquet(copy / "metadata.parquet", index=False)
    with pytest.raises(SignalError, match="no fault orders: the build has no bpfo column"):
        open_built(copy).recording("healthy/tb")


def test_signals_are_read_one_at_a_time(syn, monkeypatch):
    calls = []
    real = syn._ds.signal
    monkeypatch.setattr(syn._ds, "signal", lambda sid, **kw: calls.append(sid) or real(sid, **kw))
    it = syn.iter_signals()
    assert calls == []  # nothing read before asked
    first = next(it)
    assert calls == [first.signal_id] == ["healthy/tb"]
    next(it)
    assert len(calls) == 2


def test_an_frbd_sweep_folder_opens_the_same_way(tmp_path):
    from frbd_data.datasets.config import parse_config
    from frbd_data.datasets.store import open_dataset
    from frbd_data.datasets.sweep import run_sweep

    cfg = {
        "name": "mini",
        "bearing": "6205-2RS",
        "duration_s": 0.05,
        "part_size": 2,
        "sweep": [{"name": "g", "axes": {"location": ["none", "outer"]}}],
    }
    out = tmp_path / "mini"
    run_sweep(parse_config(cfg, source="t.yaml")[1], out, workers=1)
    sim = open_dataset(out)
    built = open_built(out)
    assert built.signal_ids == sim.metadata["signal_id"].tolist()
    for i, item in enumerate(built.iter_signals()):
        mine, theirs = item.recording, sim.to_recording(i)
        np.testing.assert_array_equal(mine.signal, theirs.in_unit("m/s^2").signal)
        assert (mine.fault_type, mine.fs_hz, mine.speed_rpm) == (
            theirs.fault_type,
            theirs.fs_hz,
            theirs.speed_rpm,
        )
        assert mine.bearing.fault_orders() == pytest.approx(theirs.bearing.fault_orders(), rel=1e-6)
        assert item.scoring_group == (HEALTHY_MACHINE if theirs.fault_type == "normal" else AT_FAULT)


def test_diagnose_one_signal_of_a_build(synthetic):
    root, _ = synthetic
    code, out, err = run(["diagnose", "syn_rig", "--root", root, "--signal", "outer/tb"])
    assert code == 0, err
    assert "(syn_rig/outer/tb, 12000 Hz, 1797 rpm, 6205-2RS" in out
    assert (
        "truth: outer for 6205-2RS at test_bearing (sensor at the fault; machine: outer at test_bearing)"
        in out
    )
    assert "diagnosis: outer" in out and "BPFO harmonics" in out
    code, out, err = run(
        ["diagnose", root / "syn_rig", "--where", "recording_id=outer", "--where", "channel=sb", "--json"]
    )
    assert code == 0, err
    d = json.loads(out)
    assert (d["signal_id"], d["truth"], d["scoring_group"], d["machine_fault_type"]) == (
        "outer/sb",
        "normal",
        HEALTHY_BEARING,
        "outer",
    )
    assert d["bearing"] == "6203-2RS" and d["correct"] == (d["prediction"] == "normal")


def test_diagnose_bad_build_invocations(synthetic, tmp_path):
    root, _ = synthetic
    assert (
        "did you mean 'outer/tb'"
        in one_line_error(["diagnose", "syn_rig", "--root", root, "--signal", "outer/t"]).lower()
    )
    assert "the selection holds 3 recordings of syn_rig" in one_line_error(["diagnose", root / "syn_rig"])
    assert "unknown metadata column 'chanel'" in one_line_error(
        ["diagnose", root / "syn_rig", "--where", "chanel=tb"]
    )
    assert "does not apply to a bearing-datasets build" in one_line_error(
        ["diagnose", root / "syn_rig", "--signal", "outer/tb", "--fs", 1000]
    )
    msg = one_line_error(["diagnose", root / "syn_rig", "--signal", "inner_vs/tb"])
    assert "speed_profile 'varying'" in msg and "--rpm" in msg
    p = tmp_path / "x.npy"
    np.save(p, np.ones(10))
    assert "--signal applies to bearing-datasets builds" in one_line_error(["diagnose", p, "--signal", "a"])
    code, out, err = run(["diagnose", root / "syn_rig", "--signal", "inner_vs/tb", "--rpm", RPM, "--json"])
    assert code == 0, err
    assert json.loads(out)["speed_rpm"] == RPM


# ---- real CWRU files ----------------------------------------------------------------------------
ELEMENT = {
    "normal": "normal",
    "inner_race": "inner",
    "outer_race": "outer",
    "rolling_element": "rolling_element",
}


@pytest.fixture(scope="module")
def cwru_picks(cwru_dir) -> pd.DataFrame:
    """One normal, one drive-end and one fan-end fault file, chosen from FILES.csv."""
    table = pd.read_csv(cwru_dir / "FILES.csv")
    table = table[[(cwru_dir / f).is_file() for f in table["file"]]]
    picks = []
    for end in ("none", "DE", "FE"):
        rows = table[table["fault_end"] == end]
        if end != "none":
            rows = rows[(rows["fs_hz"] == 12000) & (rows["element"] == "inner_race")]
        if rows.empty:
            pytest.skip(f"no {end} file of that kind in {cwru_dir}/FILES.csv")
        picks.append(rows.iloc[0])
    return pd.DataFrame(picks).set_index("fault_end")


@pytest.fixture(scope="module")
def cwru_built(cwru_dir, cwru_picks, tmp_path_factory) -> BuiltDataset:
    base = tmp_path_factory.mktemp("cwru_bd")
    n = local_cwru_spec(base / "spec", cwru_dir, name="cwru_few", files=cwru_picks["file"])
    assert n == len(cwru_picks)
    out = build_offline(base / "spec", base / "root")
    return open_built(out)


def _channels(path: Path) -> set[str]:
    from frbd_data.recordings.loaders import load_cwru

    return set(load_cwru(path, "DE").extra["channels_present"])


def _sid(built: BuiltDataset, file: str, channel: str) -> str:
    m = built.metadata
    return str(m[(m["source_file"] == file) & (m["channel"] == channel)]["signal_id"].iloc[0])


def test_cwru_build_signals_and_groups(cwru_built, cwru_picks, cwru_dir):
    n_expected = sum(len(_channels(cwru_dir / f)) for f in cwru_picks["file"])
    assert len(cwru_built) == n_expected
    lab = cwru_built.labels
    for end, pick in cwru_picks.iterrows():
        for channel in sorted(_channels(cwru_dir / pick["file"])):
            row = lab.loc[_sid(cwru_built, pick["file"], channel)]
            if end == "none":
                assert (row["truth"], row["scoring_group"]) == ("normal", HEALTHY_MACHINE)
            elif channel == end:
                assert (row["truth"], row["scoring_group"]) == (ELEMENT[pick["element"]], AT_FAULT)
            elif channel == "BA":
                assert (row["truth"], row["scoring_group"]) == (ELEMENT[pick["element"]], OFF_BEARING)
            else:
                assert (row["truth"], row["scoring_group"]) == ("normal", HEALTHY_BEARING)


def test_cwru_orders_samples_and_labels(cwru_built, cwru_picks, cwru_dir):
    from frbd_data.recordings.loaders import load_cwru

    de_file, fe_file = cwru_picks.loc["DE", "file"], cwru_picks.loc["FE", "file"]
    de = cwru_built.recording(_sid(cwru_built, de_file, "DE"))
    assert de.bearing.name == "6205-2RS"
    assert de.bearing.bpfo == pytest.approx(3.585, abs=1e-3) and de.bearing.bpfi == pytest.approx(
        5.415, abs=1e-3
    )
    assert de.bearing.fault_orders() == pytest.approx(catalogue("6205-2RS").fault_orders(), abs=1e-3)
    mine = load_cwru(cwru_dir / de_file, "DE")
    np.testing.assert_allclose(de.signal, mine.signal * G, rtol=1e-12)  # g -> m/s^2
    assert (de.speed_rpm, de.fs_hz, de.fault_type) == (mine.speed_rpm, mine.fs_hz, mine.fault_type)

    fe_of_de = cwru_built.recording(_sid(cwru_built, de_file, "FE"))  # healthy fan-end bearing
    assert (fe_of_de.fault_type, fe_of_de.bearing.name) == ("normal", "6203-2RS")
    assert fe_of_de.bearing.fault_orders() == pytest.approx(catalogue("6203-2RS").fault_orders(), abs=1e-3)
    assert fe_of_de.extra["machine_fault_type"] == ELEMENT[cwru_picks.loc["DE", "element"]]
    assert fe_of_de.extra["machine_fault_location"] == "motor_bearing_de"

    fe = cwru_built.recording(_sid(cwru_built, fe_file, "FE"))
    assert (fe.fault_type, fe.extra["scoring_group"], fe.bearing.name) == ("inner", AT_FAULT, "6203-2RS")
    de_of_fe = cwru_built.recording(_sid(cwru_built, fe_file, "DE"))
    assert (de_of_fe.fault_type, de_of_fe.extra["scoring_group"]) == ("normal", HEALTHY_BEARING)


def test_cwru_diagnose_a_signal_of_the_build_as_its_file(cwru_built, cwru_picks, cwru_dir):
    de_file = cwru_picks.loc["DE", "file"]
    rec_id = cwru_built.metadata.set_index("source_file").loc[de_file, "recording_id"].iloc[0]
    code, out, err = run(["diagnose", cwru_built.path, "--signal", f"{rec_id}/DE", "--json"])
    assert code == 0, err
    d = json.loads(out)  # one signal: the rules alone, as the file's DE channel
    code, out, err = run(["diagnose", cwru_dir / de_file, "--channel", "DE", "--json"])
    assert code == 0, err
    f = json.loads(out)
    assert (
        d["signal_id"] == f"{rec_id}/DE"
        and d["truth"] == f["truth"] == ELEMENT[cwru_picks.loc["DE", "element"]]
    )
    assert d["prediction"] == f["prediction"] and d["rule"] == f["rule"]
    # the recording: every signal of it, as the whole file
    code, out, err = run(["diagnose", cwru_built.path, "--signal", rec_id, "--json"])
    assert code == 0, err
    m = json.loads(out)
    code, out, err = run(["diagnose", cwru_dir / de_file, "--json"])
    assert code == 0, err
    fm = json.loads(out)
    assert (m["prediction"], m["faulty_bearing"]) == (fm["prediction"], fm["faulty_bearing"])
    assert m["channels"] == fm["channels"] and m["faulty_bearing"] == "DE"
    code, out, err = run(["diagnose", cwru_built.path, "--signal", rec_id, "--channel", "FE"])
    assert code == 0, err
    assert "truth: normal for 6203-2RS at motor_bearing_nde (sensor at a healthy bearing; machine:" in out


# ---- frbd evaluate datasets ----------------------------------------------------------------------
def _evaluate_json(args) -> tuple[int, dict]:
    code, out, err = run(["evaluate", "datasets", *args, "--channel", "each", "--json"])
    assert code in (0, 1), err
    return code, json.loads(out)


def test_evaluate_a_build_scores_each_sensor_for_its_own_bearing(synthetic, syn):
    from classify.evaluation.evaluate import diagnose_recording

    root, _ = synthetic
    # the varying-speed recording is undiagnosable (see below): leave it out for a clean run
    code, d = _evaluate_json(["syn_rig", "--root", root, "--where", "recording_id!=inner_vs"])
    expected = [sid for sid in syn.signal_ids if not sid.startswith("inner_vs/")]
    assert (
        code == 0 and d["exit_code"] == 0 and d["n_failed"] == 0 and d["n_recordings"] == len(expected) == 6
    )
    per = {r["signal_id"]: r for r in d["per_recording"]}
    assert sorted(per) == sorted(expected)
    for sid, r in per.items():
        assert (r["truth"], r["scoring_group"]) == tuple(syn.labels.loc[sid, ["truth", "scoring_group"]])
        assert r["machine_fault_type"] == syn.labels.loc[sid, "machine_fault_type"]
        # the command diagnoses a signal exactly as the library does its Recording
        assert r["prediction"] == diagnose_recording(syn.recording(sid)).prediction, sid
    groups = {g["group"]: g for g in d["groups"]}
    assert {AT_FAULT, HEALTHY_BEARING, OFF_BEARING, HEALTHY_MACHINE} <= set(groups)
    for name in (AT_FAULT, HEALTHY_BEARING, OFF_BEARING, HEALTHY_MACHINE):
        rows = [r for r in per.values() if r["scoring_group"] == name]
        assert (
            groups[name]["n"] == len(rows) == int((syn.labels.loc[expected, "scoring_group"] == name).sum())
        )
        assert groups[name]["correct"] == sum(r["prediction"] == r["truth"] for r in rows)
        assert groups[name]["false_alarms"] == sum(
            r["truth"] == "normal" and r["prediction"] != "normal" for r in rows
        )
    n_ok = sum(r["prediction"] == r["truth"] for r in per.values())
    assert d["accuracy"] == pytest.approx(n_ok / 6)
    # the whole build: the varying-speed signals are failed rows, the run goes on, exit 1
    code, d = _evaluate_json(["syn_rig", "--root", root])
    assert code == 1 and d["n_recordings"] == len(syn) and d["n_failed"] == 3
    assert all("speed_profile 'varying'" in r["error"] for r in d["per_recording"] if r["prediction"] is None)


def test_evaluate_a_build_with_where_terms(synthetic):
    root, _ = synthetic
    _, d = _evaluate_json([root / "syn_rig", "--where", "channel=tb", "--where", "fault_type!=normal"])
    assert sorted(r["signal_id"] for r in d["per_recording"]) == ["inner_vs/tb", "outer/tb"]
    assert {r["scoring_group"] for r in d["per_recording"]} == {AT_FAULT}


def test_evaluate_a_build_lists_undiagnosable_signals(synthetic, tmp_path):
    root, _ = synthetic
    copy, _ = _without_outer_speed(root, tmp_path)
    code, d = _evaluate_json([copy, "--where", "recording_id=healthy,outer"])
    assert code == 1 and d["exit_code"] == 1 and d["n_recordings"] == 6 and d["n_failed"] == 3
    failed = [r for r in d["per_recording"] if r["prediction"] is None]
    assert sorted(r["signal_id"] for r in failed) == ["outer/base", "outer/sb", "outer/tb"]
    assert all("speed_rpm is not known" in r["error"] for r in failed)
    assert {r["scoring_group"] for r in failed} == {AT_FAULT, HEALTHY_BEARING, OFF_BEARING}
    assert d["n_diagnosed"] == 3 and d["n_scored"] == 3  # the accuracy is over the diagnosed ones
    code, out, err = run(["evaluate", "datasets", copy, "--channel", "each", "--fail-fast"])
    errors = [line for line in err.strip().splitlines() if not line.startswith("frbd: note: ")]
    assert code == 1 and len(errors) == 1 and errors[0].startswith("frbd: error: ") and not out


def test_evaluate_datasets_bad_usage_is_one_line(synthetic, tmp_path):
    root, _ = synthetic
    assert "unknown metadata column 'chanel'" in one_line_error(
        ["evaluate", "datasets", "syn_rig", "--root", root, "--where", "chanel=tb"]
    )
    assert "--where applies to 'frbd evaluate datasets' only" in one_line_error(
        ["evaluate", "cwru", tmp_path, "--where", "channel=DE"]
    )
    assert "--root applies to 'frbd evaluate datasets' only" in one_line_error(
        ["evaluate", "mfpt", tmp_path, "--root", tmp_path]
    )
    assert "does not apply to builds" in one_line_error(
        ["evaluate", "datasets", "syn_rig", "--root", root, "--channel", "tb"]
    )


def test_cwru_evaluate_build_agrees_with_the_files(cwru_built, cwru_picks, cwru_dir):
    """The signals at the fault get the verdicts `frbd evaluate cwru` gives their files."""
    _, d = _evaluate_json([cwru_built.path, "--where", "sensor_at_fault=true"])
    by_file = {r["file"]: r for r in d["per_recording"]}
    assert set(by_file) == set(cwru_picks.loc[["DE", "FE"], "file"])
    for end in ("DE", "FE"):
        f = cwru_picks.loc[end, "file"]
        code, out, err = run(["diagnose", cwru_dir / f, "--channel", end, "--json"])
        assert code == 0, err
        assert by_file[f]["prediction"] == json.loads(out)["prediction"]
        assert by_file[f]["scoring_group"] == AT_FAULT


def test_evaluate_a_build_as_machines(synthetic):
    """--channel auto: each recording is a machine of its signals: tb at the 6205 test bearing, sb at
    the 6203 support bearing, base a witness; the verdict names the faulty bearing."""
    root, _ = synthetic
    code, out, err = run(["evaluate", "datasets", "syn_rig", "--root", root, "--json"])
    assert code == 1, err  # the varying-speed recording cannot be diagnosed: listed, the run goes on
    d = json.loads(out)
    per = {r["recording_id"].split("/")[-1]: r for r in d["per_recording"]}
    assert set(per) == {"healthy", "outer", "inner_vs"} and d["level"] == "machine"
    assert per["inner_vs"]["prediction"] is None and "speed_profile 'varying'" in per["inner_vs"]["error"]
    outer = per["outer"]
    assert (outer["truth"], outer["truth_bearing"]) == ("outer", "tb")
    assert (outer["prediction"], outer["faulty_bearing"], outer["correct"]) == ("outer", "tb", True)
    models = {b["channel"]: (b["bearing_model"], b["verdict"]) for b in outer["bearings"]}
    assert models == {"tb": ("6205-2RS", "outer"), "sb": ("6203-2RS", "normal")}  # base: a witness
    healthy = per["healthy"]
    assert healthy["prediction"] == "normal" and healthy["faulty_bearing"] is None
    assert d["false_alarms"] == 0 and d["n_healthy_bearings"] == 3
    # one recording of the build: frbd diagnose uses all its signals
    code, out, err = run(["diagnose", "syn_rig", "--root", root, "--signal", "outer", "--json"])
    assert code == 0, err
    m = json.loads(out)
    assert (m["prediction"], m["faulty_bearing"]) == ("outer", "tb") and m["channels"] == ["tb", "sb", "base"]


def test_iter_recordings_groups_the_signals_of_each_recording(syn):
    groups = list(syn.iter_recordings())
    first_seen = list(dict.fromkeys(sid.split("/")[0] for sid in syn.signal_ids))
    ids = [sorted(s.signal_id for s in g) for g in groups]
    assert ids == [sorted(sid for sid in syn.signal_ids if sid.startswith(f"{r}/")) for r in first_seen]
    from frbd_data.recordings.machine import machines_of_built

    # recordings given as lists need not be stored together: interleaved signals stay apart
    by = {g[0].signal_id.split("/")[0]: g for g in groups}
    h, o = by["healthy"], by["outer"]
    out = list(machines_of_built([[o[0], o[1]], [h[0]], [o[2]]]))
    assert [m.machine_id for m in out] == ["syn_rig/outer", "syn_rig/healthy", "syn_rig/outer"]
