"""Perceiving a world without depth (symbolic.perceive): what shows of a thing under a smaller one
is its ends, and the level those say is unsure; the smaller one rests on it. Where that cannot
tell which lies on which, for a model learned with depth, one line says so."""

from types import SimpleNamespace

import numpy as np
import pytest

from symbolic.perceive import _under_smaller
from symbolic.things import Thing, rectangle, relations
from vsl.errors import VslError
from vsl.settings import RelationParams


def _thing(name, centre, size, top, thickness=0.02):
    centre = np.array(centre, float)
    return Thing(name, name, "object", centre, 0.0, size, top, thickness,
                 rectangle(centre, 0.0, (size[0] / 2, size[1] / 2)))


def _model(with_depth):
    view = SimpleNamespace(height=np.zeros((2, 2)) if with_depth else None)
    return SimpleNamespace(instances=[SimpleNamespace(observation=SimpleNamespace(view=view))])


def _at_level(t, level):
    """Found again at ``level``: as the test's view would show it there (1 mm over per 10 mm up)."""
    return Thing(t.name, t.type, t.kind, t.centre + [0.1 * (level - t.top), 0.0], t.yaw, t.size, level,
                 t.thickness, t.polygon + [0.1 * (level - t.top), 0.0])


@pytest.mark.parametrize("with_depth", [True, False])
def test_a_stack_seen_from_above_settles_level_by_level(with_depth):
    # the smallest seen whole at 63 mm; the two under it by their ends, at levels that say nothing
    things = {"small": _thing("small", (0.0, 0.0), (0.06, 0.04), 0.063),
              "medium": _thing("medium", (0.004, 0.0), (0.08, 0.04), 0.020),
              "large": _thing("large", (0.002, 0.0), (0.10, 0.04), 0.061)}
    _under_smaller(None, things, _model(with_depth), RelationParams(), _at_level)
    assert things["medium"].top == pytest.approx(0.043) and things["large"].top == pytest.approx(0.023)
    assert things["medium"].centre[0] == pytest.approx(0.004 + 0.1 * 0.023)  # where it is seen at that level
    on = {a[1]: a[2] for a in relations(things, (), RelationParams()) if a[0] == "on"}
    assert on == {"small": "medium", "medium": "large", "large": "table"}


def test_things_apart_or_already_stacked_are_left_alone():
    things = {"small": _thing("small", (0.0, 0.0), (0.06, 0.04), 0.043),
              "large": _thing("large", (0.0, 0.0), (0.10, 0.04), 0.023),  # the small rests on it
              "other": _thing("other", (0.2, 0.0), (0.10, 0.04), 0.060)}  # apart
    before = {n: (t.top, t.centre.copy()) for n, t in things.items()}
    _under_smaller(None, things, _model(True), RelationParams(), _at_level)
    assert all(things[n].top == top and np.array_equal(things[n].centre, c) for n, (top, c) in before.items())


def test_two_alike_seen_in_one_place_cannot_be_told_apart_without_depth():
    things = {"a": _thing("a", (0.0, 0.0), (0.05, 0.05), 0.045, 0.045),
              "b": _thing("b", (0.005, 0.0), (0.05, 0.05), 0.050, 0.045)}
    with pytest.raises(VslError, match="a and b are seen in one place, neither smaller.*learned with depth"):
        _under_smaller(None, things, _model(True), RelationParams(), _at_level)
    _under_smaller(None, dict(things), _model(False), RelationParams(), _at_level)  # colour-only: left to the rest
