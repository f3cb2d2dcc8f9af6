"""Photo-like demonstrations from tests/photos.py, outside the simulator: distinct cards of one
size and one style, a perspective camera, changing light, blur, noise and a lens."""

import numpy as np
import pytest

from photos import BARREL, card_demonstration, flat_ok, flat_set, score_set
from vsl.perception.change import match_exposure


@pytest.mark.parametrize("seed,lens", [(0, None), (3, BARREL)], ids=["pinhole", "barrel-lens"])
def test_distinct_cards_of_one_size_are_learned_typed_apart_and_planned_for(tmp_path, seed, lens):
    r = score_set(tmp_path / "set", seed, 4, distortion=lens)
    assert r["worst_mm"] <= 5.0 and r["worst_deg"] <= 3.0, r
    assert r["objects"] == r["types"] == 4, r  # four cards, four types: none taken for another
    assert r["solved"] == "SOLVED" and r["plan"] == r["remaining"], r  # the moves that remain, no more


@pytest.mark.slow
def test_twenty_generated_sets():
    from photos import main

    assert main(["--sets", "20"]) == 0


@pytest.mark.parametrize("seed,lens", [(6, "none"), (2, "pincushion")])
def test_flat_printed_cards_are_learned_flat_and_planned_for(tmp_path, seed, lens):
    """Cards printed in colour, a border on each as wide as a side would look, put down anywhere,
    without depth: each learned flat, from how its outline kept between pick and place; every
    pick and place within 2 mm and 1 degree; vsl pddl and vsl plan from a new photograph give the
    moves that remain."""
    r = flat_set(tmp_path / "set", seed, lens)
    assert all(t <= 5.0 for t in r["thickness_mm"]), r  # flat (at most the least thickness a thing is given)
    assert all(how != "like the others" for how in r["thickness_from"]), r
    assert flat_ok(r), r


@pytest.mark.parametrize("seed,lens", [(7, "barrel"), (11, "pincushion"), (19, "barrel")])
def test_a_cards_shadow_and_a_border_near_the_tables_colour_do_not_move_where_it_is_learned(tmp_path, seed, lens):
    """Flat sets whose cards' changed regions were off by a pixel or more on some sides, which put
    picks and places 2.4-2.5 mm off (set 7: a shadow beside one card, a border near the table's
    colour round another; set 11: a cream border 5 mm wide on a beige table, seen on some sides
    only; set 19: shadow rims that the outline fit took for a side, 14 mm, where no view shows
    one): every pick and place within 2 mm and 1 degree."""
    r = flat_set(tmp_path / "set", seed, lens)
    assert flat_ok(r), r


@pytest.mark.slow
def test_twenty_generated_sets_of_flat_cards():
    from photos import main

    assert main(["--flat", "--sets", "20"]) == 0


def test_the_typing_says_why_cards_are_told_apart(tmp_path):
    import vsl
    from symbolic.learn import build_model

    card_demonstration(tmp_path / "set", 0)
    model = build_model(vsl.learn_folder(tmp_path / "set"))
    reasons = [i.typing for i in model.instances if i.kind == "object"]
    assert reasons[0] == "the first of its kind"
    assert all(r.startswith("unlike ") for r in reasons[1:]), reasons
    assert any("% of the features of both faces match each other in place" in r for r in reasons[1:]), reasons


def test_exposure_is_matched_before_subtraction():
    rng = np.random.default_rng(0)
    ref = np.clip(rng.normal(150, 30, (200, 300, 3)), 0, 255).astype(np.uint8)
    yy, xx = np.mgrid[0:200, 0:300]
    gain = 0.9 * (1 + 0.08 * (xx / 299 - 0.5) - 0.05 * (yy / 199 - 0.5))
    darker = np.clip(ref * gain[:, :, None], 0, 255).astype(np.uint8)
    darker[50:90, 100:160] = 255  # something that changed: left out of the fit
    back = match_exposure(ref, darker, np.ones((200, 300), bool))
    same = np.ones((200, 300), bool)
    same[50:90, 100:160] = False
    assert np.abs(back.astype(int) - ref.astype(int))[same].mean() < 1.5
    assert np.abs(darker.astype(int) - ref.astype(int))[same].mean() > 10
    # an image as bright as the reference is left alone
    assert match_exposure(ref, ref, same) is ref
