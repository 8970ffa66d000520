#!/usr/bin/env python3
"""Checks that the project speaks of the software only, and that its protocol references resolve.

1. No file under version control (code, tests, docs, scripts, messages) cites an external
   specification by name (in any case, so identifiers say "definition"), or tells how the software
   was made: numbered work sessions, issues or items, "review mends", "old recipe", or a CI-timing
   log keyed by commit hashes. History is git log.
2. Every "protocol N" / "protocol N.M" reference (also "protocol.md N.M" and "docs/protocol.md
   N.M") names a numbered section heading of docs/protocol.md ("## N." or "### N.M").

Exit 1 with one line per problem (file:line: what), 0 when clean.

usage: check_words.py REPO_ROOT
"""
import pathlib
import re
import subprocess
import sys

FORBIDDEN = [
    (re.compile(r"\bSPEC\b", re.IGNORECASE), "cites an external specification: refer to docs/protocol.md"),
    (re.compile(r"\b[Ss]essions?[- ][0-9]"), "speaks of a work session"),
    (re.compile(r"\b[Ii]ssues?[- ][0-9]"), "speaks of an issue number"),
    (re.compile(r"\b[Ii]tem [0-9]"), "speaks of an issue item"),
    (re.compile(r"\b[Rr]eview mends?\b"), "speaks of a review"),
    (re.compile(r"\bold recipe\b"), "speaks of an earlier version"),
    (re.compile(r"\|\s*[0-9]+, [0-9a-f]{7,40}\b"), "a log keyed by commit hash"),
]
REFERENCE = re.compile(r"\bprotocol(?:\.md)?,? (?:section )?([0-9]+(?:\.[0-9]+)?)")
HEADING = re.compile(r"^#{2,3} ([0-9]+(?:\.[0-9]+)?)\.? ")
# Third-party texts kept verbatim, and this checker (whose patterns name the words).
EXEMPT = {"synthetic/mediapipe/LICENSE", "tests/repo/check_words.py"}
TEXT_SUFFIXES = {".cc", ".h", ".py", ".sh", ".md", ".txt", ".cmake", ".json", ".yml", ".toml",
                 ".cfg", ".in", ""}


def tracked_files(root: pathlib.Path):
    listing = subprocess.run(["git", "-C", str(root), "ls-files", "-co", "--exclude-standard"],
                             check=True, capture_output=True, text=True).stdout.split("\n")
    for name in listing:
        path = root / name
        if not name or name in EXEMPT or not path.is_file():
            continue
        if path.suffix not in TEXT_SUFFIXES or name.startswith("tests/fuzz/corpus/"):
            continue
        yield name, path


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1])
    protocol = root / "docs" / "protocol.md"
    sections = set()
    for line in protocol.read_text(encoding="utf-8").splitlines():
        match = HEADING.match(line)
        if match:
            sections.add(match.group(1))
    problems = []
    if not sections:
        problems.append("docs/protocol.md: no numbered section headings")
    checked = 0
    for name, path in tracked_files(root):
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        checked += 1
        for number, line in enumerate(text.splitlines(), 1):
            for pattern, why in FORBIDDEN:
                if pattern.search(line):
                    problems.append(f"{name}:{number}: {why}: {line.strip()[:100]}")
            for match in REFERENCE.finditer(line):
                if match.group(1) not in sections:
                    problems.append(f"{name}:{number}: 'protocol {match.group(1)}' names no "
                                    "section of docs/protocol.md")
    for problem in problems:
        print(problem)
    if problems:
        print(f"check_words: {len(problems)} problem(s) in {checked} files", file=sys.stderr)
        return 1
    print(f"check_words: {checked} files clean; {len(sections)} protocol sections")
    return 0


if __name__ == "__main__":
    sys.exit(main())
