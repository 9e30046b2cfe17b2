"""The LU's freed memory stays in the process (compaction.solver.memory).

What it guards: with glibc's default, a block above the mmap threshold (at most 32 MB) is
mapped afresh and unmapped on free, so every factorisation of a large Jacobian pays the
kernel for its pages again (70.5 s against 55.0 s on the 0.0125 mesh to D = 0.80,
benchmarks/README.md). After ``keep_freed_memory`` a large block must come from the heap
(mallinfo2's bytes in mmapped blocks do not grow) and be reused once freed (the heap does
not shrink back)."""

import ctypes

import numpy as np
import pytest

from compaction.solver import memory


class MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
                 "fordblks", "keepcost")]


def _mallinfo():
    libc = memory._glibc()
    if libc is None or not hasattr(libc, "mallinfo2"):
        pytest.skip("glibc >= 2.33 (mallinfo2) needed")
    libc.mallinfo2.restype = MallInfo2
    return libc.mallinfo2


def test_a_large_block_comes_from_the_heap_and_stays_there():
    mallinfo = _mallinfo()
    assert memory.keep_freed_memory()
    size = 64 << 20  # above glibc's largest mmap threshold (32 MB)
    before = mallinfo()
    block = np.ones(size // 8)  # touched, as a factorisation touches its workspace
    during = mallinfo()
    assert during.hblkhd - before.hblkhd < size // 2, "the block was mapped, not taken from the heap"
    assert during.uordblks - before.uordblks >= size // 2, "the heap does not hold the block"
    del block
    after = mallinfo()
    assert after.arena >= during.arena - size // 2, "the heap was trimmed: the pages went back to the kernel"
    again = np.ones(size // 8)
    assert mallinfo().arena <= after.arena + size // 8, "the freed block was not reused"
    del again
