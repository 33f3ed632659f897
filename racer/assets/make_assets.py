"""Draw racer's own sprites with numpy and write them as PNG next to this script, where
racer loads them as package data (racer/ui/world/render.py).

Run ``python racer/assets/make_assets.py``: it writes

- ``car.png``: a 64 x 36 px top-down car facing +x on a transparent background. The body
  is white and light grey so that the game tints each car with ``sprite.color``
  (a tint multiplies: white takes the tint, dark wheels and windows stay dark);
- ``icon.png``: a 64 x 64 px window icon, a red car on a bend of road with kerbs.

Shapes are hard-edged masks evaluated on a grid ``SUPERSAMPLE`` times finer than the
picture, composited front over back in premultiplied RGBA and averaged down to the final
pixels: that is the antialiasing. Nothing here is copied from any other game's art.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib.image
import numpy as np

HERE = Path(__file__).resolve().parent
SUPERSAMPLE = 8
"""Samples per output pixel along each axis."""
CAR_SIZE = (64, 36)
"""Width (along the car, +x = forward) and height of car.png, px."""
ICON_SIZE = 64

Layer = tuple[np.ndarray, tuple[int, int, int]]
"""A boolean coverage mask on the fine grid and its RGB colour."""


# ------------------------------------------------------------------------------ shapes


def rounded_rect(u: np.ndarray, v: np.ndarray, u0: float, v0: float, u1: float, v1: float,
                 r: float) -> np.ndarray:
    """Inside the rectangle ``[u0, u1] x [v0, v1]`` with corners rounded by radius ``r``."""
    cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
    qu = np.abs(u - cu) - ((u1 - u0) / 2 - r)
    qv = np.abs(v - cv) - ((v1 - v0) / 2 - r)
    outside = np.hypot(np.maximum(qu, 0), np.maximum(qv, 0))
    inside = np.minimum(np.maximum(qu, qv), 0)
    return outside + inside <= r


def ellipse(u: np.ndarray, v: np.ndarray, cu: float, cv: float, ru: float,
            rv: float) -> np.ndarray:
    """Inside the axis-aligned ellipse centred at ``(cu, cv)`` with radii ``ru``, ``rv``."""
    return ((u - cu) / ru) ** 2 + ((v - cv) / rv) ** 2 <= 1.0


def convex_polygon(u: np.ndarray, v: np.ndarray,
                   corners: list[tuple[float, float]]) -> np.ndarray:
    """Inside the convex polygon ``corners`` (either winding)."""
    pts = np.asarray(corners, dtype=float)
    nxt = np.roll(pts, -1, axis=0)
    cross = [(b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0])
             for a, b in zip(pts, nxt, strict=True)]
    stack = np.stack(cross)
    return (stack >= 0).all(axis=0) | (stack <= 0).all(axis=0)


# ------------------------------------------------------------------------- compositing


def fine_grid(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample centres ``(u, v)`` in output-pixel units, shape ``(height*S, width*S)``;
    ``u`` grows to the right, ``v`` grows down the rows."""
    s = SUPERSAMPLE
    u = (np.arange(width * s) + 0.5) / s
    v = (np.arange(height * s) + 0.5) / s
    return np.meshgrid(u, v)


def composite(layers: list[Layer], width: int, height: int) -> np.ndarray:
    """Paint ``layers`` back to front; return the ``(height, width, 4)`` float RGBA image
    in [0, 1] (straight, not premultiplied, alpha)."""
    s = SUPERSAMPLE
    premul = np.zeros((height * s, width * s, 4))
    for mask, rgb in layers:
        colour = np.array([*rgb, 255], dtype=float) / 255.0
        premul[mask] = colour
    small = premul.reshape(height, s, width, s, 4).mean(axis=(1, 3))
    alpha = small[..., 3:]
    rgb = np.divide(small[..., :3], alpha, out=np.zeros_like(small[..., :3]), where=alpha > 0)
    return np.concatenate([np.clip(rgb, 0, 1), alpha], axis=-1)


# --------------------------------------------------------------------------------- car

BODY = (222, 222, 222)
"""Light grey body: after tinting it reads a shade darker than the stripe."""
BODY_EDGE = (96, 96, 100)
ROOF = (236, 236, 236)
STRIPE = (255, 255, 255)
GLASS = (44, 54, 70)
TYRE = (26, 26, 30)
HEADLIGHT = (255, 252, 228)
TAIL_LIGHT = (150, 40, 40)


def car_layers(u: np.ndarray, v: np.ndarray, body: tuple[int, int, int] = BODY,
               roof: tuple[int, int, int] = ROOF,
               stripe: tuple[int, int, int] = STRIPE) -> list[Layer]:
    """The car's layers, back to front, in the car's own 64 x 36 frame: ``u`` from the tail
    (0) to the nose (64), ``v`` across (0..36, the car is symmetric about v = 18)."""
    layers: list[Layer] = []
    # Wheels stick out a little beside the body.
    for u0 in (9.0, 43.0):
        for v0, v1 in ((1.0, 9.0), (27.0, 35.0)):
            layers.append((rounded_rect(u, v, u0, v0, u0 + 13.0, v1, 2.5), TYRE))
    # Body: a dark rim and a light fill, slightly narrower at the nose than at the tail.
    def hull(inset: float) -> np.ndarray:
        rear = rounded_rect(u, v, 2.0 + inset, 4.0 + inset, 40.0, 32.0 - inset, 8.0 - inset)
        front = rounded_rect(u, v, 30.0, 5.0 + inset, 62.0 - inset, 31.0 - inset, 10.0 - inset)
        return rear | front

    layers.append((hull(0.0), BODY_EDGE))
    layers.append((hull(1.4), body))
    # Cabin roof, between the rear window and the windscreen.
    layers.append((rounded_rect(u, v, 17.0, 9.0, 38.0, 27.0, 4.0), roof))
    # Twin racing stripes from nose to tail (over the roof, under the glass).
    for v0 in (13.6, 19.4):
        band = (v >= v0) & (v <= v0 + 3.0) & hull(1.4)
        layers.append((band, stripe))
    # Glass: windscreen (wider at the bonnet), rear window, side windows.
    layers.append((convex_polygon(u, v, [(36.0, 10.5), (44.5, 8.0), (44.5, 28.0),
                                         (36.0, 25.5)]), GLASS))
    layers.append((convex_polygon(u, v, [(14.0, 9.0), (19.0, 10.5), (19.0, 25.5),
                                         (14.0, 27.0)]), GLASS))
    for v0, v1 in ((8.4, 9.6), (26.4, 27.6)):
        layers.append((rounded_rect(u, v, 20.5, v0, 34.5, v1, 0.6), GLASS))
    # Lights at the corners.
    for vc in (9.5, 26.5):
        layers.append((ellipse(u, v, 60.0, vc, 1.6, 2.6), HEADLIGHT))
        layers.append((rounded_rect(u, v, 2.2, vc - 2.6, 4.2, vc + 2.6, 0.8), TAIL_LIGHT))
    return layers


def make_car() -> np.ndarray:
    """``(36, 64, 4)`` float RGBA: the car facing +x (to the right of the picture)."""
    width, height = CAR_SIZE
    u, v = fine_grid(width, height)
    return composite(car_layers(u, v), width, height)


# -------------------------------------------------------------------------------- icon

GRASS = (86, 164, 78)
GRASS_DARK = (74, 148, 68)
ASPHALT = (92, 96, 106)
EDGE = (245, 245, 245)
KERB_RED = (214, 52, 52)
KERB_WHITE = (250, 250, 250)
ICON_BODY = (225, 48, 48)
ICON_ROOF = (240, 70, 70)
ICON_STRIPE = (255, 236, 236)


def make_icon() -> np.ndarray:
    """``(64, 64, 4)`` float RGBA: a rounded square of grass, a bend of road with kerbs on
    its inside and a red car driving round it."""
    n = ICON_SIZE
    x, row = fine_grid(n, n)
    y = n - row  # y up, like the game
    layers: list[Layer] = []
    tile = rounded_rect(x, y, 0.5, 0.5, n - 0.5, n - 0.5, 11.0)
    layers.append((tile, GRASS))
    layers.append((tile & ((np.floor((x + y) / 9.0) % 2) == 0), GRASS_DARK))
    # A quarter ring about the bottom-left corner.
    cx, cy = 2.0, 2.0
    r = np.hypot(x - cx, y - cy)
    phi = np.degrees(np.arctan2(y - cy, x - cx))
    r_in, r_out = 24.0, 54.0
    layers.append((tile & (r >= r_in - 4.0) & (r <= r_in) & (np.floor(phi / 9.0) % 2 == 0),
                   KERB_RED))
    layers.append((tile & (r >= r_in - 4.0) & (r <= r_in) & (np.floor(phi / 9.0) % 2 == 1),
                   KERB_WHITE))
    layers.append((tile & (r >= r_in) & (r <= r_out), ASPHALT))
    layers.append((tile & (r >= r_in) & (r <= r_in + 1.6), EDGE))
    layers.append((tile & (r >= r_out - 1.6) & (r <= r_out), EDGE))
    layers.append((tile & (np.abs(r - (r_in + r_out) / 2) <= 0.6) & (np.floor(phi / 7.0) % 2 == 0),
                   (200, 200, 200)))
    # The car on the ring at 45 degrees, heading counter-clockwise (tangent direction).
    scale = 0.56
    rc = (r_in + r_out) / 2
    a = np.radians(40.0)
    px, py = cx + rc * np.cos(a), cy + rc * np.sin(a)
    heading = a + np.pi / 2
    dx, dy = x - px, y - py
    fwd = (dx * np.cos(heading) + dy * np.sin(heading)) / scale
    left = (-dx * np.sin(heading) + dy * np.cos(heading)) / scale
    u = fwd + CAR_SIZE[0] / 2
    v = CAR_SIZE[1] / 2 - left
    shadow = rounded_rect(u - 1.5, v - 2.5, 2.0, 3.0, 62.0, 33.0, 9.0)
    layers.append((tile & shadow, (60, 64, 72)))
    for mask, rgb in car_layers(u, v, ICON_BODY, ICON_ROOF, ICON_STRIPE):
        layers.append((tile & mask, rgb))
    return composite(layers, n, n)


def save_png(path: Path, rgba: np.ndarray) -> None:
    """Write float RGBA ``rgba`` (rows top to bottom) as an 8-bit PNG."""
    matplotlib.image.imsave(path, np.round(rgba * 255).astype(np.uint8))


def main(out: Path = HERE, makers: dict[str, Callable[[], np.ndarray]] | None = None) -> None:
    """Write every sprite into ``out``."""
    makers = makers or {"car.png": make_car, "icon.png": make_icon}
    for name, make in makers.items():
        save_png(out / name, make())
        print(f"wrote {out / name}")


if __name__ == "__main__":
    main()
