"""The process's memory policy: keep freed memory for the next allocation.

A solve allocates and frees large numpy arrays all the time (the transforms of every map
build, the fields and labels of every search: megabytes each, thousands of them).  glibc's
malloc hands an allocation above its mmap threshold (128 KiB to 32 MiB, adjusted as it goes)
to the system and gives it back on free; the next one of that size is fresh memory again,
whose pages the kernel maps and zeroes as they are first written.  :func:`keep_freed_memory`
asks malloc to serve large allocations from its heap and to keep what is freed there, so the
pages are mapped once.  The plan is the same: only where memory comes from changes.  On the
project's 2-core machine, ``tamp-chairs solve domains/school.yaml`` planned in 2.10 s against
2.47 s (the means of six runs, alternating); in a 48-chair room the system time fell from
5.0-7.4 s to 2.7-4.0 s, but the user time rose by about as much in some runs (malloc now zeroes
what the kernel zeroed), so the wall time did not change measurably there.  The peak memory
stays about the same (2.13 against 2.10 GB in that room).

The command line (:func:`tamp_chairs.cli.main`) and every worker of the local experiment
executor (one trial per worker process) call it; a program that imports the library, or a
Ray worker, decides for itself.  ``TAMP_CHAIRS_MALLOC=system`` leaves malloc as it is (for
example, to measure it).  Elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import os

__all__ = ["keep_freed_memory"]

#: glibc's ``mallopt`` parameters (``malloc.h``).
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3
#: Allocations below this are served from the heap [bytes] (above it, mmap as before: an
#: array this large is rare, and its pages are better given back at once).
_MMAP_THRESHOLD = 1 << 30
#: The heap is given back to the system only when this much is free at its top [bytes]
#: (the largest value the parameter takes: in practice never).
_TRIM_THRESHOLD = (1 << 31) - 1
#: How much more the heap grows than an allocation needs [bytes] (address space, not
#: memory: pages are mapped when first written).
_TOP_PAD = 256 << 20

_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Ask glibc's malloc to keep freed memory for reuse (see the module docstring), once per
    process; returns whether the policy is in force (``False`` off glibc, or with
    ``TAMP_CHAIRS_MALLOC=system``)."""
    global _applied
    if _applied is not None:
        return _applied
    _applied = False
    if os.environ.get("TAMP_CHAIRS_MALLOC", "").strip().lower() == "system":
        return False
    if not _glibc():
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    settings = (
        (_M_MMAP_THRESHOLD, _MMAP_THRESHOLD),
        (_M_TRIM_THRESHOLD, _TRIM_THRESHOLD),
        (_M_TOP_PAD, _TOP_PAD),
    )
    _applied = all(mallopt(param, value) == 1 for param, value in settings)
    return _applied


def _glibc() -> bool:
    """Whether this process runs on glibc (``mallopt`` and its parameters are glibc's)."""
    try:
        return (os.confstr("CS_GNU_LIBC_VERSION") or "").startswith("glibc")
    except (AttributeError, ValueError, OSError):
        return False
