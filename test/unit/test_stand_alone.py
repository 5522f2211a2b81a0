"""The repository stands on its own: no tracked file points outside it.

No file that git tracks may name the shared folder beside the worktrees (by a relative or an
absolute path), the reading notes kept there, or refer to "the" note as a source: the repo's
own account of every equation is docs/equations.md, and code cites a section of it or the
paper's equation number. The forbidden spellings are assembled below, so that this file does
not match itself.
"""
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = "shared"
FORBIDDEN = {
    "relative path to the shared folder": re.compile(re.escape("../" + SHARED)),
    "absolute path to the shared folder": re.compile(re.escape("/work/" + SHARED)),
    "the reading notes' file name": re.compile(re.escape("paper" + "-reading")),
    "a citation of a note as the source": re.compile(r"\bthe\s+" + "note" + r"\b", re.IGNORECASE),
}


def offending_lines(text: str) -> list:
    """(line number, what, line) of every forbidden mention in a text."""
    found = []
    for what, pattern in FORBIDDEN.items():
        for match in pattern.finditer(text):
            line_no = text.count("\n", 0, match.start()) + 1
            line = text.splitlines()[line_no - 1].strip() if text else ""
            found.append((line_no, what, line))
    return sorted(found)


def tracked_files() -> list:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                         capture_output=True).stdout
    return [name for name in out.decode().split("\0") if name]


def test_no_tracked_file_points_outside_the_repository():
    files = tracked_files()
    assert len(files) > 50
    report = []
    for name in files:
        path = ROOT / name
        if not path.is_file():
            continue                        # deleted in the worktree, not yet committed
        data = path.read_bytes()
        if b"\0" in data:
            continue                        # binary (figures)
        for line_no, what, line in offending_lines(data.decode("utf-8", errors="replace")):
            report.append(f"{name}:{line_no}: {what}: {line[:120]}")
    assert not report, f"{len(report)} mention(s):\n" + "\n".join(report)


def test_each_forbidden_spelling_is_caught():
    text = ("see ../" + SHARED + "/x\nin /work/" + SHARED + "/notes\n"
            "paper" + "-reading.md\nas The\nnote's sigmas say\nbut notes and denote pass\n")
    assert [(n, what) for n, what, _ in offending_lines(text)] == [
        (1, "relative path to the shared folder"), (2, "absolute path to the shared folder"),
        (3, "the reading notes' file name"), (4, "a citation of a note as the source")]
