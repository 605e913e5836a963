"""Machine-level diagnosis: which bearing is faulty, and how, from every sensor of a machine.

:class:`MachineDiagnoser` takes a :class:`~frbd_data.recordings.machine.Machine` (every sensor, and
the bearing each sensor sits at) and gives one verdict -- which bearing, which fault, with the
evidence -- or healthy. No label is read: the bearings are those the sensors are mounted at.

The rules (the same for every machine, rate and speed)
------------------------------------------------------
1. **Every sensor, every bearing.** The rule-based diagnoser
   (:class:`~classify.models.rules.EnvelopeRuleClassifier`, its constants unchanged) analyses every
   sensor's windows with the kinematics of *each* bearing of the machine: on CWRU the DE, FE and BA
   signals each with the 6205-2RS (BPFO 3.585, BPFI 5.415, 2xBSF 4.714 orders) and the 6203-2RS
   orders (3.053, 4.947, 3.987). A family is *confirmed* on a sensor as in rule 5 of
   :mod:`classify.models.rules`.
2. **Geometry decides whose comb it is.** On each sensor, the confirmed families of all bearings
   compete, and the one that matches its own bearing's geometry best -- most significant harmonics in
   the window-averaged squared envelope spectrum, then the largest summed dB -- is that sensor's
   evidence; ties go to the bearing the sensor sits at. An impact train of one bearing is dense in
   lines (its harmonics with shaft sidebands) and lets a few harmonics of the other bearing's
   families stand out too, but fewer than its own: the other bearing is not blamed for it.
3. **A bearing's verdict.** A bearing whose family wins on at least one sensor (its own, a witness,
   or another bearing's) is faulty with that fault type, from the strongest such sensor
   (``confidence`` 'evidence').
4. **Impulsiveness without a family** is weaker evidence. When the sensor that sees the most
   impulsive signal (largest median spectral kurtosis of the pre-whitened signal, over the sensors at
   a bearing) is impulsive (``sk_threshold``) and no family is confirmed on it, its bearing is
   rolling_element *by exclusion* (``confidence`` 'by_exclusion'); no other bearing is. When a
   confirmed family explains that sensor's impulses, nobody is blamed by exclusion.
5. **The machine verdict** is the faulty bearing with the strongest evidence (a family before
   exclusion, then the strength of rule 2), or normal when every bearing is healthy.

A machine of one sensor at one bearing gives the verdict of the rule-based diagnoser alone.

Trained classifiers (:class:`~classify.models.WindowModel`) are applied to the sensor of each
bearing with that bearing; a bearing is faulty when its mean window probability says a fault, and
the machine's faulty bearing is the one with the largest mean fault probability ``1 - p(normal)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from classify.models.rules import Diagnosis, EnvelopeRuleClassifier
from frbd_data.errors import FrbdError
from frbd_data.recordings.machine import Machine

__all__ = ["METHODS", "BearingVerdict", "MachineDiagnosis", "MachineDiagnoser", "SensorEvidence"]

#: Signal-processing chains (Smith & Randall 2015) as settings of the rules.
METHODS: dict[str, dict] = {
    "cpw": {"prewhiten": True, "drs": False},
    "raw": {"prewhiten": False, "drs": False},
    "drs": {"prewhiten": False, "drs": True},
}


def parse_methods(value: str) -> tuple[str, ...]:
    """``--method`` text ('cpw', 'drs', 'cpw,drs' ...) as a tuple of :data:`METHODS` keys."""
    from frbd_data.errors import UnknownNameError

    names = tuple(v.strip().lower() for v in str(value).split(",") if v.strip())
    for n in names or ("",):
        if n not in METHODS:
            raise UnknownNameError("method", n, list(METHODS))
    return names


#: ``confidence`` values of a bearing verdict.
EVIDENCE, BY_EXCLUSION, NONE = "evidence", "by_exclusion", "none"


@dataclass(frozen=True)
class SensorEvidence:
    """What one sensor says about one bearing: the rules' diagnosis with that bearing's orders."""

    sensor: str
    bearing_channel: str
    diagnosis: Diagnosis
    method: str = "cpw"

    @property
    def family(self) -> str | None:
        return self.diagnosis.family

    @property
    def strength(self) -> tuple[int, float]:
        """(significant harmonics, summed dB) of the confirmed family in the averaged SES; (0, 0) if none."""
        if self.diagnosis.family is None:
            return (0, 0.0)
        f = self.diagnosis.families[self.diagnosis.family]
        return (int(f["averaged_significant_harmonics"]), float(f["averaged_summed_db"]))

    def to_dict(self) -> dict:
        return {
            "sensor": self.sensor,
            "bearing_channel": self.bearing_channel,
            "method": self.method,
            "prediction": self.diagnosis.prediction,
            "family": self.family,
            "significant_harmonics": self.strength[0],
            "summed_db": self.strength[1],
            "spectral_kurtosis_median": self.diagnosis.spectral_kurtosis["median"],
            "evidence": self.diagnosis.evidence_summary(),
        }


@dataclass(frozen=True)
class BearingVerdict:
    """The verdict on one bearing of a machine (one entry of ``bearings`` in the JSON)."""

    channel: str
    bearing_model: str
    verdict: str
    confidence: str
    evidence: str
    family: str | None = None
    sensor: str | None = None  # the sensor whose evidence decided
    strength: tuple[int, float] = (0, 0.0)
    spectral_kurtosis_median: float = float("nan")
    seen_on: tuple[str, ...] = ()  # sensors on which this bearing's family won
    probabilities: dict | None = None  # trained classifiers
    channels: tuple[str, ...] = ()  # every sensor at this bearing (``channel`` first)
    details: dict = field(default_factory=dict)

    @property
    def faulty(self) -> bool:
        return self.verdict != "normal"

    def to_dict(self) -> dict:
        d = {
            "channel": self.channel,
            "bearing_model": self.bearing_model,
            "verdict": self.verdict,
            "confidence": self.confidence,
            "evidence": self.evidence,
            "family": self.family,
            "sensor": self.sensor,
            "significant_harmonics": self.strength[0],
            "summed_db": self.strength[1],
            "spectral_kurtosis_median": _finite(self.spectral_kurtosis_median),
            "seen_on": list(self.seen_on),
            "channels": list(self.channels or (self.channel,)),
        }
        if self.probabilities is not None:
            d["probabilities"] = dict(self.probabilities)
        return d


def _finite(v):
    v = float(v)
    return v if np.isfinite(v) else None


@dataclass(frozen=True)
class MachineDiagnosis:
    """The machine verdict, the verdict on every bearing, and every sensor's evidence."""

    machine: Machine
    prediction: str
    faulty_bearing: str | None
    bearings: tuple[BearingVerdict, ...]
    reason: str
    window_s: float
    rule: str = "machine_rules"
    sensor_evidence: tuple[SensorEvidence, ...] = ()
    n_windows: int = 0

    def bearing(self, channel: str) -> BearingVerdict:
        for b in self.bearings:
            if b.channel == channel:
                return b
        raise FrbdError(f"no bearing at channel {channel!r}")

    @property
    def confidence(self) -> str:
        return NONE if self.faulty_bearing is None else self.bearing(self.faulty_bearing).confidence

    def evidence_summary(self) -> str:
        if self.faulty_bearing is None:
            return "every bearing healthy: " + "; ".join(f"{b.channel} {b.evidence}" for b in self.bearings)
        b = self.bearing(self.faulty_bearing)
        return f"{b.channel} ({b.bearing_model}) {b.verdict} [{b.confidence}]: {b.evidence}"

    def to_dict(self) -> dict:
        return {
            "prediction": self.prediction,
            "faulty_bearing": self.faulty_bearing,
            "confidence": self.confidence,
            "rule": self.rule,
            "reason": self.reason,
            "evidence": self.evidence_summary(),
            "bearings": [b.to_dict() for b in self.bearings],
            "sensor_evidence": [e.to_dict() for e in self.sensor_evidence],
            "n_windows": self.n_windows,
            "window_s": self.window_s,
        }


class MachineDiagnoser:
    """Diagnose a machine from all its sensors (see the module docstring for the rules).

    Parameters
    ----------
    classifier : EnvelopeRuleClassifier or a trained WindowModel, optional
        The rules' constants (default settings when None), or a trained classifier applied to each
        bearing's own sensor.
    window_s : float
        Analysis window in s (default 1).
    methods : tuple of str
        Signal-processing chains of Smith & Randall's benchmark (2015) tried in order (:data:`METHODS`):
        'cpw' (cepstrum pre-whitening, the default), 'raw' (no pre-whitening), 'drs' (discrete/random
        separation, then the band tree). A later method is used only when the ones before it confirm
        no family on any sensor; impulsiveness (rule 4) is always judged by the first.
    order_tracking : str
        :data:`classify.features.order_tracking.MODES` ('auto': a sensor with a tachometer or a
        speed trace is order-tracked, :meth:`EnvelopeRuleClassifier.analyse_order_tracked`; one
        without keeps the constant-speed analysis).
    """

    def __init__(
        self,
        classifier=None,
        *,
        window_s: float = 1.0,
        methods: tuple[str, ...] = ("cpw",),
        order_tracking: str = "auto",
    ):
        self.classifier = EnvelopeRuleClassifier() if classifier is None else classifier
        self.window_s = float(window_s)
        self.order_tracking = order_tracking
        methods = tuple(methods)
        unknown = [m for m in methods if m not in METHODS]
        if unknown or not methods:
            from frbd_data.errors import UnknownNameError

            raise UnknownNameError("method", unknown[0] if unknown else "", list(METHODS))
        self.methods = methods

    # ---- rules -------------------------------------------------------------------------------
    def sensor_evidence(self, machine: Machine, method: str | None = None) -> list[SensorEvidence]:
        """The rules' diagnosis of every sensor with every bearing's orders (sensors x bearings),
        with the signal processing of ``method`` (default: the first of ``methods``)."""
        from sklearn.base import clone

        from classify.features.order_tracking import shaft_angle
        from classify.features.windowing import windows_of
        from classify.models.rules import aggregate

        method = self.methods[0] if method is None else method
        out = []
        for s in machine.sensors:
            X = windows_of(s, self.window_s)
            angle = shaft_angle(s, self.order_tracking)
            for b in machine.bearing_sensors:
                speed = s.speed_rpm if angle is None else angle.mean_speed_rpm
                clf = clone(self.classifier).set_params(
                    fs_hz=s.fs_hz, speed_rpm=speed, bearing=b.bearing, **METHODS[method]
                )
                clf.fit(X)
                if angle is None:
                    d = clf.diagnose(X)
                else:
                    d = aggregate(clf.analyse_order_tracked(s.signal, angle, X.shape[1]), clf.aggregate)
                out.append(SensorEvidence(s.channel, b.channel, d, method))
        return out

    def diagnose(self, machine: Machine) -> MachineDiagnosis:
        """The machine verdict with the evidence of every sensor.

        Raises
        ------
        FrbdError
            As the rules do for a sensor (too short, rate too low, constant signal ...).
        """
        if not isinstance(machine, Machine):
            raise TypeError(f"machine must be a Machine, got {type(machine).__name__}")
        if not isinstance(self.classifier, EnvelopeRuleClassifier):
            return self._diagnose_model(machine)
        evidence = self.sensor_evidence(machine)
        fam_evidence, used = evidence, list(evidence)
        for method in self.methods[1:]:  # Smith & Randall's other chains, while nothing is found
            if any(e.family is not None for e in fam_evidence):
                break
            fam_evidence = self.sensor_evidence(machine, method)
            used += fam_evidence
        own = {b.channel: b for b in machine.bearing_sensors}  # bearings, named by their first sensor
        home = {s: machine.bearing_channel(s) for s in machine.channels}  # None for a witness
        # rule 2: on each sensor, the confirmed family that best matches its bearing's geometry
        winners: dict[str, SensorEvidence] = {}
        for s in machine.channels:
            cands = [e for e in fam_evidence if e.sensor == s and e.family is not None]
            if cands:
                winners[s] = max(cands, key=lambda e: (e.strength, e.bearing_channel == home[s]))
        # rule 3: a bearing's verdict from the strongest sensor its family won on
        verdicts: dict[str, BearingVerdict] = {}

        def sk_of(sensor: str, bearing: str) -> float:
            e = next(e for e in evidence if e.sensor == sensor and e.bearing_channel == bearing)
            return e.diagnosis.spectral_kurtosis["median"]

        # each bearing's most impulsive own sensor: (median SK, sensor)
        sk_best = {c: max((sk_of(s.channel, c), s.channel) for s in machine.sensors_at(c)) for c in own}
        sk_own = {c: v[0] for c, v in sk_best.items()}
        for c, rec in own.items():
            won = [w for w in winners.values() if w.bearing_channel == c]
            if won:
                best = max(won, key=lambda e: e.strength)
                d = best.diagnosis
                others = [w.sensor for w in won if w.sensor != best.sensor]
                via = "" if best.method == self.methods[0] else f" (method {best.method})"
                text = (
                    f"{d.family.upper()} comb of {rec.bearing.name} on {best.sensor}{via}: "
                    f"{d.evidence_summary()}" + (f"; also on {', '.join(others)}" if others else "")
                )
                verdicts[c] = BearingVerdict(
                    c, rec.bearing.name, d.prediction, EVIDENCE, text, d.family, best.sensor, best.strength,
                    sk_own[c], tuple(w.sensor for w in won),
                )  # fmt: skip
        # rule 4: impulsiveness without a family, on the most impulsive bearing sensor only
        excl = None
        if own:
            c_max = max(own, key=lambda c: sk_own[c])
            s_max = sk_best[c_max][1]
            thr = evidence[0].diagnosis.spectral_kurtosis["threshold"]
            if sk_own[c_max] >= thr and s_max not in winners and c_max not in verdicts:
                excl = c_max
        for c, rec in own.items():
            if c in verdicts:
                continue
            sk, s_c = sk_best[c]
            thr = evidence[0].diagnosis.spectral_kurtosis["threshold"]
            if c == excl:
                verdicts[c] = BearingVerdict(
                    c, rec.bearing.name, "rolling_element", BY_EXCLUSION,
                    f"no BPFO/BPFI/2xBSF comb of any bearing on {s_c}, but its pre-whitened signal is the "
                    f"most impulsive of the bearings' sensors (median SK {sk:.2f} >= {thr:g}) -> "
                    "rolling_element by exclusion (lower confidence)",
                    None, s_c, (0, 0.0), sk,
                )  # fmt: skip
                continue
            at_c = [s.channel for s in machine.sensors_at(c) if s.channel in winners]
            if at_c:
                w = winners[at_c[0]]
                why = (
                    f"its sensor's strongest comb is {w.family.upper()} of the bearing at {w.bearing_channel}"
                )
            elif sk >= thr:
                why = (
                    f"impulsive (median SK {sk:.2f}) but less than the sensor at {excl}"
                    if excl
                    else (f"impulsive (median SK {sk:.2f}), explained by the family found on the machine")
                )
            else:
                why = f"no family, not impulsive (median SK {sk:.2f} < {thr:g})"
            verdicts[c] = BearingVerdict(c, rec.bearing.name, "normal", NONE, why, None, None, (0, 0.0), sk)
        bearings = tuple(
            replace(verdicts[c], channels=tuple(s.channel for s in machine.sensors_at(c))) for c in own
        )
        faulty = [b for b in bearings if b.faulty]
        if faulty:
            top = max(
                faulty, key=lambda b: (b.confidence == EVIDENCE, b.strength, b.spectral_kurtosis_median)
            )
            prediction, fb = top.verdict, top.channel
            reason = (
                f"bearing at {top.channel} ({top.bearing_model}): {top.verdict} [{top.confidence}]; "
                f"{top.evidence}"
            )
            if len(faulty) > 1:
                reason += "; also faulty: " + ", ".join(
                    f"{b.channel} {b.verdict}" for b in faulty if b is not top
                )
        else:
            prediction, fb = "normal", None
            reason = "no bearing shows a fault family or impulsiveness of its own -> normal"
        n_win = min(e.diagnosis.n_windows for e in evidence) if evidence else 0
        return MachineDiagnosis(
            machine, prediction, fb, bearings, reason, self.window_s, "machine_rules", tuple(used), n_win
        )

    # ---- trained classifiers ----------------------------------------------------------------
    def _diagnose_model(self, machine: Machine) -> MachineDiagnosis:
        from classify.features.windowing import recording_windows

        bearings = []
        n_win = 0
        model = self.classifier
        classes = [str(c) for c in model.classes_]
        for rec in machine.bearing_sensors:
            # the model's decision on one recording: the class of the largest mean window probability
            w = recording_windows(rec, self.window_s)
            mean = np.asarray(model.predict_proba(w), dtype=float).mean(axis=0)
            pred = classes[int(np.argmax(mean))]
            probs = {c: float(v) for c, v in zip(classes, mean, strict=True)}
            n_win = max(n_win, len(w))
            p_fault = 1.0 - probs.get("normal", 0.0)
            ranked = ", ".join(
                f"{c} {v:.2f}" for c, v in sorted(probs.items(), key=lambda kv: -kv[1]) if v >= 0.005
            )
            bearings.append(
                BearingVerdict(
                    rec.channel,
                    rec.bearing.name,
                    pred,
                    EVIDENCE if pred != "normal" else NONE,
                    f"mean p: {ranked}",
                    None,
                    rec.channel,
                    (0, p_fault),
                    float("nan"),
                    probabilities=probs,
                )  # fmt: skip
            )
        faulty = [b for b in bearings if b.faulty]
        if faulty:
            top = max(faulty, key=lambda b: b.strength[1])
            prediction, fb = top.verdict, top.channel
            reason = (
                f"{self.classifier.name}: bearing at {top.channel} {top.verdict} "
                f"(p(fault) {top.strength[1]:.2f})"
            )
        else:
            prediction, fb = "normal", None
            reason = f"{self.classifier.name}: every bearing's sensor classified normal"
        return MachineDiagnosis(
            machine,
            prediction,
            fb,
            tuple(bearings),
            reason,
            self.window_s,
            str(self.classifier.name),
            (),
            n_win,
        )
