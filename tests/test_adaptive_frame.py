"""The adaptive frame's decision among look-alikes (vsl.perception.matching.adaptive_frame), fed
known context scores per frame size and checked on which candidate it takes."""

from __future__ import annotations

import numpy as np

from vsl.perception.candidates import Candidate
from vsl.perception.matching import adaptive_frame


def _candidates(n: int) -> list[Candidate]:
    return [Candidate(np.array([[1, 0, 0.1 * k], [0, 1, 0], [0, 0, 1.0]]), 10 - k, 10.0 - k, "sift") for k in range(n)]


def _scorer(cands: list[Candidate], table: dict[float, list[float]]):
    """score(candidate, side) from a table side -> each candidate's score (sides rounded to mm)."""
    rounded = {round(side, 3): scores for side, scores in table.items()}
    return lambda c, side: rounded[round(side, 3)][next(k for k, d in enumerate(cands) if d is c)]


SIDES = [0.1, 0.15, 0.225, 0.3375]


def test_a_candidate_that_trailed_by_almost_the_margin_does_not_win_in_the_widest_frame():
    # roof-placement colour-only seed 4, the second roof's place: the body that already holds the
    # first roof (0) trails the two free bodies by 0.19 where the frame sees the place, and leads
    # by 0.02 only where it sees the whole table; the two free bodies never split by more than 0.02
    cands = _candidates(3)
    table = dict(zip(SIDES, [[0.687, 0.874, 0.864], [0.694, 0.885, 0.875], [0.526, 0.532, 0.518],
                             [0.361, 0.277, 0.342]]))
    winner, side, history = adaptive_frame(cands, _scorer(cands, table), 0.1, 0.3375, 1.5, 0.2)
    assert winner is not cands[0]
    assert winner is cands[2]  # trailed by 0.019 at most; candidate 1 by 0.084 in the widest frame
    assert np.allclose([h[0] for h in history], SIDES) and side == history[-1][0]


def test_with_two_left_the_frame_that_told_them_apart_best_decides():
    cands = _candidates(2)
    table = dict(zip(SIDES, [[0.80, 0.75], [0.70, 0.72], [0.50, 0.58], [0.40, 0.41]]))
    winner, _, _ = adaptive_frame(cands, _scorer(cands, table), 0.1, 0.3375, 1.5, 0.2)
    assert winner is cands[1]  # led by 0.08 at 225 mm; the other by 0.05 at most


def test_one_that_falls_out_is_never_the_winner():
    # candidate 0 leads by 0.18 at first, then falls 0.3 behind: it is out, even though its early
    # lead is the widest split any frame saw
    cands = _candidates(3)
    table = dict(zip(SIDES, [[0.80, 0.62, 0.61], [0.40, 0.70, 0.69], [0.0, 0.50, 0.52], [0.0, 0.40, 0.38]]))
    winner, _, history = adaptive_frame(cands, _scorer(cands, table), 0.1, 0.3375, 1.5, 0.2)
    assert winner is cands[1]  # trailed by 0.18 at most, candidate 2 by 0.19
    assert len(history[-1][1]) == 2


def test_a_single_survivor_ends_the_growth():
    cands = _candidates(3)
    table = dict(zip(SIDES, [[0.9, 0.8, 0.5], [0.9, 0.6, 0.4]] + [[0.0, 0.0, 0.0]] * 2))
    winner, side, history = adaptive_frame(cands, _scorer(cands, table), 0.1, 0.3375, 1.5, 0.2)
    assert winner is cands[0] and np.isclose(side, 0.15) and len(history) == 2
