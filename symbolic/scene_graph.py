"""The perceived scene as a graph: things as nodes, relations as edges, and a picture of it.

Nodes are the perceived objects and landmarks (and the ``table``), with their type,
position and height; an edge ``x -> y`` says how ``x`` stands to ``y`` (``on``, or a
learned placement such as ``at1``). Following the edges backwards gives the order in
which references must be in place: a disk's support before the disk, the baseline's
first slot before the second cube is put next to the first.
"""

from __future__ import annotations

import cv2
import networkx as nx
import numpy as np

from symbolic.things import TABLE, Atom, Thing
from vsl.perception.view import TopView

BINARY = ("on",)


def scene_graph(things: dict[str, Thing], atoms: frozenset[Atom], kinds: tuple[str, ...] = ()) -> nx.DiGraph:
    g: nx.DiGraph = nx.DiGraph()
    g.add_node(TABLE, kind="surface", type="surface")
    for t in things.values():
        g.add_node(t.name, kind=t.kind, type=t.type, x=float(t.centre[0]), y=float(t.centre[1]), top=t.top)
    for a in sorted(atoms):
        if len(a) == 3 and (a[0] in BINARY or a[0] in kinds) and a[1] in g and a[2] in g:
            g.add_edge(a[1], a[2], relation=a[0])
        elif len(a) == 2 and a[1] in g:
            g.nodes[a[1]].setdefault("facts", []).append(a[0])
    return g


def placement_order(graph: nx.DiGraph) -> list[str]:
    """Things in an order in which every reference comes before what is placed on or next to it."""
    return list(reversed(list(nx.topological_sort(graph)))) if nx.is_directed_acyclic_graph(graph) else list(graph)


def draw_scene_graph(graph: nx.DiGraph, view: TopView, title: str = "") -> np.ndarray:
    """The rectified view beside the graph laid out in levels: what stands on or next to
    something is drawn above it, at the thing's place along the table's x axis."""
    h, w = view.rgb.shape[:2]
    panel = np.full((h, w, 3), 250, np.uint8)
    scale = max(0.45, h / 800)
    g = graph.copy()
    g.remove_node(TABLE) if TABLE in g else None
    level: dict[str, int] = {}
    for n in (reversed(list(nx.topological_sort(g))) if nx.is_directed_acyclic_graph(g) else g):
        level[n] = 1 + max((level.get(m, 0) for m in g.successors(n)), default=-1)
    xs = {n: d.get("x", 0.0) for n, d in g.nodes(data=True)}
    lo, hi = min(xs.values(), default=0.0), max(xs.values(), default=1.0)
    pos = {}
    taken: dict[tuple[int, int], int] = {}
    top_level = max(level.values(), default=0)
    for n in g:
        col = int(0.12 * w + 0.76 * w * ((xs[n] - lo) / (hi - lo) if hi > lo else 0.5))
        row = int(h - 0.12 * h - (h * 0.72) * level[n] / max(1, top_level))
        k = taken.get((col // 40, row // 40), 0)
        taken[(col // 40, row // 40)] = k + 1
        pos[n] = (col + int(30 * k * scale), row - int(22 * k * scale))
    for u, v, d in g.edges(data=True):
        colour = (200, 40, 40) if d["relation"] == "on" else (40, 90, 200)
        cv2.arrowedLine(panel, pos[u], pos[v], colour, max(1, int(2 * scale)), cv2.LINE_AA, tipLength=0.06)
        mid = ((pos[u][0] + pos[v][0]) // 2 + 5, (pos[u][1] + pos[v][1]) // 2)
        cv2.putText(panel, d["relation"], mid, cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, colour, 1, cv2.LINE_AA)
    for n, p in pos.items():
        d = g.nodes[n]
        colour = (30, 30, 30) if d.get("kind") == "object" else (120, 80, 0)
        (tw, th), _ = cv2.getTextSize(n, cv2.FONT_HERSHEY_SIMPLEX, 0.55 * scale, 1)
        cv2.rectangle(panel, (p[0] - tw // 2 - 5, p[1] - th - 6), (p[0] + tw // 2 + 5, p[1] + 6), (255, 255, 255), -1)
        cv2.rectangle(panel, (p[0] - tw // 2 - 5, p[1] - th - 6), (p[0] + tw // 2 + 5, p[1] + 6), colour, 1)
        cv2.putText(panel, n, (p[0] - tw // 2, p[1]), cv2.FONT_HERSHEY_SIMPLEX, 0.55 * scale, colour, 1, cv2.LINE_AA)
        facts = [f for f in d.get("facts", []) if f == "clear"]
        if facts:
            cv2.putText(panel, "clear", (p[0] - tw // 2, p[1] + int(20 * scale)), cv2.FONT_HERSHEY_SIMPLEX,
                        0.42 * scale, (90, 140, 90), 1, cv2.LINE_AA)
    out = np.concatenate([view.rgb, np.full((h, 6, 3), 40, np.uint8), panel], axis=1)
    if title:
        bar = np.full((int(30 * scale), out.shape[1], 3), 30, np.uint8)
        cv2.putText(bar, title, (8, int(21 * scale)), cv2.FONT_HERSHEY_SIMPLEX, 0.65 * scale, (240, 240, 240), 1,
                    cv2.LINE_AA)
        out = np.concatenate([bar, out], axis=0)
    return out
