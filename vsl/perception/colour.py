"""How differently two aligned image patches are coloured, whatever their brightness."""

from __future__ import annotations

import numpy as np


def chroma_difference(dlab: np.ndarray, wlab: np.ndarray, valid: np.ndarray, cells: int, cell_share: float) -> float:
    """How differently coloured two aligned patches are: the distance of their mean (a*, b*)
    colours, cell by cell on a coarse grid, the median over the cells. A two-coloured tile and
    another in two other colours can have the same mean colour; they differ cell by cell."""
    n = valid.shape[0]
    edges = np.linspace(0, n, cells + 1).astype(int)
    diffs = []
    for i in range(cells):
        for j in range(cells):
            m = valid[edges[i]:edges[i + 1], edges[j]:edges[j + 1]]
            if m.sum() < max(4, cell_share * m.size):
                continue
            d = dlab[edges[i]:edges[i + 1], edges[j]:edges[j + 1]][m][:, 1:].astype(np.float32).mean(0)
            w = wlab[edges[i]:edges[i + 1], edges[j]:edges[j + 1]][m][:, 1:].astype(np.float32).mean(0)
            diffs.append(float(np.linalg.norm(d - w)))
    if not diffs:
        d = dlab[valid][:, 1:].astype(np.float32).mean(0)
        w = wlab[valid][:, 1:].astype(np.float32).mean(0)
        return float(np.linalg.norm(d - w))
    return float(np.median(diffs))
