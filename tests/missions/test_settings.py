"""missions.settings: one loader for every service's settings (defaults < file < environment <
flags), one conversion by field type, one ConfigError naming source, field and value."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

from missions.errors import MissionsError
from missions.settings import ConfigError, env_name, load_settings, setting_names, state_home


@dataclass(frozen=True, slots=True, kw_only=True)
class Inner:
    count: int = 1
    ratio: float = 0.5

    def __post_init__(self) -> None:
        if self.count < 0:
            raise ConfigError("must be >= 0", field="count", value=self.count)


@dataclass(frozen=True, slots=True, kw_only=True)
class Sample:
    name: str = "x"
    enabled: bool = False
    urls: tuple[str, ...] = ("a",)
    limit_s: float | None = None
    folder: str = ""
    inner: Inner = field(default_factory=Inner)


def load(**kwargs: object) -> Sample:
    return load_settings(Sample, prefix="UAV_T_", section="t", paths=("folder",),
                         **kwargs)  # type: ignore[arg-type]


def test_every_layer_overrides_the_one_before(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("name: file\nenabled: true\ninner: {count: 2, ratio: 0.25}\n")
    s = load(path=f, environ={"UAV_T_INNER__COUNT": "3", "UAV_T_NAME": "env"},
             flags={"name": ("--name", "flag"), "limit_s": ("--limit", None)})
    assert (s.name, s.enabled, s.inner.count, s.inner.ratio, s.limit_s) == (
        "flag", True, 3, 0.25, None)


def test_other_prefixes_are_ignored_and_unknown_own_names_refused() -> None:
    """One environment serves every service: UAV_GCS_* means nothing to UAV_T_."""
    assert load(environ={"UAV_GCS_WORKERS": "4", "UAV_AGENT_SEED": "1", "HOME": "/"}) == Sample()
    with pytest.raises(ConfigError, match=r"^UAV_T_NAM: unknown setting \(.*known: .*UAV_T_NAME"):
        load(environ={"UAV_T_NAM": "1"})
    with pytest.raises(ConfigError, match="inner is a section: set its fields as UAV_T_INNER__"):
        load(environ={"UAV_T_INNER": "1"})


def test_a_nested_setting_named_at_the_top_is_pointed_to_its_section() -> None:
    with pytest.raises(ConfigError, match=r"^UAV_T_RATIO: unknown setting \(did you mean "
                                          r"UAV_T_INNER__RATIO\? known: .*UAV_T_INNER__\*"):
        load(environ={"UAV_T_RATIO": "1"})


def test_a_misspelt_setting_gets_the_closest_name() -> None:
    with pytest.raises(ConfigError, match=r"did you mean UAV_T_INNER__COUNT\?"):
        load(environ={"UAV_T_INNER__COUNTS": "1"})


def test_no_guess_for_a_name_like_none() -> None:
    with pytest.raises(ConfigError) as err:
        load(environ={"UAV_T_WHATEVER": "1"})
    assert "did you mean" not in str(err.value)


@pytest.mark.parametrize("text, value", [("true", True), ("No", False), ("on", True),
                                         ("0", False)])
def test_booleans_from_text(text: str, value: bool) -> None:
    assert load(environ={"UAV_T_ENABLED": text}).enabled is value


def test_text_conversions_follow_the_field_types() -> None:
    s = load(environ={"UAV_T_URLS": "u1, u2", "UAV_T_LIMIT_S": "2.5", "UAV_T_INNER__RATIO": "1"})
    assert (s.urls, s.limit_s, s.inner.ratio) == (("u1", "u2"), 2.5, 1.0)
    assert load(environ={"UAV_T_LIMIT_S": "none"}).limit_s is None


@pytest.mark.parametrize("env, match", [
    ({"UAV_T_ENABLED": "maybe"}, "UAV_T_ENABLED: enabled: expected true or false"),
    ({"UAV_T_INNER__COUNT": "1.5"}, "UAV_T_INNER__COUNT: inner.count: expected an integer"),
    ({"UAV_T_INNER__COUNT": "9" * 31}, "at most 30 digits"),
    ({"UAV_T_INNER__COUNT": "-1"}, r"UAV_T_INNER__COUNT: inner.count: must be >= 0 \(got -1\)"),
    ({"UAV_T_LIMIT_S": "soon"}, "limit_s: expected a number or null"),
])
def test_a_bad_variable_names_itself_the_field_and_the_value(env: dict[str, str],
                                                             match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load(environ=env)


def test_a_bad_file_value_names_file_and_line(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("name: ok\ninner:\n  ratio: 0.1\n  count: lots\n")
    with pytest.raises(ConfigError) as info:
        load(path=f)
    assert str(info.value) == f"{f}:4: inner.count: expected an integer (got 'lots')"
    assert isinstance(info.value, MissionsError)  # the CLIs' exit 2


def test_an_unknown_file_key_names_file_line_and_the_known_ones(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("inner:\n  cont: 1\n")
    with pytest.raises(ConfigError, match=r":2: inner: unknown setting 'cont' \(known: count, "
                                          r"ratio\)"):
        load(path=f)


def test_a_check_of_the_dataclass_names_the_flag() -> None:
    with pytest.raises(ConfigError, match=r"^--count: inner.count: must be >= 0 \(got -2\)"):
        load(flags={"inner.count": ("--count", -2)})


def test_a_shared_file_keeps_each_services_settings_under_its_key(tmp_path: Path) -> None:
    f = tmp_path / "all.yaml"
    f.write_text("other: {whatever: 1}\nt:\n  name: mine\n")
    assert load(path=f).name == "mine"


def test_relative_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """File: against its folder; flag: against the working directory; environment: refused."""
    f = tmp_path / "conf" / "s.yaml"
    f.parent.mkdir()
    f.write_text("folder: state\n")
    assert load(path=f).folder == str(tmp_path / "conf" / "state")
    monkeypatch.chdir(tmp_path)
    assert load(flags={"folder": ("--folder", "here")}).folder == str(tmp_path / "here")
    with pytest.raises(ConfigError, match="UAV_T_FOLDER: folder: a relative path"):
        load(environ={"UAV_T_FOLDER": "rel"})
    assert load(environ={"UAV_T_FOLDER": "/abs"}).folder == "/abs"


def test_the_state_home_follows_xdg() -> None:
    assert state_home({"XDG_STATE_HOME": "/srv/state"}) == Path("/srv/state/uav-replan")
    relative_ignored = state_home({"XDG_STATE_HOME": "state", "HOME": "/h"})
    assert relative_ignored == Path.home() / ".local" / "state" / "uav-replan"


def test_names() -> None:
    assert env_name("UAV_AGENT_", "policy.max_replans") == "UAV_AGENT_POLICY__MAX_REPLANS"
    assert sorted(setting_names(Sample)) == ["enabled", "folder", "inner.count", "inner.ratio",
                                             "limit_s", "name", "urls"]
