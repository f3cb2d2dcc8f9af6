"""The readers' corpus: task files, demonstration manifests, calibrations and PDDL files, each
mutated many ways and handed to the library's readers directly (the verbs meet the same readers
in :mod:`sweep`, by class). Every one must end in a :class:`vsl.VslError` (the CLI's one line)
or be accepted; none in another exception.

``python -m pytest -m slow tests/test_readers_corpus.py -s`` prints the counts."""

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vsl.errors import VslError

ROOT = Path(__file__).resolve().parents[1]
WEIRD = [None, True, -1, 0, 1e400, -1e400, float("nan"), 10 ** 400, "", "x", [], [[1]], {}, {"a": 1}, [None],
         "../../etc/passwd", "\x00", 3.5, [1, 2], ["a", "b", "c", "d"]]


def _toml_value(v):
    if v is None:
        return None
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        parts = [_toml_value(x) for x in v]
        return None if None in parts else "[" + ", ".join(parts) + "]"
    if isinstance(v, dict):
        parts = [f"{k} = {_toml_value(x)}" for k, x in v.items()]
        return "{ " + ", ".join(parts) + " }"
    return None


def task_file_cases():
    """Each built-in task file with one value line replaced by each weird value, or deleted."""
    for path in sorted((ROOT / "sim" / "tasks").glob("*.toml")):
        lines = path.read_text().splitlines()
        for k, line in enumerate(lines):
            if "=" not in line or line.lstrip().startswith(("#", "[")) or line.startswith(" "):
                continue
            key = line.split("=", 1)[0].strip()
            yield f"{path.name}:{k + 1} deleted", "\n".join(lines[:k] + lines[k + 1:])
            for v in WEIRD[:12]:
                text = _toml_value(v)
                if text is not None:
                    yield f"{path.name}:{k + 1} {key} = {text[:20]}", "\n".join(
                        lines[:k] + [f"{key} = {text}"] + lines[k + 1:])


def manifest_cases(manifest: dict):
    """A demonstration manifest with one key at a time replaced by each weird value or removed."""
    paths = [("format",), ("calibration",), ("calibration", "image_points"), ("calibration", "table_points"),
             ("calibration", "intrinsics"), ("calibration", "intrinsics", "fx"), ("calibration", "intrinsics", "width"),
             ("operations",), ("operations", 0), ("operations", 0, "pre"), ("operations", 0, "post_depth"),
             ("depth_unit",), ("source",)]
    for where in paths:
        for v in [*WEIRD, "remove"]:
            m = copy.deepcopy(manifest)
            node = m
            for key in where[:-1]:
                node = node[key]
            if v == "remove":
                if isinstance(node, dict):
                    node.pop(where[-1], None)
                else:
                    del node[where[-1]]
            else:
                node[where[-1]] = v
            yield f"{'.'.join(map(str, where))} = {str(v)[:20]}", m


PDDL_DOMAIN = """(define (domain d) (:requirements :strips :typing) (:types block)
 (:predicates (on ?x - block ?y - block) (clear ?x - block))
 (:action move :parameters (?x - block ?y - block)
  :precondition (and (clear ?x) (clear ?y)) :effect (and (on ?x ?y) (not (clear ?y)))))"""
PDDL_PROBLEM = """(define (problem p) (:domain d) (:objects a b - block)
 (:init (clear a) (clear b)) (:goal (on a b)))"""


def pddl_cases():
    """The domain and problem with a token deleted, doubled or replaced, and constructs not supported."""
    for which, text in (("domain", PDDL_DOMAIN), ("problem", PDDL_PROBLEM)):
        tokens = text.replace("(", " ( ").replace(")", " ) ").split()
        for k in range(0, len(tokens), 3):
            for change in ("drop", "double", "junk"):
                t = list(tokens)
                if change == "drop":
                    del t[k]
                elif change == "double":
                    t.insert(k, t[k])
                else:
                    t[k] = "(either"
                yield f"{which} token {k} {change}", which, " ".join(t)


def run_case(fn):
    try:
        fn()
    except VslError:
        return "refused"
    except Exception as e:  # anything else is a traceback for a user
        return f"{type(e).__name__}: {e}"
    return "accepted"


def sweep(tmp: Path) -> dict:
    from sim.experiments.episode import EpisodeConfig, demonstrate
    from sim.taskfile import load_task, parse_task
    from symbolic.pddl import read_model
    from vsl.learning.demonstration import load_demonstration, save_demonstration

    results: dict[str, str] = {}
    for name, text in task_file_cases():
        results[f"task {name}"] = run_case(lambda: parse_task(text, name))
    folder = tmp / "demo"
    save_demonstration(folder, demonstrate(load_task("alphabet-ordering"), EpisodeConfig(seed=0)))
    manifest = json.loads((folder / "demo.json").read_text())
    for name, m in manifest_cases(manifest):
        (folder / "demo.json").write_text(json.dumps(m))
        results[f"demo {name}"] = run_case(lambda: load_demonstration(folder))
    for name, which, text in pddl_cases():
        d, p = tmp / "d.pddl", tmp / "p.pddl"
        d.write_text(text if which == "domain" else PDDL_DOMAIN)
        p.write_text(text if which == "problem" else PDDL_PROBLEM)
        results[f"pddl {name}"] = run_case(lambda: read_model(d, p))
    return results


def cli_cases():
    return [["run", "tower-of-hanoi", "--seed", v] for v in ("-1", "1e3", "nan", "", "9" * 30)] + \
        [["compare", "tower-of-hanoi", "--seeds", v] for v in ("0", "-2", "x")] + \
        [["plan", "a", "b", "--timeout", v] for v in ("nan", "inf", "-1", "0", "1e400")] + \
        [["bench", "arm", "--trials", v] for v in ("0", "-1", "1.5")] + \
        [["demo", "tower-of-hanoi", "--out", "x", "--resolution", v] for v in ("0x0", "99999x2", "axb", "640")] + \
        [["learn", "/nonexistent"], ["pddl", "/nonexistent", "--world", "/nonexistent.png"], ["tasks", "extra"],
         ["run", "no-such-task"], ["compare", "--all", "tower-of-hanoi"], ["plan", "/dev/null", "/dev/null"]]


@pytest.mark.slow
def test_no_bad_input_ends_in_a_traceback(tmp_path):
    results = sweep(tmp_path)
    vsl = [str(Path(sys.executable).parent / "vsl")]
    for args in cli_cases():
        r = subprocess.run(vsl + args, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
        ok = r.returncode in (1, 2) and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
        results["cli " + " ".join(args)] = "refused" if ok else f"exit {r.returncode}: {r.stderr[-300:]}"
    crashes = {k: v for k, v in results.items() if v not in ("refused", "accepted")}
    counts = {kind: sum(v == kind for v in results.values()) for kind in ("refused", "accepted")}
    print(f"\nsweep: {len(results)} bad inputs, {counts['refused']} refused with a VslError, "
          f"{counts['accepted']} accepted, {len(crashes)} tracebacks")
    for k, v in list(crashes.items())[:40]:
        print(f"  {k}: {v[:160]}")
    assert not crashes
