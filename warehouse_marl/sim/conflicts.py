"""RWARE's conflict resolution: which of the robots that want to move actually move.

RWARE (2.0.0) draws one edge per robot from its cell to its target cell (its own cell when it does
not move) in a networkx `DiGraph`, splits the graph into weakly connected components and, per
component, moves the robots on a cycle (unless the cycle is a swap of two robots, which blocks
the whole component) or those on `dag_longest_path`. Both step kernels call `nx_commit` for every
env where two robots contend (a shared target, or a target another robot stands on); elsewhere
every robot that wants to move moves.
"""

from __future__ import annotations

from typing import Any


def nx_commit(cells: list[tuple[int, int]], targets: list[tuple[int, int]]) -> list[bool]:
    """Which agents RWARE's networkx conflict resolution commits, emulated exactly for one env.

    RWARE builds `DiGraph` edges cell -> target (agent order), splits weakly connected components
    and commits the cycle (unless it is a swap) or `dag_longest_path`. Its tie-break among equal
    chains is "first predecessor in the component copy's node order", and networkx iterates a
    subgraph's nodes in the parent graph's order, except when the component has fewer than half the
    graph's nodes: then in the order of a Python `set` of `(x, y)` tuples. We rebuild the same dicts
    and sets here, so the hash-dependent order is the same as RWARE's (written against networkx
    3.6.1's `FilterAdjacency`/`_plain_bfs`; the differential test catches a change).
    `cells`, `targets`: `(x, y)` per robot, as Python ints (the set order hashes them).
    """
    succ: dict[tuple[int, int], dict] = {}
    pred: dict[tuple[int, int], dict] = {}
    for s, t in zip(cells, targets, strict=True):
        for node in (s, t):
            if node not in succ:
                succ[node] = {}
                pred[node] = {}
        succ[s][t] = None
        pred[t][s] = None
    agent_at = {c: i for i, c in enumerate(cells)}
    committed = [False] * len(cells)
    seen: set = set()
    n_total = len(succ)
    for v0 in succ:
        if v0 in seen:
            continue
        # networkx _plain_bfs, same insertion order into the same kind of set
        comp = {v0}
        nextlevel = [v0]
        n_left = n_total - len(seen)
        done = False
        while nextlevel and not done:
            thislevel = nextlevel
            nextlevel = []
            for v in thislevel:
                for w in succ[v]:
                    if w not in comp:
                        comp.add(w)
                        nextlevel.append(w)
                for w in pred[v]:
                    if w not in comp:
                        comp.add(w)
                        nextlevel.append(w)
                if len(comp) == n_left:
                    done = True
                    break
        seen.update(comp)
        nodes = set(n for n in comp if n in succ)  # as networkx builds it: same set order
        if 2 * len(nodes) < n_total:
            order = [n for n in nodes if n in succ]
        else:
            order = [n for n in succ if n in nodes]
        # cycle? every node has out-degree <= 1, so follow successors from any node
        cycle: list[tuple[int, int]] | None = None
        for start in order:
            path: dict[tuple[int, int], int] = {}
            node = start
            while node not in path and succ[node]:
                path[node] = len(path)
                node = next(iter(succ[node]))
            if node in path:  # closed a cycle
                k = path[node]
                cycle = list(path)[k:]
            break
        if cycle is not None:
            if len(cycle) != 2:
                for node in cycle:
                    committed[agent_at[node]] = True
            continue
        # tree: predecessor lists in the copy's order (= order of u), dist as dag_longest_path
        cpred: dict[tuple[int, int], list] = {n: [] for n in order}
        for u in order:
            for w in succ[u]:
                cpred[w].append(u)
        dist: dict[tuple[int, int], tuple[int, Any]] = {}

        def longest(v: tuple[int, int], dist: dict = dist, cpred: dict = cpred) -> int:
            if v not in dist:
                best = (0, v)
                if cpred[v]:
                    best = max(((longest(u) + 1, u) for u in cpred[v]), key=lambda z: z[0])
                dist[v] = best
            return dist[v][0]

        root = next(n for n in order if not succ[n])
        longest(root)
        v = root
        while True:
            u = dist[v][1]
            if u == v:
                break
            committed[agent_at[u]] = True
            v = u
    return committed
