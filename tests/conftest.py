"""Shared fixtures: hand-built geometry whose sensor readings and scores are known exactly."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import pytest

from racer.car import fast


@dataclass
class Arena:
    """The least a World needs of a track: walls (M, 2, 2), checkpoints (K, 2), spawn."""

    walls: np.ndarray
    checkpoints: np.ndarray = field(
        default_factory=lambda: np.array([[x, 0.0] for x in range(0, 6001, 200)])
    )
    spawn: tuple[float, float, float] = (0.0, 0.0, 0.0)


def corridor(half_width: float = 96.0, spawn=(0.0, 0.0, 0.0), **kwargs) -> Arena:
    """A straight road along +x, walls at y = +-half_width, from x = -2000 to 8000."""
    walls = np.array([[[-2000.0, half_width], [8000.0, half_width]],
                      [[-2000.0, -half_width], [8000.0, -half_width]]])
    return Arena(walls, spawn=spawn, **kwargs)


BACKENDS = ["numpy", "numba"] if fast.AVAILABLE else ["numpy"]


@pytest.fixture(params=BACKENDS)
def backend(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def headless_gl() -> None:
    """pyglet in headless mode (EGL), or skip where there is no headless OpenGL."""
    pyglet = pytest.importorskip("pyglet")
    if "pyglet.window" not in sys.modules and "pyglet.gl" not in sys.modules:
        pyglet.options["headless"] = True
    from racer.env import RaceEnv

    env = RaceEnv(render_mode="rgb_array")
    try:
        env.reset(seed=0)
        env.render()
    except Exception as e:  # no EGL / GL here
        pytest.skip(f"no headless OpenGL: {e}")
    finally:
        env.close()


@pytest.fixture
def no_warnings() -> Iterator[None]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.fixture(autouse=True)
def racer_home(tmp_path_factory, monkeypatch) -> None:
    """Ghosts and other per-user files go to a temporary home, never the real ~/.racer."""
    monkeypatch.setenv("RACER_HOME", str(tmp_path_factory.mktemp("racer-home")))


def hidden_window(width: int, height: int):
    """A hidden pyglet window of 8 bits a channel (headless EGL's default, RGB 565, shifts
    colours), its view the identity; or skip where there is no headless OpenGL. The test
    module sets pyglet's headless option before it imports pyglet.window."""
    import pyglet
    from pyglet.math import Mat4

    try:
        config = pyglet.gl.Config(red_size=8, green_size=8, blue_size=8, alpha_size=8)
        win = pyglet.window.Window(width, height, visible=False, config=config)
    except Exception as e:  # no EGL / GL here
        pytest.skip(f"no headless OpenGL: {e}")
    win.view = Mat4()
    return win


@pytest.fixture(scope="module")
def window(request):
    """A hidden window of the test module's size ``W`` x ``H`` (640 x 400 if it has none),
    for the widget tests; the module sets pyglet's headless option first."""
    win = hidden_window(getattr(request.module, "W", 640), getattr(request.module, "H", 400))
    yield win
    win.close()


def assert_same_tick(a, b, results) -> None:
    """Two worlds that took the same actions: the same state (1e-9 px), the same readings
    (1e-6), the same alive, scores, gains and crashes. ``results``: their StepResults."""
    for name in ("x", "y", "angle", "speed"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9)
    np.testing.assert_allclose(results[0].obs, results[1].obs, rtol=0, atol=1e-6)
    assert np.array_equal(a.alive, b.alive) and np.array_equal(a.score, b.score)
    assert np.array_equal(results[0].gained, results[1].gained)
    assert np.array_equal(results[0].crashed, results[1].crashed)
