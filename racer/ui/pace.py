"""How many fixed ticks a frame runs, and what the window really achieves.

Each frame adds ``dt * speed`` simulated seconds to an accumulator and runs a tick per 1/40
s in it, but never longer than a frame's time budget: at a speed the machine cannot keep,
the backlog is dropped instead of piling up, so the window keeps its frame rate and the
real time factor (simulated seconds per wall second, measured) falls below the one asked.
"max" runs as many ticks as fit in the budget. No pyglet here: the clock is injectable.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

from racer.world import TICKS_PER_SECOND

TICK = 1.0 / TICKS_PER_SECOND
SPEEDS: tuple[float | str, ...] = (0.5, 1, 2, 4, 8, 16, 32, 64, "max")
FRAME_BUDGET = 0.012
"""Seconds of a frame that ticks may take (of 1/60 s), so that drawing and input keep up."""
MAX_TICKS_PER_FRAME = 400
WINDOW_S = 1.0
"""The rates shown average over this much wall time."""


class Pacer:
    """Runs a frame's ticks and measures the real time factor and the frame rate."""

    def __init__(self, budget: float = FRAME_BUDGET,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.budget = budget
        self.clock = clock
        self.accumulator = 0.0
        self._frames: deque[tuple[float, int]] = deque()
        """(wall time of the frame's end, ticks it ran), over the last WINDOW_S."""

    def reset(self) -> None:
        self.accumulator = 0.0

    def frame(self, dt: float, speed: float | str, tick: Callable[[], None],
              paused: bool = False, most: int = MAX_TICKS_PER_FRAME) -> int:
        """One frame of ``dt`` s at ``speed``: runs ``tick`` as often as due and as the budget
        allows, at most ``most`` times; returns how many ran."""
        start = self.clock()
        ticks = 0
        if not paused:
            if speed == "max":
                self.accumulator = 0.0
                while ticks < most and self.clock() - start < self.budget:
                    tick()
                    ticks += 1
            else:
                self.accumulator = min(self.accumulator + dt * float(speed),
                                       MAX_TICKS_PER_FRAME * TICK)
                while self.accumulator >= TICK - 1e-9:  # the epsilon absorbs float sums
                    if ticks >= most:
                        self.accumulator = min(self.accumulator, TICK)  # drop the backlog
                        break
                    tick()
                    ticks += 1
                    self.accumulator -= TICK
                    if self.clock() - start >= self.budget:
                        self.accumulator = min(self.accumulator, TICK)  # drop the backlog
                        break
        self._record(ticks)
        return ticks

    def _record(self, ticks: int) -> None:
        now = self.clock()
        self._frames.append((now, ticks))
        while self._frames and now - self._frames[0][0] > WINDOW_S:
            self._frames.popleft()

    def _span(self) -> float:
        return self._frames[-1][0] - self._frames[0][0] if len(self._frames) > 1 else 0.0

    @property
    def fps(self) -> float:
        """Frames a wall second over the last second (0 until two frames were seen)."""
        span = self._span()
        return (len(self._frames) - 1) / span if span > 0 else 0.0

    @property
    def real_factor(self) -> float:
        """Simulated seconds per wall second over the last second."""
        span = self._span()
        ticks = sum(t for _, t in list(self._frames)[1:])
        return ticks * TICK / span if span > 0 else 0.0


def speed_text(speed: float | str, real_factor: float | None) -> str:
    """The HUD's speed: the one asked and, beside it, the one achieved (None: nothing
    ticks now, paused, counting down or waiting for a key, so there is none to show)."""
    asked = "max" if speed == "max" else f"{float(speed):g}x"
    return f"speed {asked}" + ("" if real_factor is None else f" (real {real_factor:.1f}x)")
