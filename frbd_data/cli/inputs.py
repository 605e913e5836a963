"""Reading the recording a command line names: shared by ``frbd calibrate`` and the diagnosis
commands of other packages (``frbd diagnose``).

A recording is a file (CWRU or MFPT .mat, generic CSV/NPY/WAV/Parquet), or one signal of a dataset
built by bearing-datasets (``--dataset datasets``: the build's folder or its name in ``--root``,
the signal chosen with ``--signal`` and/or ``--where``). The errors name the command-line options
(``--rpm``, ``--fs``, ``--bearing``, ``--signal``, ``--where``) a user has to add.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from frbd_data.errors import FrbdError, UnknownNameError

__all__ = ["BUILT", "is_built", "load_machine", "load_one"]

#: ``--dataset`` value of a bearing-datasets build (or an ``frbd sweep`` folder).
BUILT = "datasets"


def is_built(file: Path) -> bool:
    """True when ``file`` is the folder of a bearing-datasets build (it holds manifest.json)."""
    return Path(file).is_dir() and (Path(file) / "manifest.json").is_file()


def load_one(
    file: Path,
    dataset: str,
    channel: str,
    bearing: str | None,
    speed_rpm,
    fs_hz,
    *,
    signal: str | None = None,
    where: Sequence[str] = (),
    root: Path | str | None = None,
):
    """One recording from FILE and the options ``--dataset``, ``--channel``, ``--bearing``, ``--rpm``,
    ``--fs`` (and, for a bearing-datasets build, ``--signal``, ``--where``, ``--root``).

    Files are read as :func:`frbd_data.recordings.loaders.load_recording` reads them. With
    ``dataset='datasets'`` (or 'auto' and FILE a build's folder, or ``signal``/``where``/``root``
    given), FILE is a build's folder or name and the one signal that ``signal`` (a signal id, or a
    recording id with ``channel``) and ``where`` (``COLUMN=VALUE`` terms) select is read by
    :meth:`frbd_data.recordings.built.BuiltDataset.recording`: in m/s^2, with its own fault orders and
    the truth of the bearing its sensor measures. ``speed_rpm`` and ``bearing`` override the build's.

    Raises
    ------
    FrbdError, UnknownNameError
        One line naming the missing option, file, signal or column.
    """
    from dataclasses import replace

    from frbd_data.bearings import load_bearing
    from frbd_data.recordings.loaders import DATASETS, GENERIC_SUFFIXES, dataset_of, load_recording

    ds = dataset.strip().lower()
    file = Path(file)
    built_opts = signal is not None or bool(where) or root is not None
    if ds == BUILT or (ds == "auto" and (is_built(file) or (built_opts and not file.is_file()))):
        return _load_built(file, channel, bearing, speed_rpm, fs_hz, signal, where, root)
    if ds not in DATASETS:
        raise UnknownNameError("dataset", dataset, [*DATASETS, BUILT])
    if built_opts:
        used = [o for o, v in (("--signal", signal), ("--where", where), ("--root", root)) if v]
        verb = "applies" if len(used) == 1 else "apply"
        raise FrbdError(
            f"{', '.join(used)} {verb} to bearing-datasets builds (--dataset {BUILT}), not to the file "
            f"'{file}'"
        )
    if not file.exists():
        raise FrbdError(f"file '{file}' does not exist")
    if not file.is_file():
        raise FrbdError(
            f"'{file}' is not a file but a folder, and not a bearing-datasets build (a build holds a "
            f"manifest.json; give a build's folder, or its name with --dataset {BUILT})"
        )
    generic = ds == "generic" or (ds == "auto" and file.suffix.lower() in GENERIC_SUFFIXES)
    if generic:
        missing = [o for o, v in (("--rpm", speed_rpm), ("--bearing", bearing)) if v is None]
        if fs_hz is None and file.suffix.lower() != ".wav":
            missing.append("--fs")
        if file.suffix.lower() == ".parquet":
            missing = []  # a bearing-datasets row may carry them; the loader says what is missing
        elif file.suffix.lower() in (".csv", ".txt") and "--rpm" in missing:
            missing.remove("--rpm")  # a tachometer or speed column may give it; the loader says if not
        if missing:
            raise FrbdError(
                f"'{file.name}' is a generic file: give {', '.join(missing)} (its rate, speed, bearing)"
            )
        return load_recording(file, "generic", channel, fs_hz=fs_hz, speed_rpm=speed_rpm, bearing=bearing)
    if fs_hz is not None:
        raise FrbdError(f"--fs applies to generic files only; '{file.name}' carries its own sampling rate")
    b = None if bearing is None else load_bearing(bearing)
    kind = dataset_of(file) if ds == "auto" else ds  # the file is sniffed once
    if kind == "mfpt":
        # the loader takes it: an MFPT real-world file is diagnosable only with a bearing given
        return load_recording(file, "mfpt", channel, speed_rpm=speed_rpm, bearing=b)
    rec = load_recording(file, kind, channel, speed_rpm=speed_rpm)
    return rec if b is None else replace(rec, bearing=b)


def load_machine(
    file: Path,
    dataset: str,
    channel: str,
    bearing: str | None,
    speed_rpm,
    fs_hz,
    *,
    signal: str | None = None,
    where: Sequence[str] = (),
    root: Path | str | None = None,
):
    """The machine FILE and the options name: with ``channel`` 'auto', every sensor of it.

    * a CWRU .mat file: all its channels (:func:`~frbd_data.recordings.machine.load_cwru_machine`:
      DE at the 6205-2RS, FE at the 6203-2RS, BA a witness); ``--bearing`` is refused (each sensor
      has its own bearing), ``--rpm`` applies to all;
    * a build's recording (``signal`` a recording id, or ``where`` terms that leave the signals of
      one recording): all its signals, each at the bearing its sensor location names;
    * anything else, or an explicit channel: the one recording :func:`load_one` reads, as a machine
      of one sensor at its bearing.

    Raises
    ------
    FrbdError, UnknownNameError
        As :func:`load_one`.
    """
    from frbd_data.recordings.machine import load_cwru_machine, machine_of

    auto = str(channel).strip().lower() == "auto"
    ds = dataset.strip().lower()
    file = Path(file)
    built_opts = signal is not None or bool(where) or root is not None
    if auto and (ds == BUILT or (ds == "auto" and (is_built(file) or (built_opts and not file.is_file())))):
        m = _built_machine(file, bearing, speed_rpm, fs_hz, signal, where, root)
        if m is not None:
            return m
    if auto and not built_opts and file.is_file() and ds in ("auto", "cwru") and fs_hz is None:
        from frbd_data.recordings.loaders import dataset_of

        if file.suffix.lower() == ".mat" and (ds == "cwru" or dataset_of(file) == "cwru"):
            if bearing is not None:
                raise FrbdError(
                    "--bearing does not apply to a whole CWRU machine (each sensor sits at its own "
                    "bearing); give --channel DE or FE with it"
                )
            return load_cwru_machine(file, speed_rpm=speed_rpm)
    return machine_of(
        load_one(file, dataset, channel, bearing, speed_rpm, fs_hz, signal=signal, where=where, root=root)
    )


def _built_machine(file: Path, bearing, speed_rpm, fs_hz, signal, where, root):
    """The machine of a build's recording, or None when the selection is one signal."""
    from frbd_data.recordings.built import open_built
    from frbd_data.recordings.machine import machines_of_built

    if fs_hz is not None:
        raise FrbdError("--fs does not apply to a bearing-datasets build: each signal carries its rate")
    built = open_built(file, root=root, where=list(where or ()))
    meta = built.metadata
    if signal is not None and str(signal).strip() in set(meta["signal_id"].astype(str)):
        return None
    if signal is not None:
        rows = meta[meta["recording_id"].astype(str) == str(signal).strip()]
        if rows.empty:
            built.find_signal(signal, None)  # raises: unknown name, with close matches
    else:
        rows = meta
    rids = sorted(set(rows["recording_id"].astype(str)))
    if len(rids) != 1 or len(rows) == 1:
        if len(rids) > 1:
            shown = ", ".join(rids[:4]) + (", ..." if len(rids) > 4 else "")
            raise FrbdError(
                f"the selection holds {len(rids)} recordings of {built.name} ({shown}): name one with "
                "--signal RECORDING_ID or narrow the where terms"
            )
        return None
    if bearing is not None or speed_rpm is not None:
        raise FrbdError(
            "--bearing and --rpm apply to one signal: give its signal id with --signal, or --channel"
        )
    one = open_built(file, root=root, where=[*list(where or ()), f"recording_id={rids[0]}"])
    for item in machines_of_built(one.iter_recordings()):
        if not getattr(item, "ok", True):
            raise FrbdError(f"signal {item.signal_id}: {item.error}")
        return item
    raise FrbdError(f"recording {rids[0]!r} of {built.name} has no signal to diagnose")


def _load_built(file: Path, channel, bearing, speed_rpm, fs_hz, signal, where, root):
    from frbd_data.bearings import load_bearing
    from frbd_data.recordings.built import SignalError, open_built

    if fs_hz is not None:
        raise FrbdError("--fs does not apply to a bearing-datasets build: each signal carries its rate")
    built = open_built(file, root=root, where=list(where or ()))
    sid = built.find_signal(signal, channel)
    try:
        return built.recording(
            sid,
            speed_rpm=speed_rpm,
            bearing=None if bearing is None else load_bearing(bearing),
        )
    except SignalError as exc:
        hints = [o for k, o in _SIGNAL_HINTS.items() if k in exc.reason]
        raise FrbdError(f"{exc}{f' (give {hints[0]})' if hints else ''}") from None


# what a user can give when a build's signal lacks it
_SIGNAL_HINTS = {
    "speed_rpm": "--rpm RPM",
    "speed_profile": "--rpm RPM, if one speed fits",
    "fault orders": "--bearing NAME_OR_YAML",
    **{k: "--bearing NAME_OR_YAML" for k in ("bpfo", "bpfi", "bsf", "ftf")},
}
