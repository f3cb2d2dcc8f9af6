"""What the robot keeps in mind between looks (symbolic.belief), on drawn height maps: a thing
hidden under another stays where it was seen, one whose place shows something lower has gone,
a find that takes up its room replaces it, and things no appearance tells apart are named
after where the robot put them."""

import numpy as np

from symbolic.belief import keep_hidden, keep_placed, name_found, overlaps, vacated
from symbolic.things import Thing
from vsl.camera.pose import CameraPose
from vsl.camera.rectification import Canvas
from vsl.settings import PerceptionParams, RelationParams
from vsl.tolerances import Tolerances
from vsl.perception.view import TopView

P, REL, TOL = PerceptionParams(), RelationParams(), Tolerances()
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def bar(name, centre, length, top, kind="object", thickness=0.02, type_="unseen", yaw=0.0):
    c, s = np.cos(yaw), np.sin(yaw)
    half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array([length, 0.04]) / 2
    poly = half @ np.array([[c, s], [-s, c]]) + centre
    return Thing(name, type_, kind, np.asarray(centre, float), yaw, (length, 0.04), top, thickness, poly)


def view_of(*things, camera_height=0.9):
    """A view from straight above in which each thing (drawn lowest first) shows its top."""
    canvas = Canvas(-0.2, -0.15, 0.2, 0.15, 0.001)
    height = np.zeros((canvas.height, canvas.width))
    cols, rows = np.meshgrid(np.arange(canvas.width), np.arange(canvas.height))
    xy = canvas.canvas_to_table(np.stack([cols.ravel(), rows.ravel()], 1).astype(float))
    camera = CameraPose(DOWN, -DOWN @ np.array([0.0, 0.0, camera_height]))
    for t in sorted(things, key=lambda t: t.top):
        # the top of t is seen where the rays through it meet the table (straight-down camera)
        seen_at = (t.polygon - camera.nadir) * camera_height / (camera_height - t.top) + camera.nadir
        lo, hi = seen_at.min(0), seen_at.max(0)
        inside = np.all((xy >= lo) & (xy <= hi), axis=1).reshape(height.shape)
        height[inside] = t.top
    rgb = np.full((canvas.height, canvas.width, 3), 128, np.uint8)
    return TopView(rgb, height, canvas, camera)


def test_a_bar_under_a_shorter_one_is_kept_where_it_was_and_one_whose_place_shows_the_table_is_gone():
    long_bar, short = bar("unseen1", (0.0, 0.0), 0.12, 0.02), bar("small", (0.0, 0.0), 0.06, 0.04, type_="bars")
    covered = view_of(long_bar, short)
    assert not vacated(covered, long_bar, P, TOL)
    things = {"small": short}
    assert keep_hidden(covered, things, {"unseen1": long_bar, "small": short}, {}, REL, P, TOL) == ["unseen1"]
    assert things["unseen1"] is long_bar
    # wholly covered by something as large: still there
    assert not vacated(view_of(long_bar, bar("big", (0.0, 0.0), 0.14, 0.04)), long_bar, P, TOL)
    # the place shows the bare table: it has gone
    gone = view_of(short)
    assert vacated(gone, long_bar, P, TOL)
    assert keep_hidden(gone, {"small": short}, {"unseen1": long_bar}, {}, REL, P, TOL) == []


def test_nothing_seen_of_a_place_says_nothing_and_a_find_that_takes_up_its_room_replaces_it():
    t = bar("roof1", (0.0, 0.0), 0.08, 0.02, type_="roofs")
    blind = view_of()
    blind.height[:] = np.nan
    assert not vacated(blind, t, P, TOL)
    # a look-alike found now where it lay is that thing, not another one under it
    there = bar("roof2", (0.005, 0.0), 0.08, 0.02, type_="roofs")
    assert overlaps(t, there, REL)
    assert keep_hidden(view_of(there), {"roof2": there}, {"roof1": t}, {}, REL, P, TOL) == []
    # what rests on it does not take up its room
    assert not overlaps(t, bar("small", (0.0, 0.0), 0.06, 0.04), REL)


def test_what_the_robot_moved_is_not_kept_at_its_old_place_but_where_it_put_it():
    a = bar("unseen1", (-0.1, 0.0), 0.06, 0.02)
    put = a.moved_to(np.array([0.1, 0.0]), 0.0, 0.02)
    after = view_of(put)
    things: dict[str, Thing] = {}
    assert keep_hidden(after, things, {"unseen1": a}, {"unseen1": put}, REL, P, TOL) == []
    assert keep_placed(after, things, {"unseen1": put}, REL, P, TOL) == ["unseen1"]
    # but not where the view shows the table
    assert keep_placed(view_of(), {}, {"unseen1": put}, REL, P, TOL) == []


def test_things_of_one_size_that_no_appearance_tells_apart_are_named_after_where_they_were_put():
    one, two = bar("unseen1", (-0.1, 0.0), 0.06, 0.02), bar("unseen2", (0.0, 0.0), 0.06, 0.02)
    moved = one.moved_to(np.array([0.1, 0.0]), 0.0, 0.02)
    found = [bar("", (0.101, 0.001), 0.061, 0.02), bar("", (0.0, 0.0), 0.06, 0.02)]
    named = {t.name: tuple(np.round(t.centre, 2)) for t in name_found(found, [moved, two], set(), "unseen", P)}
    assert named == {"unseen1": (0.1, 0.0), "unseen2": (0.0, 0.0)}
    # one seen before elsewhere is known again by its size; a new size gets a new name
    again = name_found([bar("", (0.05, 0.05), 0.06, 0.02), bar("", (0.0, -0.1), 0.1, 0.02)], [two], {"unseen1"},
                       "unseen", P)
    assert sorted((t.name, t.size[0]) for t in again) == [("unseen2", 0.06), ("unseen3", 0.1)]
