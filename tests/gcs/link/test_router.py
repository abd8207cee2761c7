"""The router: an autopilot and its agent share a system id but not always a link."""

from __future__ import annotations

from typing import Any

from gcs.link.dispatch import Dispatcher
from gcs.link.messages import statustext_msg
from gcs.link.router import Router
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.replan import ReplanState, ReplanStatus
from missions.mavlink.replan_codec import status_msg
from missions.mavlink.statustext import OperatorText, Severity


class _Link:
    def __init__(self, name: str) -> None:
        self.name = name
        self.sent: list[Any] = []

    def send(self, msg: Any) -> None:
        self.sent.append(msg)


def _from(system: int, component: int) -> Any:
    msg = d.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3)
    msg._header.srcSystem, msg._header.srcComponent = system, component
    return msg


def _router() -> tuple[Router, Dispatcher, _Link, _Link]:
    autopilot_link, agent_link = _Link("tcp:autopilot"), _Link("udpin:agent")
    dispatcher = Dispatcher()
    router = Router([autopilot_link, agent_link], dispatcher)  # type: ignore[list-item]
    return router, dispatcher, autopilot_link, agent_link


def test_a_status_goes_to_the_agent_link_after_the_autopilot_spoke_last() -> None:
    """REPLAN_STATUS for 1/191 follows the agent's link, though 1/1 was heard later elsewhere."""
    router, dispatcher, autopilot_link, agent_link = _router()
    dispatcher.dispatch(_from(1, AGENT_COMPONENT_ID), agent_link.name)
    dispatcher.dispatch(_from(1, 1), autopilot_link.name)
    router.send_to(1, status_msg(ReplanStatus(request_id=7, state=ReplanState.UPLOADED),
                                 target_system=1, target_component=AGENT_COMPONENT_ID))
    assert [m.get_type() for m in agent_link.sent] == ["REPLAN_STATUS"]
    assert autopilot_link.sent == []


def test_dialect_replies_follow_the_link_that_carried_the_dialect() -> None:
    """The autopilot forwards the agent's HEARTBEAT to the GCS port but not REPLAN_*: a status
    goes back on the link the agent's request came in on."""
    router, dispatcher, autopilot_link, agent_link = _router()
    request = d.MAVLink_replan_request_message(255, 195, 7, 0, 0, 0, 0.0, 3, *[0.0] * 6, 0, 0.0,
                                               0.0, 0.0, 1.0, 0.0)
    request._header.srcSystem, request._header.srcComponent = 1, AGENT_COMPONENT_ID
    dispatcher.dispatch(request, agent_link.name)
    dispatcher.dispatch(_from(1, AGENT_COMPONENT_ID), autopilot_link.name)  # forwarded
    router.send_to(1, status_msg(ReplanStatus(request_id=7, state=ReplanState.UPLOADED),
                                 target_system=1, target_component=AGENT_COMPONENT_ID))
    assert [m.get_type() for m in agent_link.sent] == ["REPLAN_STATUS"]
    assert autopilot_link.sent == []


def test_a_component_never_heard_falls_back_to_its_system_link() -> None:
    router, dispatcher, autopilot_link, agent_link = _router()
    dispatcher.dispatch(_from(1, 1), autopilot_link.name)
    router.send_to(1, status_msg(ReplanStatus(request_id=7, state=ReplanState.UPLOADED),
                                 target_system=1, target_component=AGENT_COMPONENT_ID))
    assert len(autopilot_link.sent) == 1 and agent_link.sent == []


def test_operator_text_goes_to_the_autopilot_link_after_the_agent_spoke_last() -> None:
    """STATUSTEXT for the operator goes where 1/1 was heard, not where the agent's request
    just came in: QGroundControl is on the autopilot's side."""
    router, dispatcher, autopilot_link, agent_link = _router()
    dispatcher.dispatch(_from(1, 1), autopilot_link.name)
    dispatcher.dispatch(_from(1, AGENT_COMPONENT_ID), agent_link.name)
    router.send_to_autopilot(1, statustext_msg(OperatorText(severity=Severity.NOTICE,
                                                            text="GCS: replan 7 received")))
    assert [m.get_type() for m in autopilot_link.sent] == ["STATUSTEXT"]
    assert agent_link.sent == []


def test_operator_text_for_a_vehicle_whose_autopilot_was_never_heard_follows_its_system() -> None:
    router, dispatcher, autopilot_link, agent_link = _router()
    dispatcher.dispatch(_from(1, AGENT_COMPONENT_ID), agent_link.name)
    router.send_to_autopilot(1, statustext_msg(OperatorText(severity=Severity.NOTICE,
                                                            text="GCS: replan 7 received")))
    assert [m.get_type() for m in agent_link.sent] == ["STATUSTEXT"]
    assert autopilot_link.sent == []
