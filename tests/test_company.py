"""Direct replay's check of a place's look-alike references against what the robot has put down
(vsl.execution.replay.company), fed known demonstration and world positions."""

from types import SimpleNamespace

import numpy as np

from vsl.execution.replay import company


class _Core:
    def __init__(self, xy):
        self.xy = np.asarray(xy, float)

    def __len__(self):
        return len(self.xy)


def _shift(dx, dy):
    """A candidate whose transform moves the demonstration's table by (dx, dy)."""
    return SimpleNamespace(transform=np.array([[1, 0, dx], [0, 1, dy], [0, 0, 1.0]]))


def _roofs():
    """Roof placement: three bodies 17 cm apart in the demonstration; roofs 1 and 2 went above
    bodies 1 and 2, and roof 3 goes below body 3 (at x = 0.17), whose features are the reference."""
    body3 = [[0.17 + dx, -0.02 + dy] for dx in (-0.02, 0.02) for dy in (-0.015, 0.015)]
    third = SimpleNamespace(index=3, post_observation=SimpleNamespace(kind="post", core=_Core(body3), min_frame=0.14))
    ops = [SimpleNamespace(index=1, place=SimpleNamespace(centre=np.array([-0.17, 0.045]))),
           SimpleNamespace(index=2, place=SimpleNamespace(centre=np.array([0.0, 0.045]))), third]
    return third, SimpleNamespace(operations=ops)


def test_a_reference_that_holds_a_roof_the_robot_put_down_is_not_the_free_one():
    third, learned = _roofs()
    # in the new world the bodies lie at x = -0.2, 0.05 and 0.22; the robot put roofs above the
    # first and the last of them
    placed = {1: np.array([-0.2, 0.045, 0.045]), 2: np.array([0.22, 0.045, 0.045])}
    agrees = company(third, learned, placed)
    assert agrees is not None
    assert not agrees(_shift(-0.2 - 0.17, 0.0))  # holds roof 1
    assert agrees(_shift(0.05 - 0.17, 0.0))  # the free body
    assert not agrees(_shift(0.22 - 0.17, 0.0))  # holds roof 2


def test_a_placement_at_the_edge_of_the_reach_says_nothing():
    third, learned = _roofs()
    # roof 2 lay 18 cm from the reference in the demonstration; 12 cm from a candidate is past the
    # edge of the reach (10.5 cm) but not far (16 cm): that says nothing, 6 cm does
    edge = company(third, learned, {2: np.array([0.05, 0.10, 0.045])})
    assert edge(_shift(0.05 - 0.17, 0.0))
    near = company(third, learned, {2: np.array([0.05, 0.04, 0.045])})
    assert not near(_shift(0.05 - 0.17, 0.0))


def test_nothing_placed_yet_or_no_reference_says_nothing():
    third, learned = _roofs()
    assert company(third, learned, {}) is None
    bare = SimpleNamespace(index=3, post_observation=SimpleNamespace(kind="post", core=_Core(np.zeros((0, 2))),
                                                                min_frame=0.14))
    assert company(bare, learned, {1: np.array([0.0, 0.0, 0.0])}) is None
