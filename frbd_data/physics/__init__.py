"""The FRBD bearing model: the laws, the defects, the numba kernels and the typed simulator API.

* :mod:`~frbd_data.physics.contact`: Hertz, Jones-Harris and EHL film laws in plain Python (the
  readable reference the kernels are tested against);
* :mod:`~frbd_data.physics.defects`: arc-edged spalls (:class:`Spall`) and their depth profile;
* :mod:`~frbd_data.physics._kernels`: every ``@njit(cache=True)`` function, on plain arrays;
* :mod:`~frbd_data.physics.profiles`: speed and load profiles (:class:`SpeedProfile`,
  :class:`LoadProfile`), piecewise linear in time;
* :mod:`~frbd_data.physics.simulator`: the configuration dataclasses, :func:`simulate` and
  :func:`simulate_stream` (the same signal in chunks).

Depends on :mod:`frbd_data.bearings` and :mod:`frbd_data.recordings` (a result converts to a
:class:`~frbd_data.recordings.recording.Recording`).
"""

from frbd_data._lazy import lazy_exports

_EXPORTS = {
    "Spall": ".defects",
    "SpeedProfile": ".profiles",
    "LoadProfile": ".profiles",
    **{
        name: ".simulator"
        for name in (
            "Lubricant",
            "ModelOptions",
            "Operating",
            "Rig",
            "Sensor",
            "SimulationResult",
            "SimulationStream",
            "convergence_check",
            "simulate",
            "simulate_stream",
        )
    },
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
