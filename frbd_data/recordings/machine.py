"""A machine: the simultaneous recordings of all its sensors, and which bearing each one sits at.

A real machine has several bearings and sensors, and whoever diagnoses it does not know which
bearing is faulty. :class:`Machine` keeps what the diagnosis may use -- every sensor's
:class:`~frbd_data.recordings.Recording` (rate, speed, unit) and, for a sensor mounted at a bearing,
that bearing (its geometry gives the fault orders) -- apart from what only scoring may use: the
machine's label (``fault_type``) and the sensor at the faulty bearing (``fault_channel``).

Sensors that sit at no bearing (CWRU's base-plate accelerometer BA, a frame or motor sensor of a
bearing-datasets build) are *witnesses*: they see every bearing and belong to none.

Built here, from labels that only say which sensor sits where (never which bearing is faulty):

* :func:`load_cwru_machine`: one CWRU .mat file; DE at the drive-end 6205-2RS, FE at the fan-end
  6203-2RS, BA a witness;
* :func:`machine_of`: one recording as a machine of one sensor at its bearing (CSV/WAV/NPY/Parquet,
  MFPT, simulated signals);
* :func:`machines_of_built`: the signals of a bearing-datasets build grouped by recording, each at
  the bearing of its ``sensor_location`` with its own fault orders.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

from frbd_data.errors import FrbdError
from frbd_data.recordings.recording import Recording

__all__ = [
    "Machine",
    "load_cwru_machine",
    "iter_cwru_machines",
    "load_cwru_machines",
    "machine_of",
    "machines_of_built",
]

#: Labels that name no fault a diagnosis can be compared with.
_UNSCORED = ("unknown", "bearing")


@dataclass(frozen=True)
class Machine:
    """The sensors of one machine recorded together, and its label.

    Parameters
    ----------
    sensors : tuple of Recording
        One per channel, same speed. ``sensor.bearing`` is the bearing the sensor sits at when
        ``at_bearing`` says so; a witness's ``bearing`` is not used.
    at_bearing : tuple of bool
        Per sensor: True when it is mounted at a bearing (its own), False for a witness.
    machine_id : str
        E.g. 'cwru/105'.
    fault_type : str
        The machine's label: 'normal', 'inner', 'outer', 'rolling_element' (or 'unknown', 'bearing').
    fault_channel : str or None
        Truth, for scoring only: the channel of the sensor at the faulty bearing (None when the
        machine is normal or the dataset does not say).
    source_file, label, dataset : str
    extra : dict
        Dataset details (CWRU ``file_number``, ``fault_end``, ``fault_size_in`` ...), for reports.
    """

    sensors: tuple[Recording, ...]
    at_bearing: tuple[bool, ...]
    machine_id: str
    fault_type: str
    fault_channel: str | None = None
    source_file: str = ""
    label: str = ""
    dataset: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.sensors:
            raise FrbdError(f"machine {self.machine_id!r} has no sensor")
        if len(self.at_bearing) != len(self.sensors):
            raise FrbdError(
                f"machine {self.machine_id!r}: {len(self.sensors)} sensors but {len(self.at_bearing)} "
                "at_bearing flags"
            )
        channels = [s.channel for s in self.sensors]
        if len(set(channels)) != len(channels):
            raise FrbdError(f"machine {self.machine_id!r}: channel names repeat ({', '.join(channels)})")
        if not any(self.at_bearing):
            raise FrbdError(
                f"machine {self.machine_id!r}: no sensor sits at a bearing, so no bearing can be diagnosed"
            )
        if self.fault_channel is not None and self.fault_channel not in channels:
            raise FrbdError(
                f"machine {self.machine_id!r}: fault channel {self.fault_channel!r} is not a sensor"
            )

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(s.channel for s in self.sensors)

    def bearing_key(self, channel: str) -> str | None:
        """Which bearing the sensor ``channel`` sits at (None for a witness): its
        ``sensor_location`` and bearing model, so that two sensors at one bearing (horizontal and
        vertical accelerometers) are one bearing; the channel itself when the location is unknown."""
        for s, a in zip(self.sensors, self.at_bearing, strict=True):
            if s.channel == channel:
                if not a:
                    return None
                loc = str(s.sensor_location or "")
                known = loc not in ("", "unknown")
                return f"{loc}|{s.bearing.name}" if known else f"channel:{s.channel}"
        raise FrbdError(
            f"machine {self.machine_id!r} has no channel {channel!r}; channels: {', '.join(self.channels)}"
        )

    @property
    def bearing_sensors(self) -> tuple[Recording, ...]:
        """The first sensor at each bearing, one per bearing diagnosed (in sensor order); its
        channel names the bearing."""
        seen, out = set(), []
        for s, a in zip(self.sensors, self.at_bearing, strict=True):
            key = self.bearing_key(s.channel) if a else None
            if a and key not in seen:
                seen.add(key)
                out.append(s)
        return tuple(out)

    def sensors_at(self, channel: str) -> tuple[Recording, ...]:
        """Every sensor at the bearing that the sensor ``channel`` sits at (itself first)."""
        key = self.bearing_key(channel)
        if key is None:
            return ()
        return tuple(s for s in self.sensors if self.bearing_key(s.channel) == key)

    def bearing_channel(self, channel: str | None) -> str | None:
        """The channel that names the bearing the sensor ``channel`` sits at (its first sensor)."""
        if channel is None:
            return None
        key = self.bearing_key(channel)
        return next((s.channel for s in self.bearing_sensors if self.bearing_key(s.channel) == key), None)

    @property
    def witnesses(self) -> tuple[Recording, ...]:
        return tuple(s for s, a in zip(self.sensors, self.at_bearing, strict=True) if not a)

    @property
    def speed_rpm(self) -> float:
        return float(self.sensors[0].speed_rpm)

    @property
    def scored(self) -> bool:
        return self.fault_type not in _UNSCORED

    def sensor(self, channel: str) -> Recording:
        for s in self.sensors:
            if s.channel == channel:
                return s
        raise FrbdError(
            f"machine {self.machine_id!r} has no channel {channel!r}; channels: {', '.join(self.channels)}"
        )

    def truth_for(self, channel: str) -> str:
        """The truth of the bearing at ``channel``: the machine's fault there, else 'normal'
        ('unknown' when the machine's label does not say where its fault is)."""
        if self.fault_type == "normal":
            return "normal"
        if self.fault_channel is None:
            return self.fault_type if len(self.bearing_sensors) == 1 else "unknown"
        return (
            self.fault_type if self.bearing_key(channel) == self.bearing_key(self.fault_channel) else "normal"
        )

    def without_samples(self) -> Machine:
        return replace(self, sensors=tuple(s.without_samples() for s in self.sensors))

    def resample(self, fs_hz: float) -> Machine:
        return replace(
            self, sensors=tuple(s if s.fs_hz == fs_hz else s.resample(fs_hz) for s in self.sensors)
        )

    def __repr__(self) -> str:
        where = ", ".join(
            f"{s.channel}@{s.bearing.name}" if a else f"{s.channel} (witness)"
            for s, a in zip(self.sensors, self.at_bearing, strict=True)
        )
        return f"Machine({self.machine_id!r}, {self.fault_type!r}, sensors: {where})"


def machine_of(recording: Recording) -> Machine:
    """One recording as a machine of one sensor at its bearing (the recording's own label)."""
    if not isinstance(recording, Recording):
        raise TypeError(f"recording must be a Recording, got {type(recording).__name__}")
    faulty = recording.fault_type not in ("normal", *_UNSCORED)
    return Machine(
        sensors=(recording,),
        at_bearing=(True,),
        machine_id=recording.recording_id,
        fault_type=recording.fault_type,
        fault_channel=recording.channel if faulty else None,
        source_file=recording.source_file,
        label=recording.label,
        dataset=recording.dataset,
        extra=dict(recording.extra),
    )


def load_cwru_machine(path, *, file_number: int | None = None, speed_rpm: float | None = None) -> Machine:
    """Every channel of one CWRU .mat file as a machine: DE at the drive-end 6205-2RS, FE at the
    fan-end 6203-2RS, BA (base plate) a witness. Channels the file lacks are left out (the normal
    records have no BA; 3001-3008 have DE only).

    The sensors' bearings come from where they are mounted, not from the label; the label gives
    ``fault_type`` and ``fault_channel`` (the fault end) for scoring only.

    Raises
    ------
    FrbdError
        As :func:`~frbd_data.recordings.loaders.load_cwru` (missing, unreadable, not CWRU ...).
    """
    from frbd_data.bearings import catalogue
    from frbd_data.recordings.loaders import load_cwru

    first = load_cwru(path, "DE", file_number=file_number, speed_rpm=speed_rpm)
    present = first.extra.get("channels_present", ("DE",))
    sensors, at = [first], [True]
    for ch in ("FE", "BA"):
        if ch in present:
            rec = load_cwru(path, ch, file_number=file_number, speed_rpm=speed_rpm)
            if ch == "BA":  # a witness: at no bearing; its nominal bearing (not used) is the drive end's
                rec = replace(rec, bearing=catalogue("6205-2RS"))
            sensors.append(rec)
            at.append(ch != "BA")
    e = first.extra
    end = e.get("fault_end", "none")
    number = e.get("file_number")
    return Machine(
        sensors=tuple(sensors),
        at_bearing=tuple(at),
        machine_id=f"cwru/{number}",
        fault_type=first.fault_type,
        fault_channel=end if end in ("DE", "FE") and end in present else None,
        source_file=first.source_file,
        label=first.label,
        dataset="cwru",
        extra={k: e[k] for k in ("file_number", "fault_end", "fault_size_in", "speed_source") if k in e}
        | {"or_position": first.or_position, "load_hp": first.load_hp, "fault_size_mm": first.fault_size_mm},
    )


def load_cwru_machines(root, progress: bool = False, *, errors: str = "raise") -> list:
    """Every CWRU file of the table under ``root`` as a :class:`Machine` (sorted by number);
    ``errors="keep"`` puts a :class:`~frbd_data.recordings.loaders.LoadFailure` in the place of a
    file that cannot be loaded."""
    from frbd_data.recordings.loaders import _cwru_failure, cwru_files, load_each

    return load_each(
        cwru_files(root),
        load_cwru_machine,
        errors=errors,
        failure=lambda p, reason: _cwru_failure(p, "DE", reason, machine=True),
        progress=progress,
        desc="loading CWRU",
    )


def iter_cwru_machines(paths, *, errors: str = "raise") -> Iterator:
    """:func:`load_cwru_machine` of each path, one at a time (memory does not grow with the
    number of files); ``errors`` as in :func:`load_cwru_machines`."""
    from frbd_data.recordings.loaders import _cwru_failure, load_each

    for p in paths:
        yield from load_each(
            [p],
            load_cwru_machine,
            errors=errors,
            failure=lambda q, reason: _cwru_failure(q, "DE", reason, machine=True),
        )


def _bearing_location(location: str) -> bool:
    return "bearing" in str(location).split("_")


def machines_of_built(signals: Iterable) -> Iterator:
    """Group the signals of a bearing-datasets build into machines: one per ``recording_id``, each
    signal at the bearing its ``sensor_location`` names (with its own fault orders), the others
    witnesses. A recording whose only sensors sit at no bearing is one bearing: the one whose fault
    orders its signals carry.

    ``signals`` is :meth:`BuiltDataset.iter_recordings` (lists of one recording's signals), or any
    iterable of signals in which each recording's signals are consecutive
    (:meth:`BuiltDataset.iter_signals` of a build stored by recording).

    Yields a :class:`Machine` per recording, or, for a recording with a signal that cannot be
    diagnosed, that signal's ``BuiltSignal`` (``ok`` False, with its reason), so that the caller
    lists the recording as failed.
    """
    group: list = []
    current = None
    for item in signals:
        if isinstance(item, list):  # one recording's signals (iter_recordings)
            if group:
                yield _built_group(group)
                group, current = [], None
            if item:
                yield _built_group(item)
            continue
        s = item
        rid = _built_recording_id(s)
        if group and rid != current:
            yield _built_group(group)
            group = []
        current = rid
        group.append(s)
    if group:
        yield _built_group(group)


def _built_recording_id(s) -> str:
    rid = s.row.get("recording_id") if isinstance(s.row, dict) else None
    return str(rid) if rid is not None else s.signal_id.rsplit("/", 1)[0]


def _built_group(group: list):
    bad = [s for s in group if not s.ok]
    return bad[0] if bad else _built_machine(group)


def _built_machine(group: list) -> Machine:
    recs = [s.recording for s in group]
    at = [_bearing_location(r.sensor_location) for r in recs]
    if not any(at):
        at = [i == 0 for i in range(len(recs))]
    e = recs[0].extra
    machine_type = e.get("machine_fault_type", recs[0].fault_type)
    fault_channel = None
    for r, a in zip(recs, at, strict=True):
        if a and r.extra.get("sensor_at_fault") and r.fault_type not in ("normal", *_UNSCORED):
            fault_channel = r.channel
            break
    rid = _built_recording_id(group[0])
    return Machine(
        sensors=tuple(recs),
        at_bearing=tuple(at),
        machine_id=f"{group[0].dataset}/{rid}" if group[0].dataset else rid,
        fault_type=str(machine_type),
        fault_channel=fault_channel,
        source_file=recs[0].source_file,
        label=recs[0].label,
        dataset=recs[0].dataset,
        extra={"recording_id": rid, "machine_fault_location": e.get("machine_fault_location")},
    )


def source_name(machine: Machine) -> str:
    return Path(machine.source_file).name if machine.source_file else machine.machine_id
