"""The simulator's structure: each rule has one home both kernels read, and imports run one way."""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import numpy as np
import pytest

from warehouse_marl.sim import rules

SIM = Path(rules.__file__).parent


def test_toggle_table_answers_as_the_rule_for_every_situation() -> None:
    """The array kernel's lookup (`pack` + tables) equals `toggle_load` on all 32 flag sets."""
    combos = list(itertools.product([False, True], repeat=5))
    flags = [np.array([c[k] for c in combos]) for k in range(5)]
    code = rules.pack(*flags)
    for j, c in enumerate(combos):
        loaded, hd, events = rules.toggle_load(*c)
        got = (rules.TOGGLE_LOADED[code[j]], rules.TOGGLE_DELIVERED[code[j]])
        assert got == (loaded, hd), c
        assert rules.TOGGLE_EVENTS[code[j]] == events, c


@pytest.mark.parametrize(("rule", "n"), [(rules.blocks_entry, 2), (rules.reaches, 3)])
def test_conjunction_rules_agree_on_bools_and_arrays(rule, n: int) -> None:
    combos = list(itertools.product([False, True], repeat=n))
    arrays = rule(*[np.array([c[k] for c in combos]) for k in range(n)])
    assert [rule(*c) for c in combos] == arrays.tolist()
    assert all(isinstance(rule(*c), bool) for c in combos)


@pytest.mark.parametrize(("max_steps", "max_inactivity"), [(5, None), (None, 3), (5, 3)])
def test_episode_over_agrees_on_ints_and_arrays(max_steps, max_inactivity) -> None:
    steps, idle = np.arange(8).repeat(8), np.tile(np.arange(8), 8)
    arrays = rules.episode_over(steps, idle, max_steps, max_inactivity)
    pairs = zip(steps.tolist(), idle.tolist(), strict=True)
    ints = [rules.episode_over(s, i, max_steps, max_inactivity) for s, i in pairs]
    assert ints == arrays.tolist() and any(ints) and not all(ints)


def test_next_request_counts_only_unrequested_shelves() -> None:
    requested = [False, True, False, True, False]  # shelves 0 and 2 requested; 1 and 3 free
    assert [rules.next_request(requested, k) for k in (0, 1)] == [1, 3]
    with pytest.raises(ValueError):
        rules.next_request(requested, 2)


def _package_imports() -> dict[str, set[str]]:
    graph = {}
    for f in SIM.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                deps |= {node.module.split(".")[0]} if node.module else {a.name for a in node.names}
        graph[f.stem] = deps - {"__init__"}
    return graph


def test_sim_modules_import_without_cycles() -> None:
    graph = _package_imports()
    assert "core" in graph["gym"] and "core" not in graph["render"]
    done: set[str] = set()

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, f"import cycle: {' -> '.join((*path, module))}"
        if module in done:
            return
        for dep in graph.get(module, ()):
            visit(dep, (*path, module))
        done.add(module)

    for module in graph:
        visit(module, ())
