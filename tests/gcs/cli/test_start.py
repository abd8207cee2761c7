"""``gcs start``: the operator's arm-and-start command as a process."""

from __future__ import annotations

from tests.services import held_udp_port, refused_port, run_service


def test_start_on_a_port_another_process_holds_exits_2_naming_it() -> None:
    with held_udp_port() as port:
        res = run_service("gcs", ["start", "--connect", f"udpin:127.0.0.1:{port}",
                                  "--wait", "1"])
    assert refused_port(res, port, "gcs start"), res.stderr
