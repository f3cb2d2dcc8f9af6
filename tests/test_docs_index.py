"""docs/README.md links every page of docs/, and every link in docs/ and the README leads to a file that exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def links(page: Path) -> list[str]:
    return [t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", page.read_text(encoding="utf-8"))
            if not t.startswith(("http:", "https:", "#"))]


def test_the_index_links_every_page():
    index = set(links(DOCS / "README.md"))
    pages = {p.name for p in DOCS.glob("*.md") if p.name != "README.md"}
    assert pages and not sorted(pages - index)


def test_every_link_in_docs_and_the_readme_leads_somewhere():
    pages = [*DOCS.glob("*.md"), ROOT / "README.md"]
    broken = [f"{page.name}: {t}" for page in pages for t in links(page) if t and not (page.parent / t).exists()]
    assert not broken


def test_the_layout_page_lists_every_module_and_no_other():
    import re

    listed = re.findall(r"^- `([^`]+\.py)`", (DOCS / "layout.md").read_text(encoding="utf-8"), re.M)
    modules = sorted(str(p.relative_to(ROOT)) for pkg in ("vsl", "symbolic", "sim", "pddl_templates")
                     for p in (ROOT / pkg).rglob("*.py"))
    assert len(listed) == len(set(listed))
    assert sorted(set(modules) - set(listed)) == [] and sorted(set(listed) - set(modules)) == []
