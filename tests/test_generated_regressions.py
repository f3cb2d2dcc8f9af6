"""The generated tasks whose episodes failed in a study (``vsl tasks --generate 200 --seed 1``,
then ``vsl compare`` with seed 0, standard and colour-only), kept as a regression set: each
episode is run again and judged on ground truth. Those whose cause is not fixed yet are
expected to fail (``xfail``), with what still breaks them."""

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
    # finds none either (at full resolution and 5 degrees it finds the box, 0.83, but the appearance
    # check gives 0.59 where 0.6 passes: the turn is up to 2.5 degrees off)
    _case("towers-1-020", "direct", "standard", 0, "a finely striped box not found at its pick"),
    _case("towers-1-020", "symbolic", "standard", 0, "a finely striped box not found in the world"),
    _case("towers-1-020", "direct", "colour-only", 0, "a finely striped box not found at its pick"),
    # a hexagon (60-degree symmetry) put beside a pad ends turned 8.1-8.6 degrees off (8 pass)
    _case("shapes-1-017", "direct", "standard", 0, "a hexagon beside a pad turned 8.6 degrees off"),
    _case("shapes-1-017", "symbolic", "standard", 0, "a hexagon beside a pad turned 8.1 degrees off"),
]


@pytest.mark.slow
@pytest.mark.parametrize("task, mode, variant, seed", CASES)
def test_a_generated_episode_that_failed_succeeds(task, mode, variant, seed):
    episode = run_episode(load_task(str(HERE / f"{task}.toml")), EpisodeConfig(mode=mode, seed=seed, variant=variant))
    assert episode.score.success, [c.why for c in episode.score.checks if not c.holds]
