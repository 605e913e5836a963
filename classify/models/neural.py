"""Small 1-D convolutional networks for bearing diagnosis, in torch on the CPU.

Two classifiers of fixed-length vibration windows (:class:`frbd_data.recordings.Windows`):

* :class:`CnnRawModel` (``cnn_raw``): a compact WDCNN-like network (Zhang et al. 2017, wide first
  kernel of 64 taps with stride 16, then four layers of 3-tap kernels) on the raw samples of each
  window, standardised window by window (zero mean, unit variance).
* :class:`CnnEnvelopeModel` (``cnn_envelope``): a small network on the order-normalised squared
  envelope spectrum of each window: the signal is high-passed, squared-enveloped, and the
  envelope spectrum is resampled onto a shaft-order axis (default 0-12 orders, using each
  window's ``speed_rpm``), so that fault orders line up across speeds; log-compressed and
  standardised per order bin with statistics of the training set.

Both are seeded and deterministic on the CPU: ``fit`` seeds torch and a numpy Generator, turns on
``torch.use_deterministic_algorithms`` and a fixed number of threads, and restores the caller's
settings afterwards; two fits on the same data give the same bits. Training stops early on the
loss of a validation split that keeps all windows of one ``bearing_id`` on one side. The
preprocessing (its parameters and statistics) and the weights are saved with :meth:`get_state`
and restored by :meth:`from_state`.

This module imports torch at the top: it is only imported lazily (by the classifier registry),
so the rest of frbd runs without torch.
"""

from __future__ import annotations

import hashlib
import io
import math
import time
from collections import OrderedDict
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from frbd_data.errors import FrbdError

__all__ = [
    "CnnEnvelopeModel",
    "CnnRawModel",
    "STATE_VERSION",
    "coral_loss",
    "dann_lambda",
    "gradient_reversal",
    "shared_inputs",
]

#: Version of the dict written by ``get_state``; ``from_state`` refuses other versions.
STATE_VERSION = 1

_PREDICT_BATCH = 1024
_ENV_CHUNK = 512

#: Within :func:`shared_inputs`: the input features computed so far, least recently used first,
#: and the most bytes they may take.
_SHARED_INPUTS: OrderedDict[tuple, np.ndarray] | None = None
_SHARED_MAX_BYTES = 0


@contextmanager
def shared_inputs(max_bytes: int = 256 * 2**20) -> Iterator[None]:
    """Within the block, the networks compute their input features once per identical windows.

    ``cnn_envelope`` turns every window into an envelope spectrum on an order axis (and, in
    training, first adds its shaft-modulated copies): most of a fit's time on 1 s windows. Several
    fits on the same windows with the same settings and seed (a plain network and its deep CORAL
    and DANN versions), and the predictions and adaptations on the same target windows, get the
    same features every time, so here they are computed once: keyed by a BLAKE2 digest of the
    samples, the rates and speeds, the feature settings, the number of modulated copies and (with
    copies) the seed that draws them, and returned as copies. The features are a deterministic
    function of that key, so the results are the same bits with or without the block
    (tests/test_torch_models.py). The arrays kept take at most ``max_bytes`` (default 256 MiB;
    the least recently used go first): a benchmark seed's training set is 2.4 MB of features, a
    recording's a few kB. Used by ``frbd benchmark``; ``cnn_raw``'s inputs (each window
    standardised) are cheap and not kept.
    """
    global _SHARED_INPUTS, _SHARED_MAX_BYTES
    saved = (_SHARED_INPUTS, _SHARED_MAX_BYTES)
    _SHARED_INPUTS, _SHARED_MAX_BYTES = OrderedDict(), int(max_bytes)
    try:
        yield
    finally:
        _SHARED_INPUTS, _SHARED_MAX_BYTES = saved


def _digest(a: np.ndarray) -> bytes:
    a = np.ascontiguousarray(a)
    return hashlib.blake2b(a.tobytes(), digest_size=16, person=a.dtype.str.encode()).digest()


# ---- torch settings ----------------------------------------------------------------------
@contextmanager
def _torch_settings(n_threads: int) -> Iterator[None]:
    """Deterministic algorithms and ``n_threads`` threads inside, the caller's settings after."""
    old_threads = torch.get_num_threads()
    old_det = torch.are_deterministic_algorithms_enabled()
    old_warn = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(int(n_threads))
    _set_deterministic(True)
    try:
        yield
    finally:
        _set_deterministic(old_det, warn_only=old_warn)
        torch.set_num_threads(old_threads)


def _set_deterministic(mode: bool, warn_only: bool = False) -> None:
    """``torch.use_deterministic_algorithms(mode)`` without its import of ``torch._inductor``
    (4 s on the project's machine, for a setting of ``torch.compile``, which frbd does not use):
    the same switch of the torch core where this torch has it, the public function otherwise."""
    setter = getattr(torch._C, "_set_deterministic_algorithms", None)
    if setter is None:
        torch.use_deterministic_algorithms(mode, warn_only=warn_only)
    else:
        setter(mode, warn_only=warn_only)


# ---- input checks ------------------------------------------------------------------------
def _check_windows(name: str, windows: Any, need_meta: tuple[str, ...] = ()) -> tuple[np.ndarray, Any]:
    """``(X, meta)`` of a Windows object, or a one-line FrbdError."""
    X = getattr(windows, "X", None)
    meta = getattr(windows, "meta", None)
    if X is None or meta is None:
        raise FrbdError(
            f"{name}: needs a frbd_data.recordings.Windows (from segment()), got {type(windows).__name__}"
        )
    X = np.asarray(X)
    if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
        raise FrbdError(f"{name}: no windows to use (X has shape {X.shape})")
    if not np.issubdtype(X.dtype, np.number) or np.iscomplexobj(X):
        raise FrbdError(f"{name}: window samples must be real numbers, got dtype {X.dtype}")
    bad = ~np.isfinite(X)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        raise FrbdError(
            f"{name}: {int(bad.sum())} samples in {rows.size} of {X.shape[0]} windows are NaN or "
            f"infinite (first in window {int(rows[0])})"
        )
    missing = [c for c in need_meta if c not in meta.columns]
    if missing:
        raise FrbdError(f"{name}: window metadata lacks column(s) {', '.join(missing)}")
    return X, meta


def _check_labels(name: str, windows: Any, y: Any, n: int) -> np.ndarray:
    if y is None:
        if "fault_type" not in windows.meta.columns:
            raise FrbdError(f"{name}: no labels: pass y or windows with a fault_type column")
        y = windows.meta["fault_type"].to_numpy()
    y = np.asarray(y).astype(str)
    if y.ndim != 1 or y.size != n:
        raise FrbdError(f"{name}: {y.size} labels for {n} windows (y must have one label per window)")
    return y


# ---- preprocessing -----------------------------------------------------------------------
def _standardise_windows(X: np.ndarray) -> np.ndarray:
    """Each window to zero mean and unit variance, float32 of shape (n, 1, window)."""
    a = np.asarray(X, dtype=np.float64)
    mu = a.mean(axis=1, keepdims=True)
    sd = a.std(axis=1, keepdims=True)
    out = (a - mu) / np.maximum(sd, 1e-12)
    return out.astype(np.float32)[:, None, :]


#: Shaft-modulation augmentation: the highest shaft harmonic and the largest modulation depth of
#: the first harmonic and of the others (``shaft_modulated``).
SHAFT_MODULATION = {"harmonics": 4, "depth_1x": 0.5, "depth_other": 0.25}


def shaft_modulated(X: np.ndarray, meta: Any, n_copies: int, rng: np.random.Generator) -> np.ndarray:
    """The windows followed by ``n_copies`` shaft-modulated copies of each (augmentation).

    A real machine's unbalance, misalignment and run-out vary the load on the bearing once per
    revolution and at its harmonics, for every fault class and for a healthy bearing: the
    vibration is amplitude-modulated at the shaft orders 1-4 (:data:`SHAFT_MODULATION`). Copy
    ``c`` of window ``i`` (row ``c * n + i``) is the window times
    ``1 + sum_k m_k cos(2 pi k f_r t + phi_k)``, ``f_r = speed_rpm / 60``, with depths ``m_1``
    uniform in 0-0.5 and ``m_2..m_4`` in 0-0.25 and uniform phases, drawn per copy. The simulated
    corpus has no such modulation (a stationary outer-race defect's impacts have the same height
    every revolution), so without it a network learns "lines at the shaft orders" as the
    signature of an inner-race fault only.
    """
    X = np.asarray(X, dtype=np.float64)
    n, w = X.shape
    fs = meta["fs"].to_numpy(dtype=float)[:, None]
    fr = meta["speed_rpm"].to_numpy(dtype=float)[:, None] / 60.0
    t = np.arange(w, dtype=np.float64)[None, :] / fs
    out = [X]
    for _ in range(int(n_copies)):
        mod = np.ones_like(X)
        for k in range(1, SHAFT_MODULATION["harmonics"] + 1):
            top = SHAFT_MODULATION["depth_1x"] if k == 1 else SHAFT_MODULATION["depth_other"]
            depth = rng.uniform(0.0, top, size=(n, 1))
            phase = rng.uniform(0.0, 2.0 * np.pi, size=(n, 1))
            mod += depth * np.cos(2.0 * np.pi * k * fr * t + phase)
        out.append(X * mod)
    return np.concatenate(out)


def order_envelope_spectra(
    X: np.ndarray,
    fs_hz: np.ndarray,
    speed_rpm: np.ndarray,
    *,
    max_order: float = 12.0,
    n_orders: int = 384,
    highpass_fraction: float = 0.1,
    pad_factor: int = 4,
    floor_orders: float | None = None,
    prewhiten: bool = False,
    n_bands: int = 0,
) -> np.ndarray:
    """Squared envelope spectra of windows on a shaft-order axis, log-compressed.

    Each window is high-passed (spectral bins below ``highpass_fraction`` of the Nyquist
    frequency are zeroed), its analytic signal formed by the FFT, and the spectrum of its squared
    envelope (mean removed, zero-padded to ``pad_factor`` times the window) evaluated by linear
    interpolation at ``n_orders`` orders from ``max_order / n_orders`` to ``max_order`` times
    the shaft frequency ``speed_rpm / 60``. The spectrum is divided by its median over the order
    axis (or, with ``floor_orders``, by its running median over that many orders: the local
    floor, so that a value is the height of a line above the floor around it, whatever the
    floor's shape) and compressed with ``log1p``.

    Parameters
    ----------
    X : ndarray of shape (n_windows, window)
    fs_hz, speed_rpm : ndarray of shape (n_windows,)
        Sampling rate in Hz and shaft speed in rpm of every window.
    max_order : float
        Highest shaft order of the axis.
    n_orders : int
        Points of the order axis.
    highpass_fraction : float
        High-pass edge as a fraction of the Nyquist frequency (0 <= f < 1).
    pad_factor : int
        Zero-padding of the squared envelope before its FFT (finer interpolation).
    floor_orders : float, optional
        Width in orders of the running median that is the floor (default: the global median).
    prewhiten : bool
        Cepstrum pre-whitening first (each window's spectrum divided by its magnitude, as
        :func:`classify.features.envelope.prewhiten_spectra` does for the rules): removes the
        discrete components and equalises the resonances of the transfer path.
    n_bands : int
        0 (default): one spectrum per window, of the whole band above the high-pass edge. k > 0:
        that spectrum plus those of k bands of equal width between the high-pass edge and the
        Nyquist frequency, as k + 1 channels (each divided by its own floor).

    Returns
    -------
    ndarray of float32, shape (n_windows, n_orders), or (n_windows, n_bands + 1, n_orders) when
    ``n_bands`` > 0
    """
    from scipy import fft as sfft

    from classify.features.envelope import prewhiten_spectra

    X = np.asarray(X, dtype=np.float64)
    n, w = X.shape
    orders = np.arange(1, n_orders + 1) * (max_order / n_orders)
    n_pad = pad_factor * w
    n_bins = n_pad // 2 + 1
    half = w // 2
    k_hp = int(math.floor(highpass_fraction * (w // 2)))
    # bins [lo, hi) of each channel's analytic spectrum; hi == half + 1 keeps the Nyquist bin as the
    # whole band always did
    k0 = max(k_hp, 1)
    ranges = [(k0, half + 1)]
    if n_bands:
        edges = np.round(np.linspace(k0, half + 1, int(n_bands) + 1)).astype(int)
        ranges += [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    out = np.empty((n, len(ranges), n_orders), dtype=np.float64)
    for lo in range(0, n, _ENV_CHUNK):
        a = X[lo : lo + _ENV_CHUNK]
        Xf = sfft.fft(a, axis=1)
        if prewhiten:
            Xf = prewhiten_spectra(Xf)
        fr = np.asarray(speed_rpm[lo : lo + _ENV_CHUNK], dtype=np.float64) / 60.0
        df = np.asarray(fs_hz[lo : lo + _ENV_CHUNK], dtype=np.float64) / n_pad
        bins = orders[None, :] * (fr / df)[:, None]  # fractional FFT bin of every order
        i0 = np.minimum(np.floor(bins).astype(np.int64), n_bins - 2)
        frac = bins - i0
        for c, (b_lo, b_hi) in enumerate(ranges):
            analytic = np.zeros_like(Xf)
            top = min(b_hi, half + (w % 2))
            analytic[:, b_lo:top] = 2.0 * Xf[:, b_lo:top]
            if w % 2 == 0 and b_hi == half + 1 and k_hp <= half:
                analytic[:, half] = Xf[:, half]
            env = np.abs(sfft.ifft(analytic, axis=1)) ** 2
            env -= env.mean(axis=1, keepdims=True)
            ses = np.abs(sfft.rfft(env, n=n_pad, axis=1)) / w
            left = np.take_along_axis(ses, i0, axis=1)
            right = np.take_along_axis(ses, i0 + 1, axis=1)
            vals = left + frac * (right - left)
            vals[bins > n_bins - 1] = 0.0  # above the Nyquist frequency
            out[lo : lo + a.shape[0], c] = vals
    if floor_orders is None:
        floor = np.median(out, axis=2, keepdims=True)
    else:
        from scipy.ndimage import median_filter

        width = max(3, int(round(floor_orders * n_orders / max_order)) | 1)  # odd number of points
        floor = median_filter(out, size=(1, 1, width), mode="nearest")
    out = np.log1p(out / np.maximum(floor, 1e-300))
    out = out.astype(np.float32)
    return out if n_bands else out[:, 0]


# ---- networks ----------------------------------------------------------------------------
class _MaxPool2(nn.Module):
    """``nn.MaxPool1d(2)``, the same bits forward and backward (the gradient goes to the first
    maximum of each pair), about 1.6x faster on the CPU for these small layers: a max over the
    last axis of pairs instead of torch's pooling kernel. No parameters, so saved weights load."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        n = x.shape[-1] // 2
        return x[..., : 2 * n].unflatten(-1, (n, 2)).max(dim=-1).values


def _block(c_in: int, c_out: int, k: int, stride: int = 1, pad: int | None = None) -> list[nn.Module]:
    return [
        nn.Conv1d(c_in, c_out, k, stride=stride, padding=k // 2 if pad is None else pad),
        nn.BatchNorm1d(c_out),
        nn.ReLU(),
        _MaxPool2(),
    ]


def _raw_net(window: int, n_classes: int) -> nn.Module:
    """WDCNN-like: conv 16x64/16, then 32, 64, 64, 64 channels of 3 taps, each pooled by 2."""
    layers = [*_block(1, 16, 64, stride=16, pad=24)]
    for c_in, c_out in ((16, 32), (32, 64), (64, 64), (64, 64)):
        layers += _block(c_in, c_out, 3)
    features = nn.Sequential(*layers)
    with torch.no_grad():
        n_flat = int(features(torch.zeros(1, 1, window)).numel())
    return nn.Sequential(features, nn.Flatten(), nn.Linear(n_flat, 100), nn.ReLU(), nn.Linear(100, n_classes))


def _envelope_net(n_orders: int, n_classes: int, n_channels: int = 1) -> nn.Module:
    """Conv 8x7, 16x5, 32x5, 32x3 (each pooled by 2) on the order axis, then 64 -> classes."""
    layers: list[nn.Module] = []
    for c_in, c_out, k in ((n_channels, 8, 7), (8, 16, 5), (16, 32, 5), (32, 32, 3)):
        layers += _block(c_in, c_out, k)
    features = nn.Sequential(*layers)
    with torch.no_grad():
        n_flat = int(features(torch.zeros(1, n_channels, n_orders)).numel())
    return nn.Sequential(
        features, nn.Flatten(), nn.Dropout(0.2), nn.Linear(n_flat, 64), nn.ReLU(), nn.Linear(64, n_classes)
    )


#: Constants of :meth:`_TorchWindowModel.self_trained`, fixed before any measurement
#: (docs/benchmark.md "Self-training on the target's pseudo-labels").
SELF_TRAINING: dict[str, Any] = {"portions": (0.5, 0.75), "epochs": 5, "lr_factor": 0.1}


def _adabn(net: nn.Module, Z: torch.Tensor) -> None:
    """AdaBN: every batch-norm layer's running mean and variance re-estimated on the inputs ``Z``
    (a cumulative average over batches of 256), the weights unchanged; ``net`` left in eval mode."""
    bns = [mod for mod in net.modules() if isinstance(mod, nn.modules.batchnorm._BatchNorm)]
    for bn in bns:
        bn.reset_running_stats()
        bn.momentum = None  # cumulative average over the target batches
    net.eval()
    for bn in bns:
        bn.train()
    with torch.no_grad():
        for lo in range(0, Z.shape[0], 256):
            net(Z[lo : lo + 256])
    for bn in bns:
        bn.momentum = 0.1
    net.eval()


class _Ensemble(nn.Module):
    """Networks averaged in probability; the output is the log of the mean softmax (so that a
    softmax of it gives the mean probabilities back)."""

    def __init__(self, members: list[nn.Module]) -> None:
        super().__init__()
        self.members = nn.ModuleList(members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = torch.stack([torch.softmax(m(x), dim=1) for m in self.members]).mean(dim=0)
        return torch.log(p.clamp_min(1e-30))


def coral_loss(source: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Deep CORAL loss (Sun & Saenko 2016): ``||C_s - C_t||_F^2 / (4 d^2)`` of the feature
    covariances of a source and a target batch (rows: samples, columns: d features)."""
    d = source.shape[1]

    def cov(x: torch.Tensor) -> torch.Tensor:
        xc = x - x.mean(dim=0, keepdim=True)
        return xc.T @ xc / max(x.shape[0] - 1, 1)

    return ((cov(source) - cov(target)) ** 2).sum() / (4.0 * d * d)


class _GradientReversal(torch.autograd.Function):
    """The identity forward; the gradient times ``-lam`` backward (Ganin & Lempitsky 2015)."""

    @staticmethod
    def forward(ctx, x: torch.Tensor, lam: float) -> torch.Tensor:  # type: ignore[override]
        ctx.lam = float(lam)
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> tuple[torch.Tensor, None]:  # type: ignore[override]
        return -ctx.lam * grad, None


def gradient_reversal(x: torch.Tensor, lam: float = 1.0) -> torch.Tensor:
    """The gradient reversal layer of DANN (Ganin & Lempitsky 2015): ``x`` unchanged in the forward
    pass, the incoming gradient multiplied by ``-lam`` in the backward pass, so that the layers
    before it learn to *increase* the loss of what comes after it (the domain classifier)."""
    return _GradientReversal.apply(x, lam)


def dann_lambda(progress: float) -> float:
    """The DANN schedule of the reversal's strength, ``2 / (1 + exp(-10 p)) - 1`` for the training
    progress ``p`` in [0, 1] (clipped): 0 at the start, 0.987 at ``p = 0.5``, towards 1 at the end
    (Ganin & Lempitsky 2015, section 5.2.2), so that the domain classifier's noisy early gradient
    does not disturb the features before they classify the source."""
    p = min(max(float(progress), 0.0), 1.0)
    return 2.0 / (1.0 + math.exp(-10.0 * p)) - 1.0


#: Hidden units of the DANN domain classifier on the penultimate features.
DANN_HIDDEN = 32


def _domain_head(n_features: int) -> nn.Module:
    """The DANN domain classifier: penultimate features -> 32 ReLU units -> one logit (target vs
    source). Trained with the network, used only during training (not saved)."""
    return nn.Sequential(nn.Linear(n_features, DANN_HIDDEN), nn.ReLU(), nn.Linear(DANN_HIDDEN, 1))


# ---- validation split --------------------------------------------------------------------
def grouped_validation_split(
    y: np.ndarray, groups: np.ndarray, val_fraction: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(train, val)`` with every group (physical bearing) on one side.

    Like ``sklearn.model_selection.GroupShuffleSplit`` but stratified: within each class (the
    majority label of a group), a shuffled ``val_fraction`` of its groups (rounded, at least one
    when the class has two or more groups, never all of them) goes to validation. A class with a
    single group stays in training. ``val`` is empty when no group can be held out.
    """
    uniq, inv = np.unique(groups.astype(str), return_inverse=True)
    labels = np.empty(uniq.size, dtype=object)
    for g in range(uniq.size):
        vals, counts = np.unique(y[inv == g], return_counts=True)
        labels[g] = vals[np.argmax(counts)]
    val_groups: list[int] = []
    if val_fraction > 0:
        for cls in sorted(set(labels)):
            members = np.flatnonzero(labels == cls)
            if members.size < 2:
                continue
            k = min(max(1, int(round(val_fraction * members.size))), members.size - 1)
            val_groups.extend(rng.permutation(members)[:k].tolist())
    is_val = np.isin(inv, np.asarray(val_groups, dtype=int))
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


# ---- the models --------------------------------------------------------------------------
class _TorchWindowModel:
    """Common fit/predict/state code of the two networks (subclasses set the preprocessing)."""

    name: ClassVar[str] = ""
    _PARAMS: ClassVar[tuple[str, ...]] = (
        "seed",
        "max_epochs",
        "batch_size",
        "lr",
        "weight_decay",
        "patience",
        "val_fraction",
        "window",
        "n_threads",
        "augment",
        "coral_weight",
        "dann_weight",
        "dann_stop",
        "modulation_copies",
        "n_members",
        "label_smoothing",
        "mixup",
        "swa_epochs",
    )

    def __init__(
        self,
        *,
        seed: int = 0,
        max_epochs: int = 30,
        batch_size: int = 64,
        lr: float = 1e-3,
        weight_decay: float = 1e-4,
        patience: int = 4,
        val_fraction: float = 0.15,
        window: int | None = None,
        n_threads: int = 2,
        augment: bool = False,
        coral_weight: float = 0.0,
        modulation_copies: int = 0,
        n_members: int = 1,
        label_smoothing: float = 0.0,
        mixup: float = 0.0,
        swa_epochs: int = 0,
        dann_weight: float = 0.0,
        dann_stop: str = "source",
    ) -> None:
        self.seed = seed
        self.dann_weight = dann_weight
        self.dann_stop = dann_stop
        self.n_members = n_members
        self.label_smoothing = label_smoothing
        self.mixup = mixup
        self.swa_epochs = swa_epochs
        self.augment = augment
        self.coral_weight = coral_weight
        self.modulation_copies = modulation_copies
        self.max_epochs = max_epochs
        self.batch_size = batch_size
        self.lr = lr
        self.weight_decay = weight_decay
        self.patience = patience
        self.val_fraction = val_fraction
        self.window = window
        self.n_threads = n_threads

    # -- scikit-learn style parameters
    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor parameters (scikit-learn convention)."""
        return {p: getattr(self, p) for p in self._PARAMS}

    def set_params(self, **params: Any) -> _TorchWindowModel:
        """Set constructor parameters (scikit-learn convention)."""
        for k, v in params.items():
            if k not in self._PARAMS:
                raise FrbdError(f"{self.name}: unknown parameter {k!r}; known: {', '.join(self._PARAMS)}")
            setattr(self, k, v)
        return self

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    # -- hooks of the subclasses
    def _check_params(self) -> None:
        def need(cond: bool, what: str) -> None:
            if not cond:
                raise FrbdError(f"{self.name}: {what}")

        need(isinstance(self.seed, (int, np.integer)), f"seed must be an int, got {self.seed!r}")
        need(
            isinstance(self.max_epochs, (int, np.integer)) and self.max_epochs >= 1,
            f"max_epochs must be an int >= 1, got {self.max_epochs!r}",
        )
        need(
            isinstance(self.batch_size, (int, np.integer)) and self.batch_size >= 2,
            f"batch_size must be an int >= 2, got {self.batch_size!r}",
        )
        need(
            isinstance(self.patience, (int, np.integer)) and self.patience >= 1,
            f"patience must be an int >= 1 epochs, got {self.patience!r}",
        )
        for p in ("lr", "weight_decay", "val_fraction", "coral_weight", "dann_weight"):
            v = getattr(self, p)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, f"{p} must be >= 0, got {v!r}")
        need(self.lr > 0, f"lr must be > 0, got {self.lr!r}")
        need(
            isinstance(self.augment, (bool, np.bool_)), f"augment must be true or false, got {self.augment!r}"
        )
        need(self.val_fraction < 1, f"val_fraction must be in [0, 1), got {self.val_fraction!r}")
        need(
            self.dann_stop in ("source", "fixed"),
            f"dann_stop must be 'source' or 'fixed', got {self.dann_stop!r}",
        )
        need(
            isinstance(self.n_threads, (int, np.integer)) and self.n_threads >= 1,
            f"n_threads must be an int >= 1, got {self.n_threads!r}",
        )
        need(
            isinstance(self.modulation_copies, (int, np.integer))
            and not isinstance(self.modulation_copies, bool)
            and self.modulation_copies >= 0,
            f"modulation_copies must be an int >= 0, got {self.modulation_copies!r}",
        )
        for p in ("n_members", "swa_epochs"):
            v = getattr(self, p)
            lo = 1 if p == "n_members" else 0
            need(
                isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= lo,
                f"{p} must be an int >= {lo}, got {v!r}",
            )
        ls = self.label_smoothing
        need(
            isinstance(ls, (int, float)) and not isinstance(ls, bool) and 0 <= ls < 1,
            f"label_smoothing must be in [0, 1), got {ls!r}",
        )
        mx = self.mixup
        need(
            isinstance(mx, (int, float)) and not isinstance(mx, bool) and math.isfinite(mx) and mx >= 0,
            f"mixup must be >= 0 (the Beta(a, a) parameter; 0: none), got {mx!r}",
        )

    def _features(self, X: np.ndarray, meta: Any) -> np.ndarray:
        """Network input before the learned statistics: float32 of shape (n, 1, length)."""
        raise NotImplementedError

    def _input_settings(self) -> tuple | None:
        """The settings :meth:`_features` depends on, for :func:`shared_inputs` (None: not kept)."""
        return None

    def _inputs(self, X: np.ndarray, meta: Any, n_copies: int = 0) -> np.ndarray:
        """:meth:`_features` of the windows, after adding ``n_copies`` shaft-modulated copies of
        each (:func:`shaft_modulated`, drawn from the model's seed: the training augmentation);
        inside :func:`shared_inputs`, computed once per identical windows, settings and seed."""

        def compute() -> np.ndarray:
            if not n_copies:
                return self._features(X, meta)
            Xm = shaft_modulated(X, meta, n_copies, np.random.default_rng([int(self.seed), 1]))
            rows = np.tile(np.arange(X.shape[0]), n_copies + 1)
            return self._features(Xm, meta.iloc[rows].reset_index(drop=True))

        settings = self._input_settings()
        cache = _SHARED_INPUTS
        if cache is None or settings is None:
            return compute()
        key = (
            type(self).__name__,
            settings,
            int(n_copies),
            int(self.seed) if n_copies else None,
            X.shape,
            _digest(np.asarray(X, dtype=np.float64)),
            tuple(_digest(meta[c].to_numpy(dtype=float)) for c in ("fs", "speed_rpm") if c in meta.columns),
        )
        F = cache.get(key)
        if F is None:
            F = compute()
            cache[key] = F
            total = sum(v.nbytes for v in cache.values())
            while total > _SHARED_MAX_BYTES and cache:
                total -= cache.popitem(last=False)[1].nbytes
        else:
            cache.move_to_end(key)
        return F.copy()

    def _fit_stats(self, F: np.ndarray) -> None:
        """Learn the standardisation statistics from the training part of the features."""

    def _apply_stats(self, F: np.ndarray) -> np.ndarray:
        return F

    def _build_net(self, n_classes: int) -> nn.Module:
        raise NotImplementedError

    def _describe_preprocessing(self) -> str:
        raise NotImplementedError

    def _check_predict_input(self, X: np.ndarray, meta: Any) -> None:
        """Extra checks at predict time (sampling rate ...)."""

    _META: ClassVar[tuple[str, ...]] = ()

    # -- fitting
    def fit(self, windows: Any, y: Any = None, *, target: Any = None) -> _TorchWindowModel:
        """Train the network on windows.

        Parameters
        ----------
        windows : frbd_data.recordings.Windows
            ``X`` of shape (n_windows, window) and metadata with at least ``bearing_id`` (the
            groups of the validation split), ``fs`` and ``speed_rpm``.
        y : array-like of shape (n_windows,), optional
            Labels; default ``windows.meta["fault_type"]``.
        target : Windows, optional
            Unlabelled windows of a target domain (their labels are not read): with
            ``coral_weight`` > 0, deep CORAL (Sun & Saenko 2016) adds to the loss of every batch
            ``coral_weight`` times the distance between the covariances of the penultimate
            features of the source batch and of a random target batch; with ``dann_weight`` > 0,
            DANN (Ganin & Lempitsky 2015) adds ``dann_weight`` times the loss of a small domain
            classifier (source or target?) on those features, reached through a gradient reversal
            layer of strength :func:`dann_lambda` of the training progress (epochs over
            ``max_epochs``), so the features learn to hide the domain; with ``dann_stop``
            "fixed", such a fit trains exactly ``max_epochs`` and keeps the last weights.

        Returns
        -------
        self

        Raises
        ------
        FrbdError
            Empty windows, NaN/inf samples, fewer than two classes, a window length other than
            ``window``, missing metadata, invalid parameters.
        """
        self._check_params()
        X, meta = _check_windows(self.name, windows, self._META)
        yv = _check_labels(self.name, windows, y, X.shape[0])
        classes = np.unique(yv)
        if classes.size < 2:
            raise FrbdError(
                f"{self.name}: training needs at least two classes, got only {classes.tolist()!r} "
                f"in {yv.size} windows"
            )
        if self.window is not None and X.shape[1] != int(self.window):
            raise FrbdError(
                f"{self.name}: windows have {X.shape[1]} samples, the model expects {self.window}"
            )
        self._check_window_length(X.shape[1])
        t0 = time.perf_counter()
        self.window_ = int(X.shape[1])
        fs = meta["fs"].to_numpy(dtype=float) if "fs" in meta.columns else np.array([np.nan])
        self.fs_hz_ = float(fs[0]) if np.all(fs == fs[0]) else None
        self.classes_ = classes
        y_idx = np.searchsorted(classes, yv)
        groups = meta["bearing_id"].to_numpy() if "bearing_id" in meta.columns else np.arange(X.shape[0])
        rng = np.random.default_rng(self.seed)
        tr, va = grouped_validation_split(yv, groups, float(self.val_fraction), rng)
        n_copies = int(self.modulation_copies)
        if n_copies:
            X, meta = _check_windows(self.name, windows, ("fs", "speed_rpm"))
            n0 = yv.size  # copy c of window i is row c * n0 + i, on the side of its original
            y_idx = np.tile(y_idx, n_copies + 1)
            tr = (tr[None, :] + n0 * np.arange(n_copies + 1)[:, None]).ravel()
            va = (va[None, :] + n0 * np.arange(n_copies + 1)[:, None]).ravel()
        F = self._inputs(X, meta, n_copies)
        self._fit_stats(F[tr])
        Z = self._apply_stats(F)
        Zt = None
        if target is not None and (float(self.coral_weight) > 0 or float(self.dann_weight) > 0):
            Xt, meta_t = _check_windows(self.name, target, self._META)
            if Xt.shape[1] != X.shape[1]:
                raise FrbdError(
                    f"{self.name}: target windows have {Xt.shape[1]} samples, the training windows "
                    f"{X.shape[1]}"
                )
            Zt = self._apply_stats(self._inputs(Xt, meta_t))
        with _torch_settings(self.n_threads):
            torch.manual_seed(int(self.seed))
            net = self._build_net(classes.size)
            self._train(net, Z, y_idx, tr, va, rng, target=Zt)
            self.members_ = None
            if int(self.n_members) > 1:  # members 1.. : their own initialisation and batch order
                first = (self.history_, self.best_epoch_, self.stopped_by_, self.n_epochs_)
                members, summary = [net], [self._member_summary()]
                for j in range(1, int(self.n_members)):
                    torch.manual_seed(
                        int(np.random.SeedSequence([int(self.seed), 3, j]).generate_state(1)[0])
                    )
                    m = self._build_net(classes.size)
                    self._train(m, Z, y_idx, tr, va, np.random.default_rng([int(self.seed), 3, j]), target=Zt)
                    members.append(m)
                    summary.append(self._member_summary())
                self.history_, self.best_epoch_, self.stopped_by_, self.n_epochs_ = first
                net = _Ensemble(members)
                self.members_ = summary
        self.coral_ = (
            None
            if Zt is None or not float(self.coral_weight)
            else {"weight": float(self.coral_weight), "n_target_windows": int(Zt.shape[0])}
        )
        self.dann_ = (
            None
            if Zt is None or not float(self.dann_weight)
            else {
                "weight": float(self.dann_weight),
                "n_target_windows": int(Zt.shape[0]),
                "schedule": "2/(1+exp(-10 p))-1, p = epochs done / max_epochs",
                "stop": str(self.dann_stop),
                "domain_head": f"{(net if int(self.n_members) == 1 else net.members[0])[-1].in_features}"
                f"-{DANN_HIDDEN}-1 MLP on the penultimate features (used in training only, not saved)",
            }
        )
        self.net_ = net
        self.n_train_, self.n_val_ = int(tr.size), int(va.size)
        self.n_val_groups_ = int(np.unique(groups[va % groups.size].astype(str)).size)
        self.train_s_ = time.perf_counter() - t0
        self._set_training_summary()
        return self

    def _set_training_summary(self) -> None:
        """``training_``: a plain summary of the fit (read by the model-file writer)."""
        best = self.history_[self.best_epoch_ - 1]
        self.training_ = {
            "train_s": round(self.train_s_, 3),
            "epochs": self.n_epochs_,
            "best_epoch": self.best_epoch_,
            "stopped_by": self.stopped_by_,
            "n_train_windows": self.n_train_,
            "n_val_windows": self.n_val_,
            "val_accuracy": best.get("val_accuracy"),
        }

    def _check_window_length(self, n: int) -> None:
        pass

    def _member_summary(self) -> dict[str, Any]:
        return {"best_epoch": self.best_epoch_, "epochs": self.n_epochs_, "stopped_by": self.stopped_by_}

    def _train(
        self,
        net: nn.Module,
        Z: np.ndarray,
        y_idx: np.ndarray,
        tr: np.ndarray,
        va: np.ndarray,
        rng,
        target=None,
    ) -> None:
        Zt = torch.from_numpy(np.ascontiguousarray(Z))
        Tt = None if target is None else torch.from_numpy(np.ascontiguousarray(target))
        yt = torch.from_numpy(y_idx.astype(np.int64))
        head = None
        if Tt is not None and float(self.dann_weight) > 0:
            with torch.random.fork_rng(devices=[]):  # the net's own random stream (dropout) unchanged
                head = _domain_head(int(net[-1].in_features))
        params = list(net.parameters()) + ([] if head is None else list(head.parameters()))
        opt = torch.optim.Adam(params, lr=float(self.lr), weight_decay=float(self.weight_decay))
        loss_fn = nn.CrossEntropyLoss()
        train_loss = self._training_loss()
        history: list[dict[str, float]] = []
        best_loss, best_epoch, best_state, bad = math.inf, 0, None, 0
        stop = "max_epochs"
        fixed = head is not None and self.dann_stop == "fixed"  # DANN: no early stopping on the source
        for epoch in range(1, int(self.max_epochs) + 1):
            rec = {"epoch": epoch, **self._epoch(net, opt, train_loss, Zt, yt, Tt, tr, rng, head, epoch)}
            if va.size:
                logits = self._logits(net, Zt[torch.from_numpy(va)])
                vl = float(loss_fn(logits, yt[torch.from_numpy(va)]))
                rec["val_loss"] = vl
                rec["val_accuracy"] = float((logits.argmax(1) == yt[torch.from_numpy(va)]).float().mean())
                if vl < best_loss - 1e-6:
                    best_loss, best_epoch, bad = vl, epoch, 0
                    best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
                else:
                    bad += 1
            history.append(rec)
            if va.size and bad >= int(self.patience) and not fixed:
                stop = "early_stopping"
                break
        if best_state is not None and not fixed:
            net.load_state_dict(best_state)
        else:
            best_epoch = len(history)
        if int(self.swa_epochs):
            history += self._swa(
                net, opt, train_loss, Zt, yt, Tt, tr, rng, first_epoch=len(history) + 1, head=head
            )
        self.history_ = history
        self.best_epoch_ = best_epoch
        self.stopped_by_ = (
            "max_epochs (dann_stop: fixed, the last weights kept)"
            if fixed
            else stop
            if va.size
            else "max_epochs (no validation split: one bearing per class)"
        )
        self.n_epochs_ = len(history)

    def _training_loss(self) -> nn.Module:
        """The training loss: cross-entropy, with ``label_smoothing`` when set (stateless)."""
        return nn.CrossEntropyLoss(label_smoothing=float(self.label_smoothing or 0.0))

    def _epoch(self, net, opt, loss_fn, Zt, yt, Tt, tr, rng, head=None, epoch: int = 1) -> dict[str, float]:
        """One pass over the training rows ``tr`` in a random order: ``train_loss``, ``train_accuracy``
        (and, with a DANN domain ``head``, ``domain_loss``, ``domain_accuracy`` and ``dann_lambda``,
        the reversal's strength at the epoch's end)."""
        net.train()
        if head is not None:
            head.train()
        bs = int(self.batch_size)
        perm = tr[rng.permutation(tr.size)]
        tot_loss, tot_ok, tot_n = 0.0, 0, 0
        dom_loss, dom_ok, dom_n, lam_d = 0.0, 0, 0, 0.0
        n_batches = max(1, -(-perm.size // bs))
        for lo in range(0, perm.size, bs):
            idx = torch.from_numpy(perm[lo : lo + bs])
            if idx.numel() < 2:  # batch norm needs two samples
                continue
            xb, yb = Zt[idx], yt[idx]
            if self.augment:
                xb = self._augment(xb, rng)
            lam, partner = 1.0, None
            if self.mixup:  # mixup (Zhang et al. 2018): pairs of inputs and their losses, weight ~ Beta(a, a)
                lam = float(rng.beta(float(self.mixup), float(self.mixup)))
                partner = torch.from_numpy(rng.permutation(idx.numel()))
                xb = lam * xb + (1.0 - lam) * xb[partner]
            opt.zero_grad(set_to_none=True)
            if Tt is None:
                out = net(xb)
                loss = self._class_loss(loss_fn, out, yb, lam, partner)
            else:
                h = net[:-1](xb)
                out = net[-1](h)
                tb = Tt[torch.from_numpy(rng.integers(0, Tt.shape[0], size=max(2, idx.numel())))]
                ht = net[:-1](tb)
                loss = self._class_loss(loss_fn, out, yb, lam, partner)
                if float(self.coral_weight):
                    loss = loss + float(self.coral_weight) * coral_loss(h, ht)
                if head is not None:  # DANN: the domain classifier through the gradient reversal
                    lam_d = dann_lambda((epoch - 1 + lo // bs / n_batches) / int(self.max_epochs))
                    d = head(gradient_reversal(torch.cat([h, ht]), lam_d))[:, 0]
                    dy = torch.cat([torch.zeros(h.shape[0]), torch.ones(ht.shape[0])])
                    dl = nn.functional.binary_cross_entropy_with_logits(d, dy)
                    loss = loss + float(self.dann_weight) * dl
                    dom_loss += float(dl.detach()) * d.numel()
                    dom_ok += int(((d > 0).float() == dy).sum())
                    dom_n += d.numel()
            loss.backward()
            opt.step()
            tot_loss += float(loss.detach()) * idx.numel()
            tot_ok += int((out.argmax(1) == yb).sum())
            tot_n += idx.numel()
        rec = {"train_loss": tot_loss / max(tot_n, 1), "train_accuracy": tot_ok / max(tot_n, 1)}
        if head is not None:
            rec.update(
                domain_loss=dom_loss / max(dom_n, 1),
                domain_accuracy=dom_ok / max(dom_n, 1),
                dann_lambda=lam_d,
            )
        return rec

    @staticmethod
    def _class_loss(loss_fn, out, yb, lam: float, partner) -> torch.Tensor:
        if partner is None:
            return loss_fn(out, yb)
        return lam * loss_fn(out, yb) + (1.0 - lam) * loss_fn(out, yb[partner])

    def _swa(
        self, net, opt, loss_fn, Zt, yt, Tt, tr, rng, *, first_epoch: int, head=None
    ) -> list[dict[str, float]]:
        """Stochastic weight averaging (Izmailov et al. 2018) from the early-stopped weights:
        ``swa_epochs`` more epochs at the same learning rate, the weights kept are the mean of the
        early-stopped ones and those after each extra epoch, and the batch-norm statistics are then
        re-estimated on the (un-augmented) training inputs. Returns the extra epochs' records."""
        params = [p for p in net.parameters()]
        avg = [p.detach().clone() for p in params]
        recs = []
        for k in range(1, int(self.swa_epochs) + 1):
            e = first_epoch + k - 1
            rec = {"epoch": e, **self._epoch(net, opt, loss_fn, Zt, yt, Tt, tr, rng, head, e)}
            with torch.no_grad():
                for a, p in zip(avg, params, strict=True):
                    a += (p.detach() - a) / (k + 1)
            recs.append(rec)
        with torch.no_grad():
            for a, p in zip(avg, params, strict=True):
                p.copy_(a)
        bns = [m for m in net.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]
        for bn in bns:
            bn.reset_running_stats()
            bn.momentum = None
        net.train()
        with torch.no_grad():
            for lo in range(0, tr.size, 256):
                net(Zt[torch.from_numpy(tr[lo : lo + 256])])
        for bn in bns:
            bn.momentum = 0.1
        net.eval()
        return recs

    def _augment(self, xb: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
        """A training batch augmented (``augment=True``): each input gets white noise of a random
        level (0-0.5 of its standard deviation) and is scaled by a random gain of 0.8-1.25, so the
        network does not rely on the simulator's exact noise floor and amplitudes."""
        n = xb.shape[0]
        level = torch.from_numpy(rng.uniform(0.0, 0.5, size=(n, 1, 1)).astype(np.float32))
        gain = torch.from_numpy(
            np.exp(rng.uniform(np.log(0.8), np.log(1.25), size=(n, 1, 1))).astype(np.float32)
        )
        noise = torch.from_numpy(rng.standard_normal(tuple(xb.shape)).astype(np.float32))
        return (xb + level * noise) * gain

    @staticmethod
    def _logits(net: nn.Module, Z: torch.Tensor) -> torch.Tensor:
        net.eval()
        with torch.inference_mode():
            parts = [net(Z[lo : lo + _PREDICT_BATCH]) for lo in range(0, Z.shape[0], _PREDICT_BATCH)]
        return torch.cat(parts)

    # -- unsupervised domain adaptation
    @property
    def needs_target_windows(self) -> bool:
        """True for a model from :meth:`adapted`: meant to be adapted, with :meth:`adapted`, to the
        unlabelled windows of the recordings it diagnoses."""
        return getattr(self, "adaptation_", None) is not None

    def _target_stats(self, F: np.ndarray) -> None:
        """Input statistics re-estimated on target features (cnn_envelope: per order bin)."""

    def adapted(self, windows: Any) -> _TorchWindowModel:
        """A copy adapted to a target domain without its labels: AdaBN (Li et al. 2018).

        Every batch-norm layer's running mean and variance are re-estimated on ``windows``
        (unlabelled target windows, e.g. every window of the recordings to be diagnosed; their
        labels, if any, are not read), and for ``cnn_envelope`` the per-order standardisation of
        the input too; the learned weights stay as trained on the source.
        """
        return self._adabn_copy(windows)[0]

    def _adabn_copy(self, windows: Any) -> tuple[_TorchWindowModel, torch.Tensor]:
        """:meth:`adapted`'s copy and the target inputs it was adapted on (standardised features)."""
        import copy

        self._check_fitted()
        X, meta = _check_windows(self.name, windows, self._META)
        if X.shape[1] != self.window_:
            raise FrbdError(
                f"{self.name}: windows have {X.shape[1]} samples, the model was trained on windows of "
                f"{self.window_}"
            )
        self._check_predict_input(X, meta)
        m = copy.deepcopy(self)
        F = m._inputs(X, meta)
        m._target_stats(F)
        Z = torch.from_numpy(np.ascontiguousarray(m._apply_stats(F)))
        with _torch_settings(m.n_threads):
            _adabn(m.net_, Z)
        prior = getattr(self, "adaptation_", None)
        if prior and prior.get("self_training"):  # a self-trained model keeps its record
            m.adaptation_ = {**prior, "n_target_windows_adabn": int(X.shape[0])}
        else:
            m.adaptation_ = {
                "method": "AdaBN: batch-norm statistics re-estimated on the target",
                "n_target_windows": int(X.shape[0]),
            }
        return m, Z

    def self_trained(self, windows: Any) -> _TorchWindowModel:
        """A copy adapted to a target domain by self-training on its own pseudo-labels.

        Class-balanced self-training (after Zou et al., ECCV 2018), with the constants of
        :data:`SELF_TRAINING`, fixed before any measurement: the model is first adapted with
        AdaBN (:meth:`adapted`); then, in each round, every window of ``windows`` (unlabelled:
        their labels, if any, are not read) is predicted and, of the windows predicted as a class,
        the most confident ``portions[k]`` get that class as their label; the network is trained
        for ``epochs`` epochs on those windows alone (target-only batches, so that batch norm keeps
        the target's statistics; the model's own augmentation and mixup; Adam at ``lr_factor``
        times the training learning rate; seeded), and at the end its batch-norm statistics are
        re-estimated on all the windows. An ensemble's members are each trained on the ensemble's
        labels.

        The copy's weights are the target's: :meth:`adapted` on other recordings re-estimates its
        batch norm only (``explain()`` says so).
        """
        m, Z = self._adabn_copy(windows)
        nets = list(m.net_.members) if isinstance(m.net_, _Ensemble) else [m.net_]
        st = SELF_TRAINING
        rng = np.random.default_rng([int(self.seed), 5])
        loss_fn = self._training_loss()
        rounds = []
        with _torch_settings(m.n_threads), torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(np.random.SeedSequence([int(self.seed), 5]).generate_state(1)[0]))
            for portion in st["portions"]:
                p = torch.softmax(m._logits(m.net_, Z).double(), dim=1).numpy()
                pred, conf = p.argmax(axis=1), p.max(axis=1)
                chosen = []
                for c in np.unique(pred):
                    idx = np.flatnonzero(pred == c)
                    keep = int(math.ceil(float(portion) * idx.size))
                    chosen.append(idx[np.argsort(-conf[idx], kind="stable")[:keep]])
                sel = np.sort(np.concatenate(chosen))
                labels = torch.from_numpy(pred.astype(np.int64))
                for net in nets:
                    opt = torch.optim.Adam(
                        net.parameters(),
                        lr=float(self.lr) * float(st["lr_factor"]),
                        weight_decay=float(self.weight_decay),
                    )
                    for _ in range(int(st["epochs"])):
                        m._epoch(net, opt, loss_fn, Z, labels, None, sel, rng)
                rounds.append(
                    {
                        "portion": float(portion),
                        "n_labelled": int(sel.size),
                        "per_class": {
                            str(m.classes_[c]): int((pred[sel] == c).sum()) for c in np.unique(pred[sel])
                        },
                    }
                )
            _adabn(m.net_, Z)
        m.adaptation_ = {
            "method": f"self-training on the target's pseudo-labels ({len(rounds)} rounds, class-balanced "
            f"portions {', '.join(f'{r:g}' for r in st['portions'])}, {st['epochs']} epochs each at "
            f"{st['lr_factor']:g} x lr) after AdaBN, then AdaBN; its weights are the target's: adapted() "
            "on other recordings re-estimates batch norm only",
            "n_target_windows": int(Z.shape[0]),
            "self_training": rounds,
        }
        return m

    # -- prediction
    def _check_fitted(self) -> None:
        if not hasattr(self, "net_"):
            raise FrbdError(f"{self.name} is not fitted: call fit(windows) or load a saved model first")

    def predict_proba(self, windows: Any) -> np.ndarray:
        """Class probabilities of every window.

        Parameters
        ----------
        windows : frbd_data.recordings.Windows

        Returns
        -------
        ndarray of shape (n_windows, n_classes)
            Softmax probabilities, columns in the order of ``classes_``; rows sum to 1.

        Raises
        ------
        FrbdError
            Not fitted, empty windows, NaN/inf samples, a window length other than the training one.
        """
        self._check_fitted()
        X, meta = _check_windows(self.name, windows, self._META)
        if X.shape[1] != self.window_:
            raise FrbdError(
                f"{self.name}: windows have {X.shape[1]} samples, the model was trained on windows of "
                f"{self.window_}; segment the recordings with window={self.window_}"
            )
        self._check_predict_input(X, meta)
        Z = torch.from_numpy(np.ascontiguousarray(self._apply_stats(self._inputs(X, meta))))
        with _torch_settings(self.n_threads):
            p = torch.softmax(self._logits(self.net_, Z).double(), dim=1).numpy()
        return p

    def predict(self, windows: Any) -> np.ndarray:
        """Predicted label (a string of ``classes_``) of every window, shape (n_windows,)."""
        self._check_fitted()
        return self.classes_[np.argmax(self.predict_proba(windows), axis=1)]

    # -- description
    def n_parameters(self) -> int:
        """Number of trainable parameters of the fitted network."""
        self._check_fitted()
        return int(sum(p.numel() for p in self.net_.parameters() if p.requires_grad))

    def explain(self) -> str:
        """Architecture, parameter count, preprocessing and a summary of the training curve."""
        if not hasattr(self, "net_"):
            return f"{self.name}: not fitted ({self!r})"
        h = self.history_
        k = int(self.n_members)
        net = self.net_ if k == 1 else self.net_.members[0]
        swa = int(self.swa_epochs)
        swa_text = (
            f", then averaged with the weights after each of {swa} more epochs (SWA; batch-norm statistics "
            "re-estimated on the training inputs)"
            if swa
            else ""
        )
        extras = "".join(
            t
            for t, on in (
                (f", label smoothing {self.label_smoothing:g}", self.label_smoothing),
                (f", mixup Beta({self.mixup:g}, {self.mixup:g})", self.mixup),
            )
            if on
        )
        lines = [
            f"{self.name}: {type(self).__name__}, {self.n_parameters():,} trainable parameters, "
            f"classes {', '.join(self.classes_)}",
            f"preprocessing: {self._describe_preprocessing()}",
            "architecture:"
            if k == 1
            else f"architecture: an ensemble of {k} networks (own initialisation and batch order, the same "
            "validation split) averaged in probability, each:",
            *("  " + s for s in str(net).splitlines()),
            f"training: {self.n_train_} windows, validation {self.n_val_} windows of {self.n_val_groups_} "
            f"bearings held out by bearing_id; Adam lr {self.lr:g}, weight decay {self.weight_decay:g}, "
            f"batch {self.batch_size}, seed {self.seed}{extras}",
            f"stopped after {self.n_epochs_ - swa} of at most {self.max_epochs} epochs ({self.stopped_by_}); "
            f"weights of epoch {self.best_epoch_} kept{swa_text}; {self.train_s_:.1f} s",
        ]
        if k > 1 and getattr(self, "members_", None):
            lines.append(
                "members' best epochs (of epochs run): "
                + ", ".join(f"{m['best_epoch']} ({m['epochs']})" for m in self.members_)
            )
        c = getattr(self, "coral_", None)
        if c:
            lines.append(
                f"deep CORAL during training: weight {c['weight']:g}, {c['n_target_windows']} unlabelled "
                "target windows"
            )
        dn = getattr(self, "dann_", None)
        if dn:
            last = next((r for r in reversed(h) if "domain_accuracy" in r), None)
            acc = (
                ""
                if last is None
                else f"; domain classifier accuracy {last['domain_accuracy']:.3f} in the last epoch"
            )
            lines.append(
                f"DANN during training (domain-adversarial, gradient reversal): weight {dn['weight']:g}, "
                f"{dn['n_target_windows']} unlabelled target windows (their labels not read), reversal "
                f"strength {dn['schedule']}, domain classifier {dn['domain_head']}{acc}"
            )
        a = getattr(self, "adaptation_", None)
        if a:
            lines.append(
                f"adapted to the target without labels ({a['method']}): it needs the target's "
                f"unlabelled windows and saw {a['n_target_windows']} of them; adapt it to other "
                "recordings with adapted(windows)"
            )
        shown = sorted({0, self.best_epoch_ - 1, len(h) - 1})
        for rec in (h[i] for i in shown):
            s = f"  epoch {rec['epoch']:3d}: train loss {rec['train_loss']:.4f}"
            s += f", acc {rec['train_accuracy']:.3f}"
            if "val_loss" in rec:
                s += f"; val loss {rec['val_loss']:.4f}, acc {rec['val_accuracy']:.3f}"
            lines.append(s)
        return "\n".join(lines)

    # -- persistence
    def _preprocessing_state(self) -> dict[str, Any]:
        return {}

    def _set_preprocessing_state(self, state: dict[str, Any]) -> None:
        pass

    def get_state(self) -> dict[str, Any]:
        """Everything needed to rebuild the fitted model (plain Python, numpy and bytes).

        Returns
        -------
        dict
            ``name``, ``state_version``, ``params`` (constructor), ``classes_``, ``window``,
            ``fs_hz``, ``preprocessing`` (parameters and statistics), ``training`` (history,
            best epoch, sizes, time) and ``state_dict`` (``torch.save`` bytes of the weights).
        """
        self._check_fitted()
        buf = io.BytesIO()
        torch.save(self.net_.state_dict(), buf)
        training = {
            "history": [dict(r) for r in self.history_],
            "best_epoch": self.best_epoch_,
            "stopped_by": self.stopped_by_,
            "n_train": self.n_train_,
            "n_val": self.n_val_,
            "n_val_groups": self.n_val_groups_,
            "train_s": self.train_s_,
            "coral": getattr(self, "coral_", None),
        }
        if getattr(self, "dann_", None):
            training["dann"] = dict(self.dann_)
        if getattr(self, "members_", None):
            training["members"] = [dict(m) for m in self.members_]
        return {
            "name": self.name,
            "state_version": STATE_VERSION,
            "torch_version": torch.__version__,
            "params": self.get_params(),
            "classes_": [str(c) for c in self.classes_],
            "window": self.window_,
            "fs_hz": self.fs_hz_,
            "preprocessing": self._preprocessing_state(),
            "training": training,
            "adaptation": getattr(self, "adaptation_", None),
            "state_dict": buf.getvalue(),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> _TorchWindowModel:
        """Rebuild a fitted model from :meth:`get_state`.

        Raises
        ------
        FrbdError
            If the state is of another model or version, or incomplete.
        """
        if not isinstance(state, dict) or state.get("name") != cls.name:
            got = state.get("name") if isinstance(state, dict) else type(state).__name__
            raise FrbdError(f"state is not a saved {cls.name} model (got {got!r})")
        if state.get("state_version") != STATE_VERSION:
            raise FrbdError(
                f"saved {cls.name} model has state version {state.get('state_version')!r}; "
                f"this frbd reads version {STATE_VERSION}"
            )
        try:
            model = cls(**state["params"])
            model.classes_ = np.asarray(state["classes_"], dtype=str)
            model.window_ = int(state["window"])
            model.fs_hz_ = state["fs_hz"]
            model._set_preprocessing_state(state["preprocessing"])
            tr = state["training"]
            model.history_ = [dict(r) for r in tr["history"]]
            model.best_epoch_ = int(tr["best_epoch"])
            model.stopped_by_ = str(tr["stopped_by"])
            model.n_train_, model.n_val_ = int(tr["n_train"]), int(tr["n_val"])
            model.n_val_groups_ = int(tr["n_val_groups"])
            model.n_epochs_ = len(model.history_)
            model.train_s_ = float(tr["train_s"])
            model.coral_ = tr.get("coral")
            model.dann_ = tr.get("dann")
            if tr.get("members"):
                model.members_ = [dict(m) for m in tr["members"]]
            model._set_training_summary()
            if state.get("adaptation"):
                model.adaptation_ = dict(state["adaptation"])
            if "tensors" in state:  # from a safetensors file (classify.models.load_classifier)
                sd = dict(state["tensors"])
            else:
                sd = torch.load(io.BytesIO(state["state_dict"]), map_location="cpu", weights_only=True)
        except (KeyError, TypeError, ValueError) as exc:
            raise FrbdError(f"saved {cls.name} model is incomplete or damaged: {exc}") from None
        with _torch_settings(model.n_threads):
            torch.manual_seed(0)
            k = int(model.n_members)
            nets = [model._build_net(model.classes_.size) for _ in range(k)]
            net = nets[0] if k == 1 else _Ensemble(nets)
            net.load_state_dict(sd)
            net.eval()
        model.net_ = net
        return model


class CnnRawModel(_TorchWindowModel):
    """Compact WDCNN-like 1-D CNN on raw windows (``cnn_raw``).

    Each window is standardised on its own (zero mean, unit variance), then: a wide first
    convolution (16 filters of 64 taps, stride 16), four 3-tap convolutions (32, 64, 64, 64
    channels), each with batch norm, ReLU and max-pooling by 2, a 100-unit hidden layer and a
    linear output (about 50,000 parameters for 2,048-sample windows). The network is trained
    for one sampling rate (the training windows'); windows at another rate are refused.

    Parameters
    ----------
    seed : int
        Seed of the weight initialisation, the validation split and the batch order.
    max_epochs : int
        Most passes over the training windows.
    batch_size : int
        Windows per gradient step.
    lr : float
        Adam learning rate.
    weight_decay : float
        Adam L2 weight decay.
    patience : int
        Epochs without a lower validation loss before training stops; the best epoch's weights
        are kept.
    val_fraction : float
        Fraction of each class's bearings (``bearing_id``) held out for early stopping.
    window : int, optional
        Expected window length in samples (default: that of the training windows; >= 512).
    n_threads : int
        torch threads used inside ``fit`` and ``predict`` (the caller's setting is restored).
    augment : bool
        Noise of a random level and a random gain on every training batch.
    coral_weight : float
        Weight of the deep CORAL loss when ``fit`` is given unlabelled ``target`` windows.
    dann_weight : float
        Weight of the DANN domain-classifier loss (through a gradient reversal layer) when ``fit``
        is given unlabelled ``target`` windows (default 0: none; the domain classifier is not
        saved).
    dann_stop : {"source", "fixed"}
        How a DANN fit (``dann_weight`` > 0 and ``target`` windows) stops: "source" (default)
        early-stops on the simulated bearings' validation loss like any fit and keeps the best
        epoch's weights; "fixed" trains exactly ``max_epochs`` and keeps the last weights, so the
        gradient reversal reaches its full strength (the validation loss is still recorded).
        Fits without DANN are not affected.
    modulation_copies : int
        Shaft-modulated copies of each training window (:func:`shaft_modulated`; needs ``fs``
        and ``speed_rpm``), 0 for none.
    n_members : int
        Networks of an ensemble averaged in probability (default 1: one network). Member 0 is
        the single network of ``seed``; the others have their own initialisation and batch order
        and the same validation split.
    label_smoothing : float
        Label smoothing of the training loss, in [0, 1) (default 0; the validation loss is not
        smoothed).
    mixup : float
        ``a`` of mixup (Zhang et al. 2018): each training batch is mixed with a permutation of
        itself, inputs and losses, with a weight drawn from Beta(a, a) (default 0: none).
    swa_epochs : int
        Stochastic weight averaging: after early stopping, this many more epochs, the weights
        kept being the mean of the early-stopped ones and those after each extra epoch, with the
        batch-norm statistics re-estimated on the training inputs (default 0: none).

    Attributes
    ----------
    classes_ : ndarray of str
        Labels, in the column order of ``predict_proba``.
    history_ : list of dict
        Per epoch: ``train_loss``, ``train_accuracy``, ``val_loss``, ``val_accuracy``.
    """

    name: ClassVar[str] = "cnn_raw"
    _META: ClassVar[tuple[str, ...]] = ()

    def _check_window_length(self, n: int) -> None:
        if n < 512:
            raise FrbdError(f"{self.name}: windows of {n} samples are too short (at least 512)")

    def _features(self, X: np.ndarray, meta: Any) -> np.ndarray:
        return _standardise_windows(X)

    def _check_predict_input(self, X: np.ndarray, meta: Any) -> None:
        if self.fs_hz_ is None or "fs" not in meta.columns:
            return
        fs = meta["fs"].to_numpy(dtype=float)
        if not np.allclose(fs, self.fs_hz_):
            other = sorted(set(fs[~np.isclose(fs, self.fs_hz_)].tolist()))
            raise FrbdError(
                f"{self.name}: trained on windows at {self.fs_hz_:g} Hz, got windows at "
                f"{', '.join(f'{f:g}' for f in other)} Hz; resample the recordings first"
            )

    def _build_net(self, n_classes: int) -> nn.Module:
        return _raw_net(self.window_, n_classes)

    def _preprocessing_state(self) -> dict[str, Any]:
        return {"kind": "per_window_standardisation", "eps": 1e-12}

    def _describe_preprocessing(self) -> str:
        fs = f" at {self.fs_hz_:g} Hz" if self.fs_hz_ else ""
        return f"windows of {self.window_} samples{fs}, each standardised to zero mean and unit variance"


class CnnEnvelopeModel(_TorchWindowModel):
    """1-D CNN on order-normalised squared envelope spectra (``cnn_envelope``).

    Each window is high-passed, squared-enveloped and its envelope spectrum resampled onto a
    shaft-order axis (:func:`order_envelope_spectra`, using the window's ``speed_rpm`` and
    ``fs``), so that BPFO, BPFI and 2xBSF sit at the same place for every speed; the spectrum is
    log-compressed and standardised per order bin with the training set's mean and standard
    deviation. The network: four convolutions (8x7, 16x5, 32x5, 32x3) with batch norm, ReLU and
    max-pooling by 2, dropout, a 64-unit hidden layer and a linear output.

    Parameters
    ----------
    seed, max_epochs, batch_size, lr, weight_decay, patience, val_fraction, window, n_threads
        As for :class:`CnnRawModel` (``window`` at least 256 samples).
    max_order : float
        Highest shaft order of the spectrum axis (default 12).
    n_orders : int
        Points of the order axis (default 384, steps of 1/32 order).
    highpass_fraction : float
        High-pass edge before enveloping, as a fraction of the Nyquist frequency (default 0.1).
    augment, coral_weight, dann_weight, dann_stop, modulation_copies, n_members, label_smoothing,
    mixup, swa_epochs
        As for :class:`CnnRawModel`.
    floor_orders : float, optional
        Divide each spectrum by its running median over this many orders (its local floor)
        instead of its median (default None: the median).
    standardise : {"per_bin", "global"}
        Standardise each order bin with its own training mean and std (default) or all bins with
        one mean and std (keeps the relative line heights).
    prewhiten : bool
        Cepstrum pre-whitening of each window before the envelope (default False), as the rules do.
    n_bands : int
        Besides the whole band, the spectra of this many equal-width bands between the high-pass
        edge and Nyquist as further input channels (default 0: one channel).

    Attributes
    ----------
    classes_ : ndarray of str
    history_ : list of dict
    mean_, std_ : ndarray of shape (n_orders,), or (n_bands + 1, n_orders) with bands
        Standardisation statistics of the training spectra.
    """

    name: ClassVar[str] = "cnn_envelope"
    _META: ClassVar[tuple[str, ...]] = ("fs", "speed_rpm")
    _PARAMS: ClassVar[tuple[str, ...]] = (
        *_TorchWindowModel._PARAMS,
        "max_order",
        "n_orders",
        "highpass_fraction",
        "floor_orders",
        "standardise",
        "prewhiten",
        "n_bands",
    )

    def __init__(
        self,
        *,
        seed: int = 0,
        max_epochs: int = 30,
        batch_size: int = 64,
        lr: float = 1e-3,
        weight_decay: float = 1e-4,
        patience: int = 4,
        val_fraction: float = 0.15,
        window: int | None = None,
        n_threads: int = 2,
        max_order: float = 12.0,
        n_orders: int = 384,
        highpass_fraction: float = 0.1,
        augment: bool = False,
        coral_weight: float = 0.0,
        modulation_copies: int = 0,
        floor_orders: float | None = None,
        standardise: str = "per_bin",
        n_members: int = 1,
        label_smoothing: float = 0.0,
        mixup: float = 0.0,
        swa_epochs: int = 0,
        dann_weight: float = 0.0,
        dann_stop: str = "source",
        prewhiten: bool = False,
        n_bands: int = 0,
    ) -> None:
        super().__init__(
            dann_weight=dann_weight,
            dann_stop=dann_stop,
            n_members=n_members,
            label_smoothing=label_smoothing,
            mixup=mixup,
            swa_epochs=swa_epochs,
            augment=augment,
            coral_weight=coral_weight,
            modulation_copies=modulation_copies,
            seed=seed,
            max_epochs=max_epochs,
            batch_size=batch_size,
            lr=lr,
            weight_decay=weight_decay,
            patience=patience,
            val_fraction=val_fraction,
            window=window,
            n_threads=n_threads,
        )
        self.max_order = max_order
        self.n_orders = n_orders
        self.highpass_fraction = highpass_fraction
        self.floor_orders = floor_orders
        self.standardise = standardise
        self.prewhiten = prewhiten
        self.n_bands = n_bands

    def _check_params(self) -> None:
        super()._check_params()
        if not (
            isinstance(self.max_order, (int, float)) and math.isfinite(self.max_order) and self.max_order > 0
        ):
            raise FrbdError(f"{self.name}: max_order must be > 0 orders, got {self.max_order!r}")
        if not (isinstance(self.n_orders, (int, np.integer)) and self.n_orders >= 32):
            raise FrbdError(f"{self.name}: n_orders must be an int >= 32, got {self.n_orders!r}")
        hp = self.highpass_fraction
        if not (isinstance(hp, (int, float)) and 0 <= hp < 1):
            raise FrbdError(f"{self.name}: highpass_fraction must be in [0, 1), got {hp!r}")
        fo = self.floor_orders
        if fo is not None and not (
            isinstance(fo, (int, float)) and not isinstance(fo, bool) and math.isfinite(fo) and fo > 0
        ):
            raise FrbdError(f"{self.name}: floor_orders must be null or > 0 orders, got {fo!r}")
        if self.standardise not in ("per_bin", "global"):
            raise FrbdError(
                f"{self.name}: standardise must be 'per_bin' or 'global', got {self.standardise!r}"
            )
        if not isinstance(self.prewhiten, (bool, np.bool_)):
            raise FrbdError(f"{self.name}: prewhiten must be true or false, got {self.prewhiten!r}")
        nb = self.n_bands
        if not (isinstance(nb, (int, np.integer)) and not isinstance(nb, bool) and 0 <= nb <= 16):
            raise FrbdError(f"{self.name}: n_bands must be an int from 0 to 16, got {nb!r}")

    def _check_window_length(self, n: int) -> None:
        if n < 256:
            raise FrbdError(f"{self.name}: windows of {n} samples are too short (at least 256)")

    def _spectra(self, X: np.ndarray, meta: Any) -> np.ndarray:
        fs = meta["fs"].to_numpy(dtype=float)
        rpm = meta["speed_rpm"].to_numpy(dtype=float)
        bad = ~(np.isfinite(fs) & (fs > 0) & np.isfinite(rpm) & (rpm > 0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise FrbdError(
                f"{self.name}: window {i} has fs {fs[i]!r} Hz and speed_rpm {rpm[i]!r} rpm; both must be > 0"
            )
        return order_envelope_spectra(
            X,
            fs,
            rpm,
            max_order=float(self.max_order),
            n_orders=int(self.n_orders),
            highpass_fraction=float(self.highpass_fraction),
            floor_orders=None if self.floor_orders is None else float(self.floor_orders),
            prewhiten=bool(self.prewhiten),
            n_bands=int(self.n_bands),
        )

    def _features(self, X: np.ndarray, meta: Any) -> np.ndarray:
        S = self._spectra(X, meta)
        return S if int(self.n_bands) else S[:, None, :]

    def _input_settings(self) -> tuple:
        return (
            float(self.max_order),
            int(self.n_orders),
            float(self.highpass_fraction),
            None if self.floor_orders is None else float(self.floor_orders),
            bool(self.prewhiten),
            int(self.n_bands),
        )

    def _fit_stats(self, F: np.ndarray) -> None:
        # one channel: statistics per order bin; channels (n_bands): per channel and bin
        S = (F[:, 0, :] if F.shape[1] == 1 else F).astype(np.float64)
        if self.standardise == "global":  # one mean and std for every bin: keeps line heights
            self.mean_ = np.full(S.shape[1:], S.mean(), dtype=np.float32)
            self.std_ = np.full(S.shape[1:], max(float(S.std()), 1e-6), dtype=np.float32)
            return
        self.mean_ = S.mean(axis=0).astype(np.float32)
        self.std_ = np.maximum(S.std(axis=0), 1e-6).astype(np.float32)

    def _apply_stats(self, F: np.ndarray) -> np.ndarray:
        return ((F - self.mean_) / self.std_).astype(np.float32)

    def _target_stats(self, F: np.ndarray) -> None:
        self._fit_stats(F)

    def _build_net(self, n_classes: int) -> nn.Module:
        return _envelope_net(int(self.n_orders), n_classes, 1 + int(self.n_bands))

    def _preprocessing_state(self) -> dict[str, Any]:
        return {
            "kind": "order_envelope_spectrum",
            "max_order": float(self.max_order),
            "n_orders": int(self.n_orders),
            "highpass_fraction": float(self.highpass_fraction),
            "pad_factor": 4,
            "floor_orders": None if self.floor_orders is None else float(self.floor_orders),
            "standardise": str(self.standardise),
            "prewhiten": bool(self.prewhiten),
            "n_bands": int(self.n_bands),
            "mean": self.mean_.tolist(),
            "std": self.std_.tolist(),
        }

    def _set_preprocessing_state(self, state: dict[str, Any]) -> None:
        self.mean_ = np.asarray(state["mean"], dtype=np.float32)
        self.std_ = np.asarray(state["std"], dtype=np.float32)

    def _describe_preprocessing(self) -> str:
        floor = (
            "its median"
            if self.floor_orders is None
            else f"its running median over {self.floor_orders:g} orders (the local floor)"
        )
        stats = "per order bin" if self.standardise == "per_bin" else "globally (one mean/std)"
        pw = "cepstrum pre-whitened, " if self.prewhiten else ""
        bands = (
            f", as {int(self.n_bands) + 1} channels (the whole band and {int(self.n_bands)} equal bands)"
            if int(self.n_bands)
            else ""
        )
        mod = (
            f"; {self.modulation_copies} shaft-modulated copies of each training window"
            if self.modulation_copies
            else ""
        )
        return (
            f"{pw}high-pass above {self.highpass_fraction:g} x Nyquist, squared envelope spectrum{bands} "
            f"resampled onto {self.n_orders} points of 0-{self.max_order:g} shaft orders "
            "(each window's speed_rpm), "
            f"divided by {floor}, log1p, standardised {stats} with training mean/std{mod}"
        )
