"""The diagnosis does not hinge on the sampling rate: real CWRU 12 kHz fault records (one motor
load of each end, from FILES.csv) resampled to 8 kHz and to 25.6 kHz, rates other rigs record
at, get mostly the same decisions from the rule-based diagnoser (each rate analysed at its own
fs: bands, filters and windows follow it). Upsampling adds no information, so at 25.6 kHz the
decisions may change only where the evidence is marginal; at 8 kHz the band above 4 kHz is gone.
Skips without the data."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
import scipy.signal
from conftest import cwru_select

from classify.evaluation.evaluate import diagnose_recording
from frbd_data.recordings.loaders import load_cwru


@pytest.fixture(scope="module")
def records(cwru_dir):
    rows = cwru_select(fs_hz=12000.0, load_hp=1, fault_end=("DE", "FE"))
    if rows.empty:
        pytest.skip("no 12 kHz fault records at 1 hp in FILES.csv")
    return [load_cwru(cwru_dir / f, end) for f, end in zip(rows["file"], rows["fault_end"], strict=True)]


def _decisions(recs, rate_hz: float) -> list[str]:
    out = []
    for r in recs:
        q = Fraction(int(rate_hz), int(r.fs_hz))
        x = scipy.signal.resample_poly(r.signal, q.numerator, q.denominator) if q != 1 else r.signal
        out.append(diagnose_recording(replace(r, signal=x, fs_hz=float(rate_hz))).diagnosis.prediction)
    return out


@pytest.mark.parametrize("rate_hz, agree", [(25_600.0, 0.85), (8_000.0, 0.75)])
def test_rules_decide_the_same_at_other_sampling_rates(records, rate_hz, agree):
    base = _decisions(records, 12_000.0)
    other = _decisions(records, rate_hz)
    same = float(np.mean([a == b for a, b in zip(base, other, strict=True)]))
    truth = [r.fault_type for r in records]
    right = [sum(p == t for p, t in zip(d, truth, strict=True)) for d in (base, other)]
    assert same >= agree, (same, right)
    assert right[1] >= right[0] - max(2, len(records) // 10), right
