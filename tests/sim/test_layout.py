"""Layouts: RWARE's generator and strings, the built-in paper layouts, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_marl.sim import LayoutError, VecWarehouse, generate_layout, get_layout, parse_layout

PAPER = """\
...........
.x...x...x.
.x...x...x.
.x...x...x.
.x...x...x.
.x...x...x.
...........
...........
...........
.....g....."""

PAPER_COMPACT = """\
.......
.x.x.x.
.x.x.x.
.x.x.x.
.x.x.x.
.x.x.x.
.......
...g..."""


@pytest.mark.parametrize(
    ("name", "height", "width", "shelves"),
    [("tiny", 11, 10, 32), ("small", 20, 10, 80), ("medium", 20, 16, 144), ("large", 29, 16, 224)],
)
def test_named_rware_sizes(name: str, height: int, width: int, shelves: int) -> None:
    lay = get_layout(name)
    assert (lay.height, lay.width, lay.n_shelves) == (height, width, shelves)
    assert lay.goals == ((width // 2 - 1, height - 1), (width // 2, height - 1))


def test_paper_layouts_are_the_design_drawings() -> None:
    paper, compact = get_layout("paper"), get_layout("paper-compact")
    assert paper.to_string() == PAPER
    assert compact.to_string() == PAPER_COMPACT
    assert (paper.height, paper.width, paper.n_shelves, paper.goals) == (10, 11, 15, ((5, 9),))
    assert (compact.height, compact.width, compact.n_shelves) == (8, 7, 15)
    assert compact.goals == ((3, 7),)
    assert paper.default_agents == compact.default_agents == 2
    env = VecWarehouse("paper")  # n_agents defaults to the layout's 2
    assert env.n_agents == 2


def test_shelf_slots_in_rware_order() -> None:
    lay = parse_layout("x.x\n.xg\nxx.")
    assert lay.shelf_slots.tolist() == [[0, 0], [2, 0], [1, 1], [0, 2], [1, 2]]
    assert lay.n_shelves == 5
    assert lay.highway.tolist() == [[False, True, False], [True, False, True], [False, False, True]]


def test_parse_like_rware_strip_spaces_and_case() -> None:
    lay = parse_layout("\n\n  x . X\n  . . G  \n")
    assert (lay.height, lay.width) == (2, 3)
    assert lay.goals == ((2, 1),)
    assert lay.to_string() == "x.x\n..g"
    assert get_layout(lay.to_string()) == lay


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("x..\n...", ["no goal"]),
        ("x.g\n..\n...", ["rectangular", "row 1"]),
        ("x.g\n.a.", ["'a'", "row 1", "column 1"]),
        ("", ["empty"]),
        ("   \n  ", ["empty"]),
    ],
)
def test_bad_layout_strings(text: str, words: list[str]) -> None:
    with pytest.raises(LayoutError) as exc:
        parse_layout(text)
    for w in words:
        assert w in str(exc.value)


def test_layout_error_is_a_value_error() -> None:
    assert issubclass(LayoutError, ValueError)


def test_even_shelf_columns_refused() -> None:
    with pytest.raises(LayoutError, match="odd"):
        generate_layout(2, 1, 8)
    with pytest.raises(LayoutError, match="positive"):
        generate_layout(3, 0, 8)


def test_unknown_name() -> None:
    with pytest.raises(LayoutError, match="unknown layout 'huge'"):
        get_layout("huge")


def test_too_many_agents_or_requests() -> None:
    with pytest.raises(ValueError, match="do not fit"):
        VecWarehouse("x.g", 4)
    with pytest.raises(ValueError, match="request_queue_size 2 exceeds the 1 shelves"):
        VecWarehouse("x.g", 1, request_queue_size=2)
    with pytest.raises(ValueError, match="reward_type"):
        VecWarehouse("tiny", 2, reward_type="selfish")
    with pytest.raises(ValueError, match="time_limit"):
        VecWarehouse("tiny", 2, time_limit="stop")


@pytest.mark.parametrize(("cols", "rows", "height"), [(1, 1, 1), (3, 2, 4), (5, 3, 8), (7, 1, 2)])
def test_generator_equals_rware(cols: int, rows: int, height: int) -> None:
    wh = pytest.importorskip("rware.warehouse")
    ref = wh.Warehouse(cols, height, rows, 2, 0, 1, 1, None, 500, wh.RewardType.INDIVIDUAL)
    lay = generate_layout(cols, rows, height)
    assert ref.grid_size == (lay.height, lay.width)
    np.testing.assert_array_equal(ref.highways.astype(bool), lay.highway)
    assert [tuple(g) for g in ref.goals] == list(lay.goals)


def test_layout_is_hashable_and_immutable() -> None:
    lay = get_layout("tiny")
    assert hash(lay) == hash(get_layout("tiny"))
    with pytest.raises(ValueError):
        lay.highway[0, 0] = False
