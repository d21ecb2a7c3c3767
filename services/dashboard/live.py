"""The live view's state, and what each open page still has to be sent.

`LiveView` keeps what a page needs to draw the robot now (the world, the latest pose and
scan, the path so far, the targets, the plan, the learned model, the occupancy grid and the
recent decisions) and one `Outbox` per page. Updates go into every outbox; a page's sender
takes a frame from its outbox when it can send. An outbox coalesces: the latest state
replaces the one before, the feed keeps only its newest lines (and counts what it skipped),
and a page that fell too far behind gets a whole snapshot instead of the pieces. So a slow
page costs memory bounded by the limits, and never holds anyone else up.

Plain Python over dicts and msgspec Structs: no asyncio, no Zenoh, no clock."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from common.people import CrowdModel, PeopleTruth
from common.records import Explanation, OccupancyGrid, RunInfo, SensorState, TaskEvent
from services.dashboard.feed import Feed
from services.dashboard.views import (
    DecisionView,
    ModelView,
    crowd_view,
    feed_item,
    model_view,
    occupancy_view,
    people_view,
    plan_view,
    run_view,
    state_view,
    task_view,
    world_view,
)
from services.sim.world import World


@dataclass(frozen=True)
class Limits:
    """How much the live view holds, and sends to one page at once."""

    #: Decisions in the feed (the server's backlog and the page's list).
    feed: int = 200
    #: Points of the path so far; beyond it every second point is dropped.
    path: int = 20_000
    #: The path gains a point when the robot has moved at least this far (m).
    path_step: float = 0.05
    #: Task events kept (a mission of more targets keeps the newest).
    tasks: int = 5_000


@dataclass
class Outbox:
    """What one page has not been sent yet."""

    limits: Limits
    state: dict[str, Any] | None = None
    #: Everyone on the floor now (a floor with people), the newest replacing the one before.
    people: dict[str, Any] | None = None
    feed: Feed = field(init=False)
    path: list[list[float]] = field(default_factory=list)
    tasks: list[dict[str, Any]] = field(default_factory=list)
    plan_changed: bool = False
    run_changed: bool = False
    model_changed: bool = False
    occupancy_changed: bool = False
    world_changed: bool = False
    crowd_changed: bool = False
    #: The page needs everything again (it fell behind, or the run changed).
    needs_snapshot: bool = True
    #: Decisions that went by while this page could not keep up.
    skipped: int = 0
    #: Answers to the page's questions, sent before anything else.
    replies: list[dict[str, Any]] = field(default_factory=list)
    dirty: bool = True

    def __post_init__(self) -> None:
        self.feed = Feed(self.limits.feed)

    def add_feed(self, item: dict[str, Any]) -> None:
        self.skipped += self.feed.add(item)
        self.dirty = True

    def add_reply(self, message: dict[str, Any]) -> None:
        self.replies.append(message)
        self.dirty = True

    def add_path(self, point: list[float]) -> None:
        if len(self.path) >= self.limits.path:
            self.needs_snapshot = True
            self.path.clear()
        elif not self.needs_snapshot:
            self.path.append(point)
        self.dirty = True

    def add_task(self, event: dict[str, Any]) -> None:
        if len(self.tasks) >= self.limits.tasks:
            self.needs_snapshot = True
            self.tasks.clear()
        elif not self.needs_snapshot:
            self.tasks.append(event)
        self.dirty = True

    def clear(self) -> None:
        self.state = None
        self.people = None
        self.crowd_changed = False
        self.feed.clear()
        self.path.clear()
        self.tasks.clear()
        self.plan_changed = self.run_changed = self.world_changed = False
        self.model_changed = self.occupancy_changed = False
        self.skipped = 0


class LiveView:
    """The live view's state and its pages' outboxes."""

    def __init__(
        self,
        limits: Limits | None = None,
        words: dict[str, str] | None = None,
        actions: dict[str, Any] | None = None,
    ) -> None:
        self.limits = limits or Limits()
        #: action name -> the -ing phrase the feed shows ("bearing left").
        self.words = words or {}
        #: action name -> kind, magnitude, words (sent once to each page).
        self.actions = actions or {}
        self.world: dict[str, Any] | None = None
        self.run: str = ""
        self.run_info: dict[str, Any] | None = None
        self.state: dict[str, Any] | None = None
        self.feed = Feed(self.limits.feed)
        self.path: list[list[float]] = []
        self.tasks: deque[dict[str, Any]] = deque(maxlen=self.limits.tasks)
        self.plan: dict[str, Any] | None = None
        self._plan_key: tuple[int, int] | None = None
        self.model: dict[str, Any] | None = None
        self.occupancy: dict[str, Any] | None = None
        #: Everyone on the floor (the simulator's truth) and the crowd model learned.
        self.people: dict[str, Any] | None = None
        self.crowd: dict[str, Any] | None = None
        self.decisions = 0
        #: The simulated time of the newest decision's state (a state older than it is stale).
        self.decided_at: float | None = None
        self.outboxes: list[Outbox] = []

    # ----------------------------------------------------------------- pages

    def open_page(self) -> Outbox:
        outbox = Outbox(self.limits)
        self.outboxes.append(outbox)
        return outbox

    def close_page(self, outbox: Outbox) -> None:
        if outbox in self.outboxes:
            self.outboxes.remove(outbox)

    def snapshot(self) -> dict[str, Any]:
        """Everything a page needs to draw the robot now."""
        return {
            "type": "snapshot",
            "limits": {"feed": self.limits.feed, "path": self.limits.path},
            "actions": self.actions,
            "world": self.world,
            "run": self.run_info or ({"run": self.run} if self.run else None),
            "state": self.state,
            "path": self.path,
            "tasks": list(self.tasks),
            "plan": self.plan,
            "model": self.model,
            "occupancy": self.occupancy,
            "people": self.people,
            "crowd": self.crowd,
            "feed": list(self.feed),
            "decisions": self.decisions,
        }

    def take(self, outbox: Outbox) -> list[dict[str, Any]]:
        """The messages this page is owed now (a snapshot, or a frame and the large pieces
        that changed), emptying its outbox; [] if nothing is new."""
        if not outbox.dirty:
            return []
        outbox.dirty = False
        messages, outbox.replies = outbox.replies, []
        if outbox.needs_snapshot:
            outbox.needs_snapshot = False
            outbox.clear()
            return [*messages, self.snapshot()]
        if outbox.world_changed:
            messages.append({"type": "world", "world": self.world})
        if outbox.model_changed:
            messages.append({"type": "model", "model": self.model})
        if outbox.occupancy_changed:
            messages.append({"type": "occupancy", "occupancy": self.occupancy})
        if outbox.crowd_changed:
            messages.append({"type": "crowd", "crowd": self.crowd})
        frame: dict[str, Any] = {"type": "frame", "decisions": self.decisions}
        if outbox.state is not None:
            frame["state"] = outbox.state
        if outbox.people is not None:
            frame["people"] = outbox.people
        if outbox.feed:
            frame["feed"] = list(outbox.feed)
        if outbox.skipped:
            frame["skipped"] = outbox.skipped
        if outbox.path:
            frame["path"] = list(outbox.path)
        if outbox.tasks:
            frame["tasks"] = list(outbox.tasks)
        if outbox.plan_changed:
            frame["plan"] = self.plan
        if outbox.run_changed:
            frame["run"] = self.run_info
        outbox.clear()
        if len(frame) > 2:
            messages.append(frame)
        return messages

    # ----------------------------------------------------------------- updates

    def on_world(self, world: World) -> None:
        self.world = world_view(world)
        for outbox in self.outboxes:
            outbox.world_changed = outbox.dirty = True

    def on_run(self, info: RunInfo) -> bool:
        """The controller's run; True if it is another run than the one shown (everything of
        the old one is forgotten and every page starts over)."""
        changed = bool(self.run) and info.run != self.run
        if changed:
            self._forget_run()
        self.run = info.run
        self.run_info = run_view(info)
        for outbox in self.outboxes:
            if changed:
                outbox.needs_snapshot = True
            outbox.run_changed = outbox.dirty = True
        return changed

    def _forget_run(self) -> None:
        self.feed.clear()
        self.path.clear()
        self.tasks.clear()
        self.plan = None
        self._plan_key = None
        self.decisions = 0

    def pose_of(self, decision: int) -> tuple[float, float, float] | None:
        """The pose of a decision still in the feed."""
        for item in reversed(self.feed):
            if item["n"] == decision and item["pose"] is not None:
                x, y, theta = item["pose"]
                return float(x), float(y), float(theta)
        return None

    @property
    def robot(self) -> tuple[float, float, float] | None:
        """Where the robot is now, if known."""
        if self.state is None:
            return None
        x, y, theta = self.state["pose"]
        return float(x), float(y), float(theta)

    @property
    def target(self) -> tuple[float, float] | None:
        """The target under way, or after the mission the last one (a what-if needs one)."""
        for event in reversed(self.tasks):
            if event["target"] is not None:
                x, y = event["target"]
                return float(x), float(y)
        return None

    @property
    def state_stale(self) -> bool:
        """No state, or one older than a decision heard since (nobody was listening). Told by
        the simulated time, not by the order they arrived in: the decision a state led to
        may be heard after the state the decision's action led to."""
        if self.state is None:
            return True
        return self.decided_at is not None and self.decided_at > self.state["time"]

    def on_state(self, state: SensorState) -> None:
        view = state_view(state)
        self.state = view
        for outbox in self.outboxes:
            outbox.state = view
            outbox.dirty = True

    def on_people(self, truth: PeopleTruth) -> None:
        """Everyone on the floor now: drawn with their walking direction."""
        view = people_view(truth)
        self.people = view
        for outbox in self.outboxes:
            outbox.people = view
            outbox.dirty = True

    def on_crowd(self, model: CrowdModel) -> None:
        """The crowd model the learner keeps (an older revision than the one shown is not)."""
        if self.crowd is not None and model.revision < self.crowd["revision"]:
            return
        view = crowd_view(model)
        if view is None:
            return
        self.crowd = view
        for outbox in self.outboxes:
            outbox.crowd_changed = outbox.dirty = True

    def on_decision(self, record: DecisionView) -> None:
        """A decision's pose extends the path; its plan (tier 2) replaces the one shown."""
        if record.decision >= self.decisions and record.time is not None:
            self.decided_at = record.time
        self.decisions = max(self.decisions, record.decision)
        if record.pose is not None:
            self._extend_path(record.decision, record.pose[0], record.pose[1])
        plan = record.plan
        key = None if plan is None else (plan.id, plan.current)
        if key != self._plan_key:
            self._plan_key = key
            self.plan = None if plan is None else plan_view(plan)
            for outbox in self.outboxes:
                outbox.plan_changed = outbox.dirty = True

    def _extend_path(self, decision: int, x: float, y: float) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            return
        if self.path:
            last = self.path[-1]
            if math.hypot(x - last[0], y - last[1]) < self.limits.path_step:
                return
        point = [round(x, 2), round(y, 2), decision]
        self.path.append(point)
        if len(self.path) > self.limits.path:
            self.path = self.path[::2]
            for outbox in self.outboxes:
                outbox.needs_snapshot = outbox.dirty = True
            return
        for outbox in self.outboxes:
            outbox.add_path(point)

    def history(self, poses: list[tuple[int, float, float]]) -> None:
        """The path before the service started (decision id, x, y, from the controller's log):
        put before what was heard live."""
        heard = self.path
        self.path = []
        for decision, x, y in sorted(poses):
            if heard and decision >= heard[0][2]:
                break
            self._extend_quietly(decision, x, y)
        self.path += [p for p in heard if not self.path or p[2] > self.path[-1][2]]
        if len(self.path) > self.limits.path:
            step = math.ceil(len(self.path) / self.limits.path)
            self.path = self.path[::step]
        for outbox in self.outboxes:
            outbox.needs_snapshot = outbox.dirty = True

    def _extend_quietly(self, decision: int, x: float, y: float) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            return
        if self.path and math.hypot(x - self.path[-1][0], y - self.path[-1][1]) < (
            self.limits.path_step
        ):
            return
        self.path.append([round(x, 2), round(y, 2), decision])

    def on_explanation(self, explanation: Explanation) -> dict[str, Any]:
        item = feed_item(explanation, self.words)
        self.feed.add(item)
        self.decisions = max(self.decisions, explanation.decision)
        for outbox in self.outboxes:
            outbox.add_feed(item)
        return item

    def on_task(self, event: TaskEvent) -> None:
        view = task_view(event)
        known = {(t["kind"], t["task"]) for t in self.tasks}
        if (view["kind"], view["task"]) in known:
            return  # heard live and fetched from the log: shown once
        self.tasks.append(view)
        for outbox in self.outboxes:
            outbox.add_task(view)

    def on_model(self, model: ModelView) -> None:
        if self.model is not None and model.revision < self.model["revision"]:
            return  # an older model than the one shown
        self.model = model_view(model)
        for outbox in self.outboxes:
            outbox.model_changed = outbox.dirty = True

    def on_occupancy(self, grid: OccupancyGrid | None) -> None:
        """The controller's occupancy grid (tier 2), or None when it serves none."""
        view = None if grid is None else occupancy_view(grid)
        if view is None and self.occupancy is None:
            return
        if (
            view is not None
            and self.occupancy is not None
            and (view["revision"] == self.occupancy["revision"])
        ):
            return
        self.occupancy = view
        for outbox in self.outboxes:
            outbox.occupancy_changed = outbox.dirty = True
