"""The parameters of finding a learned observation in a world view (:mod:`vsl.perception.matching`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MatchParams:
    matcher: str = "auto"  # "sift", "template" or "auto" (template when the observation has few features)
    adaptive: bool = True
    growth: float = 1.5
    keep_margin: float = 0.2  # candidates within this NCC of the best survive a frame step
    # candidates with fewer features than this share of the best are not look-alikes; 0: every
    # candidate that looks like the observation is one (a feature count says how much of a thing
    # shows and how sharply, not which of two twins it is)
    lookalike_ratio: float = 0.0
    min_ncc: float = 0.2  # a candidate must look at least this much like the observation in the smallest frame
    max_chroma: float = 12.0  # ... and differ by at most this in mean colour (CIELAB a*b* units)
    use_colour: bool = True
    grow_to_world: bool = False  # grow the adaptive frame up to the whole world, not to the captured frames
    place_frame_growth: float = 2.2  # a place's frame grows up to this many times its captured frame
    min_features: int = 8  # an observation with fewer features is searched by window ("auto")
    # where SIFT's usual consensus finds nothing, this few places agreeing in position and turn will do
    # (one place a keypoint: SIFT puts several at one spot, one per orientation, which count once)
    few_inliers: int = 2
    # an object's features' pose is looked at by its top's pixels within this turn (at most as far as
    # keypoint orientations may disagree) and as far as their places may, and moved where the pixels
    # correlate this much better (vsl.perception.appearance._refined); 0: not looked at
    refine_turn_deg: float = 15.0
    refine_gain: float = 0.02
    max_candidates: int = 6
    object_frame_growth: float = 2.5  # an object's frame grows up to this many times its captured frame
    avoid_radius: float = 0.02  # a candidate this close to something the robot put in place is that thing (m)
    surface_gap: float = 0.004  # feature heights split into surfaces where they jump by more than this (m)
    surface_share: float = 0.25  # the top surface holds at least this share of the features
    top_frame_ratio: float = 1.2  # in frames up to this many times the smallest, an object is compared where its top shows
    visible_share: float = 0.35  # ... and enough of it must show: this share of what showed in the demonstration
    min_pixels: int = 16  # a comparison needs at least this many pixels
    flat_difference: float = 8.0  # two textureless patches this close in mean grey level look alike
    colour_cells: int = 3  # colours are compared cell by cell on a grid of this many cells a side ...
    cell_share: float = 0.1  # ... over the cells that hold at least this share of valid pixels
    occupied_margin_px: int = 4  # a place that may hold its object already is compared this far around it
    square_aspect: float = 1.15  # an object's top this close to square is also tried a quarter turn round
    shift: float = 0.002  # without depth, a candidate of the right colour is also compared shifted this far (m)
