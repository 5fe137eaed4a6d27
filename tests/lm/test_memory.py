"""keep_freed_memory: large blocks are reused from the heap instead of being mapped (and faulted) anew."""

from __future__ import annotations

import subprocess
import sys

import pytest

_PROBE = """
import resource, sys
if sys.argv[1] == "on":
    from robosr.lm.memory import keep_freed_memory
    assert keep_freed_memory()
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
b = bytearray(64 << 20); del b  # the first block maps its pages either way
t0 = faults()
for _ in range(10):
    b = bytearray(64 << 20)  # zero-filled: every page is touched
    del b
print(faults() - t0)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc mallopt")
def test_freed_blocks_are_reused_without_page_faults() -> None:
    def run(mode: str) -> int:
        out = subprocess.run([sys.executable, "-c", _PROBE, mode], capture_output=True, text=True, check=True)
        return int(out.stdout.strip())

    pages = 10 * (64 << 20) // 4096
    assert run("off") > pages // 2  # glibc unmaps each block: ten blocks' worth of fresh pages
    assert run("on") < pages // 20  # the heap keeps the block: (almost) no new pages
