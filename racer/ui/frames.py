"""Frames for the gymnasium environment (racer/env.py): a pyglet window, hidden in
headless mode unless a human watches, that draws a World's track and car 0 with the app's
own renderer. pyglet loads only when the first renderer is made."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from racer.errors import RacerError

FRAME_SIZE = (640, 400)
"""Width and height px of a rendered frame."""


def _import_pyglet(headless: bool) -> Any:
    """pyglet with its window module. If no window was opened yet (``pyglet.window`` and
    ``pyglet.gl`` not imported), ``headless`` chooses pyglet's headless mode (EGL); a
    visible window then needs a display. Once imported, pyglet is used as it is."""
    if "pyglet.window" not in sys.modules and "pyglet.gl" not in sys.modules:
        import pyglet

        if headless:
            pyglet.options["headless"] = True
        elif not pyglet.options["headless"]:
            from racer.ui.display import display_available

            if not display_available():
                raise RacerError("render_mode 'human' needs a display (DISPLAY or "
                                 "WAYLAND_DISPLAY); use render_mode 'rgb_array'")
    import pyglet
    import pyglet.window

    return pyglet


class FrameRenderer:
    """A pyglet window (hidden unless ``visible``) drawing a World's track and car, the view
    centred on car 0. ``slots``: how many worlds it draws in turn (one track view each)."""

    def __init__(self, visible: bool, slots: int = 1) -> None:
        pyglet = _import_pyglet(headless=not visible)
        from racer.ui.display import gl_config
        from racer.ui.world import render
        from racer.ui.world.camera import Camera

        self._pyglet, self._render = pyglet, render
        width, height = FRAME_SIZE
        try:
            self.window = pyglet.window.Window(width, height, caption="racer", visible=visible,
                                               config=gl_config("off"))
        except pyglet.window.NoSuchDisplayException as error:  # pragma: no cover - needs X
            raise RacerError(f"cannot open a window: {error}") from None
        self.camera = Camera()
        self._tracks: list[Any] = [None] * slots
        self._track_views: list[Any] = [None] * slots
        self._cars = render.CarsView(1)
        self.user_closed = False

    def draw(self, world, slot: int = 0) -> None:
        """Draw ``world`` (its track and car 0) into the back buffer."""
        window = self.window
        window.switch_to()
        if self._tracks[slot] is not world.track:
            if self._track_views[slot] is not None:
                self._track_views[slot].delete()
            self._track_views[slot] = self._render.TrackDrawing(world.track)
            self._tracks[slot] = world.track
        self.camera.jump(world.x[0], world.y[0])
        window.view = self.camera.view(*FRAME_SIZE)
        self._cars.update(world.x[:1], world.y[:1], world.angle[:1], world.alive[:1])
        window.clear()
        self._track_views[slot].draw()
        self._cars.draw()

    def frame(self, world, slot: int = 0) -> np.ndarray:
        """``(H, W, 3)`` uint8 of ``world`` drawn, row 0 at the top."""
        self.draw(world, slot)
        buffer = self._pyglet.image.get_buffer_manager().get_color_buffer()
        data = buffer.get_image_data()
        rgba = np.frombuffer(data.get_data("RGBA", data.width * 4), dtype=np.uint8)
        return rgba.reshape(data.height, data.width, 4)[::-1, :, :3].copy()

    def show(self, world) -> None:
        """Draw ``world`` in the window and put it on screen, handling its events; once the
        user closes the window it stays closed and nothing more is drawn."""
        if self.user_closed:
            return
        self.window.dispatch_events()
        if self.window.has_exit:
            self.user_closed = True
            self.window.close()
            return
        self.draw(world)
        self.window.flip()

    def close(self) -> None:
        if not self.user_closed:
            self.window.switch_to()
            for view in self._track_views:
                if view is not None:
                    view.delete()
            self._cars.delete()
            self.window.close()
            self.user_closed = True
