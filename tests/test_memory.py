"""The process's memory policy (tamp_chairs.memory): freed large arrays are reused, not mapped
afresh, and the policy can be turned off."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tamp_chairs.memory import _glibc

pytestmark = pytest.mark.skipif(not _glibc(), reason="the policy is glibc's mallopt")

# Allocates, writes and frees a 64 MiB array 20 times after a first one, and prints the page
# faults of those 20 (each fresh mapping of it faults its pages in again: 16,384 of 4 KiB, or
# 32 of 2 MiB where the kernel backs it with huge pages), then whether the policy is in force.
_FAULTS = """
import resource, numpy as np
from tamp_chairs.memory import keep_freed_memory
on = keep_freed_memory()
a = np.ones(8 << 20); del a
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    a = np.ones(8 << 20); del a
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, on)
"""


def _faults(policy: str) -> tuple[int, bool]:
    env = {**os.environ, "TAMP_CHAIRS_MALLOC": policy}
    out = subprocess.run(
        [sys.executable, "-c", _FAULTS], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    return int(out[0]), out[1] == "True"


def test_a_freed_large_array_is_reused_without_mapping_its_pages_again() -> None:
    kept, on = _faults("")
    fresh, off = _faults("system")
    assert on and not off
    assert fresh >= 20 * 32  # (every allocation faulted its pages in again)
    assert kept * 10 < fresh  # (the pages were mapped once, before the loop)


# Each entry point in a fresh process: whether the policy is in force after it ran.
_ENTRY = {
    "the command line": "from tamp_chairs.cli import main\nmain(['plugins'])",
    "an experiment worker": (
        "from tamp_chairs.experiments.executors import _init_worker\n_init_worker()"
    ),
}


@pytest.mark.parametrize("entry", sorted(_ENTRY))
def test_the_command_line_and_each_experiment_worker_keep_freed_memory(entry: str) -> None:
    code = _ENTRY[entry] + "\nimport tamp_chairs.memory as m\nprint('policy', m._applied)"
    env = {k: v for k, v in os.environ.items() if k != "TAMP_CHAIRS_MALLOC"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert out.splitlines()[-1] == "policy True"
