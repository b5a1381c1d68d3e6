"""Give a finished sim run's memory back when its world closes: collect its cycles, trim the C heap.

A process that ran 30 sim picks in a row grew about 3 MB a run in resident memory
(``frida-bt bench soak --runs 30 --backend sim``: 430 -> 517 MB), while after a ``gc.collect()``
its Python heap stayed flat (38.1 MB from run to run, tracemalloc).  Two things kept it:

* a run's tree and backends are reference cycles (py_trees parents and children, behaviours and
  their backends), and they hold the large arrays of clouds, meshes and plans; with tens of
  thousands of long-lived objects in the process, the collector's oldest generation runs rarely,
  so runs of garbage piled up between its passes;
* glibc keeps freed pages in its arenas (the compute worker's thread has its own): with
  ``malloc_trim(0)`` the same process went from 425 to 309 MB after one run.

So closing a world collects the garbage of the runs before it and returns the free pages;
without glibc (macOS, musl) ``malloc_trim`` is absent and only the collection is done.
"""

from __future__ import annotations

import ctypes
import functools
import gc
from collections.abc import Callable


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    try:
        libc = ctypes.CDLL(None)  # the C library this process already has loaded
    except OSError:
        return None
    return getattr(libc, "malloc_trim", None)


def trim() -> bool:
    """Collect cyclic garbage, then return free heap pages to the OS; True when the C library did so."""
    gc.collect()
    malloc_trim = _malloc_trim()
    return bool(malloc_trim(0)) if malloc_trim is not None else False


@functools.cache
def freeze_long_lived() -> int:
    """Once per process: collect, then move every object there is into the collector's permanent generation.

    What a sim bundle's imports leave (pinocchio, coal, OMPL, open3d and their bindings) is
    about 80,000 tracked objects that live as long as the process, and a pass of the oldest
    generation walks them all: 50-80 ms on an idle 2-core machine, 150 ms in the compute
    worker on a busy one, holding the GIL, hence stopping a host's tick for as long
    (``frida-bt bench embed``: a 157 ms first tick, 150 ms of it a generation-2 collection).
    Frozen, they are skipped.  A bundle itself adds few (79,378 tracked objects after one was
    built and closed, 121 more while a second is open), so the one bundle frozen with them
    (its Python objects stay when its world closes) is a bounded cost, not a leak per run.
    Returns how many objects were frozen.
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
