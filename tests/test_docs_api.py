"""docs/api.md against the code: its Python blocks, run in order as one script next to a
demonstration the simulator records here, work without the simulator; every signature in a
heading is the code's; every name the packages export is on the page."""

import importlib
import inspect
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")


def page_script() -> str:
    return "\n".join(re.findall(r"```python\n(.*?)```", PAGE, re.S))


def resolve(dotted: str):
    """``vsl.LearnedTask.save`` -> the object, importing the longest module prefix."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


def written(sig: inspect.Signature) -> list[tuple[str, str | None]]:
    """Each parameter as the page writes it: ``*`` where the keyword-only ones start, and its
    default's repr (None where the page may write any placeholder: no short repr)."""
    out, star = [], False
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.KEYWORD_ONLY and not star:
            out.append(("*", None))
            star = True
        if p.default is p.empty:
            out.append((p.name, None))
        else:
            text = repr(p.default)
            out.append((p.name, text if len(text) <= 20 and "<" not in text else "..."))
    return out


def on_page(params: str) -> list[tuple[str, str | None]]:
    out = []
    for part in [p.strip() for p in params.split(",") if p.strip()]:
        name, _, default = part.partition("=")
        out.append((name, default or None))
    return out


HEADINGS = re.findall(r"^### `([\w.]+)\((.*)\)`$", PAGE, re.M)


def test_the_page_has_signatures_to_check():
    assert len(HEADINGS) >= 15


@pytest.mark.parametrize("name,params", HEADINGS, ids=[h[0] for h in HEADINGS])
def test_every_signature_in_a_heading_is_the_codes(name, params):
    code = written(inspect.signature(resolve(name)))
    page = on_page(params)
    assert [n for n, _ in page] == [n for n, _ in code], (name, page, code)
    for (n, shown), (_, actual) in zip(page, code):
        if actual != "...":  # a default with a short repr is written as it is
            assert shown == actual, (name, n, shown, actual)
        else:
            assert shown is not None, (name, n, "has a default")


def test_every_name_the_packages_export_is_on_the_page():
    import symbolic
    import vsl

    names = [f"vsl.{n}" for n in vsl.__all__] + [f"symbolic.{n}" for n in symbolic.__all__]
    assert not [n for n in names if f"`{n}" not in PAGE]


@pytest.fixture(scope="module")
def hanoi_folder(tmp_path_factory):
    from sim.experiments.episode import EpisodeConfig, demonstrate
    from sim.taskfile import load_task
    from vsl.learning.demonstration import save_demonstration

    folder = tmp_path_factory.mktemp("api-page")
    save_demonstration(folder / "hanoi-demo", demonstrate(load_task("tower-of-hanoi"), EpisodeConfig(seed=0)))
    return folder


def test_the_pages_examples_run_in_order_without_the_simulator(hanoi_folder):
    script = page_script() + textwrap.dedent("""
        import sys
        assert "pybullet" not in sys.modules and "sim" not in sys.modules, "the API reached the simulator"
        print("NO-SIMULATOR")
    """)
    r = subprocess.run([sys.executable, "-c", script], cwd=hanoi_folder, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    out = r.stdout
    assert "7 operations learned" in out
    assert "7 steps: (put-on " in out
    assert "error: no-such-folder: no such demonstration folder" in out
    # the robot of the page replayed all seven moves in both modes and believed them done
    assert "direct believes it done: True after 7 steps" in out
    assert "symbolic believes it done: True after 7 steps" in out
    assert "pyperplan" in out and "NO-SIMULATOR" in out
    assert (hanoi_folder / "hanoi-pddl" / "problem.pddl").is_file()
    assert (hanoi_folder / "hanoi-learned" / "learned.json").is_file()
