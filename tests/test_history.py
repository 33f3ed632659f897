"""racer.training.history: History, history.csv read and written, moving averages, figures."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from racer.errors import RacerError
from racer.training.history import History, HistoryWriter, moving_average, plot_history

EA = ("index", "max", "mean", "alive", "wall_s", "car_steps", "track_seed")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FILES = settings(
    max_examples=50,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


def ea_row(i: int) -> dict[str, int | float]:
    return {
        "index": i,
        "max": 3 * i,
        "mean": i / 3,
        "alive": 40 - i,
        "wall_s": 0.1 + i,
        "car_steps": 48000,
        "track_seed": 1000 + i,
    }


def ea_history(n: int) -> History:
    history = History(EA)
    for i in range(n):
        history.append(ea_row(i))
    return history


def learning_curve(n: int, columns: tuple[str, ...] = EA) -> History:
    """A noisy rising curve, like a real run's."""
    rng = np.random.default_rng(0)
    history = History(columns)
    for i in range(n):
        base = 40 * (1 - math.exp(-i / 50))
        row = {
            "index": i,
            "max": int(base + 8 + rng.integers(0, 10)),
            "mean": base / 2 + float(rng.normal()),
            "alive": 3,
            "wall_s": 9.5,
            "car_steps": 48000,
            "track_seed": i,
        }
        history.append({c: row[c] for c in columns})
    return history


def write_text(path: Path, text: str) -> Path:
    path.write_bytes(text.encode())
    return path


def leftovers(directory: Path, keep: set[str]) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name not in keep)


# ----------------------------------------------------------------- moving_average


def test_moving_average_window_3_by_hand():
    got = moving_average([4, 8, 0, 2, 6], window=3)
    np.testing.assert_allclose(got, [4, 6, 4, 10 / 3, 8 / 3])


def test_moving_average_window_10_by_hand_first_points_average_what_exists():
    got = moving_average(np.arange(12.0), window=10)
    want = [0, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5.5, 6.5]
    np.testing.assert_allclose(got, want)
    assert got.dtype == np.float64 and len(got) == 12


def test_moving_average_default_window_is_10_and_short_input_keeps_its_length():
    np.testing.assert_allclose(moving_average([2, 4, 6]), [2, 3, 4])
    np.testing.assert_array_equal(moving_average([5.0, 1.0], window=1), [5.0, 1.0])
    assert moving_average([]).shape == (0,)


def test_moving_average_rejects_bad_window_and_shape():
    with pytest.raises(ValueError, match="window"):
        moving_average([1, 2], window=0)
    with pytest.raises(ValueError, match="1-D"):
        moving_average(np.ones((2, 2)))


@settings(max_examples=300, deadline=None, database=None)
@given(
    st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=60),
    st.integers(min_value=1, max_value=15),
)
def test_moving_average_stays_within_the_data_and_keeps_the_length(values, window):
    got = moving_average(values, window)
    assert len(got) == len(values)
    assert np.all(np.isfinite(got))
    if values:
        assert np.all(got >= min(values)) and np.all(got <= max(values))


# ----------------------------------------------------------------- History


def test_history_columns_must_start_with_index_max_mean():
    with pytest.raises(ValueError, match="index,max,mean"):
        History(("index", "mean", "max"))
    with pytest.raises(ValueError, match="distinct"):
        History(("index", "max", "mean", "wall_s", "wall_s"))
    assert History(["index", "max", "mean"]).columns == ("index", "max", "mean")


def test_history_append_names_the_missing_and_the_extra_key():
    history = History(("index", "max", "mean", "wall_s"))
    with pytest.raises(ValueError, match="wall_s"):
        history.append({"index": 0, "max": 1, "mean": 0.5})
    with pytest.raises(ValueError, match="alive"):
        history.append({"index": 0, "max": 1, "mean": 0.5, "wall_s": 1.0, "alive": 3})
    assert len(history) == 0 and history.last is None


def test_history_column_last_and_truncate():
    history = ea_history(5)
    column = history.column("max")
    assert column.dtype == np.float64
    np.testing.assert_array_equal(column, [0, 3, 6, 9, 12])
    assert history.last == ea_row(4)
    history.truncate(2)
    assert len(history) == 2 and history.rows == [ea_row(0), ea_row(1)]
    history.truncate(10)
    assert len(history) == 2
    with pytest.raises(KeyError, match="transitions"):
        history.column("transitions")


def test_history_rows_are_a_copy_and_numpy_numbers_become_plain():
    history = History(("index", "max", "mean"))
    history.append({"index": np.int64(0), "max": np.int32(4), "mean": np.float32(0.5)})
    history.rows[0]["max"] = 99
    row = history.last
    assert row == {"index": 0, "max": 4, "mean": 0.5}
    assert type(row["index"]) is int and type(row["mean"]) is float


# ----------------------------------------------------------------- history.csv


def test_written_rows_read_back_equal_with_ints_as_ints(tmp_path):
    path = tmp_path / "history.csv"
    rows = [ea_row(i) for i in range(4)] + [dict(ea_row(4), mean=0.1 + 0.2, wall_s=1e-300)]
    with HistoryWriter(path, EA) as writer:
        for row in rows:
            writer.write(row)
    history = History.read_csv(path)
    assert history.columns == EA
    assert history.rows == rows
    assert all(type(r["index"]) is int and type(r["track_seed"]) is int for r in history.rows)
    assert type(history.rows[0]["mean"]) is float  # 0.0 was written as a float
    assert history.rows[4]["mean"] == 0.1 + 0.2  # repr() round-trips exactly
    assert path.read_text().splitlines()[0] == ",".join(EA)


def test_each_row_is_on_disk_right_after_write(tmp_path):
    path = tmp_path / "history.csv"
    writer = HistoryWriter(path, EA)
    assert path.read_text() == ",".join(EA) + "\n"
    for i in range(3):
        writer.write(ea_row(i))
        assert History.read_csv(path).rows == [ea_row(j) for j in range(i + 1)]
    writer.close()


def test_writer_rejects_a_row_with_wrong_keys(tmp_path):
    with HistoryWriter(tmp_path / "history.csv", EA) as writer:
        with pytest.raises(ValueError, match="track_seed"):
            writer.write({k: v for k, v in ea_row(0).items() if k != "track_seed"})
    assert len(History.read_csv(tmp_path / "history.csv")) == 0


def test_partial_last_line_of_a_killed_run_is_ignored(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\n0,1,0.5\n1,2,1.")
    assert History.read_csv(path).rows == [{"index": 0, "max": 1, "mean": 0.5}]


def test_a_complete_last_line_is_kept_and_a_header_alone_is_empty(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\r\n0,1,0.5\r\n")
    assert History.read_csv(path).rows == [{"index": 0, "max": 1, "mean": 0.5}]
    path = write_text(tmp_path / "header.csv", "index,max,mean,wall_s\n")
    assert len(History.read_csv(path)) == 0


def test_malformed_middle_line_names_the_file_and_the_line(tmp_path):
    text = "index,max,mean,wall_s\n0,1,0.5,2.0\n1,2,1.0\n2,3,1.5,2.0\n"
    path = write_text(tmp_path / "history.csv", text)
    with pytest.raises(RacerError, match=r"history\.csv: line 3: expected 4 values .*got 3"):
        History.read_csv(path)


def test_a_field_that_is_not_a_number_names_the_line_and_the_column(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\n0,1,0.5\n1,two,1.0\n")
    with pytest.raises(RacerError, match=r"history\.csv: line 3: max: 'two' is not a number"):
        History.read_csv(path)


@pytest.mark.parametrize("text", ["", "max,index,mean\n0,1,2\n", "generation,best\n"])
def test_wrong_header_names_the_file_and_line_1(tmp_path, text):
    path = write_text(tmp_path / "history.csv", text)
    with pytest.raises(RacerError, match=r"history\.csv: line 1: header must start with"):
        History.read_csv(path)


def test_missing_file_names_the_file(tmp_path):
    path = tmp_path / "runs" / "x" / "history.csv"
    with pytest.raises(RacerError, match=r"runs/x/history\.csv: no such file"):
        History.read_csv(path)


def test_refuses_to_overwrite_an_existing_history_without_overwrite(tmp_path):
    path = tmp_path / "history.csv"
    with HistoryWriter(path, EA) as writer:
        writer.write(ea_row(0))
    with pytest.raises(RacerError, match=r"history\.csv: already exists.*--force"):
        HistoryWriter(path, EA)
    assert History.read_csv(path).rows == [ea_row(0)]
    with HistoryWriter(path, EA, overwrite=True) as writer:
        writer.write(ea_row(7))
    assert History.read_csv(path).rows == [ea_row(7)]


def test_append_continues_an_existing_file(tmp_path):
    path = tmp_path / "history.csv"
    with HistoryWriter(path, EA) as writer:
        writer.write(ea_row(0))
        writer.write(ea_row(1))
    with HistoryWriter(path, EA, append=True) as writer:
        writer.write(ea_row(2))
    assert History.read_csv(path).rows == [ea_row(i) for i in range(3)]
    assert path.read_text().count("index") == 1


def test_append_drops_a_partial_last_line_before_writing(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\n0,1,0.5\n1,2,")
    with HistoryWriter(path, ("index", "max", "mean"), append=True) as writer:
        writer.write({"index": 1, "max": 2, "mean": 1.25})
    assert path.read_text() == "index,max,mean\n0,1,0.5\n1,2,1.25\n"


def test_append_checks_the_header_and_needs_the_file(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\n0,1,0.5\n")
    with pytest.raises(RacerError, match=r"history\.csv: line 1: header"):
        HistoryWriter(path, EA, append=True)
    with pytest.raises(RacerError, match=r"gone\.csv: no such file"):
        HistoryWriter(tmp_path / "gone.csv", EA, append=True)


def test_rewrite_is_atomic_and_holds_the_truncated_history(tmp_path):
    path = tmp_path / "history.csv"
    with HistoryWriter(path, EA) as writer:
        for i in range(6):
            writer.write(ea_row(i))
    history = History.read_csv(path)
    history.truncate(3)
    HistoryWriter.rewrite(path, history)
    assert History.read_csv(path).rows == [ea_row(i) for i in range(3)]
    assert leftovers(tmp_path, {"history.csv"}) == []
    with HistoryWriter(path, EA, append=True) as writer:  # a resumed run goes on from there
        writer.write(ea_row(3))
    assert len(History.read_csv(path)) == 4


def test_rewrite_that_fails_leaves_the_old_file_and_no_temp_file(tmp_path):
    path = write_text(tmp_path / "history.csv", "index,max,mean\n0,1,0.5\n")
    bad = History(("index", "max", "mean"))
    bad._rows.append({"index": 0, "max": 1, "mean": object()})  # cannot be formatted as a number
    with pytest.raises(Exception):  # noqa: B017 (whatever fails, the old file must survive)
        HistoryWriter.rewrite(path, bad)
    assert path.read_text() == "index,max,mean\n0,1,0.5\n"
    assert leftovers(tmp_path, {"history.csv"}) == []


row_values = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63),
    st.floats(allow_nan=False, allow_infinity=False),
    st.none(),  # an empty cell: val_mean on a row without validation
)


@FILES
@given(st.lists(st.tuples(row_values, row_values, row_values, row_values), max_size=20))
def test_csv_round_trip_of_random_rows_is_exact(tmp_path, values):
    columns = ("index", "max", "mean", "wall_s")
    rows = [dict(zip(columns, v, strict=True)) for v in values]
    path = tmp_path / "history.csv"
    with HistoryWriter(path, columns, overwrite=True) as writer:
        for row in rows:
            writer.write(row)
    got = History.read_csv(path).rows
    assert got == rows
    assert [[type(v) for v in r.values()] for r in got] == [
        [type(v) for v in r.values()] for r in rows
    ]


# ----------------------------------------------------------------- plot_history


def read_png(path: Path) -> np.ndarray:
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    return matplotlib.image.imread(path)


@pytest.mark.parametrize("n", [1, 300])
@pytest.mark.parametrize("columns", [EA, ("index", "max", "mean")], ids=["wall_s", "no_wall_s"])
def test_plot_history_writes_a_png_and_no_temp_file(tmp_path, n, columns):
    import matplotlib.pyplot as plt

    path = tmp_path / "history.png"
    plot_history(learning_curve(n, columns), path, title="EA run", x_label="generation")
    image = read_png(path)
    height, width = image.shape[:2]
    assert 500 <= height <= 700 and 800 <= width <= 1000 and image.shape[2] in (3, 4)
    assert image[..., :3].std() > 0.05  # not a blank canvas
    assert leftovers(tmp_path, {"history.png"}) == []
    assert plt.get_fignums() == []


def test_plot_history_replaces_an_existing_png(tmp_path):
    path = write_text(tmp_path / "history.png", "old")
    plot_history(learning_curve(20), path)
    assert read_png(path).shape[:2] == (600, 900)
    assert leftovers(tmp_path, {"history.png"}) == []


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_a_history_holds_no_nan_or_infinity(tmp_path, value):
    with pytest.raises(TypeError, match="must be a number"):
        History(("index", "max", "mean")).append({"index": 0, "max": value, "mean": 1})
    path = tmp_path / "history.csv"
    path.write_text(f"index,max,mean\n0,{value},1\n")
    with pytest.raises(RacerError, match="is not a number"):
        History.read_csv(path)


def test_an_empty_cell_reads_as_none_and_its_column_as_nan(tmp_path):
    path = tmp_path / "history.csv"
    path.write_text("index,max,mean,val_mean\n0,3,1.5,\n1,4,2.0,80.5\n")
    history = History.read_csv(path)
    assert history.rows[0]["val_mean"] is None and history.rows[1]["val_mean"] == 80.5
    assert np.isnan(history.column("val_mean")[0])


def test_plot_history_counts_generations_from_1_as_the_window_does(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    drawn = []
    save = Figure.savefig

    def keep_lines(figure, *args, **kwargs):
        drawn.extend(list(line.get_xdata()) for ax in figure.axes for line in ax.lines)
        return save(figure, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep_lines)
    history = learning_curve(5)
    assert list(history.column("index")) == [0, 1, 2, 3, 4]
    plot_history(history, tmp_path / "history.png")
    full = [x for x in drawn if len(x) == 5]
    assert full and all(x == [1, 2, 3, 4, 5] for x in full)  # the HUD's "generation 1"
