"""docs/README.md links every page of docs/, and every link in docs/ leads to a file that exists
(or to a page that ``vsl report`` writes from a study folder)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Pages written by ``vsl report DIR --doc docs/NAME`` from a study folder, not kept by hand.
GENERATED = {"results.md"}


def links(page: Path) -> list[str]:
    return [t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", page.read_text(encoding="utf-8"))
            if not t.startswith(("http:", "https:", "#"))]


def test_the_index_links_every_page():
    index = set(links(DOCS / "README.md"))
    pages = {p.name for p in DOCS.glob("*.md") if p.name != "README.md"}
    assert {"task-files.md", "demonstration-folder.md", "api.md"} <= pages
    assert not sorted(pages - index)


def test_every_link_in_docs_leads_somewhere():
    broken = [f"{page.name}: {t}" for page in DOCS.glob("*.md") for t in links(page)
              if t and not (page.parent / t).exists() and t not in GENERATED]
    assert not broken
