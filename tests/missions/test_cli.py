"""The ``missions`` command line, through main(argv) and its return codes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from missions.cli import main
from missions.formats import Format, read_file
from tests.missions.formats.helpers import DATA, assert_same_items


@pytest.fixture
def plan(tmp_path: Path) -> Path:
    path = tmp_path / "sample.plan"
    shutil.copy(DATA / "sample.plan", path)
    return path


def test_convert_plan_to_yaml(plan: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """convert writes the output, guessing both formats from the extensions, and exits 0; the
    "wrote" notice is a diagnostic, on stderr."""
    out = plan.with_suffix(".yaml")
    assert main(["convert", str(plan), str(out)]) == 0
    assert_same_items(read_file(out), read_file(plan))
    printed = capsys.readouterr()
    assert "wrote" in printed.err and printed.out == ""


def test_convert_with_explicit_formats_and_lossy(plan: Path) -> None:
    """--to overrides the extension; --lossy lets the fenced sample go to WPL 110."""
    out = plan.parent / "out.txt"
    assert main(["convert", str(plan), str(out), "--to", "waypoints", "--lossy"]) == 0
    assert out.read_text().startswith("QGC WPL 110\n")


def test_convert_origin_supplies_home(tmp_path: Path) -> None:
    """--origin gives a home to an input without one, so it can become a .plan."""
    out = tmp_path / "line.plan"
    assert main(["convert", str(DATA / "line.geojson"), str(out), "--origin", "47.1,8.2,410"]) == 0
    assert json.loads(out.read_text())["mission"]["plannedHomePosition"] == [47.1, 8.2, 410.0]


def test_convert_flavour(plan: Path) -> None:
    """--flavour ardupilot writes firmwareType 3."""
    out = plan.parent / "apm.plan"
    assert main(["convert", str(plan), str(out), "--flavour", "ardupilot"]) == 0
    assert json.loads(out.read_text())["mission"]["firmwareType"] == 3


def test_validate_ok(plan: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A clean file validates with exit 0."""
    assert main(["validate", str(plan)]) == 0
    assert "valid" in capsys.readouterr().out


def test_validate_reports_problems_with_lines(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A file with a bad latitude exits 1 with a FILE:LINE: field: problem line."""
    bad = tmp_path / "bad.yaml"
    bad.write_text((DATA / "sample.yaml").read_text().replace("lat_deg: -35.36398765", "lat_deg: -95.36398765"))
    assert main(["validate", str(bad)]) == 1
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{bad}:") and ": items[3].lat/lon: latitude" in line


def test_validate_malformed_is_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """validate reports a parse error as a problem (exit 1), in the FILE:LINE form."""
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t400\n")
    assert main(["validate", str(bad)]) == 1
    assert f"{bad}:2: line: needs exactly 12" in capsys.readouterr().err


def test_malformed_input_is_exit_2_with_location(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """convert and show exit 2 on malformed input, naming FILE:LINE, the field and the value."""
    bad = tmp_path / "bad.plan"
    text = (DATA / "sample.plan").read_text()
    line = text[: text.index('"command": 178')].count("\n") + 1
    bad.write_text(text.replace('"command": 178', '"command": "fast"'))
    for argv in (["convert", str(bad), str(tmp_path / "o.yaml")], ["show", str(bad)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"{bad}:{line}: mission.items[2].command: must be an integer" in err and "'fast'" in err


def test_refused_conversion_leaves_output_untouched(plan: Path) -> None:
    """A refused conversion (fence to WPL without --lossy) does not touch an existing output."""
    out = plan.parent / "existing.waypoints"
    out.write_text("precious")
    assert main(["convert", str(plan), str(out)]) == 2
    assert out.read_text() == "precious"
    assert sorted(p.name for p in plan.parent.iterdir()) == ["existing.waypoints", "sample.plan"]


@pytest.mark.parametrize(
    "argv",
    [
        ["convert", "a.plan"],
        ["convert", "a.plan", "b.kml"],
        ["convert", "a.plan", "b.yaml", "--origin", "47,8"],
        ["convert", "a.plan", "b.yaml", "--flavour", "inav"],
        ["frobnicate"],
    ],
)
def test_bad_arguments_exit_2(argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Missing or invalid arguments, unknown extensions and unknown commands exit 2."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(DATA / "sample.plan", tmp_path / "a.plan")
    assert main(argv) == 2


def test_missing_input_is_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A mission file that does not exist exits 2 with its name."""
    assert main(["convert", str(tmp_path / "nope.plan"), str(tmp_path / "o.yaml")]) == 2
    assert "nope.plan" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["show", "validate"])
def test_errors_name_the_subcommand_and_the_file(command: str, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """``missions show: error: FILE: no such file or directory``, not Python's errno text."""
    missing = tmp_path / "nope.plan"
    assert main([command, str(missing)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"missions {command}: error: {missing}: no such file or directory")


def test_show_lists_items_and_distance(plan: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """show prints one row per item and the total distance."""
    assert main(["show", str(plan)]) == 0
    out = capsys.readouterr().out
    assert "DO_CHANGE_SPEED" in out and "NAV_RETURN_TO_LAUNCH" in out
    assert "distance:" in out


def test_show_plot_writes_png(plan: Path) -> None:
    """--plot writes a PNG of the path."""
    png = plan.parent / "m.png"
    assert main(["show", str(plan), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_show_plot_has_a_legend_entry_per_kind_and_travel_arrows(
        plan: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The sample's fences (inclusion and exclusion) and rally points each appear once in the
    legend, and each leg carries an arrow the way it is flown."""
    import matplotlib.pyplot as plt

    drawn = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig: (drawn.append(fig), close(fig)))
    assert main(["show", str(plan), "--plot", str(plan.parent / "m.png")]) == 0
    ax = drawn[0].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["path", "home", "inclusion fence", "exclusion fence", "rally point"]
    assert sum(1 for child in ax.texts if child.arrow_patch is not None) >= 3


def test_formats_listed_in_help(capsys: pytest.CaptureFixture[str]) -> None:
    """--help exits 0 and names every format for --to."""
    assert main(["convert", "--help"]) == 0
    out = capsys.readouterr().out
    assert all(f.value in out for f in Format)


def test_show_scenario_sums_the_waypoints_own_dwells(capsys: pytest.CaptureFixture[str]) -> None:
    """Each waypoint has its own dwell: the line gives their total and range, not the 85 s
    default that no waypoint of `default` uses."""
    assert main(["show", "default"]) == 0
    out = capsys.readouterr().out
    assert "dwell 1050 s over 12 waypoints (20-145 s each)" in out
    assert "s per waypoint" not in out


@pytest.fixture
def empty(tmp_path: Path) -> Path:
    path = tmp_path / "polygon.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [
            [[8.5, 47.3], [8.6, 47.3], [8.6, 47.4], [8.5, 47.3]]]}}]}))
    return path


def test_validate_refuses_an_empty_mission(empty: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A GeoJSON of only a Polygon is not 'valid (0 items)': exit 1 naming --allow-empty."""
    assert main(["validate", str(empty)]) == 1
    assert "--allow-empty" in capsys.readouterr().out


def test_validate_allow_empty_accepts_it(empty: Path) -> None:
    assert main(["validate", str(empty), "--allow-empty"]) == 0


def test_convert_refuses_an_empty_mission(empty: Path) -> None:
    """No empty .plan is written from it (exit 2, nothing at the output)."""
    out = empty.with_suffix(".plan")
    assert main(["convert", str(empty), str(out), "--origin", "47.1,8.2,410"]) == 2
    assert not out.exists()


def test_convert_allow_empty_writes_it(empty: Path) -> None:
    out = empty.with_suffix(".plan")
    assert main(["convert", str(empty), str(out), "--origin", "47.1,8.2,410", "--allow-empty"]) == 0
    assert json.loads(out.read_text())["mission"]["items"] == []


def test_show_lists_problems_instead_of_an_estimate(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """An altitude of 1e308 m gives exit 1 and the problem, not an estimate of inf Wh."""
    bad = tmp_path / "high.plan"
    bad.write_text((DATA / "sample.plan").read_text().replace(
        "47.3977419, 8.5455938, 20]", "47.3977419, 8.5455938, 1e308]"))
    assert main(["show", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "altitude must be within" in out and "energy" not in out


def test_show_refuses_an_empty_mission_unless_asked(empty: Path) -> None:
    assert main(["show", str(empty)]) == 1
    assert main(["show", str(empty), "--allow-empty"]) == 0
