"""The README stays a front page, and no relative link in it or in docs/ points at nothing.

Links are checked as GitHub renders them: a relative path must name a file or folder of the tree
(relative to the page that holds it), and a ``#anchor`` must match a heading of the target page
by GitHub's slug rule. External links (http, https, mailto) are not fetched. Fenced code blocks
and inline code are not Markdown, so links and headings inside them are skipped.
"""

import re
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
CHANGELOG = ROOT / "CHANGELOG.md"
# Issue 21: a front page of about 200 lines, 220 at most.
README_MAX_LINES = 220

PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^\s*(```|~~~)")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
INLINE_CODE = re.compile(r"(`+)(.+?)\1")
# [text](target "title") and ![alt](target); the text may hold one level of brackets (images
# inside links).
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"""<(?:a|img)\b[^>]*?\b(?:href|src)\s*=\s*["']([^"']+)["']""", re.I)
EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)  # http:, https:, mailto: ...


def heading_text(raw: str) -> str:
    """A heading as GitHub renders it: code spans keep their text, links their label."""
    text = INLINE_CODE.sub(lambda m: m.group(2), raw)
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    return text.replace("*", "")


def slug(text: str) -> str:
    """GitHub's anchor for a heading: lowercase, punctuation dropped except hyphens (letters,
    digits and underscores stay), each space a hyphen."""
    return re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every anchor of a page's headings; a repeated heading gets -1, -2 ... as on GitHub."""
    seen: dict[str, int] = {}
    found = set()
    in_fence = False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            in_fence = not in_fence
            continue
        match = None if in_fence else HEADING.match(line)
        if not match:
            continue
        base = slug(heading_text(match.group(2)))
        count = seen.get(base, 0)
        seen[base] = count + 1
        found.add(base if count == 0 else f"{base}-{count}")
    return found


def markdown_lines(text: str) -> list[str | None]:
    """One entry per line of a page: None inside a fenced code block, else the line with its
    inline code blanked out, so that a problem can name its line."""
    lines: list[str | None] = []
    in_fence = False
    for line in text.splitlines():
        if FENCE.match(line):
            in_fence = not in_fence
            lines.append(None)
        else:
            lines.append(None if in_fence else INLINE_CODE.sub(" ", line))
    return lines


def links(page: Path) -> list[tuple[int, str]]:
    """(line number, target) of every link and image on a page, outside code."""
    found = []
    for number, line in enumerate(markdown_lines(page.read_text(encoding="utf-8")), start=1):
        if line is not None:
            for pattern in (LINK, HTML_LINK):
                found.extend((number, target) for target in pattern.findall(line))
    return found


def link_problem(page: Path, target: str) -> str | None:
    """Why a link's target does not resolve, or None when it does (or is external)."""
    if not target or EXTERNAL.match(target):
        return None
    path_part, _, anchor = target.partition("#")
    destination = (page.parent / unquote(path_part)).resolve() if path_part else page
    if not destination.exists():
        return f"{destination} does not exist"
    if anchor and destination.suffix == ".md":
        if unquote(anchor).lower() not in anchors(destination):
            return f"no heading in {destination.name} gives #{anchor}"
    return None


def test_the_readme_is_a_front_page_of_at_most_220_lines():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, (
        f"README.md has {len(lines)} lines; move detail to docs/ (at most {README_MAX_LINES})"
    )


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_relative_link_and_anchor_resolves(page):
    problems = [
        f"{page.relative_to(ROOT)}:{number}: ({target}) {problem}"
        for number, target in links(page)
        if (problem := link_problem(page, target))
    ]
    assert not problems, "\n".join(problems)


def test_the_readme_shows_one_picture_that_exists():
    images = [target for _, target in links(README) if target.endswith((".png", ".jpg", ".svg"))]
    assert images, "the front page shows a screenshot"
    for image in images:
        assert (ROOT / image).is_file(), image


@pytest.mark.parametrize(
    ("heading", "expected"),
    [
        ("The two commands", "the-two-commands"),
        ("The study's stimuli as files", "the-studys-stimuli-as-files"),
        ("The demo (`make demo`)", "the-demo-make-demo"),
        (
            "2026-12-18: issue 20 (viewing evidence, faster suite)",
            "2026-12-18-issue-20-viewing-evidence-faster-suite",
        ),
        (
            "Where a frame's time goes (225 frames, 480 px, CPU seconds per thread)",
            "where-a-frames-time-goes-225-frames-480-px-cpu-seconds-per-thread",
        ),
        ("The colour read-back (`_read_color_only`)", "the-colour-read-back-_read_color_only"),
        ("I want to…", "i-want-to"),
    ],
)
def test_slugs_follow_githubs_rule(heading, expected):
    assert slug(heading_text(heading)) == expected


def test_a_repeated_heading_gets_a_numbered_anchor(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "# Figures\n\n## Figures\n\n```\n# Figures\n```\n\n### Figures\n", encoding="utf-8"
    )
    assert anchors(page) == {"figures", "figures-1", "figures-2"}


def test_a_broken_link_and_a_broken_anchor_are_reported(tmp_path):
    (tmp_path / "other.md").write_text("# Other page\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text("# Here\n", encoding="utf-8")
    assert link_problem(page, "other.md#other-page") is None
    assert link_problem(page, "#here") is None
    assert link_problem(page, "https://example.org/missing") is None
    assert "does not exist" in link_problem(page, "missing.md")
    assert "#nowhere" in link_problem(page, "other.md#nowhere")
    assert "#nowhere" in link_problem(page, "#nowhere")


def test_links_inside_code_are_not_links(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "Run `[--size 480](x)` or\n\n```sh\n[a](missing.md)\n```\n\n[real](page.md)\n",
        encoding="utf-8",
    )
    assert [target for _, target in links(page)] == ["page.md"]


def release_sections(changelog: str) -> dict[str, str]:
    """Each ``## `` section of the changelog (a release, or Unreleased) by its heading."""
    sections: dict[str, list[str]] = {}
    current = None
    for line in changelog.splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            sections[current] = []
        elif current is not None:
            sections[current].append(line)
    return {name: "\n".join(lines) for name, lines in sections.items()}


def test_the_changelog_has_one_added_section_at_most_per_release():
    sections = release_sections(CHANGELOG.read_text(encoding="utf-8"))
    assert "[Unreleased]" in sections
    repeated = {
        name: count
        for name, body in sections.items()
        if (count := sum(line.strip() == "### Added" for line in body.splitlines())) > 1
    }
    assert not repeated, f"releases with more than one '### Added': {repeated}"
