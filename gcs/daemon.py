"""GcsDaemon.run(): one TaskGroup, one task per concern, talking through queues.

    links ──► dispatcher ──► watchdog (vehicles by sysid)
                          └► request listener ──jobs──► replanner (executor) ──plans──► uploader
    heartbeat ──► links ◄── REPLAN_STATUS (listener, replanner, uploader through Replies)

Everything it uses is built by the caller (gcs/cli/serve_commands.py) and passed in.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable
from concurrent.futures import Executor
from dataclasses import dataclass

from gcs.link.heartbeat import send_heartbeats
from gcs.link.router import Router
from gcs.link.transfers import RttBook
from gcs.services.events import ReplanHistory, log_event
from gcs.services.listener import RequestListener
from gcs.services.planjob import CostModel, JobResult
from gcs.services.replanner import Replanner
from gcs.services.requests import Replies, RequestBook
from gcs.services.situation import PlanJob, PlanSettings
from gcs.services.store import MissionStore
from gcs.services.uploader import Uploader
from gcs.services.vehicles import VehicleRegistry
from gcs.services.watchdog import Watchdog
from missions.items import Flavour
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.transfer import ProtocolTimeouts
from missions.scenario import Scenario

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True, kw_only=True)
class DaemonSettings:
    system_id: int = GCS_SYSTEM_ID
    component_id: int = GCS_COMPONENT_ID
    flavour: Flavour | None = None  # None: per vehicle, from its heartbeat
    workers: int = 2
    heartbeat_period_s: float = 1.0
    vehicle_timeout_s: float = 3.0
    timeouts: ProtocolTimeouts = ProtocolTimeouts()
    # The replanner's first guesses at build, overhead and upload times (then learned).
    planner_cost: CostModel = CostModel()
    # The longest search any one replan gets, however early its deadline (None: the deadline).
    max_search_s: float | None = 0.6


class GcsDaemon:
    def __init__(self, *, router: Router, scenario: Scenario, plan_settings: PlanSettings,
                 executor: Executor, store: MissionStore,
                 settings: DaemonSettings = DaemonSettings()) -> None:
        self.router = router
        self.scenario = scenario
        self.plan_settings = plan_settings
        self.settings = settings
        self.registry = VehicleRegistry(timeout_s=settings.vehicle_timeout_s)
        self.history = ReplanHistory()
        self.book = RequestBook()
        self.replies = Replies(router, self.book, self.history)
        jobs: asyncio.Queue[PlanJob] = asyncio.Queue()
        plans: asyncio.Queue[JobResult] = asyncio.Queue()
        own = {"own_system": settings.system_id, "own_component": settings.component_id}
        self.watchdog = Watchdog(self.registry, router.dispatcher)
        self.rtts = RttBook(settings.timeouts)  # each vehicle's round trip, kept across uploads
        self.listener = RequestListener(
            dispatcher=router.dispatcher, replies=self.replies, registry=self.registry,
            store=store, scenario=scenario, settings=plan_settings, jobs=jobs,
            flavour=settings.flavour, rtts=self.rtts, **own)
        self.replanner = Replanner(jobs=jobs, results=plans, executor=executor,
                                   workers=settings.workers, replies=self.replies,
                                   cost=settings.planner_cost,
                                   max_search_s=settings.max_search_s)
        self.uploader = Uploader(results=plans, router=router, registry=self.registry,
                                 store=store, replies=self.replies, scenario_name=scenario.name,
                                 timeouts=settings.timeouts, rtts=self.rtts,
                                 deadline_s=plan_settings.deadline_s, **own)
        self.started = asyncio.Event()

    async def run(self, *views: Callable[[GcsDaemon], Awaitable[None]]) -> None:
        """Serve until cancelled; ``views`` (the live console) run alongside."""
        log_event(log, "serving", links=",".join(link.name for link in self.router.links),
                  scenario=self.scenario.name, solver=self.plan_settings.solver,
                  deadline_s=self.plan_settings.deadline_s)
        async with asyncio.TaskGroup() as tg:
            for link in self.router.links:
                tg.create_task(link.run(), name=f"link {link.name}")
            tg.create_task(send_heartbeats(self.router, period_s=self.settings.heartbeat_period_s),
                           name="heartbeat")
            tg.create_task(self.watchdog.run(), name="watchdog")
            tg.create_task(self.listener.run(), name="listener")
            tg.create_task(self.replanner.run(), name="replanner")
            tg.create_task(self.uploader.run(), name="uploader")
            for view in views:
                tg.create_task(view(self), name="view")
            self.started.set()
