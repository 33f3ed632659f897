"""What the machine's screen offers: whether a window can open on one, and the best GL
config for racer's windows. Import pyglet.window (gl_config) only after
``pyglet.options["headless"]`` is set."""

from __future__ import annotations

import os
import sys

ANTIALIAS = ("auto", "on", "off")
"""racer play --antialias: multisampling where the GPU draws it (auto), always, never."""
SAMPLES = 4
"""Multisampling's samples a pixel, where it is on."""
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software rasterizer",
                      "swiftshader", "gdi generic", "software renderer")
"""Words in GL_RENDERER (lower case) that name a renderer drawing on the CPU: Mesa's
llvmpipe, softpipe and swrast, Google's SwiftShader, Windows' "GDI Generic", Apple's
"Software Renderer". There 4x multisampling costs half the frame rate (docs/window_fps.py
on Mesa's llvmpipe, 2 cores: 21 frames per CPU-second with it, 42 to 44 without; the
figures are in docs/window.md, Frame rate)."""


def display_available() -> bool:
    """Whether a window can open on a screen (X11 or Wayland) here."""
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def is_software(renderer: str | None) -> bool:
    """Whether GL_RENDERER ``renderer`` names a software rasteriser (None: not known)."""
    return renderer is not None and any(w in renderer.lower() for w in SOFTWARE_RENDERERS)


def samples_for(renderer: str | None, antialias: str = "auto") -> int:
    """Multisampling's samples a pixel for a window on ``renderer`` (GL_RENDERER, None
    where no context tells it): ``antialias`` "on" SAMPLES, "off" 0, "auto" SAMPLES
    unless the renderer is a software one (:func:`is_software`)."""
    if antialias not in ANTIALIAS:
        raise ValueError(f"antialias {antialias!r}: one of {', '.join(ANTIALIAS)}")
    if antialias == "auto":
        return 0 if is_software(renderer) else SAMPLES
    return SAMPLES if antialias == "on" else 0


def renderer() -> str | None:
    """The GL renderer pyglet's shadow window runs on (it exists before any window of
    ours opens), or None where there is no context to ask."""
    from pyglet.gl import gl_info

    return gl_info.get_renderer() if gl_info.have_context() else None


def gl_config(antialias: str = "auto"):
    """8 bits a colour (headless EGL defaults to RGB 565, which shifts colours) and
    multisampling as :func:`samples_for` chooses where the driver has it; else whatever it
    offers (None)."""
    import pyglet

    screen = pyglet.display.get_display().get_default_screen()
    wanted_samples = samples_for(renderer(), antialias)
    for samples in ((wanted_samples, 0) if wanted_samples else (0,)):
        wanted = pyglet.gl.Config(red_size=8, green_size=8, blue_size=8, alpha_size=8,
                                  double_buffer=True, sample_buffers=int(samples > 0),
                                  samples=samples)
        try:
            return screen.get_best_config(wanted)
        except pyglet.window.NoSuchConfigException:
            continue
    return None
