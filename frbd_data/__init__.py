"""frbd_data: bearing catalogue, FRBD physics simulator, datasets and loaders of real data.

The lower layer of frbd (``classify`` builds on it; this package never imports ``classify``):

* :mod:`frbd_data.bearings`: the catalogue and kinematic fault frequencies;
* :mod:`frbd_data.physics`: the FRBD model (contact laws, defects, numba kernels, ``simulate``);
* :mod:`frbd_data.recordings`: the :class:`Recording` type and loaders of real data;
* :mod:`frbd_data.calibration`: a machine's transfer path and background, from its recordings;
* :mod:`frbd_data.datasets`: sweep configs, sweeps and Parquet datasets;
* :mod:`frbd_data.cli`: the ``frbd`` command group.

The public names below are imported lazily (PEP 562), so that ``frbd bearing info`` does not pay
for scipy.signal and numba.
"""

from __future__ import annotations

from frbd_data._lazy import lazy_exports

__version__ = "0.1.0"

_EXPORTS = {
    # catalogue and kinematics
    "Bearing": ".bearings",
    "FaultFrequencies": ".bearings",
    "KinematicBearing": ".bearings",
    "catalogue": ".bearings",
    "catalogue_names": ".bearings",
    "fault_frequencies": ".bearings",
    "load_bearing": ".bearings",
    "FrbdError": ".errors",
    "UnknownNameError": ".errors",
    # real recordings
    "Recording": ".recordings.recording",
    "Windows": ".recordings.recording",
    "segment": ".recordings.recording",
    "to_si": ".recordings.recording",
    "cwru_table": ".recordings.loaders",
    "load_cwru": ".recordings.loaders",
    "load_cwru_dir": ".recordings.loaders",
    "load_generic": ".recordings.loaders",
    "load_mfpt": ".recordings.loaders",
    "load_recording": ".recordings.loaders",
    # the FRBD simulator
    "Spall": ".physics.defects",
    "Lubricant": ".physics.simulator",
    "ModelOptions": ".physics.simulator",
    "Operating": ".physics.simulator",
    "Rig": ".physics.simulator",
    "Sensor": ".physics.simulator",
    "SimulationResult": ".physics.simulator",
    "convergence_check": ".physics.simulator",
    "simulate": ".physics.simulator",
    "simulate_stream": ".physics.simulator",
    "SimulationStream": ".physics.simulator",
    "SpeedProfile": ".physics.profiles",
    "LoadProfile": ".physics.profiles",
    # calibration to a machine
    "Calibration": ".calibration",
    "calibrate": ".calibration",
    # declarative sweeps into Parquet datasets
    "save_simulation": ".datasets.io",
    "save_stream": ".datasets.io",
    "SweepConfig": ".datasets.config",
    "SweepSpec": ".datasets.config",
    "apply_calibration": ".datasets.config",
    "load_config": ".datasets.config",
    "expand": ".datasets.sweep",
    "run_sweep": ".datasets.sweep",
    "SimDataset": ".datasets.store",
    "open_dataset": ".datasets.store",
    "verify": ".datasets.store",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
