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


_SIGNALLED: list[int] = []  # SIGTERM and SIGINT, as they are received


def _on_signal(signum, frame) -> None:
    import signal

    _SIGNALLED.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _handle_signals() -> None:
    import signal

    try:
        for signum in (signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, _on_signal)
    except ValueError:  # main() called from a thread other than the main one: left as they are
        pass


def terminated() -> bool:
    """Whether what stopped this process was SIGTERM (not Ctrl-C)."""
    import signal

    return signal.SIGTERM in _SIGNALLED


def _stopped(status: int) -> int:
    """A verb's status after Ctrl-C (130) is 143 if it was SIGTERM that stopped it. A SIGTERM whose
    exception a library swallowed (an "Exception ignored" in a finaliser) still ends in 143."""
    if terminated() and status in (0, check.EXIT_NOT_ACHIEVED):
        print("vsl: terminated (after the work had finished)", file=sys.stderr)
    return check.EXIT_TERMINATED if terminated() and status in (0, check.EXIT_INTERRUPTED, check.EXIT_NOT_ACHIEVED) \
        else status


def _temporary_folder() -> None:
    """A temporary folder whose name native code and the planners can take: where TMPDIR's name
    holds bytes that are not UTF-8 (which crashed OpenCV, and which unified-planning cannot decode
    in a planner's output), this process and its children use the system's own."""
    import os
    import tempfile

    from vsl.paths import native

    try:
        native(tempfile.gettempdir(), "native code")
        return
    except VslError:
        pass
    for folder in ("/tmp", "/var/tmp"):
        if os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            import logging

            logging.getLogger("vsl.cli").warning(f"TMPDIR {tempfile.gettempdir()!r}: its name is not UTF-8; "
                                                 f"temporary files go to {folder}")
            tempfile.tempdir = os.environ["TMPDIR"] = folder
            return
    raise VslError(f"TMPDIR {tempfile.gettempdir()!r}: its name holds bytes that are not UTF-8; set TMPDIR to a "
                   "folder whose name is")


def version_text() -> str:
    """``vsl 0.1.0`` and, run from a git checkout, its commit."""
    from vsl.provenance import provenance

    p = provenance()
    return f"vsl {p['vsl']}" + (f" (commit {p['commit'][:12]})" if p["commit"] else "")


def main(argv: Sequence[str] | None = None) -> int:
    _names_as_given()
    _handle_signals()
    try:
        return _main(argv)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM, whenever it comes (building the parser imports modules)
        return _said_stopped()
    except Exception:
        if _SIGNALLED:  # what a signal's exception became inside a library (a C extension's ImportError)
            return _said_stopped()
        raise


def _said_stopped() -> int:
    print("vsl: terminated" if terminated() else "vsl: interrupted", file=sys.stderr)
    return _stopped(check.EXIT_INTERRUPTED)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    check.check_applicable(check.paths.verb_parser(parser, args.command), args)
    check.configure_logging(args.verbose, args.quiet)
    args.stdout = sys.stdout
    args.argv = list(argv) if argv is not None else sys.argv[1:]
    try:
        args.gate = check.paths.open_gate(parser, args)  # every path, before any work
        _temporary_folder()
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
    except BrokenPipeError:  # the reader of standard output went away (vsl tasks | head): stop, say nothing
        _quiet_stdout()
        return check.EXIT_BROKEN_PIPE
    except OSError as e:  # what the system refused where nothing of vsl's named it: a full disk, a limit
        from vsl.paths import system_error

        print(f"vsl: error: {system_error(e)}", file=sys.stderr)
        return check.EXIT_ERROR
    except MemoryError:
        print("vsl: error: out of memory", file=sys.stderr)
        return check.EXIT_ERROR


def _quiet_stdout() -> None:
    """Standard output to /dev/null, so that flushing it at exit does not fail a second time."""
    import os

    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
