"""AgentConfig from YAML with UAV_AGENT_* overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from missions.loader import load_scenario
from onboard.config import AgentConfig, ConfigError, load_config


def test_defaults_without_file() -> None:
    """No file and no environment gives the defaults."""
    assert load_config() == AgentConfig()


def test_yaml_then_env_override(tmp_path: Path) -> None:
    """The file sets values; UAV_AGENT_SECTION__FIELD overrides them."""
    path = tmp_path / "agent.yaml"
    path.write_text("period_s: 5\npolicy: {max_replans: 1, plan_timeout_s: 20}\n")
    config = load_config(path, env={"UAV_AGENT_POLICY__MAX_REPLANS": "3",
                                    "UAV_AGENT_LINK__CONNECT": "udpin:x:1", "HOME": "/x"})
    assert config.period_s == 5.0 and config.policy.plan_timeout_s == 20.0
    assert config.policy.max_replans == 3 and config.link.connect == "udpin:x:1"


@pytest.mark.parametrize("text", ["nope: 1\n", "policy: {max_replans: many}\n", "period_s: -1\n"])
def test_bad_values_raise(tmp_path: Path, text: str) -> None:
    """Unknown keys, wrong types and invalid values raise ConfigError naming the field."""
    path = tmp_path / "agent.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError):
        load_config(path)


def test_from_scenario_takes_margin_and_pack() -> None:
    """The scenario's agent margin, replan limit and pack layout carry over."""
    scenario = load_scenario("default")
    config = AgentConfig.from_scenario(scenario)
    assert config.policy.margin_frac == scenario.replanning.agent_margin_frac
    assert config.battery.parallel_cells == scenario.vehicle.battery.parallel_cells


@pytest.mark.parametrize("name", ["default", "figure5", "harder"])
def test_default_pack_is_the_scenarios_pack(name: str) -> None:
    """Without a scenario the agent assumes the pack (and its 2.5 V cut-off) the sim flies."""
    spec = load_scenario(name).vehicle.battery
    battery = AgentConfig().battery
    assert (battery.series_cells, battery.parallel_cells, battery.cell_capacity_ah,
            battery.cell_cutoff_v) == (spec.series_cells, spec.parallel_cells,
                                       spec.cell_capacity_ah, spec.cell_cutoff_v)


def test_the_agent_trusts_the_gcs_daemon_by_default() -> None:
    """255/195, the GCS daemon's default identity (not QGroundControl's 255/190); itself 191."""
    link = AgentConfig().link
    assert (link.gcs_system_id, link.gcs_component_id, link.component_id) == (255, 195, 191)


def test_a_config_that_is_a_device_is_refused() -> None:
    """``--config /dev/zero`` is a ConfigError at once, not a read until memory runs out."""
    with pytest.raises(ConfigError, match="not a regular file"):
        load_config(Path("/dev/zero"))


def test_a_config_nested_ten_thousand_deep_is_refused(tmp_path: Path) -> None:
    """Deep nesting is a ConfigError, not a RecursionError."""
    path = tmp_path / "agent.yaml"
    path.write_text("policy: " + "[" * 10_000 + "]" * 10_000 + "\n")
    with pytest.raises(ConfigError, match="nested deeper than 64"):
        load_config(path)


def test_an_override_past_the_digit_bound_is_refused() -> None:
    """A 5,001-digit UAV_AGENT_* value is refused naming the variable (no int str-limit
    ValueError)."""
    with pytest.raises(ConfigError, match="UAV_AGENT_SEED.*at most 30 digits"):
        load_config(None, env={"UAV_AGENT_SEED": "1" * 5001})


def _numeric_settings(cls: type, prefix: str = "") -> list[str]:
    import dataclasses

    out: list[str] = []
    for f in dataclasses.fields(cls):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default):
            out += _numeric_settings(type(default), f"{prefix}{f.name}.")
        elif isinstance(default, int | float) and not isinstance(default, bool):
            out.append(f"{prefix}{f.name}")
    return out


def test_every_numeric_setting_has_a_file_range() -> None:
    """No number a file can set escapes a range check."""
    from onboard.config import FILE_BOUNDS

    assert sorted(_numeric_settings(AgentConfig)) == sorted(FILE_BOUNDS)


def test_the_defaults_are_inside_the_file_ranges(tmp_path: Path) -> None:
    """Writing every default to a file reads back the defaults."""
    import dataclasses

    import yaml

    path = tmp_path / "agent.yaml"
    path.write_text(yaml.safe_dump(dataclasses.asdict(AgentConfig())))
    assert load_config(path) == AgentConfig()


@pytest.mark.parametrize("text", ["period_s: 1.0e+308\n", "seed: -1\n",
                                  "policy: {plan_timeout_s: 1.0e+300}\n",
                                  "battery: {cell_capacity_ah: 1.0e+308}\n",
                                  "policy: {max_replans: 100000000000}\n"])
def test_a_setting_outside_its_range_is_refused_naming_it(tmp_path: Path, text: str) -> None:
    path = tmp_path / "agent.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="must be within"):
        load_config(path)


def test_the_agents_peers_come_from_flags_as_a_list() -> None:
    """`onboard run --peer A --peer B --trust 0:158`: both links' extra peers."""
    from onboard.cli import build_config, build_parser

    args = build_parser().parse_args(["run", "--peer", "10.0.0.2:14550", "--peer",
                                      "10.0.0.3:14550", "--trust", "0:158"])
    config, _ = build_config(args, env={})
    assert config.link.peers == ("10.0.0.2:14550", "10.0.0.3:14550")
    assert config.link.trusted == ("0:158",)
