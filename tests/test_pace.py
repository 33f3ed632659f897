"""The frame pacer: the ticks a frame runs at each speed, its time budget, and the real
time factor and frame rate it reports (a fake clock: no waiting)."""

import pytest

from racer.ui.pace import FRAME_BUDGET, MAX_TICKS_PER_FRAME, TICK, Pacer, speed_text


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def ticker(clock: FakeClock, cost: float):
    """A tick that takes ``cost`` seconds of the fake clock."""
    count = [0]

    def tick() -> None:
        clock.now += cost
        count[0] += 1

    return tick, count


@pytest.mark.parametrize(("speed", "per_second"), [(0.5, 20), (1, 40), (4, 160), (16, 640)])
def test_a_cheap_tick_runs_exactly_the_ticks_due(speed, per_second):
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, count = ticker(clock, 1e-6)
    for _ in range(180):  # three seconds at 60 frames a second
        pacer.frame(1 / 60, speed, tick)
        clock.now += 1 / 60
    assert abs(count[0] - per_second * 3) <= 1  # 40 ticks a simulated second
    assert pacer.real_factor == pytest.approx(speed, rel=0.03)
    assert pacer.fps == pytest.approx(60, rel=0.02)


def test_a_speed_the_machine_cannot_keep_drops_the_backlog_and_says_so():
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, count = ticker(clock, 0.002)  # 2 ms a tick: 6 fit in a frame's 12 ms budget
    frame_times = []
    for _ in range(120):
        start = clock.now
        pacer.frame(1 / 60, 64, tick)
        clock.now += 0.004  # drawing
        frame_times.append(clock.now - start)
    assert max(frame_times) <= FRAME_BUDGET + 0.002 + 0.004 + 1e-9  # the frame rate holds
    assert pacer.accumulator <= TICK + 1e-9  # no backlog piles up
    # 6 ticks a frame of 16 ms: 0.15 s simulated per 0.016 s of wall time, far below 64x
    assert pacer.real_factor == pytest.approx(6 * TICK / 0.016, rel=0.05)
    assert "speed 64x (real 9.4x)" == speed_text(64, pacer.real_factor)


def test_max_fills_the_budget_and_no_more():
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, count = ticker(clock, 0.001)
    assert pacer.frame(1 / 60, "max", tick) == round(FRAME_BUDGET / 0.001)
    tick, count = ticker(clock, 0.0)  # free ticks stop at the cap
    assert pacer.frame(1 / 60, "max", tick) == MAX_TICKS_PER_FRAME


def test_paused_runs_nothing_and_keeps_counting_frames():
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, count = ticker(clock, 0.0)
    for _ in range(61):
        pacer.frame(1 / 60, 4, tick, paused=True)
        clock.now += 1 / 60
    assert count[0] == 0 and pacer.real_factor == 0.0 and pacer.fps == pytest.approx(60)


def test_the_rates_ignore_frames_older_than_a_second():
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, _ = ticker(clock, 0.0)
    for _ in range(120):
        pacer.frame(1 / 60, 8, tick)
        clock.now += 1 / 60
    for _ in range(120):  # then paused: the old ticks leave the window
        pacer.frame(1 / 60, 8, tick, paused=True)
        clock.now += 1 / 60
    assert pacer.real_factor == 0.0


def test_a_burst_of_frames_does_not_read_as_thousands_a_second():
    """A resize makes a few frames in a row at once; the rate is frames over wall time."""
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    tick, _ = ticker(clock, 0.0)
    for i in range(70):
        pacer.frame(1 / 60, 1, tick)
        clock.now += 1 / 60 if i % 10 else 0.0005
    assert 50 < pacer.fps < 75
