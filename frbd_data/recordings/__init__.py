"""Vibration recordings: the :class:`Recording` type and the loaders of real datasets.

* :mod:`~frbd_data.recordings.recording`: :class:`Recording` (a signal with its rate, speed,
  bearing, unit and label), :class:`Windows` and :func:`segment`;
* :mod:`~frbd_data.recordings.loaders`: CWRU and MFPT .mat files, generic CSV/NPY/WAV/Parquet
  signals, and :func:`load_recording` that picks the loader;
* :mod:`~frbd_data.recordings.machine`: :class:`Machine`, every sensor of one acquisition and the
  bearing each sits at (CWRU files, a build's recordings, one recording);
* :mod:`~frbd_data.recordings.built`: datasets built by bearing-datasets (and ``frbd sweep``
  folders), opened by name or folder, signals selected with where terms and read one at a time,
  each labelled for the bearing its sensor measures (:func:`open_built`).

Depends only on :mod:`frbd_data.bearings` and :mod:`frbd_data.errors` (and the bearing-datasets package).
"""

from frbd_data._lazy import lazy_exports

_EXPORTS = {
    **{name: ".recording" for name in ("Recording", "Windows", "segment", "to_si")},
    **{
        name: ".loaders"
        for name in (
            "LoadFailure",
            "RecordingFailedError",
            "cwru_table",
            "dataset_of",
            "load_cwru",
            "load_cwru_dir",
            "load_generic",
            "load_mfpt",
            "load_mfpt_dir",
            "load_recording",
        )
    },
    **{
        name: ".machine"
        for name in ("Machine", "load_cwru_machine", "load_cwru_machines", "machine_of", "machines_of_built")
    },
    **{
        name: ".built"
        for name in (
            "BuiltDataset",
            "BuiltSignal",
            "SCORING_GROUPS",
            "SignalError",
            "open_built",
            "parse_where",
        )
    },
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
