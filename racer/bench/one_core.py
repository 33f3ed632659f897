"""Benchmarks run on one core, so figures compare across machines and runs."""

from __future__ import annotations

import os


def pin_to_one_core() -> None:
    """This process on the lowest core it may use, from now on."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
