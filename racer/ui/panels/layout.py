"""Where the race page's panels go, in window px, so that none covers another at any
window size: the HUD top left, the leaderboard top right, and along the bottom the
network panel (left, under the HUD), the minimap (beside it) and the live chart (right,
under the leaderboard). A panel of the bottom row gets less height where the window is
short, and one with no room left for a readable size is left out (the minimap first:
the world shows where the cars are).

The followed car needs room too: it is shown in the roomiest part of the window that the
panels leave (:func:`free_area`), and a window where every panel would leave it less than
a square of ROOM (its rays and their readings) is laid out compact (:func:`plan_panels`;
640 x 360 with every panel on): the bottom row keeps one panel under the HUD (the network
when it is on, else the chart), the others only where the car keeps its square, and the
leaderboard shows fewer rows where the window is short (:func:`leaderboard_rows`), so that
the right of the window, under the leaderboard, is the car's.

Sizes are px at scale 1 (a 1280 x 720 window) times ``scale``; text is never set below
MIN_PT points (about 9 px), whatever the scale.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

Rect = tuple[float, float, float, float]
"""x, y (bottom-left corner), width, height, window px."""

MIN_WIDTH, MIN_HEIGHT = 640, 360
"""The smallest window (App.set_minimum_size): the HUD and the leaderboard side by side at
the smallest scale."""
MIN_SCALE = 0.7
"""The least scale of text and panels (a 640 x 360 window is drawn at this)."""
MIN_PT = 7.0
"""No text is smaller than this, points (9.3 px): the overlay's least size too."""
MARGIN = 8.0
"""Between a panel and the window's edge or another panel, px."""
MESSAGE_ROOM = 40.0
"""Height kept free at the bottom for the message line, px at scale 1."""
CHART_SIZE, CHART_MIN_HEIGHT = (320.0, 160.0), 90.0
NETWORK_SIZE, NETWORK_MIN_HEIGHT = (420.0, 300.0), 200.0
MINIMAP_SIZE, MINIMAP_MIN = (260.0, 160.0), (110.0, 70.0)
"""Each bottom panel's size and the least it is drawn at (px at scale 1)."""
ROOM = 400.0
"""The side of the square free of panels that the followed car needs, px at scale 1: its
rays reach 180 px at the default zoom (300 world px x 0.6) and their readings stand
beyond them. Where the full layout leaves less, the window is laid out compact."""
ROWS, LEAST_ROWS = 8, 3
"""The leaders the leaderboard shows (besides the selected car), and the fewest it is cut
to in a short compact window."""
ROW_HEIGHT = 1.45 * 10.0 * 96 / 72
"""A leaderboard line's height, px at scale 1 (its 10 points, 1.45 apart); the board is
its rows, a header and a footer high, and 20 px of margins."""
NOMINAL_HUD, NOMINAL_LEADERBOARD = (450.0, 215.0), (370.0, (ROWS + 2) * ROW_HEIGHT + 20)
"""The HUD's and the leaderboard's (8 rows) sizes at scale 1, as a race of EA draws them:
what :func:`plan_panels` plans with (the real ones change with what they say)."""


def readable(points: float) -> float:
    """A font size, at least MIN_PT."""
    return max(MIN_PT, points)


def intersects(a: Rect, b: Rect) -> bool:
    """Whether two rectangles share more than an edge."""
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    return ax < bx + bw and bx < ax + aw and ay < by + bh and by < ay + ah


@dataclass
class PanelLayout:
    """Each panel's rectangle, window px; None where it is not drawn."""

    hud: Rect
    leaderboard: Rect
    chart: Rect | None = None
    network: Rect | None = None
    minimap: Rect | None = None

    def rects(self) -> dict[str, Rect]:
        """The panels drawn, by name."""
        return {name: rect for name, rect in vars(self).items() if rect is not None}


def board_height(rows: int) -> float:
    """The leaderboard's height with ``rows`` rows, px at scale 1."""
    return (rows + 2) * ROW_HEIGHT + 20


def leaderboard_rows(height: float, scale: float, compact: bool) -> int:
    """How many leaders the leaderboard shows in a window ``height`` px high at ``scale``:
    ROWS, or in a compact window as many as leave the followed car ROOM * ``scale`` under
    the board (at least LEAST_ROWS)."""
    if not compact:
        return ROWS
    room = height - 2 * MARGIN - (ROOM + board_height(0)) * scale
    return max(LEAST_ROWS, min(ROWS, int(room // (ROW_HEIGHT * scale))))


@dataclass(frozen=True)
class Plan:
    """Which panels of the bottom row may show (each still only where it finds room), and
    whether the window is laid out compact (:func:`plan_panels`)."""

    network: bool = False
    minimap: bool = True
    chart: bool = True
    compact: bool = False


def plan_panels(width: float, height: float, scale: float, network: bool = False,
                minimap: bool = True) -> Plan:
    """The plan for a ``width`` x ``height`` window at ``scale`` with the network panel and
    the minimap switched on or off (V, M): every panel, where that leaves the followed car
    a free square of ROOM * ``scale``; else compact: the first panel under the HUD (the
    network when it is on, else the chart), then the chart (under the leaderboard) and the
    minimap (beside the first) each only where the car keeps its square. Decided with the
    HUD's and the leaderboard's NOMINAL sizes, from the window alone, so that panels do
    not come and go with what the HUD says."""
    hud = (NOMINAL_HUD[0] * scale, NOMINAL_HUD[1] * scale)

    def roomy(plan: Plan) -> bool:
        board = board_height(leaderboard_rows(height, scale, plan.compact))
        out = layout_panels(width, height, scale, hud, (NOMINAL_LEADERBOARD[0] * scale,
                                                        board * scale), plan)
        _, _, w, h = free_area(list(out.rects().values()), width, height)
        return min(w, h) >= ROOM * scale

    plan = Plan(network, minimap)
    if roomy(plan):
        return plan
    plan = Plan(network, minimap=False, chart=not network, compact=True)
    for extra in ["chart"] * network + ["minimap"] * minimap:
        more = replace(plan, **{extra: True})
        if roomy(more):
            plan = more
    return plan


def layout_panels(width: float, height: float, scale: float, hud: tuple[float, float],
                  leaderboard: tuple[float, float], plan: Plan = Plan()) -> PanelLayout:
    """The panels' rectangles in a ``width`` x ``height`` window at ``scale``, given the
    HUD's and the leaderboard's (width, height) as laid out and the ``plan``
    (:func:`plan_panels`)."""
    s, m = scale, MARGIN
    hud_rect = (m, height - m - hud[1], hud[0], hud[1])
    board_rect = (width - m - leaderboard[0], height - m - leaderboard[1], *leaderboard)
    out = PanelLayout(hud_rect, board_rect)
    bottom = m + MESSAGE_ROOM * s

    def room_under(x0: float, x1: float) -> float:
        """Height free from ``bottom`` up to the lowest top panel over [x0, x1]."""
        tops = [r[1] for r in (hud_rect, board_rect) if r[0] < x1 and x0 < r[0] + r[2]]
        return min(tops, default=height) - m - bottom

    left, right = m, width - m
    if plan.compact:  # the first panel under the HUD: the right, under the board, is the car's
        size, least = (NETWORK_SIZE, NETWORK_MIN_HEIGHT) if plan.network else (
            CHART_SIZE, CHART_MIN_HEIGHT)
        w = min(size[0] * s, right - left)
        h = min(size[1] * s, room_under(left, left + w))
        if h >= least * s:
            if plan.network:
                out.network = (left, bottom, w, h)
            else:
                out.chart = (left, bottom, w, h)
            left += w + m
    if plan.chart and out.chart is None:
        w = CHART_SIZE[0] * s
        h = min(CHART_SIZE[1] * s, room_under(right - w, right))
        if h >= CHART_MIN_HEIGHT * s and right - w >= left:
            out.chart = (right - w, bottom, w, h)
            right -= w + m
    if plan.network and not plan.compact:
        w = min(NETWORK_SIZE[0] * s, right - left)
        h = min(NETWORK_SIZE[1] * s, room_under(left, left + w))
        if h >= NETWORK_MIN_HEIGHT * s and w >= 0.6 * NETWORK_SIZE[0] * s:
            out.network = (left, bottom, w, h)
            left += w + m
    if plan.minimap:
        w = min(MINIMAP_SIZE[0] * s, right - left)
        h = min(MINIMAP_SIZE[1] * s, room_under(left, left + w))
        if w >= MINIMAP_MIN[0] * s and h >= MINIMAP_MIN[1] * s:
            out.minimap = (left, bottom, w, h)
    return out


def free_area(rects: list[Rect], width: float, height: float) -> Rect:
    """The roomiest rectangle of the window that no panel covers (the largest least side,
    then the largest area): where the followed car is shown, so that no panel covers its
    rays' readings or its rank."""
    xs = sorted({0.0, float(width), *(v for x, _, w, _ in rects for v in (x, x + w))})
    ys = sorted({0.0, float(height), *(v for _, y, _, h in rects for v in (y, y + h))})
    xs = [x for x in xs if 0 <= x <= width]
    ys = [y for y in ys if 0 <= y <= height]
    best, best_key = (0.0, 0.0, float(width), float(height)), (-1.0, -1.0)
    for i, x0 in enumerate(xs):
        for x1 in xs[i + 1:]:
            for j, y0 in enumerate(ys):
                for y1 in ys[j + 1:]:
                    key = (min(x1 - x0, y1 - y0), (x1 - x0) * (y1 - y0))
                    if key <= best_key:
                        continue
                    area = (x0, y0, x1 - x0, y1 - y0)
                    if not any(intersects(area, r) for r in rects):
                        best, best_key = area, key
    return best
