"""Our YAML mission schema."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings

from missions.commands import MavCmd, MavFrame
from missions.errors import MissionFormatError
from missions.formats import Format, dumps, loads, read_file, yaml_mission
from missions.formats.document import PlanDocument
from missions.items import Flavour
from tests.missions.formats.helpers import DATA, assert_same_document
from tests.missions.formats.strategies import documents


def test_names_and_numbers_both_read() -> None:
    """Commands/frames given by name, MAV_ prefixed name or number read as the same values."""
    doc = read_file(DATA / "sample.yaml")
    assert [it.command for it in doc.items] == [22, 16, 178, 16, 21]
    assert doc.items[2].frame == MavFrame.MISSION and math.isnan(doc.items[2].z)
    assert doc.items[0].frame == MavFrame.GLOBAL_RELATIVE_ALT  # the default frame
    assert doc.items[3].autocontinue is False and doc.flavour is Flavour.ARDUPILOT


def test_written_yaml_uses_names_and_reads_back_the_same() -> None:
    """yaml -> yaml keeps everything, NaN included, and names known commands."""
    doc = read_file(DATA / "sample.yaml")
    text = dumps(doc, Format.YAML)
    assert "command: DO_CHANGE_SPEED" in text and ".nan" in text
    assert_same_document(loads(text, Format.YAML, file="again.yaml"), doc)


def test_yaml_to_plan_to_yaml() -> None:
    """yaml -> plan -> yaml gives back the same YAML text."""
    doc = read_file(DATA / "sample.yaml")
    via_plan = loads(dumps(doc, Format.PLAN), Format.PLAN, file="v.plan")
    assert dumps(via_plan, Format.YAML) == dumps(doc, Format.YAML)


def test_unknown_key_names_its_line() -> None:
    """A misspelt key is refused at its own line, listing the keys that are allowed."""
    text = (DATA / "sample.yaml").read_text().replace("    alt_m: 30\n    autocontinue", "    altitude: 30\n    autocontinue")
    with pytest.raises(MissionFormatError, match="unknown key") as exc:
        loads(text, Format.YAML, file="k.yaml")
    assert "altitude" in text.splitlines()[exc.value.line - 1]
    assert exc.value.field == "items[3].altitude"


def test_unknown_command_name_is_refused() -> None:
    """A command name MavCmd does not know is an error suggesting a number."""
    with pytest.raises(MissionFormatError, match="unknown name") as exc:
        loads("items:\n  - command: NAV_TELEPORT\n", Format.YAML, file="c.yaml")
    assert exc.value.line == 2


def test_global_frame_refuses_xyz() -> None:
    """Global frames are written with lat_deg/lon_deg/alt_m; x/y there is a mistake."""
    with pytest.raises(MissionFormatError, match="lat_deg/lon_deg/alt_m"):
        loads("items:\n  - {command: 16, x: 1, y: 2}\n", Format.YAML, file="x.yaml")


def test_yaml_syntax_error_has_line() -> None:
    """A YAML syntax error is reported with the line the parser stopped at."""
    with pytest.raises(MissionFormatError) as exc:
        loads("kind: mission\nitems:\n  - {command: 16\n", Format.YAML, file="s.yaml")
    assert exc.value.field == "invalid YAML" and exc.value.line is not None
    assert str(exc.value).startswith(f"s.yaml:{exc.value.line}: invalid YAML: ")


@pytest.mark.parametrize("argv", [["missions", "validate"], ["gcs", "plan", "--scenario"],
                                  ["onboard", "run", "--check", "--config"],
                                  ["gcs", "serve", "--config"]])
def test_every_tool_words_a_yaml_syntax_error_alike_on_one_line(
        argv: list[str], tmp_path: Path) -> None:
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: scenario\nname: [\n")
    res = subprocess.run([str(Path(sys.executable).parent / argv[0]), *argv[1:], str(bad)],
                         capture_output=True, text=True, timeout=60, check=False)
    assert res.returncode in (1, 2)
    [line] = res.stderr.strip().splitlines()
    assert f"{bad}" in line and "invalid YAML: did not find expected node content" in line


def test_other_kinds_are_not_missions() -> None:
    """A scenario file read as a mission is refused at its kind line."""
    with pytest.raises(MissionFormatError, match='must be "mission"') as exc:
        loads("kind: scenario\n", Format.YAML, file="s.yaml")
    assert exc.value.line == 1


def test_exponent_without_dot_is_a_number() -> None:
    """1e-5 reads as a float (YAML 1.1 alone would read it as a string)."""
    doc = loads("items:\n  - {command: DO_CHANGE_SPEED, frame: MISSION, params: [1, 1e-5, -1, 0]}\n",
                Format.YAML, file="e.yaml")
    assert doc.items[0].param2 == 1e-5 and doc.items[0].command == MavCmd.DO_CHANGE_SPEED


@settings(max_examples=40, deadline=None)
@given(documents())
def test_fast_items_reader_agrees_with_pyyaml(doc: PlanDocument) -> None:
    """The line reader for our own items layout yields what PyYAML yields, lines included."""
    text = dumps(doc, Format.YAML)
    fast = yaml_mission.read(text, file="f.yaml")
    slow = yaml_mission.read(text, file="f.yaml", fast=False)
    assert_same_document(fast, slow)
    assert [fast.line_of(i) for i in range(len(doc.items))] == [slow.line_of(i) for i in range(len(doc.items))]


def test_unusual_layout_falls_back_to_pyyaml() -> None:
    """An items block with comments and flow mappings still reads (through PyYAML)."""
    text = "items:\n  # first\n  - {command: 16, lat_deg: 1.5, lon_deg: 2, alt_m: 3}  # note\n"
    assert loads(text, Format.YAML, file="u.yaml").items[0].x == 1.5


def test_fast_items_reader_leaves_long_integers_to_the_bounded_loader() -> None:
    """A 401-digit command in our own layout is refused with its line, not an OverflowError."""
    text = dumps(read_file(DATA / "sample.yaml"), Format.YAML)
    lines = text.split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.startswith("  alt_m: "))
    lines[at] = "  alt_m: " + "1" * 401
    with pytest.raises(MissionFormatError, match=rf"f\.yaml:{at + 1}: .*at most 30 digits"):
        yaml_mission.read("\n".join(lines), file="f.yaml")
