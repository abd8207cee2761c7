"""--system-id/--component-id on every gcs command that talks MAVLink, like the other settings
(defaults < YAML < UAV_GCS_* env < flags), range-checked with exit 2."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from gcs.cli import build_parser, main
from gcs.config import ConfigError, GcsConfig, load_config
from gcs.cli.serve_commands import _router, config_from
from tests.gcs.fakes import free_udp_port

COMMANDS = ["serve", "upload", "start"]


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("flag, value", [("--system-id", "256"), ("--component-id", "0")])
def test_an_id_out_of_range_exits_2_naming_flag_and_value(
        command: str, flag: str, value: str, capsys: pytest.CaptureFixture[str]) -> None:
    """0 and 256 are refused before anything connects; the message names the flag and value."""
    assert main([command, flag, value]) == 2
    err = capsys.readouterr().err
    assert flag in err and repr(value) in err


@pytest.mark.parametrize("command", ["serve", "upload"])
def test_the_flags_set_the_identity(command: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """serve and upload speak as the flags say, over the environment's setting."""
    monkeypatch.setenv("UAV_GCS_COMPONENT_ID", "150")
    args = build_parser().parse_args([command, "--system-id", "254", "--component-id", "200"])
    config = config_from(args)
    assert (config.system_id, config.component_id) == (254, 200)


def test_the_environment_sets_the_identity() -> None:
    """UAV_GCS_SYSTEM_ID and UAV_GCS_COMPONENT_ID, like every other setting."""
    config = load_config(None, {"UAV_GCS_SYSTEM_ID": "250", "UAV_GCS_COMPONENT_ID": "200"})
    assert (config.system_id, config.component_id) == (250, 200)


def test_a_config_file_id_out_of_range_names_file_field_and_value(tmp_path: Path) -> None:
    """component_id: 300 in the YAML is a ConfigError (exit 2) naming all three."""
    f = tmp_path / "gcs.yaml"
    f.write_text("component_id: 300\n")
    with pytest.raises(ConfigError, match=r"component_id: .*1\.\.255 \(got 300\)") as info:
        load_config(f, {})
    assert str(f) in str(info.value)


def test_the_links_send_as_the_configured_identity() -> None:
    """The daemon's links stamp its frames with the configured system and component id."""
    url = f"udpin:127.0.0.1:{free_udp_port()}"
    router = _router(GcsConfig(connect=(url,), system_id=254, component_id=200))
    try:
        mav = router.links[0].mav
        assert (mav.srcSystem, mav.srcComponent) == (254, 200)
    finally:
        router.close()


def _start_sources(argv: list[str], monkeypatch: pytest.MonkeyPatch) -> tuple[int, int]:
    import gcs.link.operator as operator

    seen: dict[str, Any] = {}

    def fake(url: str, **kwargs: Any) -> operator.StartResult:
        seen.update(kwargs)
        return operator.StartResult(system_id=1, armed_s=0.1, started_s=0.2)
    monkeypatch.setattr(operator, "arm_and_start", fake)
    assert main(["start", "--connect", "udpin:127.0.0.1:14999", *argv]) == 0
    return seen["source_system"], seen["source_component"]


def test_start_defaults_to_the_gcs_identity(monkeypatch: pytest.MonkeyPatch) -> None:
    """gcs start without flags arms and starts as 255/195."""
    monkeypatch.delenv("UAV_GCS_SYSTEM_ID", raising=False)
    monkeypatch.delenv("UAV_GCS_COMPONENT_ID", raising=False)
    assert _start_sources([], monkeypatch) == (255, 195)


def test_start_takes_the_environment_then_the_flags(monkeypatch: pytest.MonkeyPatch) -> None:
    """UAV_GCS_SYSTEM_ID applies to gcs start too; --component-id overrides UAV_GCS_COMPONENT_ID."""
    monkeypatch.setenv("UAV_GCS_SYSTEM_ID", "250")
    monkeypatch.setenv("UAV_GCS_COMPONENT_ID", "150")
    assert _start_sources(["--component-id", "200"], monkeypatch) == (250, 200)
