"""Image subtraction and thresholding (section 4.4.1) on images whose changes are known."""

from __future__ import annotations

import numpy as np

from vsl.perception.change import ChangeParams, detect_changes
from vsl.camera.rectification import Canvas
from vsl.perception.view import TopView

CANVAS = Canvas(-0.2, -0.15, 0.2, 0.15, 0.001)


def _view(squares: list[tuple[float, float, tuple[int, int, int]]]) -> TopView:
    """A grey table with 4 cm squares of the given colours centred at the given (x, y)."""
    rgb = np.full((CANVAS.height, CANVAS.width, 3), 120, np.uint8)
    for x, y, colour in squares:
        col, row = CANVAS.table_to_canvas(np.array([[x, y]]))[0]
        c0, r0 = int(round(col)) - 20, int(round(row)) - 20
        rgb[r0:r0 + 40, c0:c0 + 40] = colour
    return TopView(rgb, None, CANVAS, None)


def test_a_moved_square_leaves_two_regions_where_it_was_and_where_it_is():
    pre = _view([(-0.1, 0.0, (200, 40, 40))])
    post = _view([(0.08, 0.05, (200, 40, 40))])
    change = detect_changes(pre, post, ChangeParams(exposure=False))
    assert len(change.regions) == 2
    centres = sorted(tuple(np.round(r.centroid, 3)) for r in change.regions)
    assert np.allclose(centres, [(-0.1, 0.0), (0.08, 0.05)], atol=0.002)
    for r in change.regions:
        assert abs(r.area - 0.04 * 0.04) < 0.2 * 0.04 * 0.04
    # the difference is the largest channel's, of the blurred images: 80 grey levels inside a square
    assert change.difference.dtype == np.uint8 and change.difference.max() == 80


def test_a_change_below_the_colour_threshold_in_every_channel_is_no_change():
    pre = _view([(0.0, 0.0, (150, 150, 150))])
    post = _view([(0.0, 0.0, (150 + 39, 150 - 39, 150 + 20))])  # each channel under 40 levels
    assert detect_changes(pre, post, ChangeParams(exposure=False)).regions == ()
    post = _view([(0.0, 0.0, (150, 150 - 41, 150))])  # one channel over
    assert len(detect_changes(pre, post, ChangeParams(exposure=False)).regions) == 1
