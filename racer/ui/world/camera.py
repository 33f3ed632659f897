"""The camera: which part of the world the window shows, and how it moves.

It follows a car smoothly (an exponential approach, so the picture never jumps), or
stays where the user drags it (free camera). ``view(width, height)`` is the matrix that
maps world px (y up) to window px, for ``window.view``. ``zoom`` is the viewer's (the
scroll wheel's); ``screen`` the window's scale (1 at 1280 x 720), so that a bigger window
shows the same stretch of track larger, not more of it smaller: ``magnification`` =
``zoom * screen`` window px per world px.
"""

from __future__ import annotations

import math

from pyglet.math import Mat4, Vec3

MIN_ZOOM, MAX_ZOOM = 0.08, 3.0


class Camera:
    def __init__(self, x: float = 0.0, y: float = 0.0, zoom: float = 0.6) -> None:
        self.x, self.y, self.zoom = x, y, zoom
        self.screen = 1.0
        """The window's scale (App.ui_scale), set by the page every frame."""
        self.focus = (0.0, 0.0)
        """Where (x, y) shows, window px from the window's centre: the middle of the room
        the panels leave (set by the race page's panels)."""
        self.free = False
        """True: the camera stays where the user dragged it; False: it follows a car."""
        self.smoothing = 6.0
        """How fast the camera closes on its target, per second (higher: snappier)."""

    @property
    def magnification(self) -> float:
        """Window px per world px: the viewer's zoom times the window's scale."""
        return self.zoom * self.screen

    def follow(self, x: float, y: float, dt: float) -> None:
        """Move towards (x, y) px, unless free."""
        if self.free:
            return
        k = 1.0 - math.exp(-self.smoothing * dt)
        self.x += (float(x) - self.x) * k
        self.y += (float(y) - self.y) * k

    def jump(self, x: float, y: float) -> None:
        self.x, self.y = float(x), float(y)

    def drag(self, dx: float, dy: float) -> None:
        """The mouse moved (dx, dy) window px with a button down: move the world with it."""
        self.free = True
        self.x -= dx / self.magnification
        self.y -= dy / self.magnification

    def zoom_by(self, factor: float) -> None:
        self.zoom = min(MAX_ZOOM, max(MIN_ZOOM, self.zoom * factor))

    def window_centre(self) -> tuple[float, float]:
        """The world point, px, at the window's centre."""
        fx, fy = self.focus
        return self.x - fx / self.magnification, self.y - fy / self.magnification

    def view(self, width: int, height: int) -> Mat4:
        x, y, zoom = float(self.x), float(self.y), float(self.magnification)  # no numpy for GL
        fx, fy = self.focus
        return (Mat4.from_translation(Vec3(width / 2 + fx, height / 2 + fy, 0))
                @ Mat4.from_scale(Vec3(zoom, zoom, 1))
                @ Mat4.from_translation(Vec3(-x, -y, 0)))
