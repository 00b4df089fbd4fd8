"""Warehouse layouts: RWARE's generator, RWARE layout strings and the built-in `paper` layouts.

A layout is static (which cells are highway, where the goals are); everything that moves lives in
`VecWarehouse`. Shelf slots are the non-highway cells in RWARE's order (row-major, y then x), so a
shelf index here is the same shelf as RWARE's `shelfs[index]` (id `index + 1`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Layout",
    "LayoutError",
    "parse_layout",
    "generate_layout",
    "get_layout",
    "NAMED_SIZES",
    "BUILTIN_LAYOUTS",
]


class LayoutError(ValueError):
    """A layout (string, generator parameters or name) that cannot be built; says why."""


# RWARE's registered sizes: name -> (shelf_rows, shelf_columns); column height 8 for all of them.
NAMED_SIZES: dict[str, tuple[int, int]] = {
    "tiny": (1, 3),
    "small": (2, 3),
    "medium": (2, 5),
    "large": (3, 5),
}
NAMED_COLUMN_HEIGHT = 8

# Our reconstruction of the paper's Figure 10 (not in the text); see docs/design.md, section 2.5.
_PAPER = """
...........
.x...x...x.
.x...x...x.
.x...x...x.
.x...x...x.
.x...x...x.
...........
...........
...........
.....g.....
"""

_PAPER_COMPACT = """
.......
.x.x.x.
.x.x.x.
.x.x.x.
.x.x.x.
.x.x.x.
.......
...g...
"""

# name -> (layout string, default number of agents)
BUILTIN_LAYOUTS: dict[str, tuple[str, int | None]] = {
    "paper": (_PAPER, 2),
    "paper-compact": (_PAPER_COMPACT, 2),
}


@dataclass(frozen=True, eq=False)
class Layout:
    """Static map: `highway[y, x]` True for corridors (goals included), False for shelf slots."""

    name: str
    height: int
    width: int
    highway: np.ndarray
    goals: tuple[tuple[int, int], ...]
    default_agents: int | None = None
    _slots: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        hw = np.array(self.highway, dtype=bool)
        if hw.shape != (self.height, self.width):
            raise LayoutError(
                f"layout {self.name!r}: highway mask has shape {hw.shape}, "
                f"expected (height, width) = ({self.height}, {self.width})"
            )
        hw.setflags(write=False)
        object.__setattr__(self, "highway", hw)
        goals = tuple((int(x), int(y)) for x, y in self.goals)
        object.__setattr__(self, "goals", goals)
        if not goals:
            raise LayoutError(f"layout {self.name!r}: at least one goal is required")
        for x, y in goals:
            if not (0 <= x < self.width and 0 <= y < self.height):
                raise LayoutError(f"layout {self.name!r}: goal {(x, y)} is outside the map")
            if not hw[y, x]:
                raise LayoutError(f"layout {self.name!r}: goal {(x, y)} must be a highway cell")
        ys, xs = np.nonzero(~hw)  # row-major: by y, then x (RWARE's shelf order)
        slots = np.stack([xs, ys], axis=1).astype(np.int64)
        slots.setflags(write=False)
        object.__setattr__(self, "_slots", slots)

    @property
    def shelf_slots(self) -> np.ndarray:
        """`(S, 2)` int array of `(x, y)` shelf slots in RWARE's shelf order."""
        return self._slots

    @property
    def n_shelves(self) -> int:
        return int(self._slots.shape[0])

    @property
    def n_cells(self) -> int:
        return self.height * self.width

    def to_string(self) -> str:
        """RWARE layout string (`x` shelf, `.` corridor, `g` goal) for `Warehouse(layout=...)`."""
        rows = []
        goals = set(self.goals)
        for y in range(self.height):
            row = []
            for x in range(self.width):
                if (x, y) in goals:
                    row.append("g")
                else:
                    row.append("." if self.highway[y, x] else "x")
            rows.append("".join(row))
        return "\n".join(rows)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Layout):
            return NotImplemented
        return (
            self.height == other.height
            and self.width == other.width
            and self.goals == other.goals
            and bool(np.array_equal(self.highway, other.highway))
        )

    def __hash__(self) -> int:
        return hash((self.height, self.width, self.goals, self.highway.tobytes()))


def parse_layout(text: str, name: str = "custom", default_agents: int | None = None) -> Layout:
    """Parse an RWARE layout string as RWARE does (`strip()`, spaces removed, `x`/`.`/`g`).

    RWARE asserts on bad input; we raise `LayoutError` naming the row and column instead.
    """
    if not isinstance(text, str):
        raise LayoutError(f"layout must be a string, got {type(text).__name__}")
    body = text.strip().replace(" ", "").replace("\t", "").replace("\r", "")
    if not body:
        raise LayoutError("layout string is empty")
    lines = body.split("\n")
    width = len(lines[0])
    for row, line in enumerate(lines):
        if len(line) != width:
            raise LayoutError(
                f"layout must be rectangular: row {row} has {len(line)} cells, row 0 has {width}"
            )
    height = len(lines)
    highway = np.zeros((height, width), dtype=bool)
    goals: list[tuple[int, int]] = []
    for y, line in enumerate(lines):
        for x, char in enumerate(line):
            c = char.lower()
            if c == "g":
                goals.append((x, y))
                highway[y, x] = True
            elif c == ".":
                highway[y, x] = True
            elif c != "x":
                raise LayoutError(
                    f"unknown character {char!r} at row {y}, column {x} "
                    "(expected 'x' shelf, '.' corridor or 'g' goal)"
                )
    if not goals:
        raise LayoutError("layout has no goal: at least one 'g' cell is required")
    return Layout(name, height, width, highway, tuple(goals), default_agents)


def generate_layout(
    shelf_columns: int, shelf_rows: int, column_height: int, name: str | None = None
) -> Layout:
    """RWARE's `_make_layout_from_params`: parallel racks, goals at the bottom middle."""
    for label, v in (
        ("shelf_columns", shelf_columns),
        ("shelf_rows", shelf_rows),
        ("column_height", column_height),
    ):
        if int(v) != v or v < 1:
            raise LayoutError(f"{label} must be a positive integer, got {v!r}")
    shelf_columns, shelf_rows, column_height = (
        int(shelf_columns),
        int(shelf_rows),
        int(column_height),
    )
    if shelf_columns % 2 != 1:
        raise LayoutError(
            f"shelf_columns must be odd (RWARE supports only odd numbers), got {shelf_columns}"
        )
    height = (column_height + 1) * shelf_rows + 2
    width = (2 + 1) * shelf_columns + 1
    goals = ((width // 2 - 1, height - 1), (width // 2, height - 1))
    ys, xs = np.indices((height, width))
    highway = (
        (xs % 3 == 0)
        | (ys % (column_height + 1) == 0)
        | (ys == height - 1)
        | ((ys > height - (column_height + 3)) & ((xs == width // 2 - 1) | (xs == width // 2)))
    )
    if name is None:
        name = f"rware-{shelf_columns}x{shelf_rows}x{column_height}"
    return Layout(name, height, width, highway, goals, None)


def get_layout(name_or_text: str | Layout) -> Layout:
    """A named layout (`tiny`, `small`, `medium`, `large`, `paper`, `paper-compact`) or a string."""
    if isinstance(name_or_text, Layout):
        return name_or_text
    if not isinstance(name_or_text, str):
        raise LayoutError(f"layout must be a name or a layout string, got {name_or_text!r}")
    key = name_or_text.strip().lower()
    if key in NAMED_SIZES:
        rows, cols = NAMED_SIZES[key]
        return generate_layout(cols, rows, NAMED_COLUMN_HEIGHT, name=key)
    if key in BUILTIN_LAYOUTS:
        text, agents = BUILTIN_LAYOUTS[key]
        return parse_layout(text, name=key, default_agents=agents)
    if "\n" in name_or_text or (key and set(key) <= set("xg. ")):
        return parse_layout(name_or_text)
    known = ", ".join([*NAMED_SIZES, *BUILTIN_LAYOUTS])
    raise LayoutError(f"unknown layout {name_or_text!r}: use one of {known} or a layout string")
