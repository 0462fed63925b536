"""How this process's allocator keeps freed memory (:func:`retain_freed_memory`).

Never changes a number: only whether the pages of freed site arrays are reused.
"""

import ctypes
import ctypes.util
import functools
import sys

# glibc mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
#: blocks up to this size come from the heap, and freed memory up to this much stays in it
RETAIN_MMAP_BYTES = 32 << 20
RETAIN_TRIM_BYTES = 1 << 30


@functools.lru_cache(maxsize=None)
def retain_freed_memory():
    """Keep freed large blocks in this process's heap for reuse (glibc only; else a no-op).

    A solve of a batch of rows allocates its site arrays afresh (about 100 MB for 200 rows
    of n = 5000); glibc returns such blocks to the system when they are freed, so the next
    batch's arrays are new pages, zeroed by the kernel on first touch: measured 0.1-0.17 ms
    per row (a sixth of a cheap coupled solve). With blocks up to :data:`RETAIN_MMAP_BYTES`
    taken from the heap and up to :data:`RETAIN_TRIM_BYTES` of freed heap kept, the pages are
    reused. The sweep's pool workers (:func:`mdrflash.sweep.executors.watch_parent`) and the
    ``mdrflash`` command call this; a Python session may (it changes only how this
    process's allocator keeps memory, never a number). Returns whether the setting took
    effect."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, RETAIN_MMAP_BYTES)
                and mallopt(_M_TRIM_THRESHOLD, RETAIN_TRIM_BYTES))
