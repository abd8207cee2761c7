"""The commands docs/sitl.md gives, as the sitl tests run them.

A command is a line of a ```sh block (a trailing backslash joins the next line; a block may be
indented under a list item) or an inline code span that starts with one of the project's or
PX4's programs and says where it connects (``--connect``, ``--master``): the others name a
command in passing. The tests run them with the
user's paths replaced by the ones of this machine: ``~/PX4-Autopilot/build/px4_sitl_default``
by the build folder of ``PX4_SITL``, ``~/ardupilot`` by the checkout of ``ARDUPILOT_SITL``, the
walkthroughs' scratch folders (/tmp/px4, /tmp/ap) by the test's, and 0.0.0.0 by 127.0.0.1
(tests bind 127.0.0.1 only).
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SITL_MD = ROOT / "docs" / "sitl.md"
PX4_BUILD_IN_DOCS = "~/PX4-Autopilot/build/px4_sitl_default"
ARDUPILOT_IN_DOCS = "~/ardupilot"
PROGRAMS = ("gcs ", "onboard ", "mavproxy.py ", PX4_BUILD_IN_DOCS)
_FENCE = re.compile(r"^([ ]*)```sh\n(.*?)^[ ]*```", re.MULTILINE | re.DOTALL)
_SPAN = re.compile(r"`([^`\n]+)`")


def section(title: str, *, text: str | None = None) -> str:
    """The text under the heading ``title`` (any level) up to the next heading of that level
    or above."""
    doc = SITL_MD.read_text(encoding="utf-8") if text is None else text
    match = re.search(rf"^(#+) {re.escape(title)}\n", doc, re.MULTILINE)
    if match is None:
        raise AssertionError(f"docs/sitl.md has no heading {title!r}")
    level = len(match.group(1))
    rest = doc[match.end():]
    end = re.search(rf"^#{{1,{level}}} ", rest, re.MULTILINE)
    return rest if end is None else rest[:end.start()]


def blocks(text: str) -> list[str]:
    """The ```sh blocks of ``text``, unindented, in order."""
    out = []
    for block in _FENCE.finditer(text):
        indent = len(block.group(1))
        out.append("".join(line[indent:] if line[:indent].isspace() else line
                           for line in block.group(2).splitlines(keepends=True)))
    return out


def commands(text: str) -> list[str]:
    """Every command in ``text``, in the order it gives them."""
    found: list[tuple[int, str]] = []
    for block, body in zip(_FENCE.finditer(text), blocks(text), strict=True):
        joined = body.replace("\\\n", " ")
        offset = block.start()
        for line in joined.splitlines():
            if line.strip():
                found.append((offset, " ".join(line.split())))
                offset += 1
    fenced = [(b.start(), b.end()) for b in _FENCE.finditer(text)]
    for span in _SPAN.finditer(text):
        if any(a <= span.start() < b for a, b in fenced):
            continue
        body = span.group(1).strip()
        if (body.startswith(PROGRAMS) and "..." not in body
                and ("--connect" in body or "--master" in body)):
            found.append((span.start(), body))
    return [command for _, command in sorted(found)]


def steps(text: str) -> list[str]:
    """The ```sh blocks (each whole) and the inline commands of ``text``, in order."""
    found = [(m.start(), body) for m, body in zip(_FENCE.finditer(text), blocks(text),
                                                  strict=True)]
    fenced = [(b.start(), b.end()) for b in _FENCE.finditer(text)]
    for span in _SPAN.finditer(text):
        body = span.group(1).strip()
        if (not any(a <= span.start() < b for a, b in fenced) and body.startswith(PROGRAMS)
                and "..." not in body and ("--connect" in body or "--master" in body)):
            found.append((span.start(), body))
    return [body for _, body in sorted(found)]


def localise(command: str, *, px4_build: Path | None = None, ardupilot: Path | None = None,
             workdir: Path | None = None, folder_in_docs: str = "/tmp/px4") -> str:
    """The command as a test on this machine runs it (``workdir`` for the docs' scratch folder
    ``folder_in_docs``; ``ardupilot`` the checkout for ``~/ardupilot``)."""
    if px4_build is not None:
        command = command.replace(PX4_BUILD_IN_DOCS, str(px4_build))
    if ardupilot is not None:
        command = command.replace(ARDUPILOT_IN_DOCS + "/", f"{ardupilot}/")
    if workdir is not None:
        command = command.replace(folder_in_docs, str(workdir))
    return command.replace("0.0.0.0", "127.0.0.1")


def argv(command: str, *, px4_build: Path | None = None, ardupilot: Path | None = None,
         workdir: Path | None = None, folder_in_docs: str = "/tmp/px4") -> list[str]:
    # A backslash-newline continues the line, as the shell reads it.
    return shlex.split(localise(command, px4_build=px4_build, ardupilot=ardupilot,
                                workdir=workdir, folder_in_docs=folder_in_docs)
                       .replace("\\\n", " "))


def one(text: str, containing: str) -> str:
    """The single command in ``text`` that contains ``containing``."""
    hits = [c for c in commands(text) if containing in c]
    if len(hits) != 1:
        raise AssertionError(f"expected one command with {containing!r}, found {hits}")
    return hits[0]
