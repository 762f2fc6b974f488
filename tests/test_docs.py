"""The docs a user reads hold no history, and no relative link points nowhere.

- README.md, docs/README.md, the user guide pages and the reference pages but the generated
  results.md: no date (YYYY-MM-DD), no commit hash, no reference to an issue ("issue 12",
  "#12"). Dated history belongs in docs/notes/ and CHANGELOG.md.
- README.md, CHANGELOG.md, docs/*.md and docs/notes/*.md: every relative markdown link names a
  file that exists, and an anchor that one of its headings gives (GitHub's slugs).
  docs/results.md is written by ``make paper``: its links are checked, its dates and hashes are not.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ("data", "training", "imitation", "registry", "ui", "robustness")
REFERENCE = ("components", "expert", "benchmarks", "protocol")  # and results.md, written by make paper
NO_HISTORY = [ROOT / "README.md", ROOT / "docs" / "README.md", *(ROOT / "docs" / f"{g}.md" for g in GUIDE + REFERENCE)]
LINKED = sorted({ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").glob("*.md"),
                 *(ROOT / "docs" / "notes").glob("*.md")})

DATE = re.compile(r"\b\d{4}-\d{2}-\d{2}\b")
HEX = re.compile(r"(?<![\w.-])[0-9a-f]{7,40}(?![\w-])")
ISSUE = re.compile(r"\bissues?\s+#?\d+\b|(?<![\w&/#])#\d+\b", re.IGNORECASE)
LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~)")


def history_marks(text: str) -> list[str]:
    """Dates, commit hashes and issue references in ``text``."""
    hashes = [h for h in HEX.findall(text) if re.search(r"\d", h) and re.search(r"[a-f]", h)]
    return DATE.findall(text) + hashes + ISSUE.findall(text)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: links reduced to their text, lower case, punctuation dropped,
    spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """The anchors of a markdown file's headings (outside code fences), duplicates numbered."""
    seen: dict[str, int] = {}
    out = set()
    fenced = False
    for line in path.read_text().splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        m = None if fenced else re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            s = slug(m.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            out.add(s if n == 0 else f"{s}-{n}")
    return out


def prose(text: str) -> str:
    """``text`` without its fenced code blocks (a shell comment such as ``# 12 steps`` is no link)."""
    return re.sub(r"^(```|~~~).*?^\1[^\n]*$", "", text, flags=re.S | re.M)


def broken_links(path: Path) -> list[str]:
    """The relative links of ``path`` whose file or anchor is missing."""
    bad = []
    for target in LINK.findall(prose(path.read_text())):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        if not dest.exists():
            bad.append(f"{target} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{target} (no such heading in {dest.name})")
    return bad


def sentences(text: str) -> list[int]:
    """Word counts of the prose sentences of a markdown text: code blocks, tables, headings,
    HTML comments and link targets left out; a list item or a blank line ends one too."""
    text = re.sub(r"<!--.*?-->", "", prose(text), flags=re.S)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith(("|", "#", "!["))]
    body = "\n".join(lines)
    body = re.sub(r"\]\([^)]*\)", "]", body)                                # [text](target) -> [text]
    body = re.sub(r"^\s*[-*]\s+", "\n\n", body, flags=re.M)                   # list items
    parts = re.split(r"(?<=[.!?])\s+(?=[A-Z`(\[*])|\n\s*\n", body)
    return [n for n in (len(p.split()) for p in parts) if n > 0]


def test_the_readme_is_a_landing_page():
    """At most 150 lines, and short sentences (median at most 16 words)."""
    text = (ROOT / "README.md").read_text()
    counts = sorted(sentences(text))
    assert len(text.splitlines()) <= 150
    assert counts[len(counts) // 2] <= 16, counts


def test_sentences_are_counted_in_prose_only():
    text = "# A title here\n\nOne two three. Four five.\n\n```bash\nnot counted at all\n```\n| a | b |\n- six seven\n"
    assert sentences(text) == [3, 2, 2]


def test_the_marks_are_found_and_ordinary_text_is_not():
    assert history_marks("measured 2026-12-18 at commit `5fc261f`, see issue 12 and #7") == [
        "2026-12-18", "5fc261f", "issue 12", "#7"]
    assert history_marks("32000 steps, 1e-5, `0xff`, seeds 0-2, a defaced file, [x](a.md#1-the-crops)") == []


def test_a_missing_file_or_anchor_is_found(tmp_path):
    (tmp_path / "a.md").write_text("# A page\n\n## Its `make all` step (2 min)\n\n```\n# not a heading\n```\n")
    page = tmp_path / "b.md"
    page.write_text("[ok](a.md#its-make-all-step-2-min) [top](a.md) [web](https://x.org/y#z) [self](#b)\n"
                    "[gone](c.md) [bad](a.md#not-a-heading) ![img](a.md)\n\n# B\n")
    assert broken_links(page) == ["c.md (no such file)", "a.md#not-a-heading (no such heading in a.md)"]


@pytest.mark.parametrize("path", NO_HISTORY, ids=lambda p: str(p.relative_to(ROOT)))
def test_readme_guide_and_reference_pages_hold_no_dates_hashes_or_issue_references(path):
    assert path.exists(), path
    assert history_marks(path.read_text()) == []


@pytest.mark.parametrize("path", LINKED, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_to_files_and_headings_that_exist(path):
    assert broken_links(path) == []
