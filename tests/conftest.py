import numpy as np
import pytest

from sim.process import tune_for_episodes
from sim.taskfile import load_task

tune_for_episodes()  # the test process runs episodes, as a study's worker does


@pytest.fixture(scope="session")
def hanoi_task():
    return load_task("tower-of-hanoi")


@pytest.fixture(scope="session")
def hanoi_demo(tmp_path_factory, hanoi_task):
    """One recorded Hanoi demonstration (folder), shared by the tests that only read it."""
    from sim.tutor import record_demonstration
    from sim.world import SimWorld
    from vsl.learning.demonstration import save_demonstration

    with SimWorld.create(hanoi_task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng(0))
        demo = record_demonstration(world.scene, hanoi_task)
    return save_demonstration(tmp_path_factory.mktemp("demos") / "hanoi", demo)


@pytest.fixture(scope="session")
def user_demo(tmp_path_factory):
    """A demonstration folder as a user makes one (``vsl demo alphabet-ordering --seed 0``), for the
    tests of bad input that only read it."""
    from faults import accepted, vsl

    folder = tmp_path_factory.mktemp("user") / "demo"
    accepted(vsl("demo", "alphabet-ordering", "--out", folder, "--seed", 0))
    return folder


@pytest.fixture(scope="session")
def user_learned(user_demo, tmp_path_factory):
    """What ``vsl learn --save`` keeps of :func:`user_demo`."""
    from faults import accepted, vsl

    base = tmp_path_factory.mktemp("user-learned")
    accepted(vsl("learn", user_demo, "--save", base / "learned", "--json", base / "summary.json"))
    return base / "learned"
