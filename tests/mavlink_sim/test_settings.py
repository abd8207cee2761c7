"""`mavlink-sim run`'s settings follow the services' one convention: defaults < --config <
UAV_SIM_* < flags; other services' variables are ignored, an unknown own one is exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from mavlink_sim.cli import build_parser, main, settings_from
from mavlink_sim.settings import ConfigError, SimSettings


def _settings(argv: list[str], monkeypatch: pytest.MonkeyPatch,
              env: dict[str, str] | None = None) -> SimSettings:
    for name, value in (env or {}).items():
        monkeypatch.setenv(name, value)
    return settings_from(build_parser().parse_args(["run", *argv]))


def test_without_file_variables_or_flags_the_defaults(monkeypatch: pytest.MonkeyPatch) -> None:
    assert _settings([], monkeypatch) == SimSettings()


def test_a_file_then_a_variable_then_a_flag_override(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    f = tmp_path / "sim.yaml"
    f.write_text("sim:\n  speedup: 5\n  vehicles: 3\n  seed: 7\n")
    s = _settings(["--config", str(f), "--seed", "9"], monkeypatch,
                  {"UAV_SIM_VEHICLES": "4", "UAV_SIM_SEED": "8"})
    assert (s.speedup, s.vehicles, s.seed) == (5.0, 4, 9)


def test_other_services_variables_are_ignored(monkeypatch: pytest.MonkeyPatch) -> None:
    env = {"UAV_GCS_WORKERS": "4", "UAV_AGENT_SEED": "1", "UAV_CONNECT": "x"}
    assert _settings([], monkeypatch, env) == SimSettings()


def test_links_come_comma_separated_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    s = _settings([], monkeypatch, {"UAV_SIM_LINKS": "udpout:127.0.0.1:1,udpin:127.0.0.1:2"})
    assert s.links == ("udpout:127.0.0.1:1", "udpin:127.0.0.1:2")


def test_a_flag_that_is_not_given_keeps_the_variables_value(
        monkeypatch: pytest.MonkeyPatch) -> None:
    assert _settings([], monkeypatch, {"UAV_SIM_AUTOSTART": "true"}).autostart is True


@pytest.mark.parametrize("env, match", [
    ({"UAV_SIM_SPEDUP": "2"}, r"UAV_SIM_SPEDUP: unknown setting \(did you mean UAV_SIM_SPEEDUP"),
    ({"UAV_SIM_SPEEDUP": "1e9"}, r"UAV_SIM_SPEEDUP: speedup: must be within"),
    ({"UAV_SIM_FLAVOUR": "apm"}, r"UAV_SIM_FLAVOUR: flavour: px4 or ardupilot"),
])
def test_a_bad_variable_is_refused_naming_it(env: dict[str, str], match: str,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ConfigError, match=match):
        _settings([], monkeypatch, env)


def test_a_bad_setting_is_exit_2_with_one_error_line(monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("UAV_SIM_VEHICLES", "500")
    assert main(["run"]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("mavlink-sim run: error: UAV_SIM_VEHICLES: vehicles: must be within")
