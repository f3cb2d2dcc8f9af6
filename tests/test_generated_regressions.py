"""The generated tasks whose episodes failed in a study (``vsl tasks --generate 200 --seed 1``,
``--seed 2``, ``--seed 3`` and ``--seed 5``, then ``vsl compare`` with seed 0, standard and
colour-only), kept as a regression set: each episode is run again and judged on ground truth.
Those whose cause is not fixed yet are expected to fail (``xfail``), with what still breaks them."""

from pathlib import Path

import pytest

from sim.experiments.episode import EpisodeConfig, run_episode
from sim.taskfile import load_task

HERE = Path(__file__).parent / "data" / "generated"

def _case(task, mode, variant, seed, still=""):
    marks = [pytest.mark.xfail(reason=still, strict=False)] if still else []
    return pytest.param(task, mode, variant, seed, marks=marks, id=f"{task}-{mode}-{variant}-{seed}")


CASES = [
    # a 25 mm cube without depth was learned picked from the pad it was put on (which region it left);
    # its striped twin-sized cube was not verified where it was found (the parallax of a guessed height)
    _case("small-1-002", "symbolic", "colour-only", 0),
    _case("small-1-002", "direct", "colour-only", 0),
    # a checker pad seen in two pieces without depth; twins renamed after a move
    _case("twins-1-003", "symbolic", "colour-only", 0),
    # two look-alike blocks stacked: the upper was named after the lower (xy alone), the goal unreachable
    _case("twins-1-011", "symbolic", "standard", 0),
    # a 25 mm hexagon printed with a checker, put beside a box: its turn (60-degree symmetry) 25-29 deg off
    _case("mixed-1-007", "symbolic", "colour-only", 0),
    _case("mixed-1-007", "direct", "colour-only", 0),
    # without depth a box put on a smaller one was learned as a slot beside the pad (at2), not 'on':
    # it went onto the pad first, and the smaller one onto it. Then it was learned flat: a checker's
    # squares along its edge were taken for views that show no side (they show a side of its colour)
    _case("simple-1-008", "symbolic", "colour-only", 0),
    _case("simple-1-008", "direct", "colour-only", 0),
    # a 40 x 32 mm box printed with fine stripes (about 5 mm apart) and strokes over them: SIFT finds
    # no candidate, and the window search, at half the canvas' resolution and in 10-degree turns,
    # found none either (it aliases there); symbolic perception did not search by window at all
    _case("towers-1-020", "direct", "standard", 0),
    _case("towers-1-020", "symbolic", "standard", 0),
    _case("towers-1-020", "direct", "colour-only", 0),
    # a hexagon (60-degree symmetry) put beside a pad ended turned 8.1-8.6 degrees off (8 pass): its
    # smallest rectangle, taken for its axis, lay 7 degrees from how its features turned
    _case("shapes-1-017", "direct", "standard", 0),
    _case("shapes-1-017", "symbolic", "standard", 0),
    # seed 2: a 25 mm striped cube found by window search only at the canvas' own pixel
    _case("small-2-018", "direct", "standard", 0),
    _case("small-2-018", "direct", "colour-only", 0),
    _case("small-2-018", "symbolic", "standard", 0),
    # seed 2: striped boxes whose window search peak lies between 10-degree turn steps
    _case("simple-2-024", "direct", "standard", 0),
    _case("simple-2-024", "symbolic", "colour-only", 0),
    _case("towers-2-028", "direct", "standard", 0),
    _case("towers-2-028", "symbolic", "standard", 0),
    # seed 2: a 70 x 31 mm trapezoid printed with blobs: three features agree on its turn (to 1.5
    # degrees), too few, and its pixels reappear best turned 97 degrees off (0.61 against 0.50); its
    # outline fits at one turn only, and now says which (vsl.learning.turns.object_turn)
    _case("shapes-2-057", "direct", "standard", 0),
    # seed 2, without depth: a 72 x 30 x 21 mm box beside a pad whose 'top edge' was found past its
    # far side: learned 180 mm tall, the grasp closed above it
    _case("slots-2-021", "direct", "colour-only", 0),
    _case("slots-2-021", "symbolic", "colour-only", 0),
    # seed 3: two hexagon twins whose footprints' axes lie 14 degrees apart (a hexagon's smallest
    # rectangle lies along any side or between); a twin is found by its type's appearance, in the
    # other's frame, and its goal's turn is in its own: it ends 11.9 degrees off
    # (a look-alike found is now seen in its own frame: Instance.frame_turn)
    _case("mixed-3-127", "symbolic", "standard", 0),
    # seed 3: a 46 x 21 mm striped trapezoid, no features agree: its pixels reappear best turned
    # half round (the stripes, 0.74 against under 0.68). Its outline fits best at the true turn (0.72
    # against 0.66 half round), but without depth its place's face takes in a side (1251 pixels
    # against 892 at the pick) and an outline that fits nowhere as well as 0.75 is not trusted
    _case("mixed-3-119", "direct", "colour-only", 0, "a striped trapezoid's pixels say a half turn off; "
          "its outline, seen with a side, fits too loosely to be trusted"),
    # seed 5: look-alike L-shapes (their footprints' smallest rectangles are squares) learned in
    # frames a quarter turn apart: the twin found by the other's appearance ended 88-90 deg off
    _case("mixed-5-015", "symbolic", "standard", 0, "its other pair of striped L twins is typed apart (their faces "
          "match 19 %, 60 % of the 36 % each matches itself is asked): either is found for either type"),
    _case("mixed-5-047", "symbolic", "standard", 0),
    _case("mixed-5-111", "symbolic", "standard", 0),
    # seed 5: a 25 mm hexagon and a 34 mm L found by six or seven features 10 and 11.5 deg off (a
    # millimetre of noise in their places), in every mode: put on a pad, they ended as far off.
    # Now looked at by the whole top's pixels near the features' pose (vsl.perception.appearance._refined)
    _case("mixed-5-031", "direct", "standard", 0),
    _case("mixed-5-143", "direct", "standard", 0),
    _case("mixed-5-143", "symbolic", "colour-only", 0),
    # seed 5, failing on 61de055, traced but not fixed:
    # two pads printed with checkers of one purple, 118 x 90 and 113 x 81 mm, typed alike (a
    # landmark's type asks its features and colour only): slots beside 'the first' go by the other
    _case("slots-5-077", "symbolic", "standard", 0, "two pads of one colour and print typed alike though "
          "their sizes differ"),
    # a 46 x 31 mm trapezoid found at its pick by two agreeing places, 35 deg off (more than the
    # pixels are looked at within), and the L it is put beside found as far off
    _case("mixed-5-023", "direct", "standard", 0, "a small trapezoid found by two agreeing places, 35 deg off"),
    # without depth a box put on its twin's stack is not seen on it ('the robot doubted it'), and the
    # state perceived next leaves a slot's goal unreachable
    _case("twins-5-059", "symbolic", "colour-only", 0, "a stack of twins perceived wrong after a move, "
          "without depth: unsolvable"),
]


@pytest.mark.slow
@pytest.mark.parametrize("task, mode, variant, seed", CASES)
def test_a_generated_episode_that_failed_succeeds(task, mode, variant, seed):
    episode = run_episode(load_task(str(HERE / f"{task}.toml")), EpisodeConfig(mode=mode, seed=seed, variant=variant))
    assert episode.score.success, [c.why for c in episode.score.checks if not c.holds]
