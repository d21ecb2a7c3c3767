"""The live view keeping up with the robot, on the web side's event loop: what the mailbox
holds is drained into the live view whenever the loop is woken (at most every
`DRAIN_INTERVAL`), and what is not published is asked for on the worker threads (a query
blocks): the world, the run, what happened before the view started, the occupancy grid.
When the view has news, `news()` is called to wake the pages."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Final, TypeVar

from common.log_follow import CurrentRun
from common.people import CrowdModel
from common.records import ExplainRequest, OccupancyGrid, RunInfo, SensorState, TaskEvent
from common.shell import Stopped
from common.validation import RecordError
from services.dashboard.intake import Intake
from services.dashboard.live import LiveView
from services.dashboard.mailbox import Mailbox
from services.dashboard.views import ModelView
from services.sim.world import World

log = logging.getLogger("whynav.dashboard")
T = TypeVar("T")

#: The mailbox is drained at most this often (s): hundreds of samples a second are taken a
#: few at a time, not one wake-up each.
DRAIN_INTERVAL: Final = 0.01
#: How often the live view asks for what is not published (s).
WORLD_RETRY, RUN_EVERY, OCCUPANCY_EVERY = 1.0, 5.0, 2.0
#: Decisions fetched from the controller's log for the path, when the view starts late.
HISTORY: Final = 3_000


@dataclass(frozen=True)
class Sources:
    """What the live view asks of the robot's services: blocking calls, each run on a worker
    thread; None (or an error) when the service is not there."""

    explain: Callable[[ExplainRequest], bytes]
    world: Callable[[], World | None]
    run: Callable[[], RunInfo | None]
    tasks: Callable[[], list[TaskEvent]]
    model: Callable[[], ModelView | None]
    occupancy: Callable[[], OccupancyGrid | None]
    #: (first, last) -> (decision id, x, y) of the stored decisions first..last.
    history: Callable[[int, int], list[tuple[int, float, float]]]
    #: (True/False) hear the robot's pose and scan, or stop hearing them: they are wanted
    #: only while a page is open (hundreds a second, each with a whole scan).
    watch_state: Callable[[bool], None] = lambda on: None
    #: The robot's pose and scan at its latest decision (for a page opened while nobody
    #: was listening to the pose).
    latest_state: Callable[[], SensorState | None] = lambda: None
    #: The crowd model the learner keeps (None: none learned, or no learner).
    crowd: Callable[[], CrowdModel | None] = lambda: None


class KeepUp:
    """Keeps `live` up with the robot. `news()` wakes the pages that have something new;
    `watched()` says whether a page is open (the occupancy grid is asked for only then)."""

    def __init__(
        self,
        live: LiveView,
        mailbox: Mailbox,
        sources: Sources,
        pool: ThreadPoolExecutor,
        *,
        news: Callable[[], None],
        watched: Callable[[], bool],
    ) -> None:
        self.live = live
        self.mailbox = mailbox
        self.sources = sources
        self.pool = pool
        self.news = news
        self.watched = watched
        self.current = CurrentRun(sources.run)
        self.intake = Intake(
            live, self.current, foreign=self._foreign, tasks_changed=self._tasks_changed
        )
        self._loop: asyncio.AbstractEventLoop | None = None
        self._poke: asyncio.Event | None = None
        self._run_wanted = False
        self._drained = 0.0

    def start(self) -> asyncio.Task[None]:
        """On the loop: drain the mailbox whenever it has samples from now on, and ask for
        what is not published until the task returned is cancelled."""
        loop = asyncio.get_running_loop()
        self._loop = loop
        self._poke = asyncio.Event()
        self.mailbox.bind(lambda: _wake(loop, self._woken))
        return asyncio.create_task(self._keep_up())

    def _woken(self) -> None:
        """Samples wait: drain now, or when DRAIN_INTERVAL has passed since the last drain
        (the mailbox does not wake the loop again meanwhile)."""
        assert self._loop is not None
        wait = self._drained + DRAIN_INTERVAL - self._loop.time()
        if wait > 0:
            self._loop.call_later(wait, self._drain)
        else:
            self._drain()

    def _drain(self) -> None:
        """Everything the mailbox holds into the live view; wake the pages that have news."""
        assert self._loop is not None
        self._drained = self._loop.time()
        latest, queued = self.mailbox.take()
        for kind, payload in queued:
            self.intake.handle(kind, payload)
        for kind, payload in latest.items():
            self.intake.handle(kind, payload)
        self.news()

    def _foreign(self, run: str) -> None:
        self._tasks_changed()

    def _tasks_changed(self) -> None:
        self._run_wanted = True
        if self._poke is not None:
            self._poke.set()

    async def _call(self, function: Callable[..., T], *args: Any) -> T | None:
        """A blocking call on a worker thread; None if it failed (logged)."""
        assert self._loop is not None
        try:
            return await self._loop.run_in_executor(self.pool, function, *args)
        except Stopped:
            raise asyncio.CancelledError from None
        except RecordError as e:
            log.debug("%s: %s", getattr(function, "__name__", "call"), e)
        except Exception:
            log.exception("asking for %s failed", getattr(function, "__name__", "data"))
        return None

    async def fresh_state(self) -> None:
        """The robot's pose and scan at its latest decision, if the view's are stale (a page
        opened while nobody was listening to the pose)."""
        state = await self._call(self.sources.latest_state)
        if state is not None and self.live.state_stale:
            self.live.on_state(state)
            self.news()

    async def _keep_up(self) -> None:
        """Ask for what is not published: the world (until the simulator answers), the run
        (now and then, and when a task event or another run's record was heard), what
        happened before the view started, and the occupancy grid while pages are open."""
        assert self._loop is not None and self._poke is not None
        loop = self._loop
        next_world = next_run = next_grid = 0.0
        caught_up = False
        while True:
            now = loop.time()
            if self.live.world is None and now >= next_world:
                world = await self._call(self.sources.world)
                if world is not None:
                    self.live.on_world(world)
                next_world = loop.time() + WORLD_RETRY
            if self._run_wanted or now >= next_run:
                self._run_wanted = False
                info = await self._call(self.current.now)
                next_run = loop.time() + RUN_EVERY
                if info is not None:
                    changed = self.live.on_run(info)
                    self.intake.replay()
                    if changed or not caught_up:
                        await self._catch_up(info)
                        caught_up = True
            if self.watched() and now >= next_grid:
                self.live.on_occupancy(await self._call(self.sources.occupancy))
                next_grid = loop.time() + OCCUPANCY_EVERY
            self.news()
            self._poke.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._poke.wait(), 0.5)

    async def _catch_up(self, info: RunInfo) -> None:
        """What the run did before the view heard it: its task events, the learned model,
        and the path of its last decisions."""
        for event in await self._call(self.sources.tasks) or []:
            if event.run == info.run:
                self.live.on_task(event)
        model = await self._call(self.sources.model)
        if model is not None:
            self.live.on_model(model)
        crowd = await self._call(self.sources.crowd)
        if crowd is not None:
            self.live.on_crowd(crowd)
        if info.decisions:
            first = max(1, info.decisions - HISTORY + 1)
            poses = await self._call(self.sources.history, first, info.decisions)
            if poses:
                self.live.history(poses)


def _wake(loop: asyncio.AbstractEventLoop, drain: Callable[[], None]) -> None:
    loop.call_soon_threadsafe(drain)
