"""Imported by the sweep's fork server (:func:`frbd_data.datasets.sweep._mp_context`) before it
forks the workers, so that each worker starts with numba's typing and target contexts built:
numba builds them (importing some forty of its modules) at a process's first kernel call, cached
or not, which cost each sweep worker about half a second. A trivial function compiled here, not
cached, does it once for all the workers of a run."""

from __future__ import annotations

from numba import njit


@njit(cache=False)
def _plus_one(x: int) -> int:
    return x + 1


_plus_one(1)
