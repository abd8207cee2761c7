"""GcsConfig: defaults < YAML < UAV_GCS_* env < flags, and clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.config import ConfigError, GcsConfig, load_config
from gcs.solvers import SOLVERS
from missions.errors import MissionsError


def test_defaults_match_design() -> None:
    """udpin:0.0.0.0:14550, sysid 255, compid 195 (not QGroundControl's 190), beam+ga with mods
    ABCD, deadline from the scenario."""
    c = load_config(None, {})
    assert (c.connect, c.system_id, c.component_id, c.solver, c.mods, c.deadline_s) == (
        ("udpin:0.0.0.0:14550",), 255, 195, "beam+ga", "ABCD", None)


def test_env_overrides_yaml_and_flags_override_env(tmp_path: Path) -> None:
    """A setting in all three places takes the flag's value; env beats the file."""
    f = tmp_path / "gcs.yaml"
    f.write_text("gcs:\n  deadline_s: 2.0\n  seed: 3\n  connect: [udpout:127.0.0.1:14551]\n")
    c = load_config(f, {"UAV_GCS_SEED": "9",
                        "UAV_GCS_CONNECT": "udpin:0.0.0.0:1,tcp:127.0.0.1:5760"})
    assert c.deadline_s == 2.0 and c.seed == 9
    assert c.connect == ("udpin:0.0.0.0:1", "tcp:127.0.0.1:5760")
    assert c.replace(seed=4, mods=None).seed == 4


def test_a_serial_url_in_uav_connect_keeps_its_baud_rate() -> None:
    """UAV_GCS_CONNECT separates URLs with commas; DEVICE,BAUD is one URL."""
    c = load_config(None, {"UAV_GCS_CONNECT": "/dev/ttyACM0,921600,udpin:0.0.0.0:14550"})
    assert c.connect == ("/dev/ttyACM0,921600", "udpin:0.0.0.0:14550")


@pytest.mark.parametrize("text, match", [
    ("deadlin_s: 2\n", "unknown setting 'deadlin_s'"),
    ("deadline_s: -1\n", "deadline_s"),
    ("solver: magic\n", "solver"),
    ("connect: serial:/dev/tty\n", "connect"),
    ("connect: /dev/ttyACM0,fast\n", "baud rate 'fast'"),
    ("seed: 1.5\n", "seed"),
])
def test_bad_settings_name_file_field_and_value(tmp_path: Path, text: str, match: str) -> None:
    """Exit-2 errors an operator can act on."""
    f = tmp_path / "gcs.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(f, {})
    assert str(f) in str(info.value)


def test_flavour_must_be_known() -> None:
    """px4 or ardupilot."""
    with pytest.raises(ConfigError, match="flavour"):
        GcsConfig(flavour="inav")


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_gcs_plan_offers_is_a_valid_setting(solver: str) -> None:
    """`solver: ga+ls` (and UAV_GCS_SOLVER=ga+ls) are accepted: the daemon takes gcs.solvers'."""
    assert load_config(None, {"UAV_GCS_SOLVER": solver}).solver == solver


def test_a_config_that_is_a_device_is_refused() -> None:
    """``gcs serve --config /dev/zero`` is refused at once (exit 2), not read forever."""
    with pytest.raises(MissionsError, match="not a regular file"):
        load_config(Path("/dev/zero"), {})


def test_peers_and_trusted_identities_come_from_the_environment() -> None:
    c = load_config(None, {"UAV_GCS_PEERS": "10.0.0.2:14550,10.0.0.3:14550",
                           "UAV_GCS_TRUSTED": "0:158"})
    assert c.peers == ("10.0.0.2:14550", "10.0.0.3:14550") and c.trusted == ("0:158",)


def test_a_malformed_trusted_identity_names_the_variable_and_value() -> None:
    with pytest.raises(ConfigError, match=r"UAV_GCS_TRUSTED: trusted: .*'1:999'"):
        load_config(None, {"UAV_GCS_TRUSTED": "1:999"})


def test_the_daemons_links_answer_the_configured_peers() -> None:
    """`gcs serve --trust 0:158 --peer HOST:PORT`: its listening link's policy holds both."""
    from gcs.cli.serve_commands import _router
    from tests.gcs.fakes import free_udp_port

    config = GcsConfig(connect=(f"udpin:127.0.0.1:{free_udp_port()}",),
                       peers=("127.0.0.1:14551",), trusted=("0:158",))
    router = _router(config)
    try:
        policy = router.links[0].peers.policy
        assert ("127.0.0.1", 14551) in policy.addresses
        assert policy.trusts_identity(42, 158) and policy.trusts_identity(42, 1)
    finally:
        for link in router.links:
            link.close()


def _numeric_settings() -> list[str]:
    import dataclasses
    import typing

    hints = typing.get_type_hints(GcsConfig)
    return [f.name for f in dataclasses.fields(GcsConfig)
            if hints[f.name] in (int, float, int | None, float | None)]


def test_every_numeric_setting_has_a_file_range() -> None:
    """No number a file, variable or flag can set escapes a range check."""
    from gcs.config import FILE_BOUNDS

    assert sorted(_numeric_settings()) == sorted(FILE_BOUNDS)


def test_the_defaults_are_inside_the_file_ranges(tmp_path: Path) -> None:
    import dataclasses

    import yaml

    doc = {k: list(v) if isinstance(v, tuple) else v
           for k, v in dataclasses.asdict(GcsConfig()).items() if v is not None}
    path = tmp_path / "gcs.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert load_config(path, {}) == GcsConfig()


@pytest.mark.parametrize("name, value", [("UAV_GCS_WORKERS", "1000000000"),
                                         ("UAV_GCS_DEADLINE_S", "1e308"),
                                         ("UAV_GCS_HEARTBEAT_PERIOD_S", "1e300"),
                                         ("UAV_GCS_UPLOAD_TIMEOUT_S", "1e308"),
                                         ("UAV_GCS_MAX_RTO_S", "1e300"),
                                         ("UAV_GCS_SEED", "9" * 30)])
def test_a_number_outside_its_range_is_refused_naming_the_variable(name: str, value: str) -> None:
    with pytest.raises(ConfigError, match=f"{name}.*must be within"):
        load_config(None, {name: value})
