"""Keep the memory each LU factorisation frees in the process, for the next one.

MUMPS allocates its factors and workspace afresh in every numeric factorisation and frees
them at the next. glibc's malloc serves a block above its mmap threshold (which adapts up
to 32 MB) with newly mapped pages and unmaps it when it is freed, so once the factors
outgrow that threshold every Newton iteration pays the kernel for zeroing and mapping
tens of megabytes again. Measured on the 0.0125 mesh (26,640 unknowns) to D = 0.80,
serial: 70.5 s, 15.4 s of it in the kernel, against 55.0 s and 0.2 s with malloc told
to keep the memory; the default mesh's factors stay below the threshold and its run
takes the same time (benchmarks/README.md, the candidates row "LU workspace kept").

``keep_freed_memory`` tells it so, through ``mallopt``: no block from mmap
(M_MMAP_MAX = 0; should the heap not grow, glibc still falls back to mmap), and the
freed top of the heap kept instead of trimmed (M_TRIM_THRESHOLD = -1), so the next
factorisation reuses the pages the last one touched. The process's resident memory then
stays at its peak instead of falling between factorisations; the peak is the same. glibc
only (Linux); elsewhere it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

#: mallopt parameters of glibc's malloc.h
M_TRIM_THRESHOLD, M_MMAP_MAX = -1, -4
#: -1: the freed top of the heap is never given back (mallopt(3): "Setting
#: M_TRIM_THRESHOLD to -1 disables trimming completely"; a positive int would stop at 2 GiB,
#: less than a large 3D factorisation)
TRIM_THRESHOLD = -1

_done = False


def _glibc():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt  # noqa: B018 - absent outside glibc
        return libc
    except (OSError, AttributeError):
        return None


def keep_freed_memory() -> bool:
    """Have malloc keep freed memory for reuse (see module docstring); once per process.
    True if it took effect (glibc), False elsewhere."""
    global _done
    if _done:
        return True
    libc = _glibc()
    if libc is None:
        return False
    libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    ok = libc.mallopt(M_MMAP_MAX, 0) == 1
    ok = libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1 and ok
    _done = ok
    return ok
