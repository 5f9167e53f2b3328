"""The README is the front door and ``docs/`` holds the rest: every page is reachable from
the README or the docs index, and every relative link of either resolves, anchors included."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from thesis_lib.foundation.paths import REPO_ROOT

README = REPO_ROOT / "README.md"
DOCS = REPO_ROOT / "docs"
PAGES = [README, *sorted(DOCS.glob("*.md"))]
#: The README stays a front page: what the workbook found, two commands, the notebooks and
#: the map of the code. Everything else goes to a page in docs/.
README_MAX_BYTES = 12 * 1024
#: The README's sections, in the order a newcomer needs them.
README_SECTIONS = ("What it found", "Two commands", "Opening a notebook", "Layout")


def _prose(text: str) -> str:
    """``text`` without fenced code blocks and inline code, where a ``](`` is no link."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def _links(page: Path) -> list[str]:
    return re.findall(r"\]\(([^)\s]+)\)", _prose(page.read_text()))


def _slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to ``-``."""
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    """The anchors of ``page``'s headings."""
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
    return {_slug(h) for h in re.findall(r"^#{1,6} +(.+?) *#*$", text, flags=re.M)}


def _local(page: Path) -> list[tuple[str, Path, str]]:
    """``page``'s links inside the repository: (as written, the path, the anchor)."""
    out = []
    for link in _links(page):
        url = urlparse(link)
        if url.scheme or url.netloc:
            continue  # an address outside
        target = (page.parent / unquote(url.path)).resolve() if url.path else page
        out.append((link, target, url.fragment))
    return out


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO_ROOT)))
def test_every_relative_link_resolves(page):
    broken = []
    for link, target, anchor in _local(page):
        if not target.exists():
            broken.append(f"{link}: no such file")
        elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
            broken.append(f"{link}: no heading #{anchor}")
    assert broken == []


def test_every_docs_page_is_linked_from_the_readme_or_the_index():
    linked = {target for page in (README, DOCS / "README.md") for _, target, _ in _local(page)}
    unlinked = [p.name for p in DOCS.glob("*.md") if p.resolve() not in linked
                and p.name != "README.md"]
    assert (DOCS / "README.md").resolve() in linked, "the README does not link docs/README.md"
    assert unlinked == [], "link these from README.md or docs/README.md"


def test_the_readme_is_a_front_door():
    text = README.read_text()
    assert len(text.encode()) <= README_MAX_BYTES, (
        f"README.md is {len(text.encode()):,} bytes: move a topic to docs/")
    heads = re.findall(r"^## +(.+)$", _prose(text), flags=re.M)
    assert [h for h in heads if h in README_SECTIONS] == list(README_SECTIONS)
    assert heads[0] == README_SECTIONS[0], "what the workbook found comes first"


def test_the_anchor_rule_is_githubs():
    assert [_slug(h) for h in ("What it found", "Estimated by `--plan`", "torch without CUDA",
                               "tables_7_3_7_4")] == [
        "what-it-found", "estimated-by---plan", "torch-without-cuda", "tables_7_3_7_4"]
