"""PDDL emission from the templates, reading back through unified-planning, template and file errors."""

from __future__ import annotations

import dataclasses
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

import pddl_templates
from symbolic import pddl
from symbolic.model import Domain, ModelError, PddlError, Predicate, Problem, Schema
from test_symbolic_core import HANOI, hanoi
from vsl.errors import VslError


@pytest.fixture()
def written(tmp_path):
    domain, problem = hanoi()
    return domain, problem, pddl.write_pddl(tmp_path / "pddl", domain, problem)


def test_domain_text_is_typed_strips():
    text = pddl.domain_text(HANOI)
    assert "(define (domain hanoi)" in text
    assert "(:requirements :strips :typing)" in text
    assert "place - object" in text and "disk base - place" in text
    assert "(on ?x - disk ?y - place)" in text
    assert ":parameters (?d - disk ?from - place ?to - place)" in text
    assert ":precondition (and (clear ?d) (clear ?to) (on ?d ?from) (smaller ?d ?to))" in text
    assert ":effect (and (clear ?from) (on ?d ?to) (not (clear ?to)) (not (on ?d ?from)))" in text
    assert "{" not in text and text.count("(") == text.count(")")


def test_problem_text_lists_typed_objects_and_sorted_atoms():
    _, problem = hanoi()
    text = pddl.problem_text(problem)
    assert "(define (problem hanoi-3)" in text and "(:domain hanoi)" in text
    assert "small - disk" in text and "base3 - base" in text
    init = text[text.index("(:init") : text.index("(:goal")]
    facts = [ln.strip().rstrip(")") + ")" for ln in init.splitlines()[1:] if ln.strip()]
    assert facts == sorted(facts) and len(facts) == len(problem.init)
    assert "(on large base3)" in text[text.index("(:goal") :]
    assert text.count("(") == text.count(")")


def test_emission_is_deterministic():
    domain, problem = hanoi()
    shuffled = dataclasses.replace(problem, init=frozenset(sorted(problem.init, reverse=True)))
    assert pddl.problem_text(shuffled) == pddl.problem_text(problem)
    assert pddl.domain_text(domain) == pddl.domain_text(HANOI)


def test_write_is_atomic_and_returns_both_paths(written, tmp_path):
    domain, problem, (dom, prob) = written
    assert (dom.name, prob.name) == ("domain.pddl", "problem.pddl")
    assert dom.read_text() == pddl.domain_text(domain)
    assert prob.read_text() == pddl.problem_text(problem)
    assert sorted(p.name for p in dom.parent.iterdir()) == ["domain.pddl", "problem.pddl"]


def test_write_refuses_a_problem_of_another_domain(tmp_path):
    domain, problem = hanoi()
    with pytest.raises(ModelError, match="is for domain 'blocks', not 'hanoi'"):
        pddl.write_pddl(tmp_path, domain, dataclasses.replace(problem, domain="blocks"))
    assert not list(tmp_path.iterdir())


def test_round_trip_through_unified_planning(written):
    domain, problem, paths = written
    up_problem = pddl.read_pddl(*paths)
    back_domain, back_problem = pddl.to_model(up_problem, domain_name="hanoi")
    assert back_domain.types == domain.types
    assert back_domain.predicates == domain.predicates
    assert back_domain.schemas == domain.schemas
    assert back_problem.objects == problem.objects
    assert back_problem.init == problem.init
    assert back_problem.goal == problem.goal
    assert (back_domain, back_problem) == (domain, problem)
    assert pddl.read_model(*paths) == (domain, problem)


def test_round_trip_without_domain_name_and_with_object_parameters(tmp_path):
    # a parameter typed "object" makes unified-planning declare an explicit object type
    domain = Domain(
        "lights",
        (("lamp", None), ("switch", None)),
        (Predicate("on", (("?x", "object"),)), Predicate("wired", (("?s", "switch"), ("?l", "lamp")))),
        (
            Schema(
                "flip",
                (("?s", "switch"), ("?l", "lamp")),
                frozenset({("wired", "?s", "?l")}),
                frozenset({("on", "?l"), ("on", "?s")}),
                frozenset(),
            ),
        ),
    )
    problem = Problem(
        "room", "lights", (("lamp1", "lamp"), ("s1", "switch")), frozenset({("wired", "s1", "lamp1")}),
        frozenset({("on", "lamp1")}),
    )
    paths = pddl.write_pddl(tmp_path, domain, problem)
    assert pddl.read_model(*paths) == (domain, problem)
    unnamed_domain, unnamed_problem = pddl.to_model(pddl.read_pddl(*paths))
    assert unnamed_domain.name == "room-domain" == unnamed_problem.domain
    assert unnamed_domain.types == domain.types


def test_empty_sections_are_left_out(tmp_path):
    domain = Domain("empty", (), (Predicate("lit"),), (Schema("go", (), frozenset(), frozenset({("lit",)}), frozenset()),))
    problem = Problem("dark", "empty", (), frozenset(), frozenset({("lit",)}))
    text = pddl.domain_text(domain)
    assert ":types" not in text and ":precondition (and)" in text
    assert ":objects" not in pddl.problem_text(problem)
    assert pddl.read_model(*pddl.write_pddl(tmp_path, domain, problem)) == (domain, problem)


def _translator_command(domain_path: Path, problem_path: Path, sas: Path) -> list[str] | None:
    if importlib.util.find_spec("fast_downward.translate") is not None:
        return [sys.executable, "-m", "fast_downward.translate", str(domain_path), str(problem_path),
                "--sas-file", str(sas)]
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is not None and spec.origin is not None:
        driver = Path(spec.origin).parent / "downward" / "fast-downward.py"
        if driver.is_file():
            return [sys.executable, str(driver), "--translate", "--sas-file", str(sas),
                    str(domain_path), str(problem_path)]
    return None


def test_fast_downward_translator_reads_the_files(written, tmp_path):
    _, _, (dom, prob) = written
    out = tmp_path / "translated"
    out.mkdir()
    sas = out / "output.sas"
    cmd = _translator_command(dom, prob, sas)
    if cmd is None:
        pytest.skip("Fast Downward's translator is not installed (neither fast_downward.translate nor up_fast_downward's driver)")
    run = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert sas.is_file()
    text = sas.read_text()
    assert text.startswith("begin_version") and "move small base1 base2" in text


# -- templates -----------------------------------------------------------------------


def _broken_copy(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = pddl_templates.template_text(name)
    assert old in text
    path = tmp_path / f"broken-{name}"
    path.write_text(text.replace(old, new, 1))
    return path


def _line_of(path: Path, needle: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if needle in ln)


def test_template_with_missing_placeholder(tmp_path):
    broken = _broken_copy(tmp_path, "domain.pddl", "{actions})", ")")
    with pytest.raises(PddlError, match=rf"^{broken}: placeholder\(s\) \{{actions\}} missing"):
        pddl.domain_text(HANOI, template=broken)


def test_template_with_unclosed_parenthesis(tmp_path):
    text = pddl_templates.template_text("domain.pddl").rstrip()
    assert text.endswith(")")
    broken = tmp_path / "broken-domain.pddl"
    broken.write_text(text[:-1] + "\n")  # the last ')' is gone
    opened = _line_of(broken, "(define")
    with pytest.raises(PddlError, match=rf"^{broken}, line {opened}: '\(' is never closed"):
        pddl.domain_text(HANOI, template=broken)


def test_template_with_extra_closing_parenthesis(tmp_path):
    broken = _broken_copy(tmp_path, "problem.pddl", "(:domain {domain_name})", "(:domain {domain_name}))")
    line = _line_of(broken, "(:domain")
    opened = _line_of(broken, "(define")
    with pytest.raises(
        PddlError, match=rf"^{broken}, line {line}: '\)' closes the '\(' of line {opened} too early, text follows on line {line + 1}"
    ):
        pddl.problem_text(hanoi()[1], template=broken)
    broken = _broken_copy(tmp_path, "problem.pddl", "(define (problem", ") (define (problem")
    with pytest.raises(PddlError, match=rf"^{broken}, line {opened}: '\)' closes nothing"):
        pddl.problem_text(hanoi()[1], template=broken)


def test_template_with_unknown_or_commented_placeholder(tmp_path):
    broken = _broken_copy(tmp_path, "problem.pddl", "{init}", "{initial}")
    with pytest.raises(PddlError, match=rf"^{broken}, line {_line_of(broken, '{initial}')}: unknown placeholder \{{initial\}}"):
        pddl.problem_text(hanoi()[1], template=broken)
    broken = _broken_copy(tmp_path, "problem.pddl", "    {goal})))", "    ))) ; {goal}")
    with pytest.raises(PddlError, match=rf"line {_line_of(broken, '; {goal}')}: placeholder \{{goal\}} is inside a comment"):
        pddl.problem_text(hanoi()[1], template=broken)


def test_an_edited_template_is_used(tmp_path):
    domain, problem = hanoi()
    edited = _broken_copy(tmp_path, "domain.pddl", "(:types\n    {types})", "(:types {types}) ; our hierarchy")
    text = pddl.domain_text(domain, template=edited)
    assert "(:types place - object\n  disk base - place)\n" in text
    assert "our hierarchy" not in text and ";" not in text  # the template's comments stay in the template
    folder = tmp_path / "out"
    paths = pddl.write_pddl(folder, domain, problem, domain_template=edited)
    assert paths[0].read_text() == text
    assert pddl.read_model(*paths) == (domain, problem)


def test_package_templates_are_valid():
    for name in pddl_templates.NAMES:
        text, where = pddl_templates.template_source(name)
        pddl.check_template(name, text, where)
        assert where.endswith(name)


def test_missing_template_file(tmp_path):
    with pytest.raises(PddlError, match="cannot read the domain.pddl template"):
        pddl.domain_text(HANOI, template=tmp_path / "nope.pddl")


# -- files unified-planning cannot read ----------------------------------------------


def test_unparsable_domain_file_is_named(written):
    _, _, (dom, prob) = written
    dom.write_text(dom.read_text().replace(":parameters (", ":parameters ((", 1))
    with pytest.raises(PddlError) as info:
        pddl.read_pddl(dom, prob)
    message = str(info.value)
    line = next(n for n, text in enumerate(dom.read_text().splitlines(), 1) if ":parameters ((" in text)
    assert message.startswith(f"{dom}:{line}: unified-planning cannot read it: ")  # the line pyparsing stopped at
    assert "\n" not in message
    assert isinstance(info.value, VslError)


def test_unparsable_problem_file_is_named(written):
    _, _, (dom, prob) = written
    prob.write_text(prob.read_text().replace("small - disk", "small - plate"))
    with pytest.raises(PddlError, match=rf"^{prob}: unified-planning cannot read it: .*plate"):
        pddl.read_pddl(dom, prob)


def test_missing_pddl_file(written, tmp_path):
    _, _, (dom, _) = written
    with pytest.raises(PddlError, match="PDDL file is missing"):
        pddl.read_pddl(dom, tmp_path / "absent.pddl")
