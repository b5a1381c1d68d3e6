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
