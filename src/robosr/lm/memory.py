"""Keep freed memory inside the process while torch runs on the CPU (glibc only).

glibc hands every large block (activations, logits, KV-cache growth) back to the kernel on ``free``
and maps fresh pages for the next one, and the kernel zero-fills each of them: on a 2-core machine a
LoRA SFT step of SmolLM2-135M spent a sixth of its time in the kernel, and took 3.9 s instead of
2.75 s.  Raising the mmap and trim thresholds lets the heap reuse those blocks; the cost is that the
process keeps its peak memory until it exits, which suits training runs and model servers.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_THRESHOLD = 2_000_000_000  # bytes: every block under 2 GB comes from (and returns to) the heap


@functools.cache
def keep_freed_memory() -> bool:
    """Raise glibc's mmap/trim thresholds once per process; ``False`` where that is not possible
    (not Linux, not glibc, or glibc refused), which only costs speed."""
    if not sys.platform.startswith("linux"):
        return False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return bool(mallopt(_M_MMAP_THRESHOLD, _THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, _THRESHOLD))
