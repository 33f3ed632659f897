"""The picker: the first screen of `racer`, a card for each brain of the registry
(agents/registry.py). Up/Down and Enter, a number key, or a click pick one."""

from __future__ import annotations

import pyglet
from pyglet import shapes

BACKGROUND = (34, 92, 52)
CARD, CARD_SELECTED = (24, 28, 32, 220), (55, 110, 200, 240)
TITLE, TEXT, HINT = (255, 255, 255, 255), (235, 238, 240, 255), (190, 200, 205, 255)
CARD_H, GAP = 64, 14


class Menu:
    """Cards, one a brain: (title, description) pairs, in the registry's order."""

    def __init__(self, entries: list[tuple[str, str]]) -> None:
        self.entries = entries
        self.selected = 0
        self.message = ""
        self.batch = pyglet.graphics.Batch()
        ground, back, front = (pyglet.graphics.Group(i) for i in range(3))
        self.background = shapes.Rectangle(0, 0, 10, 10, color=BACKGROUND, batch=self.batch,
                                           group=ground)
        self.title = pyglet.text.Label("racer", font_size=40, weight="bold", anchor_x="center",
                                       color=TITLE, batch=self.batch, group=front)
        self.subtitle = pyglet.text.Label(
            "cars learn to race on random tracks  -  pick who drives", font_size=13,
            anchor_x="center", color=HINT, batch=self.batch, group=front)
        self.cards = [shapes.Rectangle(0, 0, 10, CARD_H, color=CARD, batch=self.batch,
                                       group=back) for _ in entries]
        self.names = [pyglet.text.Label(f"{i + 1}   {title}", font_size=16, weight="bold",
                                        color=TEXT, batch=self.batch, group=front)
                      for i, (title, _) in enumerate(entries)]
        self.notes = [pyglet.text.Label(text, font_size=11, color=HINT, batch=self.batch,
                                        group=front) for _, text in entries]
        self.footer = pyglet.text.Label("Up/Down + Enter, a number or a click.  F1: keys.  "
                                        "Esc: quit", font_size=11, anchor_x="center",
                                        color=HINT, batch=self.batch, group=front)
        self.note = pyglet.text.Label("", font_size=12, anchor_x="center",
                                      color=(255, 220, 120, 255), batch=self.batch,
                                      group=front)

    def layout(self, width: int, height: int) -> None:
        self.background.width, self.background.height = width, height
        card_w = min(560, width - 40)
        x = (width - card_w) / 2
        top = height / 2 + len(self.cards) * (CARD_H + GAP) / 2
        self.title.x, self.title.y = width // 2, int(top + 80)
        self.subtitle.x, self.subtitle.y = width // 2, int(top + 40)
        for i, (card, name, note) in enumerate(zip(self.cards, self.names, self.notes,
                                                   strict=True)):
            card.x, card.y, card.width = x, top - (i + 1) * (CARD_H + GAP), card_w
            card.color = CARD_SELECTED if i == self.selected else CARD
            name.x, name.y = int(x + 18), int(card.y + 36)
            note.x, note.y = int(x + 46), int(card.y + 13)
        self.footer.x, self.footer.y = width // 2, int(top - len(self.cards) * (CARD_H + GAP)
                                                       - 30)
        self.note.text = self.message
        self.note.x, self.note.y = width // 2, int(self.footer.y - 30)

    def move(self, step: int) -> None:
        self.selected = (self.selected + step) % len(self.entries)

    def hit(self, x: float, y: float) -> int | None:
        """The card under window point (x, y), if any."""
        for i, card in enumerate(self.cards):
            if card.x <= x <= card.x + card.width and card.y <= y <= card.y + CARD_H:
                return i
        return None

    def draw(self, width: int, height: int) -> None:
        self.layout(width, height)
        self.batch.draw()
