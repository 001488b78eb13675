"""The documents' cross-references resolve: links to files (and headings), cited file names.

Checked: README.md, bags/README.md and every docs/**/*.md. A relative link ``[text](path)`` or
``[text](path#anchor)`` must name an existing file or folder (relative to the document), and an
anchor must be a heading of the target (GitHub's heading ids). A cited file name in capitals
(``ARCHITECTURE.md``, ``STYLE.md``) must be a file of the repository, in docs and in code.
"""

from __future__ import annotations

import re
import unicodedata
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = sorted([ROOT / "README.md", ROOT / "bags" / "README.md", *(ROOT / "docs").rglob("*.md")])
CODE = sorted(p for p in (ROOT / "src").rglob("*.py") if "ros2_ws" not in p.parts)
LINK = re.compile(r"!?\[[^\]]*\]\(\s*([^)\s]+)(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
CITED_DOC = re.compile(r"\b([A-Z][A-Z_]+\.md)\b")


def _prose(text: str) -> str:
    """The text without fenced code blocks (their brackets are code, not links)."""
    return FENCE.sub("", text)


def heading_ids(path: Path) -> set[str]:
    """The ids GitHub gives the headings of a markdown file (``## A b`` -> ``a-b``)."""
    seen: Counter[str] = Counter()
    ids = set()
    for line in _prose(path.read_text("utf-8")).splitlines():
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m[1])  # a link in a heading: its text
        slug = "".join(
            c
            for c in unicodedata.normalize("NFC", text.lower())
            if c.isalnum() or c in " -_" or unicodedata.category(c).startswith("M")
        ).replace(" ", "-")
        ids.add(slug if not seen[slug] else f"{slug}-{seen[slug]}")
        seen[slug] += 1
    return ids


def relative_links(path: Path) -> list[str]:
    """The relative link targets of a markdown file (no URLs, no same-page anchors)."""
    return [
        t
        for t in LINK.findall(_prose(path.read_text("utf-8")))
        if not re.match(r"[a-z][a-z0-9+.-]*:", t) and not t.startswith("#")
    ]


def broken_links(path: Path) -> list[str]:
    out = []
    for target in relative_links(path):
        file, _, anchor = target.partition("#")
        where = (path.parent / file).resolve()
        if not where.exists():
            out.append(f"{target}: no such file")
        elif anchor and where.suffix == ".md" and anchor not in heading_ids(where):
            out.append(f"{target}: no heading #{anchor} in {where.name}")
    return out


def test_there_are_documents_to_check():
    assert len(DOCS) > 20
    assert sum(len(relative_links(p)) for p in DOCS) > 50


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(doc):
    assert broken_links(doc) == []


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_docs_are_organised_by_topic(doc):
    """docs/ holds only README.md (the index) and the design/, results/, howto/ folders."""
    rel = doc.relative_to(ROOT)
    if rel.parts[0] == "docs":
        assert rel == Path("docs/README.md") or rel.parts[1] in {"design", "results", "howto"}


def test_the_index_links_every_document():
    index = ROOT / "docs" / "README.md"
    linked = {(index.parent / t.partition("#")[0]).resolve() for t in relative_links(index)}
    missing = [p for p in DOCS if "docs" in p.relative_to(ROOT).parts[:1] and p != index]
    assert sorted(str(p.relative_to(ROOT)) for p in missing if p not in linked) == []


def _cited_missing(path: Path) -> list[str]:
    names = set(CITED_DOC.findall(path.read_text("utf-8")))
    return sorted(n for n in names if not list(ROOT.glob(n)) and not (path.parent / n).exists())


@pytest.mark.parametrize("files", [DOCS, CODE], ids=["docs", "code"])
def test_no_citation_of_a_file_the_repository_lacks(files):
    cited = {str(p.relative_to(ROOT)): _cited_missing(p) for p in files}
    assert {k: v for k, v in cited.items() if v} == {}


def test_the_checks_catch_what_they_should(tmp_path):
    """The checkers themselves, on a small document set."""
    (tmp_path / "a.md").write_text("# Top\n## Two words, `code` (x)\n", "utf-8")
    (tmp_path / "b.md").write_text(
        "[ok](a.md) [ok](a.md#two-words-code-x) [bad](a.md#nope) [gone](c.md) "
        "[web](https://x.org/y.md) [here](#top)\n```\n[code](not-a-link.md)\n```\n"
        "See ARCHITECTURE.md.\n",
        "utf-8",
    )
    assert heading_ids(tmp_path / "a.md") == {"top", "two-words-code-x"}
    assert broken_links(tmp_path / "b.md") == [
        "a.md#nope: no heading #nope in a.md",
        "c.md: no such file",
    ]
    assert _cited_missing(tmp_path / "b.md") == ["ARCHITECTURE.md"]
