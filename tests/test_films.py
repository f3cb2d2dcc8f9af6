"""Photo-like films from tests/films.py, outside the simulator: the tutor's hand and arm lay cards
into their slots, pausing at grasps and releases, covering cards and markers as they pass; the
film is cut, learned and planned for."""

import pytest

from films import BARREL, good, score_film


def test_a_filmed_card_demonstration_is_cut_learned_and_planned_for(tmp_path):
    r = score_film(tmp_path / "film", 3, n_cards=2, distortion=BARREL, video="tutor.mp4")
    assert r["found"] == r["shown"] == 2, r  # exactly the operations shown, whatever else the hand did
    assert r["worst_mm"] <= 5.0 and r["worst_deg"] <= 3.0, r
    assert r["plan"] == r["remaining"], r  # the moves that remain, no more
    assert good(r)


@pytest.mark.slow
def test_ten_generated_films():
    from films import main

    assert main(["--films", "10"]) == 0
