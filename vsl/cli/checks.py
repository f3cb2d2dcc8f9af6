"""What the command line checks at its boundary, before any work starts: numbers in their
range, paths (:mod:`vsl.cli.gate`), options the chosen mode would ignore, and usage errors on
one line.

An option that only some values of another option use says so where it is declared,
``p.add_argument("--problem", ..., only={"mode": ("symbolic",)})``; given with any other
value it is a usage error, not silently ignored (:func:`check_applicable`).

Exit statuses: 0 done, 1 an error the input caused (``vsl: error: ...``), 2 a usage error
(a bad option or value), 3 the task ran but was not achieved (``vsl run``), 130 interrupted
(Ctrl-C), 143 stopped by SIGTERM.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, NoReturn, TextIO

from vsl.cli import gate as paths
from vsl.cli.gate import STDOUT

EXIT_ERROR, EXIT_USAGE, EXIT_NOT_ACHIEVED, EXIT_INTERRUPTED, EXIT_TERMINATED = 1, 2, 3, 130, 143
EXIT_BROKEN_PIPE = 141  # as a shell reports a command ended by SIGPIPE
GIVEN = "_given_options"  # the namespace's set of the options given on the command line
_RECORDING: dict[type, type] = {}


def _recording(base: type) -> type:
    """``base`` (an argparse action class) that also notes, in the namespace, that it was given."""
    if base not in _RECORDING:
        def __call__(self, parser, namespace, values, option_string=None):
            given = getattr(namespace, GIVEN, None)
            if given is None:
                given = set()
                setattr(namespace, GIVEN, given)
            given.add(self.dest)
            base.__call__(self, parser, namespace, values, option_string)
        _RECORDING[base] = type(base.__name__, (base,), {"__call__": __call__})
    return _RECORDING[base]


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, ``vsl: error: ...``, exit status 2, and
    whose options may say which values of another option they are for (``only=``)."""

    def error(self, message: str) -> NoReturn:
        verb = "" if self.prog == "vsl" else f"{self.prog}: "
        print(f"vsl: error: {verb}{message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)

    def add_argument(self, *args: Any, only: dict[str, tuple] | None = None, **kwargs: Any) -> argparse.Action:
        action = super().add_argument(*args, **kwargs)
        action.only = only or {}  # type: ignore[attr-defined]
        action.__class__ = _recording(type(action))
        return action


def _option(parser: argparse.ArgumentParser, dest: str) -> str:
    for a in parser._actions:
        if a.dest == dest:
            return max(a.option_strings, key=len) if a.option_strings else ""
    return dest


class _Given(tuple):
    """``only={"generate": WITH}``: for when the other option is given at all, whatever its value."""


WITH = _Given()


def check_applicable(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A usage error for an option given that the chosen value of another (``only=``) ignores."""
    given: set[str] = getattr(args, GIVEN, set())
    for action in parser._actions:
        for key, allowed in getattr(action, "only", {}).items():
            value = getattr(args, key, None)
            if action.dest not in given:
                continue
            other = _option(parser, key)
            name = max(action.option_strings, key=len)
            if allowed is WITH:
                if value is None:
                    parser.error(f"{name} is for {other}; without it it would do nothing")
            elif value not in allowed:
                chosen = f"{other} {value}" if other else f"{parser.prog} {value}"
                wanted = " or ".join(f"{other} {v}" if other else f"{parser.prog} {v}" for v in allowed)
                parser.error(f"{name} is for {wanted}; with {chosen} it would do nothing")


#: Per verb: what it does, at more length than its one-line help, and an example.
VERBS: dict[str, tuple[str, str]] = {
    "tasks": ("The built-in tasks (sim/tasks/*.toml), one a line with what each shows; with --generate N, N task "
              "files drawn at random from families of tasks (docs/generated-tasks.md), each checked in the simulator "
              "before it is written.", "vsl tasks --generate 200 --seed 1 --out generated"),
    "demo": ("The simulated tutor performs the task's demonstration while the camera records it: a folder of "
             "images, depth and demo.json with the calibration and the fiducial layout (the demonstration that "
             "vsl run TASK --seed N learns from).", "vsl demo tower-of-hanoi --out hanoi-demo --seed 0"),
    "learn": ("Learns every operation of a demonstration folder from its images alone (a folder of photographs "
              "works) and writes the poses as JSON and an overlay picture per operation; --save keeps everything "
              "learned, for vsl pddl without learning again.", "vsl learn hanoi-demo --save hanoi-learned"),
    "check": ("Each file is read by the simulator's own reader (a problem is one line naming the file and the "
              "key, exit 1) and said in words: its bodies, the demonstration's operations, how the reproduction "
              "starts, what success is, the tutor's part, its variants and capabilities (docs/task-files.md). "
              "--demonstrate also lets the tutor perform the demonstration in the simulator (each place clear and "
              "within the arm's reach, each object staying put) and judges on ground truth whether it reaches the "
              "task's own success.",
              "vsl check my-task.toml --demonstrate"),
    "run": ("One episode in the simulator: demonstrate, learn, lay the world out anew, reproduce (symbolic: plan "
            "on the learned model; direct: replay the demonstration), and judge every step and the end on ground "
            "truth. Exit status 0 achieved, 3 not achieved.",
            "vsl run tower-of-hanoi --seed 2 --variant intervention --pictures hanoi-pictures"),
    "pddl": ("The learned domain and the problem perceived in one world image (and its depth, if any): what the "
             "robot sees there is the initial state, the demonstrated goal the goal.",
             "vsl pddl hanoi-learned --world hanoi-demo/op01_pre.png --world-depth hanoi-demo/op01_pre_depth.png"
             " --out hanoi-pddl"),
    "plan": ("Plans for a PDDL domain and problem with the planner asked for (only that one is started) and "
             "replays the plan on the files as read (with --unified-planning, its validator checks it too); "
             "prints one action a line. --timeout bounds the whole call.",
             "vsl plan hanoi-pddl/domain.pddl hanoi-pddl/problem.pddl --planner fast-downward-opt"),
    "compare": ("Symbolic against direct reproduction on the same seeds, variants and planners, on local worker "
                "processes or Ray: the success rates with 95 % intervals, failed operations on ground truth, belief "
                "against truth. With --out each finished episode is kept in DIR/episodes.jsonl at once, Ctrl-C "
                "stops the study and keeps what finished, and --resume carries it on.",
                "vsl compare --all --seeds 20 --variants standard,user-intervention --out study"),
    "report": ("The tables and charts of a study folder (vsl compare --out DIR), made again from its "
               "episodes.jsonl without running any episode; with --pictures also the pictures, for which one "
               "episode per task is re-run.", "vsl report study"),
    "bench": ("Each measures one thing and prints its figures: arm, pick-and-place accuracy of the arm alone; "
              "perception, its speed per task and world size; episode, where one Hanoi episode's time goes (with "
              "--against, beside another checkout's); planning, vsl plan on the Hanoi files beside the planners "
              "alone; strips, planning competition problems; cutting, cutting a long film into operations (frames "
              "a second, peak memory). Options apply to the benchmark named before them in their help.",
              "vsl bench arm --trials 50 --json arm.json"),
    "markers": ("A sheet of ArUco markers along the edges of the paper, as a PNG at the given dpi and a PDF, and "
                "markers.json beside them: the dictionary, each marker's corners in millimetres and where the "
                "sheet's frame is. Taped down where the camera sees it, it calibrates every photo of a "
                "demonstration whose demo.json names it. With --board charuco, a ChArUco board for vsl calibrate.",
                "vsl markers --out sheet --paper a4 --dpi 300 --marker-mm 40"),
    "calibrate": ("The camera's intrinsics and its lens's distortion (OpenCV's k1, k2, p1, p2) from photos of a "
                  "printed ChArUco board, and the RMS reprojection error; refused above 1 px, with too few views, "
                  "or where the board is not found. Writes the intrinsics block of demo.json's calibration.",
                  "vsl calibrate board/*.png --board charuco --squares 7x5 --square-mm 30 --marker-mm 22 "
                  "--out intrinsics.json"),
}


def verb(sub, name: str, summary: str) -> argparse.ArgumentParser:
    """The sub-command ``name``: its one-line ``summary``, its description and an example."""
    description, example = VERBS[name]
    p = sub.add_parser(name, help=summary, description=f"{summary[0].upper()}{summary[1:]}. {description}",
                       epilog=f"example:\n  {example}", formatter_class=argparse.RawDescriptionHelpFormatter)
    talk(p, argparse.SUPPRESS)  # also after the verb: vsl run TASK -v
    return p


def talk(parser: argparse.ArgumentParser, default: Any = 0) -> None:
    """``-v`` (more, twice for debugging) and ``-q`` (errors and results only, no progress)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", action="count", default=default,
                       help="say more of what is done (-vv: debugging detail)")
    group.add_argument("-q", "--quiet", action="store_true", default=default if default != 0 else False,
                       help="only errors and results: no progress, no warnings")


def configure_logging(verbose: int, quiet: bool) -> None:
    """The ``vsl`` loggers on stderr, one line a message: warnings by default, ``-v`` info,
    ``-vv`` debug, ``-q`` errors only."""
    import logging

    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO)[verbose] if verbose < 2 else logging.DEBUG
    class OneLine(logging.Formatter):  # "vsl: warning: ...", as "vsl: error: ..." reads
        def format(self, record: logging.LogRecord) -> str:
            return f"vsl: {record.levelname.lower()}: " + (f"{record.name}: " if level <= logging.DEBUG else "") + \
                record.getMessage()

    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(OneLine())
    for name in ("vsl", "symbolic", "sim"):
        logger = logging.getLogger(name)
        logger.handlers[:] = [handler]
        logger.setLevel(level)
        logger.propagate = False


def quiet() -> bool:
    """Whether ``-q`` was given: progress bars and warnings stay off."""
    import logging

    return not logging.getLogger("vsl").isEnabledFor(logging.WARNING)


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < low or value >= 2 ** 32:
        raise argparse.ArgumentTypeError(f"{what} must be from {low} to {2 ** 32 - 1}, got {text}")
    return value


def seed(text: str) -> int:
    """A random seed: a whole number from 0."""
    return _integer(text, 0, "a seed")


def count(text: str) -> int:
    """How many (seeds, trials): a whole number from 1."""
    return _integer(text, 1, "the count")


def workers(text: str) -> int:
    """How many worker processes: 0 (all cores) or more."""
    return _integer(text, 0, "the number of workers")


def seconds(text: str) -> float:
    """A time limit: a finite number of seconds above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"a time limit must be a finite number of seconds above 0, got {text}")
    return value


def resolution(text: str) -> tuple[int, int]:
    """A camera resolution WIDTHxHEIGHT."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x960, got {text!r}") from None
    if not (64 <= w <= 4096 and 48 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"resolution {w}x{h} is out of range (64..4096 x 48..4096)")
    return w, h


def progress(label: str):
    """A progress bar on stderr for (done, total) calls: redrawn on a terminal, else once at the end."""
    def report(done: int, total: int) -> None:
        if quiet():
            return
        if sys.stderr.isatty() or done == total:
            bar = "#" * (20 * done // total)
            print(f"\r{label} [{bar:<20}] {done}/{total}", end="\n" if done == total else "",
                  file=sys.stderr, flush=True)
    return report


def output_file(path: Path | None, what: str) -> None:
    """Refuse, before any work, an output file that cannot be written or that would write over
    what the command reads (``-`` is standard output)."""
    paths.current().output(path, paths.json_out, what)


def output_folder(path: Path | None, what: str, files: tuple[str, ...] = ()) -> None:
    """Refuse, before any work, an output folder that cannot be written, whose ``files`` are
    folders, or that would write over what the command reads."""
    paths.current().output(path, paths.PathArg("out", "folder", "output", files=files), what)


def write_json(path: Path, data: Any, stdout: TextIO) -> None:
    """Write ``data`` as JSON to ``path`` (atomically), or to ``stdout`` for ``-`` (where the
    command's other lines then go to stderr)."""
    if path == STDOUT:
        import json

        print(json.dumps(data, indent=2), file=stdout)
        return
    from vsl.io import atomic_write_json

    atomic_write_json(path, data)


__all__ = ["EXIT_BROKEN_PIPE", "EXIT_ERROR", "EXIT_INTERRUPTED", "EXIT_NOT_ACHIEVED", "EXIT_TERMINATED", "EXIT_USAGE", "Parser", "STDOUT",
           "VERBS", "WITH", "check_applicable", "count", "output_file", "output_folder", "paths", "progress", "resolution",
           "seconds", "seed", "verb", "workers", "write_json"]
