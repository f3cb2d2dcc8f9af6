"""``vsl check FILE.toml [FILE ...]``: a task file validated by the project's own reader, and what
it will do said in words (docs/task-files.md); with ``--demonstrate`` also tried in the simulator."""

from __future__ import annotations

import argparse
import sys

from vsl.cli import checks as check


def check_one(name: str, demonstrate: bool, seed: int) -> bool:
    """Print what the task file ``name`` will do, or one error line; whether it passed."""
    from sim.experiments.variants import VARIANTS
    from sim.taskdescription import describe
    from sim.taskfile import load_task
    from vsl.errors import VslError

    try:
        task = load_task(name)
    except VslError as e:
        print(f"vsl: error: {e}", file=sys.stderr)
        return False
    print(f"{name}: a valid task file")
    if not check.quiet():
        print("\n".join(describe(task, tuple(v for v in VARIANTS if v != "standard"))))
    if not demonstrate:
        return True
    from sim.experiments.task_check import score_words, try_task

    try:
        trial = try_task(task, seed)
    except VslError as e:
        print(f"vsl: error: {name}: {e}", file=sys.stderr)
        return False
    if trial.score is not None and trial.score.success:
        print(f"  in the simulator, seed {seed}: the tutor's demonstration reaches the task's success on ground "
              f"truth ({score_words(trial.score)})")
    for problem in trial.problems:
        print(f"vsl: error: {name}: seed {seed}: {problem}", file=sys.stderr)
    if trial.ok:
        print(f"  in the simulator, seed {seed}: every reproduction start is laid out")
    return trial.ok


def cmd_check(args: argparse.Namespace) -> int:
    if args.demonstrate:
        from sim.process import tune_for_episodes

        tune_for_episodes()
    passed = 0
    for k, name in enumerate(args.files):
        if k and not check.quiet():
            print()
        passed += check_one(name, args.demonstrate, args.seed)
    if len(args.files) > 1:
        print(f"{passed} of {len(args.files)} task files passed")
    return 0 if passed == len(args.files) else check.EXIT_ERROR


def register(sub) -> None:
    """Add this module's verb to the parser's subcommands."""
    p = check.verb(sub, "check", "check task files and say what each will do")
    p.add_argument("files", nargs="+", metavar="FILE", help="a task file (.toml), or a built-in task's name")
    p.add_argument("--demonstrate", action="store_true",
                   help="also let the tutor perform the demonstration in the simulator and judge it on ground truth")
    p.add_argument("--seed", type=check.seed, default=0, help="the episode seed whose layouts --demonstrate draws "
                   "(default 0)")
    p.set_defaults(func=cmd_check)
