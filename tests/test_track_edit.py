"""The track editor's model (racer/track/edit.py): a loop laid cell by cell on the 5 x 3
grid becomes a Track built by the generator's own build_track, with a verdict that says
in one line why a draft cannot be raced yet."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from racer.errors import TrackError
from racer.track import TILE, Track, all_loops, generate_track
from racer.track.edit import TrackDraft, cells_around_the_border, port_position
from racer.track.generate import MIN_LOOP_CELLS, build_track

SEEDS = st.integers(min_value=0, max_value=2**31 - 1)
GRID = [(c, r) for c in range(5) for r in range(3)]
EIGHT = [(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (2, 1), (1, 1), (0, 1)]
"""A closed loop of 8 cells: two fewer than the generator's smallest."""


def border() -> TrackDraft:
    draft = TrackDraft()
    for cell in cells_around_the_border():
        assert draft.add(cell)
    return draft


def assert_same(a: Track, b: Track) -> None:
    for attr in ("left", "right", "gates", "checkpoints", "walls", "centerline"):
        assert getattr(a, attr).tobytes() == getattr(b, attr).tobytes(), attr
    assert (a.spawn, a.seed, a.name, a.cells, a.lap_length, a.bounds) == (
        b.spawn, b.seed, b.name, b.cells, b.lap_length, b.bounds)


def passes_through(track: Track, point) -> bool:
    return float(np.hypot(*(track.centerline - point).T).min()) < 1e-6


# ----------------------------------------------------------------- laying loops


def test_the_12_cell_ring_round_the_border_races_and_its_file_round_trips(tmp_path):
    draft = border()
    assert len(draft.cells) == 12 and draft.closed and draft.verdict() == ""
    track = draft.track()
    track.validate()
    assert track.cells == tuple(cells_around_the_border()) and track.name == "edited"
    assert 40 <= len(track.checkpoints) <= 50
    track.save(tmp_path / "ring.json")
    loaded = Track.load(tmp_path / "ring.json")
    assert_same(loaded, track)
    assert_same(TrackDraft.from_track(loaded).track(), track)  # it opens in the editor again


def test_every_loop_of_the_generator_laid_by_hand_races():
    for loop in all_loops():
        draft = TrackDraft()
        for cell in loop:
            draft.add(cell)
        assert draft.verdict() == "", (loop, draft.verdict())


def test_an_open_chain_is_not_a_closed_loop():
    draft = TrackDraft()
    assert draft.verdict().startswith("not a closed loop: no cells")
    for cell in [(0, 0), (1, 0), (2, 0), (2, 1)]:
        draft.add(cell)
    assert draft.verdict() == ("not a closed loop: the chain of 4 cells ends at cell 4, not "
                               "next to its start, cell 1")
    assert draft.track() is None and not draft.closed


def test_a_click_on_a_cell_that_does_not_touch_the_chain_says_so():
    draft = TrackDraft()
    draft.add((0, 0))
    draft.add((1, 0))
    assert draft.add((3, 2))  # laid, but the verdict says where the chain breaks
    assert draft.verdict() == "not a closed loop: cells 2 and 3 are not grid neighbours"
    assert sorted(draft.ports) == [0]  # no crossing between the two


def test_a_loop_of_fewer_than_10_cells_is_too_short():
    for cells in (EIGHT, [(0, 0), (1, 0), (1, 1), (0, 1)]):
        draft = TrackDraft(cells)
        assert draft.closed and draft.track() is None
        assert draft.verdict() == (f"too short: a loop passes through at least "
                                   f"{MIN_LOOP_CELLS} cells, as the generator's do; this one "
                                   f"has {len(cells)}")


def test_a_cell_is_laid_once_and_only_on_the_grid():
    draft = border()
    assert not draft.add((0, 0)) and len(draft.cells) == 12
    with pytest.raises(ValueError, match="off the 5 x 3 grid"):
        draft.toggle((5, 0))
    with pytest.raises(ValueError, match="laid twice"):
        TrackDraft([(0, 0), (0, 0)])


def test_a_cell_taken_out_leaves_a_gap_that_the_next_click_beside_it_fills():
    draft = border()
    draft.toggle((2, 0))  # out of the middle of the bottom row
    assert draft.verdict() == "not a closed loop: cells 2 and 3 are not grid neighbours"
    draft.add((1, 1))  # touches (1, 0), before the gap: goes into it
    draft.add((2, 1))
    draft.add((3, 1))
    assert draft.cells[:6] == [(0, 0), (1, 0), (1, 1), (2, 1), (3, 1), (3, 0)]
    assert draft.verdict() == "" and len(draft.cells) == 14


# ------------------------------------------------------------------ undo, ports


def test_undo_takes_back_each_change_in_turn():
    draft = border()
    states = [draft.state()]
    draft.set_port(0, 2)
    states.append(draft.state())
    draft.toggle((4, 1))
    states.append(draft.state())
    draft.clear()
    assert draft.cells == [] and draft.verdict().startswith("not a closed loop")
    for state in reversed(states):
        assert draft.undo() and draft.state() == state
    while draft.undo():
        pass
    assert draft.cells == [] and not draft.undo()


def test_set_port_moves_the_road_through_the_new_port():
    draft = border()
    before = draft.track()
    a, b = draft.cells[3], draft.cells[4]  # (3, 0) -> (4, 0)
    assert passes_through(before, port_position(a, b, 1))
    draft.set_port(3, 0)
    after = draft.track()
    assert draft.ports[3] == 0 and draft.verdict() == ""
    assert passes_through(after, port_position(a, b, 0))
    assert not passes_through(after, port_position(a, b, 1))
    assert after.lap_length != before.lap_length
    assert passes_through(after, port_position(draft.cells[5], draft.cells[6], 1))  # the rest stays
    with pytest.raises(ValueError):
        draft.set_port(3, 3)
    with pytest.raises(ValueError):
        draft.set_port(12, 0)


def test_a_port_stays_with_its_edge_when_its_cells_are_laid_again():
    draft = border()
    draft.set_port(11, 2)  # the closing crossing, (0, 1) -> (0, 0)
    draft.toggle((0, 1))
    assert 11 not in draft.ports
    draft.add((0, 1))
    assert draft.ports[11] == 2


def test_port_slots_lie_at_a_sixth_a_half_and_five_sixths_of_the_edge():
    assert port_position((0, 0), (1, 0), 0) == (TILE, TILE / 6)
    assert port_position((1, 0), (0, 0), 2) == (TILE, 5 * TILE / 6)  # the same edge
    assert port_position((2, 1), (2, 2), 1) == (2.5 * TILE, 2 * TILE)


# --------------------------------------------------------------- generated tracks


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 7, 42, 1234])
def test_a_generated_track_opens_with_its_seed_s_loop_and_ports_and_rebuilds_the_same(seed):
    track = generate_track(seed)
    draft = TrackDraft.from_track(track)
    assert draft.cells == list(track.cells) and draft.closed
    rebuilt = draft.track()
    assert np.array_equal(rebuilt.gates, track.gates)
    assert_same(rebuilt, track)


@settings(max_examples=150, deadline=None, database=None)
@given(SEEDS)
def test_build_track_of_a_generated_track_s_own_cells_and_ports_equals_it(seed):
    track = generate_track(seed)
    ports = TrackDraft.from_track(track).ports
    assert_same(build_track(track.cells, ports, name=track.name, seed=track.seed), track)
    assert_same(build_track(track.cells, [ports[j] for j in range(len(ports))],
                            name=track.name, seed=track.seed), track)


def test_an_edited_generated_track_keeps_its_name_but_not_its_seed():
    draft = TrackDraft.from_track(generate_track(3))
    draft.set_port(0, (draft.ports[0] + 1) % 3)
    track = draft.track()
    assert track.seed is None and track.name == "seed-3, edited"
    draft.undo()
    assert draft.track().seed == 3 and draft.track().name == "seed-3"


def test_a_track_without_tiles_cannot_be_opened():
    track = generate_track(0)
    plain = Track(track.left, track.right, track.gates, name="gates.csv")
    with pytest.raises(TrackError, match="gates.csv: not a tile track"):
        TrackDraft.from_track(plain)
    moved = Track(track.left + 50.0, track.right + 50.0, track.gates + 50.0, cells=track.cells)
    with pytest.raises(TrackError, match="at no port"):
        TrackDraft.from_track(moved)


def test_build_track_refuses_what_is_not_a_loop():
    with pytest.raises(ValueError, match="at least 4 distinct cells"):
        build_track([(0, 0), (1, 0)], [1, 1])
    with pytest.raises(ValueError, match="not neighbours"):
        build_track([(0, 0), (1, 0), (2, 1), (0, 1)], [1, 1, 1, 1])
    with pytest.raises(ValueError, match="port slots"):
        build_track(EIGHT, [1] * 7 + [3])


# ---------------------------------------------------------------------- property

EDITS = st.lists(st.one_of(
    st.tuples(st.just("toggle"), st.sampled_from(GRID)),
    st.tuples(st.just("add"), st.sampled_from(GRID)),
    st.tuples(st.just("port"), st.integers(0, 14), st.integers(0, 2)),
    st.tuples(st.just("undo")),
), max_size=40)


@settings(max_examples=150, deadline=None, database=None)
@given(EDITS)
def test_any_sequence_of_edits_never_fails_and_races_exactly_when_the_verdict_is_empty(edits):
    draft = TrackDraft()
    for edit in edits:
        if edit[0] == "toggle":
            draft.toggle(edit[1])
        elif edit[0] == "add":
            draft.add(edit[1])
        elif edit[0] == "port" and edit[1] in draft.ports:
            draft.set_port(edit[1], edit[2])
        elif edit[0] == "undo":
            draft.undo()
        verdict, track = draft.verdict(), draft.track()
        assert isinstance(verdict, str) and "\n" not in verdict
        assert (verdict == "") == (track is not None)
        assert len(set(draft.cells)) == len(draft.cells)
        if track is not None:
            track.validate()
            assert track.cells == tuple(draft.cells) and len(draft.cells) >= MIN_LOOP_CELLS
