"""Every commit hash the docs cite exists in `git log` (issue 25: the docs once cited a commit
that was never in history). A cited hash is a word of 7-40 hex digits with at least one digit
and one letter a-f: in backticks (optionally with ``-dirty``), after "at" / "commit", or
standing alone in the text ("code 1c8d669", a table cell) -- the docs cite commits all these
ways. Not taken for a hash: numbers (`1000000`), words (`facade`), longer hex (a SHA-256),
hex inside a path, URL, anchor or ``0x`` literal, and hex after a digest's name (sha256,
md5, digest, key: a file's or a run's hash, not a commit). Skipped outside a git checkout
(an sdist has no history) and in a shallow clone."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WORD = re.compile(r"(?<![0-9a-zA-Z_./#@:=+-])([0-9a-f]{7,40})(?![0-9a-zA-Z_+]|\.[0-9a-zA-Z])", re.I)
DIGEST = re.compile(r"(sha-?\d*|md5|digest|key|hash of)\W{0,3}$", re.I)


def cited(text: str) -> set[str]:
    """The commit hashes ``text`` cites (lower case)."""
    found = set()
    for m in WORD.finditer(text):
        h = m.group(1)
        if not (re.search(r"\d", h) and re.search(r"[a-f]", h, re.I)):
            continue
        if DIGEST.search(text[max(0, m.start() - 12) : m.start()]):
            continue
        found.add(h.lower())
    return found


def _history() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    git = ["git", "-C", str(ROOT)]
    shallow = subprocess.run([*git, "rev-parse", "--is-shallow-repository"], capture_output=True)
    if shallow.stdout.strip() == b"true":
        pytest.skip("a shallow clone: its history is cut")
    out = subprocess.run([*git, "log", "--format=%H"], capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("git log failed: " + out.stderr.strip()[:200])
    return out.stdout.split()


def test_cited_finds_hashes_and_leaves_other_hex_alone() -> None:
    text = (
        "at 90815e4 and 330163f, `22797fc`, `1c8d669-dirty`, commit a4bd286, "
        "| 3E08B67 | code 0f5dfe1 / e39c80f.\n"
        "Not: `1000000`, `facade`, `" + "ab12" * 16 + "`, 0x1f2e3d4c, at 4000 slots, "
        "#a1b2c3d4, docs/a1b2c3d.md, https://x.org/b2c3d4e5, key=c3d4e5f6, "
        "sha256 d4e5f6a7b8, SHA-256: e5f6a7b8c9, digest f6a7b8c9d0, 1e5 7.89e-29"
    )
    assert cited(text) == {
        "90815e4", "330163f", "22797fc", "1c8d669", "a4bd286", "3e08b67", "0f5dfe1", "e39c80f"
    }  # fmt: skip


def test_every_commit_the_docs_cite_is_in_git_log() -> None:
    history = _history()
    pages = sorted((ROOT / "docs").glob("*.md")) + sorted((ROOT / "docs/results").glob("*.md"))
    missing = {
        f"{page.relative_to(ROOT)}: {h}"
        for page in pages
        for h in cited(page.read_text())
        if not any(full.startswith(h) for full in history)
    }
    assert not missing, sorted(missing)
