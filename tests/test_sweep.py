"""The sweep of hostile input by class (:mod:`sweep`), found from the parser: every verb that can
meet a class meets it, and no case ends in a traceback, a crash, a time-out, a silent accept, a
changed file of the user's, half a file, or more than one line.

The whole sweep is slow (``python -m pytest -m slow tests/test_sweep.py -s`` prints its table of
cases per class and verb; ``VSL_SWEEP_VERBS=bench,learn`` sweeps only those verbs); a sample of it,
a few cases of each class, runs by default.
"""

import os
import sys
from collections import Counter, defaultdict
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sweep  # noqa: E402
import sweep_run  # noqa: E402

BAD = ("traceback", "crash", "timeout", "silent accept", "wrong exit", "changed", "half-written", "not one line",
       "processes left")


def test_every_path_option_says_what_it_is():
    """A path option declared as a bare ``type=Path`` is invisible to the gate (and to this sweep)."""
    untyped = {name: sweep.untyped_paths(p) for name, p in sweep.verbs().items()}
    assert not any(untyped.values()), {k: v for k, v in untyped.items() if v}
    assert sum(len(sweep.path_actions(p)) for p in sweep.verbs().values()) >= 28


@pytest.fixture(scope="module")
def fx(user_demo, user_learned, tmp_path_factory):
    import tempfile

    root = Path(tempfile.mkdtemp(prefix="vsl-sweep-", dir=tmp_path_factory.getbasetemp().parent.parent))
    root.chmod(0o755)  # the permissions' class runs as an unprivileged user, who must reach the fixtures
    yield sweep_run.fixtures(root / "sweep", user_demo, user_learned)
    import shutil

    shutil.rmtree(root, ignore_errors=True)


def _report(results) -> Counter:
    print("\n" + sweep_run.table(results))
    return Counter(outcome for _, outcome, _ in results)


def test_a_sample_of_the_sweep(fx):
    """Two cases of each class and verb, cheap ones (refused before any work), on the default run."""
    picked, per = [], defaultdict(int)
    for case in sweep.cases(fx, ("paths", "encodings", "sizes", "numbers", "structure")):
        key = (case.cls, case.verb)
        if case.expect in ("refuse", "usage") and per[key] < 2 and not case.fill and case.worker == "plain":
            per[key] += 1
            picked.append(case)
    results = sweep_run.run(picked, fx, log=sys.stdout)
    counts = _report(results)
    assert {c for c, _ in per} == {"paths", "encodings", "sizes", "numbers", "structure"}
    assert len({v for _, v in per}) == len(sweep.verbs())  # every verb
    assert not {k: n for k, n in counts.items() if k in BAD}, counts


@pytest.mark.slow
def test_the_whole_sweep(fx):
    cases = list(sweep.cases(fx))
    met = defaultdict(set)
    for case in cases:
        met[case.cls].add(case.verb)
    every = set(sweep.verbs())
    for cls in ("paths", "signals", "disk", "permissions"):  # every verb meets these
        assert met[cls] == every, (cls, every - met[cls])
    only = [v for v in os.environ.get("VSL_SWEEP_VERBS", "").split(",") if v]  # to sweep again after a fix
    if only:
        assert set(only) <= every, set(only) - every
        cases = [c for c in cases if c.verb in only]
    results = sweep_run.run(cases, fx, log=sys.stdout)
    counts = _report(results)
    print(f"{len(results)} cases: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    assert not {k: n for k, n in counts.items() if k in BAD}, counts
