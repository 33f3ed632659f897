"""Every key of the race page, bound to the name of the RacePage method it calls
(racer/ui/pages/race.py): the page's dispatch, the F1 help and the docs' key table are
all made from KEYMAP."""

from __future__ import annotations

from dataclasses import dataclass

from pyglet.window import key


@dataclass(frozen=True)
class Binding:
    keys: tuple[int, ...]
    name: str
    action: str
    """The name of the RacePage method the key calls."""
    help: str


KEYMAP = (
    Binding((key.F1,), "F1", "toggle_help", "show or hide this help"),
    Binding((key.D,), "D", "toggle_debug",
            "debug view: rays with their readings, walls, checkpoints, inputs, outputs"),
    Binding((key.S,), "S", "save", "save the model and config into the run directory"),
    Binding((key.H,), "H", "show_history", "reward-history plot: writes history.png, shows it"),
    Binding((key.P,), "P", "toggle_pause", "pause or resume"),
    Binding((key.R,), "R", "retry_track", "race the same track again (the round starts over)"),
    Binding((key.T,), "T", "new_track", "a new random track (the round starts over)"),
    Binding((key.G,), "G", "type_seed", "type a track seed, then Enter (Esc cancels)"),
    Binding((key.V,), "V", "toggle_network",
            "the selected car's network, live: inputs, neurons, weights, outputs"),
    Binding((key.E,), "E", "edit_track", "open this track in the track editor"),
    Binding((key.M,), "M", "toggle_minimap", "minimap on or off (click it: the camera goes there)"),
    Binding((key.HOME,), "Home", "fit_whole_track", "fit the whole track on screen"),
    Binding((key.F,), "F", "toggle_fullscreen", "fullscreen on or off"),
    Binding((key.C,), "C", "toggle_free_camera", "free camera: drag the world with the mouse"),
    Binding((key.LEFT,), "Left", "previous_car", "select the previous car"),
    Binding((key.RIGHT,), "Right", "next_car", "select the next car"),
    Binding((key.UP,), "Up", "follow_the_leader", "follow the leader"),
    Binding((key.PLUS, key.EQUAL, key.NUM_ADD), "+", "zoom_in", "zoom in (or the wheel)"),
    Binding((key.MINUS, key.NUM_SUBTRACT), "-", "zoom_out", "zoom out"),
    Binding((key.BRACKETLEFT,), "[", "slower", "slower: 1/2x to 64x and max"),
    Binding((key.BRACKETRIGHT,), "]", "faster", "faster"),
    Binding((key.L,), "L", "toggle_labels", "car labels (rank numbers) on or off"),
    Binding((key.N,), "N", "toggle_training_view",
            "training view: skip drawing the track (learning runs faster)"),
    Binding((key.ESCAPE,), "Esc", "back",
            "back to the picker; a training run is kept (pick it again to resume)"),
)


def help_text() -> str:
    lines = ["Keys", ""] + [f"  {b.name:<6} {b.help}" for b in KEYMAP]
    lines += ["", "  Drive yourself: Up accelerates, Left / Right steer.", "  Mouse wheel: zoom."]
    return "\n".join(lines)


def keys_markdown() -> str:
    """The README's table of keys, made from KEYMAP."""
    rows = ["| key | what it does |", "|---|---|"]
    rows += [f"| `{b.name}` | {b.help} |" for b in KEYMAP]
    return "\n".join(rows)
