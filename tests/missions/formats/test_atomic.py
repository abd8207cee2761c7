"""Atomic output: the old file or the new, never a part."""

from __future__ import annotations

from pathlib import Path

import pytest

from missions.formats.atomic import write_text_atomic


def test_replaces_content_and_leaves_no_temp(tmp_path: Path) -> None:
    """The new text is in place and no temporary file is left beside it."""
    out = tmp_path / "m.plan"
    out.write_text("old")
    write_text_atomic(out, "new")
    assert out.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["m.plan"]


def test_failed_write_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If the rename fails, the old content stays and the temporary file is removed."""
    out = tmp_path / "m.plan"
    out.write_text("old")

    def boom(src: str, dst: str) -> None:
        raise OSError("disk on fire")

    monkeypatch.setattr("missions.formats.atomic.os.replace", boom)
    with pytest.raises(OSError, match="disk on fire"):
        write_text_atomic(out, "new")
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["m.plan"]
