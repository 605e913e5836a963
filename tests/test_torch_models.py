"""The small neural networks of classify.models.neural: fitting, determinism, persistence, bad input."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from frbd_data.errors import FrbdError  # noqa: E402
from frbd_data.recordings.recording import Windows, segment  # noqa: E402

MODELS = ("CnnRawModel", "CnnEnvelopeModel")
FAST = {"max_epochs": 6, "batch_size": 32, "patience": 2, "val_fraction": 0.3}


@pytest.fixture(scope="module")
def windows() -> Windows:
    """4 classes x 3 simulated 0.6 s signals (6205-2RS, 12 kHz), 2,048-sample windows, hop 512."""
    import frbd_data as fd

    recs = []
    for c, loc in enumerate((None, "inner", "outer", "ball")):
        for i in range(3):
            res = fd.simulate(
                "6205-2RS",
                fd.Operating(speed_rpm=1730.0 + 30 * i, load_n=200.0),
                None if loc is None else fd.Spall(loc, depth_mm=0.3, length_mm=0.4, edge_radius_mm=0.1),
                duration_s=0.6,
                fs_hz=12_000,
                seed=10 * c + i,
            )
            recs.append(res.to_recording(recording_id=f"t/{loc or 'normal'}/{i}"))
    return segment(recs, 2048, hop=512)


@pytest.fixture(scope="module")
def fitted(windows):
    """One fitted model of each kind (shared by the read-only tests)."""
    from classify.models import neural as tm

    return {name: getattr(tm, name)(**FAST).fit(windows) for name in MODELS}


def _subset(w: Windows, idx) -> Windows:
    idx = np.asarray(idx)
    return Windows(X=w.X[idx], meta=w.meta.iloc[idx].reset_index(drop=True))


def test_torch_imported_only_by_the_model_module():
    import subprocess
    import sys

    code = "import sys, frbd_data, classify, classify.features; assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_pair_max_is_torchs_max_pool_bit_for_bit():
    """_MaxPool2 (the networks' pooling) gives nn.MaxPool1d(2)'s values and gradients exactly,
    ties included (after a ReLU most pairs of zeros tie) and for odd lengths (the last sample
    dropped)."""
    from classify.models.neural import _MaxPool2

    g = torch.Generator().manual_seed(0)
    for shape in ((7, 3, 385), (64, 8, 384), (2, 1, 5)):
        x = torch.randn(*shape, generator=g).relu().round(decimals=1)  # many exact ties
        up = torch.randn(*shape[:-1], shape[-1] // 2, generator=g)
        grads, outs = [], []
        for pool in (torch.nn.MaxPool1d(2), _MaxPool2()):
            xi = x.clone().requires_grad_()
            y = pool(xi)
            (y * up).sum().backward()
            outs.append(y.detach())
            grads.append(xi.grad)
        assert torch.equal(outs[0], outs[1]) and torch.equal(grads[0], grads[1])


@pytest.mark.parametrize("name", MODELS)
def test_predict_shapes_labels_and_probabilities(fitted, windows, name):
    m = fitted[name]
    assert m.name in ("cnn_raw", "cnn_envelope")
    assert list(m.classes_) == ["inner", "normal", "outer", "rolling_element"]
    pred = m.predict(windows)
    assert pred.shape == (len(windows),) and set(pred) <= set(m.classes_)
    p = m.predict_proba(windows)
    assert p.shape == (len(windows), 4)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_array_equal(pred, m.classes_[p.argmax(axis=1)])


@pytest.mark.parametrize("name", MODELS)
def test_learns_the_easy_simulated_faults(fitted, windows, name):
    m = fitted[name]
    assert np.mean(m.predict(windows) == windows.y) >= 0.9
    best = m.history_[m.best_epoch_ - 1]
    assert best["train_accuracy"] >= 0.8


@pytest.mark.parametrize("name", MODELS)
def test_validation_split_keeps_bearings_on_one_side(fitted, name):
    m = fitted[name]
    assert m.n_val_ > 0 and m.n_val_groups_ >= 4  # one of the 3 bearings of each class held out
    assert all("val_loss" in r for r in m.history_)


def test_grouped_split_never_shares_a_bearing():
    from classify.models.neural import grouped_validation_split

    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(20), 7).astype(str)
    y = np.repeat(np.array(["a", "b"] * 10), 7)
    tr, va = grouped_validation_split(y, groups, 0.25, rng)
    assert not set(groups[tr]) & set(groups[va])
    assert set(y[va]) == {"a", "b"} and set(y[tr]) == {"a", "b"}
    assert len(tr) + len(va) == len(y)


@pytest.mark.parametrize("name", MODELS)
def test_state_roundtrip_gives_identical_predictions(fitted, windows, name):
    import pickle

    m = fitted[name]
    state = m.get_state()
    assert isinstance(state["state_dict"], bytes)
    state = pickle.loads(pickle.dumps(state))  # plain data: survives joblib/pickle
    m2 = type(m).from_state(state)
    np.testing.assert_array_equal(m2.predict_proba(windows), m.predict_proba(windows))
    assert m2.explain() == m.explain()


@pytest.mark.parametrize("name", MODELS)
def test_safetensors_model_file_roundtrip(fitted, windows, name, tmp_path):
    """save_model writes the weights as safetensors and the rest as JSON in its header;
    load_classifier reads it without unpickling anything."""
    import json

    from safetensors import safe_open

    from classify.models.classifiers import load_classifier, save_model

    m = fitted[name]
    path = save_model(m, tmp_path / f"{m.name}.safetensors")
    with safe_open(str(path), framework="pt") as fh:
        meta = json.loads(fh.metadata()["frbd_json"])
        assert set(fh.keys()) == set(m.net_.state_dict())  # noqa: SIM118
    assert meta["name"] == m.name and meta["state"]["classes_"] == list(m.classes_)
    back = load_classifier(path)
    np.testing.assert_array_equal(back.predict_proba(windows), m.predict_proba(windows))
    with pytest.raises(FrbdError, match="saved as a .safetensors file"):
        save_model(m, tmp_path / "x.skops")


def test_envelope_state_keeps_preprocessing(fitted):
    st = fitted["CnnEnvelopeModel"].get_state()["preprocessing"]
    assert st["kind"] == "order_envelope_spectrum" and len(st["mean"]) == st["n_orders"] == 384


@pytest.mark.parametrize("name", MODELS)
def test_two_fits_are_identical_and_settings_restored(windows, name):
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 2))
    threads = torch.get_num_threads()
    det = torch.are_deterministic_algorithms_enabled()
    kw = {**FAST, "max_epochs": 2}
    a = getattr(tm, name)(**kw).fit(small)
    b = getattr(tm, name)(**kw).fit(small)
    np.testing.assert_array_equal(a.predict_proba(small), b.predict_proba(small))
    assert a.history_ == b.history_
    assert torch.get_num_threads() == threads and torch.are_deterministic_algorithms_enabled() == det


def test_deterministic_mode_is_switched_on_without_importing_inductor():
    """Inside a fit torch runs its deterministic algorithms, and switching them on does not import
    torch._inductor (``torch.use_deterministic_algorithms`` does, 4 s, for torch.compile only)."""
    code = (
        "import sys, torch\n"
        "from classify.models.neural import _torch_settings\n"
        "before = torch.are_deterministic_algorithms_enabled()\n"
        "with _torch_settings(1):\n"
        "    inside = torch.are_deterministic_algorithms_enabled()\n"
        "print(before, inside, torch.are_deterministic_algorithms_enabled(),"
        " 'torch._inductor.config' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "False", "False"]


def test_early_stopping_stops(windows):
    from classify.models.neural import CnnEnvelopeModel

    # a learning rate this large makes the validation loss stop improving quickly
    m = CnnEnvelopeModel(max_epochs=40, patience=1, val_fraction=0.3, lr=0.05).fit(windows)
    assert m.stopped_by_ == "early_stopping"
    assert m.n_epochs_ < 40 and m.n_epochs_ == m.best_epoch_ + 1


@pytest.mark.parametrize("name", MODELS)
def test_explain_mentions_architecture_and_curve(fitted, name):
    text = fitted[name].explain()
    assert "trainable parameters" in text and "Conv1d" in text and "epoch" in text
    assert "preprocessing" in text


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg
    return msg


@pytest.mark.parametrize("name", MODELS)
def test_bad_input_raises_one_line_frbd_error(fitted, windows, name):
    from classify.models import neural as tm

    cls = getattr(tm, name)
    empty = Windows(X=np.empty((0, 2048)), meta=windows.meta.iloc[:0])
    with pytest.raises(FrbdError) as e:
        cls(**FAST).fit(empty)
    assert "no windows" in _one_line(e)

    X = windows.X.copy()
    X[3, 10] = np.nan
    with pytest.raises(FrbdError) as e:
        cls(**FAST).fit(Windows(X=X, meta=windows.meta))
    assert "NaN" in _one_line(e)

    one = _subset(windows, np.flatnonzero(windows.y == "outer"))
    with pytest.raises(FrbdError) as e:
        cls(**FAST).fit(one)
    assert "two classes" in _one_line(e)

    with pytest.raises(FrbdError) as e:
        cls(**FAST).fit(windows, y=windows.y[:5])
    _one_line(e)

    short = Windows(X=windows.X[:, :1024], meta=windows.meta)
    with pytest.raises(FrbdError) as e:
        fitted[name].predict(short)
    assert "1024" in _one_line(e) and "2048" in _one_line(e)

    with pytest.raises(FrbdError) as e:
        fitted[name].predict_proba(Windows(X=X, meta=windows.meta))
    assert "NaN" in _one_line(e)

    with pytest.raises(FrbdError) as e:
        cls().predict(windows)
    assert "not fitted" in _one_line(e)

    with pytest.raises(FrbdError) as e:
        cls(max_epochs=0).fit(windows)
    assert "max_epochs" in _one_line(e)

    with pytest.raises(FrbdError) as e:
        cls.from_state({"name": "svm"})
    _one_line(e)


def test_raw_model_refuses_another_sampling_rate(fitted, windows):
    meta = windows.meta.copy()
    meta["fs"] = 48_000.0
    with pytest.raises(FrbdError) as e:
        fitted["CnnRawModel"].predict(Windows(X=windows.X, meta=meta))
    assert "48000" in _one_line(e)


def test_order_axis_lines_up_fault_orders(windows):
    from classify.models.neural import order_envelope_spectra

    outer = np.flatnonzero(windows.y == "outer")
    S = order_envelope_spectra(
        windows.X[outer], windows.meta["fs"].to_numpy()[outer], windows.meta["speed_rpm"].to_numpy()[outer]
    )
    orders = np.arange(1, 385) * (12.0 / 384)
    peak = orders[np.argmax(S.mean(axis=0)[orders < 5])]
    assert abs(peak - windows.meta["bpfo"].iloc[outer[0]]) < 0.1


@pytest.mark.parametrize("name", MODELS)
def test_adabn_reestimates_batch_norm_on_the_target_only(fitted, windows, name):
    """adapted(): a copy whose batch-norm statistics are those of the target windows (AdaBN); the
    weights and the original model are unchanged, the labels are not read, and it survives a model file."""
    m = fitted[name]
    before = {k: v.clone() for k, v in m.net_.state_dict().items()}
    target = Windows(X=windows.X * 3.0 + 0.1, meta=windows.meta.drop(columns=["fault_type"]))
    a = m.adapted(target)
    assert a.needs_target_windows and not m.needs_target_windows
    for k, v in m.net_.state_dict().items():
        assert torch.equal(v, before[k]), k  # the source model is untouched
    sd = a.net_.state_dict()
    bn = next(k for k in sd if k.endswith("running_mean"))
    assert not torch.allclose(sd[bn], before[bn])
    weights = [k for k in sd if k.endswith("weight")]
    assert all(torch.equal(sd[k], before[k]) for k in weights)
    # the first batch-norm layer's running mean is the mean of its input over the target windows
    first = next(mod for mod in a.net_.modules() if isinstance(mod, torch.nn.BatchNorm1d))
    conv = a.net_[0][0]
    Z = torch.from_numpy(np.ascontiguousarray(a._apply_stats(a._features(target.X, target.meta))))
    with torch.no_grad():
        pre = conv(Z)
    torch.testing.assert_close(first.running_mean, pre.mean(dim=(0, 2)), rtol=1e-4, atol=1e-5)
    assert "AdaBN" in a.explain() and "unlabelled" in a.explain()
    p = a.predict_proba(target)
    assert p.shape == (len(target), len(m.classes_)) and np.allclose(p.sum(axis=1), 1.0)
    back = type(a).from_state(a.get_state())
    np.testing.assert_array_equal(back.predict_proba(target), p)
    assert back.needs_target_windows


def test_augment_changes_training_and_stays_deterministic(windows):
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 2))
    a = tm.CnnRawModel(**FAST, augment=True).fit(small)
    b = tm.CnnRawModel(**FAST, augment=True).fit(small)
    c = tm.CnnRawModel(**FAST).fit(small)
    np.testing.assert_array_equal(a.predict_proba(small), b.predict_proba(small))
    assert not np.array_equal(a.predict_proba(small), c.predict_proba(small))
    with pytest.raises(FrbdError, match="augment"):
        tm.CnnRawModel(augment="yes").fit(small)


def test_coral_loss_is_the_covariance_distance():
    from classify.models.neural import coral_loss

    rng = np.random.default_rng(0)
    a = torch.from_numpy(rng.standard_normal((200, 3)))
    assert float(coral_loss(a, a)) == 0.0
    b = a * 2.0  # covariance x4: ||3 C||_F^2 / (4 * 9)
    ca = np.cov(a.numpy(), rowvar=False)
    assert float(coral_loss(a, b)) == pytest.approx(float(np.sum((3 * ca) ** 2)) / 36.0, rel=1e-9)


def test_deep_coral_aligns_the_target_features(windows):
    """coral_weight > 0 with target windows: the penultimate features of the target move closer, in
    covariance, to the source's than without it; the target's labels are not read."""
    from classify.models import neural as tm
    from classify.models.neural import coral_loss

    rng = np.random.default_rng(1)
    X = windows.X
    target = Windows(
        X=X + 3.0 * X.std() * rng.standard_normal(X.shape), meta=windows.meta.drop(columns=["fault_type"])
    )

    def distance(m):
        net = m.net_.eval()
        with torch.no_grad():
            hs = net[:-1](torch.from_numpy(m._apply_stats(m._features(windows.X, windows.meta))))
            ht = net[:-1](torch.from_numpy(m._apply_stats(m._features(target.X, target.meta))))
        return float(coral_loss(hs, ht))

    plain = tm.CnnEnvelopeModel(**FAST).fit(windows, target=target)  # coral_weight 0: target unused
    coral = tm.CnnEnvelopeModel(**FAST, coral_weight=10.0).fit(windows, target=target)
    assert plain.coral_ is None and coral.coral_["n_target_windows"] == len(target)
    assert distance(coral) < distance(plain)
    assert "deep CORAL" in coral.explain()
    assert type(coral).from_state(coral.get_state()).coral_ == coral.coral_


def test_shaft_modulated_copies_follow_their_originals():
    """shaft_modulated: the originals first, then each copy = window x (1 + shaft-order
    modulation); the modulated white noise gets an envelope line at 1x that the original lacks."""
    from classify.models.neural import order_envelope_spectra, shaft_modulated

    rng = np.random.default_rng(0)
    X = rng.standard_normal((4, 12_000))
    meta = __import__("pandas").DataFrame({"fs": [12_000.0] * 4, "speed_rpm": [1797.0] * 4})
    out = shaft_modulated(X, meta, 2, np.random.default_rng(1))
    assert out.shape == (12, 12_000)
    np.testing.assert_array_equal(out[:4], X)
    mod = out[4:8] / X  # the modulation: 1 + sum of four shaft harmonics of depth <= 0.5, 0.25
    assert np.all(np.abs(mod - 1) <= 0.5 + 3 * 0.25 + 1e-9) and abs(float(mod.mean()) - 1) < 0.05
    fs, rpm = np.full(12, 12_000.0), np.full(12, 1797.0)
    S = order_envelope_spectra(out, fs, rpm, floor_orders=1.0)
    one_x = 32 - 1  # order 1 on the default axis (384 points of 1/32 order)
    assert S[:4, one_x].max() < 1.5 and np.median(S[4:, one_x]) > 2.5
    np.testing.assert_array_equal(shaft_modulated(X, meta, 2, np.random.default_rng(1)), out)


def test_local_floor_gives_line_height_above_floor(windows):
    """floor_orders: each spectrum divided by its running median, so its typical value is
    log1p(1) whatever the floor's level; the default (global median) is unchanged."""
    from classify.models.neural import order_envelope_spectra

    m = windows.meta
    fs, rpm = m["fs"].to_numpy(float), m["speed_rpm"].to_numpy(float)
    S = order_envelope_spectra(windows.X, fs, rpm, floor_orders=1.0)
    assert np.allclose(np.median(S, axis=1), np.log1p(1.0), atol=0.1)
    S10 = order_envelope_spectra(10.0 * windows.X, fs, rpm, floor_orders=1.0)
    np.testing.assert_allclose(S10, S, rtol=1e-4, atol=1e-5)
    base = order_envelope_spectra(windows.X, fs, rpm)
    assert np.allclose(np.median(base, axis=1), np.log1p(1.0), atol=1e-4)


def test_envelope_bands_and_prewhitening_of_the_spectra(windows):
    """n_bands: channel 0 is the whole band's spectrum as before, the others its equal parts;
    prewhiten: the spectra do not change when the transfer path reshapes the magnitude spectrum
    (a zero-phase filter), while without pre-whitening they do."""
    from classify.models.neural import order_envelope_spectra

    m = windows.meta
    fs, rpm = m["fs"].to_numpy(float), m["speed_rpm"].to_numpy(float)
    X = windows.X[:12].astype(np.float64)
    S = order_envelope_spectra(X, fs[:12], rpm[:12], floor_orders=1.0)
    B = order_envelope_spectra(X, fs[:12], rpm[:12], floor_orders=1.0, n_bands=3)
    assert B.shape == (12, 4, S.shape[1]) and B.dtype == np.float32
    np.testing.assert_array_equal(B[:, 0], S)
    assert not np.allclose(B[:, 1], B[:, 3], atol=0.05)  # the bands see different carriers
    # a smooth zero-phase magnitude shaping (a resonance at 3 kHz, 20 dB) applied by the FFT
    f = np.fft.fftfreq(X.shape[1], 1 / 12_000.0)
    H = 1.0 + 9.0 / (1.0 + ((np.abs(f) - 3000.0) / 300.0) ** 2)
    Y = np.real(np.fft.ifft(np.fft.fft(X, axis=1) * H, axis=1))
    P = order_envelope_spectra(X, fs[:12], rpm[:12], prewhiten=True)
    np.testing.assert_allclose(order_envelope_spectra(Y, fs[:12], rpm[:12], prewhiten=True), P, atol=1e-4)
    assert (
        np.abs(
            order_envelope_spectra(Y, fs[:12], rpm[:12]) - order_envelope_spectra(X, fs[:12], rpm[:12])
        ).max()
        > 0.1
    )


def test_envelope_model_with_bands_and_prewhitening(windows):
    """The options reach the network (channels), the statistics, the saved state and explain();
    bad values are one-line errors."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 1}
    m = tm.CnnEnvelopeModel(**fast, floor_orders=1.0, n_bands=2, prewhiten=True).fit(small)
    assert m.mean_.shape == (3, 384) and m.net_[0][0].in_channels == 3
    g = tm.CnnEnvelopeModel(**fast, n_bands=2, standardise="global").fit(small)
    assert g.mean_.shape == (3, 384) and np.unique(g.mean_).size == 1
    text = m.explain()
    assert "pre-whitened" in text and "3 channels" in text
    back = type(m).from_state(m.get_state())
    np.testing.assert_array_equal(back.predict_proba(small), m.predict_proba(small))
    ad = m.adapted(small)
    assert ad.predict_proba(small).shape == (len(small), m.classes_.size)
    for bad, match in (
        ({"n_bands": -1}, "n_bands"),
        ({"n_bands": 1.5}, "n_bands"),
        ({"prewhiten": "yes"}, "prewhiten"),
    ):
        with pytest.raises(FrbdError, match=match):
            tm.CnnEnvelopeModel(**fast, **bad).fit(small)


def test_envelope_options_global_standardisation_and_copies(windows):
    """standardise='global' keeps one mean/std for every bin; modulation_copies multiplies the
    training windows (copies on the side of their original); both saved and described."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 1}
    m = tm.CnnEnvelopeModel(**fast, standardise="global", floor_orders=1.0, modulation_copies=2)
    m.fit(small)
    plain = tm.CnnEnvelopeModel(**fast).fit(small)
    assert np.unique(m.mean_).size == 1 and np.unique(m.std_).size == 1
    assert m.n_train_ == 3 * plain.n_train_ and m.n_val_ == 3 * plain.n_val_
    assert m.n_val_groups_ == plain.n_val_groups_
    text = m.explain()
    assert "running median over 1 orders" in text and "2 shaft-modulated copies" in text
    back = type(m).from_state(m.get_state())
    np.testing.assert_array_equal(back.predict_proba(small), m.predict_proba(small))
    raw = tm.CnnRawModel(**fast, modulation_copies=1).fit(small)
    assert raw.n_train_ == 2 * plain.n_train_
    for bad, match in (
        ({"standardise": "bins"}, "standardise"),
        ({"floor_orders": 0}, "floor_orders"),
        ({"modulation_copies": -1}, "modulation_copies"),
    ):
        with pytest.raises(FrbdError, match=match):
            tm.CnnEnvelopeModel(**fast, **bad).fit(small)


def test_deep_coral_never_reads_the_target_labels(windows):
    """The CORAL path with target windows whose labels are garbage (or absent) trains the very
    same network: the target's labels are never read."""
    from classify.models import neural as tm

    windows = _subset(windows, np.arange(0, len(windows), 3))
    rng = np.random.default_rng(2)
    X = windows.X + 0.5 * windows.X.std() * rng.standard_normal(windows.X.shape)
    garbage = windows.meta.copy()
    garbage["fault_type"] = rng.permutation(["x", "normal", "inner", "y"] * (len(garbage) // 4 + 1))[
        : len(garbage)
    ]
    no_labels = windows.meta.drop(columns=["fault_type"])
    kw = {**FAST, "max_epochs": 2, "coral_weight": 5.0, "standardise": "global", "floor_orders": 1.0}
    a = tm.CnnEnvelopeModel(**kw).fit(windows, target=Windows(X=X, meta=garbage))
    b = tm.CnnEnvelopeModel(**kw).fit(windows, target=Windows(X=X, meta=no_labels))
    plain = tm.CnnEnvelopeModel(**{**kw, "coral_weight": 0.0}).fit(windows)
    np.testing.assert_array_equal(a.predict_proba(windows), b.predict_proba(windows))
    assert not np.array_equal(a.predict_proba(windows), plain.predict_proba(windows))


def test_ensemble_averages_its_members_in_probability(windows, tmp_path):
    """n_members=k trains k networks on the same split (member 0 is the single network of the
    same seed) and predicts the mean of their softmax probabilities; saved, loaded and adapted
    as one model."""
    from classify.models import neural as tm
    from classify.models.classifiers import load_classifier, save_model

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 2}
    one = tm.CnnEnvelopeModel(**fast).fit(small)
    ens = tm.CnnEnvelopeModel(**fast, n_members=3).fit(small)
    Z = torch.from_numpy(ens._apply_stats(ens._features(small.X, small.meta)))
    with torch.inference_mode():
        probs = [torch.softmax(m.eval()(Z).double(), dim=1).numpy() for m in ens.net_.members]
    np.testing.assert_allclose(probs[0], one.predict_proba(small), atol=1e-6)
    assert not np.allclose(probs[1], probs[0], atol=1e-3)
    np.testing.assert_allclose(ens.predict_proba(small), np.mean(probs, axis=0), atol=1e-6)
    assert ens.history_ == one.history_ and len(ens.members_) == 3
    assert ens.n_parameters() == 3 * one.n_parameters()
    assert "an ensemble of 3 networks" in ens.explain()
    back = load_classifier(save_model(ens, tmp_path / "ens.safetensors"))
    np.testing.assert_array_equal(back.predict_proba(small), ens.predict_proba(small))
    assert back.explain() == ens.explain()
    ada = ens.adapted(small)
    assert ada.needs_target_windows and ada.predict_proba(small).shape == (len(small), 4)
    with pytest.raises(FrbdError, match="n_members"):
        tm.CnnEnvelopeModel(**fast, n_members=0).fit(small)


@pytest.mark.parametrize(
    "option", [{"label_smoothing": 0.1}, {"mixup": 0.2}, {"swa_epochs": 2}], ids=lambda o: next(iter(o))
)
def test_training_stabilisers_change_training_and_stay_deterministic(windows, option):
    """label_smoothing, mixup and swa_epochs each change the trained network, two fits give the
    same bits, the options are saved and described; bad values are one-line errors."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 2}
    a = tm.CnnEnvelopeModel(**fast, **option).fit(small)
    b = tm.CnnEnvelopeModel(**fast, **option).fit(small)
    plain = tm.CnnEnvelopeModel(**fast).fit(small)
    np.testing.assert_array_equal(a.predict_proba(small), b.predict_proba(small))
    assert not np.array_equal(a.predict_proba(small), plain.predict_proba(small))
    back = type(a).from_state(a.get_state())
    np.testing.assert_array_equal(back.predict_proba(small), a.predict_proba(small))
    key = next(iter(option))
    assert back.get_params()[key] == option[key]
    text = a.explain()
    assert {"label_smoothing": "label smoothing 0.1", "mixup": "mixup Beta(0.2, 0.2)", "swa_epochs": "SWA"}[
        key
    ] in text
    if key == "swa_epochs":
        assert a.n_epochs_ == plain.n_epochs_ + 2
    bad = {"label_smoothing": 1.0, "mixup": -0.1, "swa_epochs": -1}[key]
    with pytest.raises(FrbdError, match=key):
        tm.CnnEnvelopeModel(**fast, **{key: bad}).fit(small)


def test_gradient_reversal_flips_the_gradient_sign():
    """The reversal layer is the identity forward and multiplies the gradient by -lam backward
    (by hand: d/dx sum(w * x) = w, reversed -lam * w); the DANN schedule 2 / (1 + e^(-10 p)) - 1."""
    from classify.models.neural import dann_lambda, gradient_reversal

    x = torch.tensor([1.0, -2.0, 3.0], dtype=torch.float64, requires_grad=True)
    w = torch.tensor([1.0, 2.0, 3.0], dtype=torch.float64)
    y = gradient_reversal(x, 0.5)
    assert torch.equal(y.detach(), x.detach())
    (w * y).sum().backward()
    assert x.grad.tolist() == [-0.5, -1.0, -1.5]
    x.grad = None
    (w * x).sum().backward()  # without the layer: +w
    assert x.grad.tolist() == [1.0, 2.0, 3.0]
    assert dann_lambda(0.0) == 0.0
    assert dann_lambda(0.5) == pytest.approx(2.0 / (1.0 + 0.006737947) - 1.0, rel=1e-8)  # 0.98661
    assert dann_lambda(1.0) == pytest.approx(0.9999092, rel=1e-6)
    assert dann_lambda(2.0) == dann_lambda(1.0) and dann_lambda(-1.0) == 0.0  # p clipped to [0, 1]


def _noisy_target(windows, seed: int = 1, level: float = 2.0, labels: str | None = "drop") -> Windows:
    rng = np.random.default_rng(seed)
    X = windows.X + level * windows.X.std() * rng.standard_normal(windows.X.shape)
    meta = windows.meta.copy()
    if labels == "drop":
        meta = meta.drop(columns=["fault_type"])
    elif labels == "garbage":
        meta["fault_type"] = rng.permutation(["x", "normal", "inner", "y"] * (len(meta) // 4 + 1))[
            : len(meta)
        ]
    return Windows(X=X, meta=meta)


@pytest.mark.parametrize("name", MODELS)
def test_dann_weight_zero_is_the_network_without_target(windows, name):
    """dann_weight 0 (the default): target windows given to fit change nothing, bit for bit (the
    same weights and curve as a fit without them); no DANN metadata."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 2}
    a = getattr(tm, name)(**fast).fit(small)
    b = getattr(tm, name)(**fast, dann_weight=0.0).fit(small, target=_noisy_target(small))
    sa, sb = a.net_.state_dict(), b.net_.state_dict()
    assert list(sa) == list(sb) and all(torch.equal(sa[k], sb[k]) for k in sa)
    assert a.history_ == b.history_ and b.dann_ is None and "DANN" not in b.explain()
    assert "dann" not in b.get_state()["training"]


def test_dann_fit_with_target_windows_records_and_saves_its_metadata(windows, tmp_path):
    """dann_weight > 0 with unlabelled target windows: another network, deterministic, with the
    domain classifier's curve in the history and the reversal strength rising with the schedule;
    the metadata (weight, unlabelled windows) saved and explained, the domain head not saved."""
    from classify.models import neural as tm
    from classify.models.classifiers import load_classifier, save_model

    small = _subset(windows, np.arange(0, len(windows), 3))
    target = _noisy_target(small)
    kw = {**FAST, "max_epochs": 3, "patience": 3, "standardise": "global", "floor_orders": 1.0}
    plain = tm.CnnEnvelopeModel(**kw).fit(small)
    a = tm.CnnEnvelopeModel(**kw, dann_weight=1.0).fit(small, target=target)
    b = tm.CnnEnvelopeModel(**kw, dann_weight=1.0).fit(small, target=target)
    np.testing.assert_array_equal(a.predict_proba(small), b.predict_proba(small))
    assert not np.array_equal(a.predict_proba(small), plain.predict_proba(small))
    assert a.dann_["weight"] == 1.0 and a.dann_["n_target_windows"] == len(target)
    assert a.coral_ is None
    lams = [r["dann_lambda"] for r in a.history_]
    assert lams == sorted(lams) and 0.9 < lams[-1] <= 1.0  # p at the last batch: (3 - 1/n) / 3
    assert all(0.0 <= r["domain_accuracy"] <= 1.0 and r["domain_loss"] > 0 for r in a.history_)
    text = a.explain()
    assert "DANN" in text and f"{len(target)} unlabelled target windows" in text
    assert set(a.net_.state_dict()) == set(plain.net_.state_dict())  # no domain head in the model
    back = load_classifier(save_model(a, tmp_path / "dann.safetensors"))
    np.testing.assert_array_equal(back.predict_proba(small), a.predict_proba(small))
    assert back.dann_ == a.dann_ and back.get_params()["dann_weight"] == 1.0 and "DANN" in back.explain()
    ada = a.adapted(target)  # the benchmark's DANN + AdaBN
    assert ada.dann_ == a.dann_ and "AdaBN" in ada.explain() and "DANN" in ada.explain()
    with pytest.raises(FrbdError, match="dann_weight"):
        tm.CnnEnvelopeModel(**kw, dann_weight=-1.0).fit(small, target=target)


def test_dann_never_reads_the_target_labels(windows):
    """The DANN path with target windows whose labels are garbage, absent or the true ones trains the
    very same network: the target's labels are never read (the domain labels are source/target)."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    kw = {**FAST, "max_epochs": 2, "dann_weight": 1.0}
    fits = [
        tm.CnnRawModel(**kw).fit(small, target=_noisy_target(small, labels=lab))
        for lab in ("garbage", "drop", None)
    ]
    for other in fits[1:]:
        np.testing.assert_array_equal(other.predict_proba(small), fits[0].predict_proba(small))


@pytest.mark.parametrize("name", MODELS)
def test_dann_stop_fixed_leaves_fits_without_dann_unchanged(windows, name):
    """dann_stop "fixed" acts on DANN fits only: without a domain loss (dann_weight 0, with or
    without target windows) the network is the default one bit for bit; the default is "source"."""
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 3))
    fast = {**FAST, "max_epochs": 3, "patience": 1}
    assert getattr(tm, name)().dann_stop == "source"
    a = getattr(tm, name)(**fast).fit(small)
    for b in (
        getattr(tm, name)(**fast, dann_stop="fixed").fit(small),
        getattr(tm, name)(**fast, dann_stop="fixed").fit(small, target=_noisy_target(small)),
    ):
        sa, sb = a.net_.state_dict(), b.net_.state_dict()
        assert list(sa) == list(sb) and all(torch.equal(sa[k], sb[k]) for k in sa)
        assert a.history_ == b.history_ and a.best_epoch_ == b.best_epoch_ and a.stopped_by_ == b.stopped_by_


def test_dann_stop_fixed_trains_max_epochs_and_keeps_the_last_weights(windows, tmp_path):
    """dann_stop "fixed" with DANN: no early stopping (patience 1 would stop the source-stopped fit),
    every epoch's validation loss recorded, the last epoch kept, the reversal at full strength;
    "source" is the default DANN fit bit for bit; the option is saved and checked."""
    from classify.models import neural as tm
    from classify.models.classifiers import load_classifier, save_model

    small = _subset(windows, np.arange(0, len(windows), 3))
    target = _noisy_target(small)
    kw = {**FAST, "max_epochs": 5, "patience": 1, "dann_weight": 1.0, "lr": 0.03}  # stops at epoch 2
    src = tm.CnnRawModel(**kw).fit(small, target=target)
    same = tm.CnnRawModel(**kw, dann_stop="source").fit(small, target=target)
    np.testing.assert_array_equal(same.predict_proba(small), src.predict_proba(small))
    assert src.stopped_by_ == "early_stopping" and src.n_epochs_ < 5  # the case the option is for
    fixed = tm.CnnRawModel(**kw, dann_stop="fixed").fit(small, target=target)
    assert fixed.n_epochs_ == 5 and fixed.best_epoch_ == 5 and "dann_stop: fixed" in fixed.stopped_by_
    assert all("val_loss" in r for r in fixed.history_) and fixed.history_[-1]["dann_lambda"] > 0.99
    assert fixed.history_[: src.n_epochs_] == src.history_  # the same epochs until the source stopped
    assert not np.array_equal(fixed.predict_proba(small), src.predict_proba(small))
    assert fixed.dann_["stop"] == "fixed" and src.dann_["stop"] == "source"
    back = load_classifier(save_model(fixed, tmp_path / "fixed.safetensors"))
    assert back.get_params()["dann_stop"] == "fixed" and back.training_["best_epoch"] == 5
    np.testing.assert_array_equal(back.predict_proba(small), fixed.predict_proba(small))
    with pytest.raises(FrbdError, match="dann_stop must be 'source' or 'fixed'"):
        tm.CnnRawModel(**kw, dann_stop="last").fit(small, target=target)


@pytest.mark.parametrize("name", MODELS)
def test_self_training_on_pseudo_labels_never_reads_the_target_labels(fitted, windows, name):
    """self_trained(): AdaBN, then rounds of training on the model's own most confident labels of
    each predicted class (the counts recorded), then AdaBN again. The target's labels are never read
    (garbage, absent or true labels give the same bits), the source model is untouched, two calls
    give the same bits, and re-adapting to the same windows (what evaluation does) changes nothing."""
    from classify.models import neural as tm

    m = fitted[name]
    before = {k: v.clone() for k, v in m.net_.state_dict().items()}
    target = _noisy_target(windows, level=0.5, labels="drop")
    a = m.self_trained(target)
    assert a.needs_target_windows and not m.needs_target_windows
    for k, v in m.net_.state_dict().items():
        assert torch.equal(v, before[k]), k
    sd = a.net_.state_dict()
    weights = [k for k in sd if k.endswith("weight")]
    assert any(not torch.equal(sd[k], before[k]) for k in weights)  # trained, not only AdaBN
    rounds = a.adaptation_["self_training"]
    assert [r["portion"] for r in rounds] == list(tm.SELF_TRAINING["portions"])
    pred = m.adapted(target).predict(target)  # the first round's labels are the AdaBN model's
    want = sum(-(-int((pred == c).sum()) // 2) for c in np.unique(pred))  # half of each class, rounded up
    assert rounds[0]["n_labelled"] == want == sum(rounds[0]["per_class"].values())
    assert rounds[0]["n_labelled"] < rounds[1]["n_labelled"] <= len(target)
    assert "self-training" in a.explain() and "pseudo-labels" in a.explain()
    p = a.predict_proba(target)
    for labels in ("garbage", None):
        other = m.self_trained(_noisy_target(windows, level=0.5, labels=labels))
        np.testing.assert_array_equal(other.predict_proba(target), p)
    again = a.adapted(target)
    np.testing.assert_array_equal(again.predict_proba(target), p)
    assert again.adaptation_["self_training"] == rounds


def test_self_training_an_ensemble_trains_each_member(windows):
    from classify.models import neural as tm

    small = _subset(windows, np.arange(0, len(windows), 2))
    ens = tm.CnnEnvelopeModel(**{**FAST, "max_epochs": 2, "n_members": 2}).fit(small)
    target = _noisy_target(small, level=0.5)
    a = ens.self_trained(target)
    for src, new in zip(ens.net_.members, a.net_.members, strict=True):
        w = next(k for k in src.state_dict() if k.endswith("weight"))
        assert not torch.equal(src.state_dict()[w], new.state_dict()[w])
    p = a.predict_proba(target)
    assert np.allclose(p.sum(axis=1), 1.0)


def _weights(m) -> list[np.ndarray]:
    return [v.detach().numpy().copy() for v in m.net_.state_dict().values()]


def test_shared_inputs_give_the_same_bits_and_compute_each_input_once(windows, monkeypatch):
    """shared_inputs(): fits, CORAL fits, AdaBN and predictions inside the block give exactly the
    bits of those outside it, and identical windows, settings and seed are turned into envelope
    spectra once (the plain and the CORAL fit share their modulated training inputs, every
    prediction and adaptation on the same target shares the target's)."""
    from classify.models import neural as tm

    opts = {**FAST, "modulation_copies": 2, "floor_orders": 1.0, "standardise": "global"}
    target = _noisy_target(windows, level=0.5)

    def run():
        plain = tm.CnnEnvelopeModel(**opts).fit(windows)
        coral = tm.CnnEnvelopeModel(**opts, coral_weight=1.0).fit(windows, target=target)
        ada = plain.adapted(target)
        probs = [m.predict_proba(target) for m in (plain, coral, ada)] + [plain.predict_proba(target)]
        return [_weights(m) for m in (plain, coral, ada)], probs

    calls = []
    real = tm.order_envelope_spectra

    def counted(X, *a, **k):
        calls.append(X.shape[0])
        return real(X, *a, **k)

    monkeypatch.setattr(tm, "order_envelope_spectra", counted)
    w_out, p_out = run()
    n_outside = len(calls)
    calls.clear()
    with tm.shared_inputs():
        w_in, p_in = run()
    for a, b in zip(w_out, w_in, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    for x, y in zip(p_out, p_in, strict=True):
        np.testing.assert_array_equal(x, y)
    # inside: the modulated training set once, the target once (the CORAL fit, AdaBN, 4 predictions)
    assert sorted(calls) == sorted([3 * len(windows), len(target)]), calls
    assert n_outside == 2 + 1 + 1 + 4 and tm._SHARED_INPUTS is None  # outside: every call computes


def test_shared_inputs_key_on_samples_settings_and_seed(windows, monkeypatch):
    from classify.models import neural as tm

    calls = []
    real = tm.order_envelope_spectra
    monkeypatch.setattr(tm, "order_envelope_spectra", lambda X, *a, **k: calls.append(1) or real(X, *a, **k))
    X, meta = windows.X, windows.meta
    m = tm.CnnEnvelopeModel(**FAST)
    n_bytes = m._features(X, meta).nbytes
    calls.clear()
    with tm.shared_inputs(max_bytes=3 * n_bytes):
        F = m._inputs(X, meta)
        F[:] = 0.0  # a copy: the kept features are not touched
        np.testing.assert_array_equal(m._inputs(X, meta), m._features(X, meta))
        assert len(calls) == 2  # the second _inputs was kept; _features itself always computes
        shifted = X.copy()
        shifted[0, :100] *= 2.0
        np.testing.assert_array_equal(m._inputs(shifted, meta), m._features(shifted, meta))
        assert len(calls) == 4  # other samples: computed
        a = m._inputs(X, meta, 1)
        b = tm.CnnEnvelopeModel(**FAST, seed=1)._inputs(X, meta, 1)
        assert len(calls) == 6 and not np.array_equal(a, b)  # the copies are drawn from the seed
        tm.CnnEnvelopeModel(**FAST, floor_orders=1.0)._inputs(X, meta)
        assert len(calls) == 7  # other settings: computed
        kept = list(tm._SHARED_INPUTS.values())  # the least recently used went first, to 3 windows' worth
        assert [k.nbytes for k in kept] == [2 * n_bytes, n_bytes]
        m._inputs(X, meta)
        assert len(calls) == 8  # ... and the first one was among them
    assert tm._SHARED_INPUTS is None
