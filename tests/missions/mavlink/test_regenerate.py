"""The committed dialect module is exactly what mavgen makes from the committed XML."""

from __future__ import annotations

from pathlib import Path

import pytest

from missions.mavlink.regenerate import DIALECT_MODULE, generate, main


def test_regenerated_module_matches_the_committed_one(tmp_path: Path) -> None:
    """Regenerating into a scratch dir gives the committed module byte for byte (mavgen embeds
    only file basenames, and the output name is kept, so nothing needs normalising)."""
    fresh = generate(tmp_path / DIALECT_MODULE.name)
    assert fresh.read_bytes() == DIALECT_MODULE.read_bytes()


def test_help_and_version_write_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    """``--help`` and ``--version`` are options, not output paths."""
    monkeypatch.chdir(tmp_path)
    assert main(["--help"]) == 0
    assert main(["--version"]) == 0
    assert "usage:" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []
