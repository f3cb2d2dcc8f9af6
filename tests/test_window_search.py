"""Finding an object whose features do not (vsl.perception.window.TemplateMatcher and the
appearance check of vsl.perception.matching), on views drawn at eight times the canvas'
resolution: a top printed with stripes 3 mm apart, found where it was moved and turned."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import pytest

from vsl.camera.rectification import Canvas
from vsl.perception.candidates import Candidate, apply
from vsl.perception.features import Features
from vsl.perception.match_params import MatchParams
from vsl.perception.appearance import _looks
from vsl.perception.window import TemplateMatcher
from vsl.perception.view import TopView

CANVAS = Canvas(-0.15, -0.12, 0.15, 0.12, 0.001)
FINE = 8
TABLE = (200, 195, 185)


def _fine(xy):
    px = CANVAS.table_to_canvas(np.asarray(xy, float))
    return np.round(((px + 0.5) * FINE - 0.5) * 16).astype(np.int32)


def _top(img, centre, yaw, side=0.032, period=0.003, corner=(40, 160, 60)):
    """A square top of ``side`` at ``centre`` turned ``yaw``: dark and light stripes ``period``
    apart across it, and a quarter of it printed in ``corner`` (so that a half turn shows)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, s], [-s, c]])
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * side / 2
    cv2.fillConvexPoly(img, _fine(square @ rot + centre), (235, 235, 230), cv2.LINE_AA, shift=4)
    for k in np.arange(-side / 2, side / 2 - 1e-9, period):
        band = np.array([[k, -side / 2], [k + period / 2, -side / 2], [k + period / 2, side / 2], [k, side / 2]])
        cv2.fillConvexPoly(img, _fine(band @ rot + centre), (40, 40, 50), cv2.LINE_AA, shift=4)
    patch = np.array([[0, 0], [side / 2, 0], [side / 2, side / 2], [0, side / 2]])
    cv2.fillConvexPoly(img, _fine(patch @ rot + centre), corner, cv2.LINE_AA, shift=4)


def _view(rng, tops):
    h, w = CANVAS.height * FINE, CANVAS.width * FINE
    img = np.empty((h, w, 3), np.float32)
    img[:] = TABLE
    # a printed pad of blobs: texture to be confused with
    pad = np.zeros((h, w), np.float32)
    for x, y in rng.uniform([-0.14, -0.11], [-0.06, 0.11], (60, 2)):
        cv2.circle(pad, tuple(int(v) for v in _fine([x, y]) // 16), int(rng.uniform(2, 6) * FINE), 1.0, -1)
    img[pad > 0] = (90, 120, 160)
    for centre, yaw in tops:
        _top(img, np.array(centre), yaw)
    small = cv2.resize(img, (CANVAS.width, CANVAS.height), interpolation=cv2.INTER_AREA)
    small = cv2.GaussianBlur(small, (0, 0), 0.5) + rng.normal(0, 2.0, small.shape)
    return TopView(np.clip(small, 0, 255).astype(np.uint8), None, CANVAS, None)


@dataclass(frozen=True)
class _Seen:
    view: TopView
    anchor: np.ndarray
    min_frame: float
    frame: float
    kind: str = "pre"
    height: float = 0.0
    exclude: np.ndarray | None = None
    face: np.ndarray | None = None
    world_plane: float | None = None
    core: Features = Features(np.zeros((0, 2)), np.zeros((0, 128), np.float32), np.zeros(0), np.zeros(0), np.zeros(0))


@pytest.mark.parametrize("turn_deg", [63.5, -117.0, 4.0])
def test_a_finely_striped_top_is_found_where_it_went_and_as_it_turned(turn_deg):
    """Stripes 3 mm apart alias at twice the canvas' pixel, and correlate only within a degree or
    two of their turn: the window search finds the top at the canvas' own pixel."""
    rng = np.random.default_rng(3)
    demo_at, world_at, yaw = np.array([0.02, -0.04]), np.array([0.08, 0.05]), math.radians(10.0)
    demo = _view(rng, [(demo_at, yaw)])
    world = _view(rng, [(world_at, yaw + math.radians(turn_deg))])
    seen = _Seen(demo, demo_at, 0.036, 0.06)
    found = TemplateMatcher().candidates(seen, world, 6)
    assert found, "not found"
    best = found[0]
    assert np.linalg.norm(apply(best.transform, demo_at) - world_at) < 0.001
    assert abs(math.degrees(math.remainder(best.theta - math.radians(turn_deg), 2 * math.pi))) < 1.5


def test_features_that_agree_on_the_wrong_half_turn_are_corrected_by_the_appearance():
    """A striped top looks the same half a turn round but for its coloured corner: a candidate
    turned the wrong way does not pass, the same place half a turn round does, and is taken."""
    rng = np.random.default_rng(4)
    demo_at, world_at, yaw, turn = np.array([0.02, -0.04]), np.array([0.08, 0.05]), 0.3, math.radians(40.0)
    demo = _view(rng, [(demo_at, yaw)])
    world = _view(rng, [(world_at, yaw + turn)])
    wrong = turn + math.pi
    c, s = math.cos(wrong), math.sin(wrong)
    t = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    t[:2, 2] = world_at - t[:2, :2] @ demo_at
    seen = _Seen(demo, demo_at, 0.036, 0.06)
    (cand, ncc, chroma, ok), = _looks(world, seen, [Candidate(t, 8, 8.0, "sift")], MatchParams())
    assert ok
    assert abs(math.degrees(math.remainder(cand.theta - turn, 2 * math.pi))) < 0.5
    assert np.linalg.norm(apply(cand.transform, demo_at) - world_at) < 1e-6
