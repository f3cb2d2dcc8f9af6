"""The ``vsl`` command line; the composition root, the only module that wires ``sim`` in.

Errors the user can cause print one line, ``vsl: error: ...``, and exit with status 1; usage
errors exit with 2 and a task that ran but was not achieved with 3 (:mod:`vsl.cli.checks`).
Output paths are checked before any work starts.

One module per family of verbs, each with ``register(sub)`` (:data:`FAMILIES`): :mod:`vsl.cli.learning`
(tasks, demo, learn), :mod:`vsl.cli.check`, :mod:`vsl.cli.run`, :mod:`vsl.cli.planning` (pddl, plan),
:mod:`vsl.cli.study` (compare, report), :mod:`vsl.cli.bench` and :mod:`vsl.cli.camera` (markers, calibrate).
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from vsl.cli import checks as check
from vsl.errors import UsageError, VslError

FAMILIES = ("learning", "check", "run", "planning", "study", "bench", "camera")
#: The family that registers each verb (tests/test_pddl_tools.py checks it against what each registers).
FAMILY_OF = {"tasks": "learning", "demo": "learning", "learn": "learning", "check": "check", "run": "run",
             "pddl": "planning", "plan": "planning", "compare": "study", "report": "study", "bench": "bench",
             "markers": "camera", "calibrate": "camera"}


class _Version(argparse.Action):
    """``--version``: the version text, made only when asked for (it reads every dependency's version)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show the version and its commit, and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def _verb_of(argv: Sequence[str]) -> str | None:
    """The verb of a command line, if it names one before any ``-h``: the first word that is no option."""
    for word in argv:
        if word in ("-h", "--help") or not word.startswith("-"):
            return word if word in FAMILY_OF else None
    return None


def build_parser(argv: Sequence[str] | None = None) -> check.Parser:
    """The parser of every verb; given a command line ``argv`` that names a verb, of that verb's family
    only (a verb does not pay for importing the others': the simulator's import it to list variants)."""
    import importlib

    parser = check.Parser(prog="vsl", description="Visuospatial Skill Learning: learn a tabletop "
                          "task from one watched demonstration and reproduce it.")
    parser.add_argument("--version", action=_Version)
    check.talk(parser)
    sub = parser.add_subparsers(dest="command", required=True)
    verb = _verb_of(argv) if argv is not None else None
    for family in (FAMILY_OF[verb],) if verb is not None else FAMILIES:
        importlib.import_module(f"vsl.cli.{family}").register(sub)
    return parser


def _names_as_given() -> None:
    """File names whose bytes are not UTF-8 are printed back as the bytes they are, not refused
    by the terminal's encoding."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="surrogateescape")  # type: ignore[union-attr]
        except (AttributeError, ValueError, OSError):  # not a text stream that can be changed: left as it is
            pass


class Terminated(KeyboardInterrupt):
    """SIGTERM, taken as Ctrl-C is: what runs is stopped (a study's workers and their planners with
    it), temporary files are removed, what finished is kept; the exit status is 143 (128 + 15)."""


_SIGNALLED: list[int] = []  # SIGTERM, once received


def _on_terminate(signum, frame) -> None:
    _SIGNALLED.append(signum)
    raise Terminated()


def _handle_sigterm() -> None:
    import signal

    try:
        signal.signal(signal.SIGTERM, _on_terminate)
    except ValueError:  # main() called from a thread other than the main one: left as it is
        pass


def _stopped(status: int) -> int:
    """A verb's status after Ctrl-C (130) is 143 if it was SIGTERM that stopped it."""
    return check.EXIT_TERMINATED if status == check.EXIT_INTERRUPTED and _SIGNALLED else status


def version_text() -> str:
    """``vsl 0.1.0`` and, run from a git checkout, its commit."""
    from vsl.provenance import provenance

    p = provenance()
    return f"vsl {p['vsl']}" + (f" (commit {p['commit'][:12]})" if p["commit"] else "")


def main(argv: Sequence[str] | None = None) -> int:
    _names_as_given()
    _handle_sigterm()
    parser = build_parser(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    check.check_applicable(check.paths.verb_parser(parser, args.command), args)
    check.configure_logging(args.verbose, args.quiet)
    args.stdout = sys.stdout
    args.argv = list(argv) if argv is not None else sys.argv[1:]
    try:
        args.gate = check.paths.open_gate(parser, args)  # every path, before any work
        if getattr(args, "json", None) == check.STDOUT:  # standard output is the JSON's alone
            from contextlib import redirect_stdout

            with redirect_stdout(sys.stderr):
                return _stopped(int(args.func(args) or 0))
        return _stopped(int(args.func(args) or 0))
    except UsageError as e:
        print(f"vsl: error: vsl {args.command}: {e} (see vsl {args.command} --help)", file=sys.stderr)
        return check.EXIT_USAGE
    except VslError as e:
        print(f"vsl: error: {e}", file=sys.stderr)
        return check.EXIT_ERROR
    except KeyboardInterrupt:
        print("vsl: terminated" if _SIGNALLED else "vsl: interrupted", file=sys.stderr)
        return _stopped(check.EXIT_INTERRUPTED)
