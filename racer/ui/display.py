"""What the machine's screen offers: whether a window can open on one, and the best GL
config for racer's windows. Import pyglet.window (gl_config) only after
``pyglet.options["headless"]`` is set."""

from __future__ import annotations

import os
import sys


def display_available() -> bool:
    """Whether a window can open on a screen (X11 or Wayland) here."""
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def gl_config(multisample: bool = True):
    """8 bits a colour (headless EGL defaults to RGB 565, which shifts colours) and, where
    asked and the driver has it, 4x multisampling; else whatever it offers (None)."""
    import pyglet

    screen = pyglet.display.get_display().get_default_screen()
    for samples in ((4, 0) if multisample else (0,)):
        wanted = pyglet.gl.Config(red_size=8, green_size=8, blue_size=8, alpha_size=8,
                                  double_buffer=True, sample_buffers=int(samples > 0),
                                  samples=samples)
        try:
            return screen.get_best_config(wanted)
        except pyglet.window.NoSuchConfigException:
            continue
    return None
