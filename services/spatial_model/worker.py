"""Learning while the robot travels: decisions followed through the controller's log
(`common.log_follow`: a forged run refused, a gap or a conflict settled by the log), targets
learned from the controller's log of task events (so a forged event teaches nothing), what was
missed while the learner or the router was away caught up on (docs/architecture.md)."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

from common.clients.controller import ControllerClient
from common.log_follow import LogFollower
from common.people import CrowdModel
from common.records import SpatialModel, TaskEvent
from common.shell import Inbox, Shell
from services.spatial_model.core import SpatialModelCore

log = logging.getLogger("whynav.spatial_model")
#: At start, how long to wait for the controller to catch up on what it did meanwhile (s).
CATCH_UP_WAIT = 10.0
#: After this long without a message, the controller's task events are checked anyway (s).
IDLE_CHECK = 5.0
#: Reached targets heard but not yet found in the controller's log, kept at most.
HEARD_KEPT = 64
#: The crowd model is published at most this often (wall-clock s): for the live view.
CROWD_EVERY = 1.0


class LearnerWorker:
    """The learner's one worker: `learn` drains the inbox of decisions and task events (the
    gaps the live decisions show are fetched on it too: nothing here waits on a person)."""

    def __init__(
        self,
        shell: Shell,
        core: SpatialModelCore,
        controller: ControllerClient,
        publish: Callable[[SpatialModel], None],
        publish_crowd: Callable[[CrowdModel], None] | None = None,
    ) -> None:
        self.shell = shell
        self.core = core
        self.controller = controller
        self.publish = publish
        self.publish_crowd = publish_crowd
        self._crowd_sent = (0, -CROWD_EVERY)  # revision, when
        self.current = controller.current_run()
        self.follower = LogFollower(
            core.ledger, controller.fetch, self.current, name="spatial_model"
        )
        #: reached targets heard but not yet found in the controller's log
        self.heard: dict[str, TaskEvent] = {}

    def learn(self, inbox: Inbox[tuple[str, bytes]]) -> None:
        if self.shell.wait_for("controller", CATCH_UP_WAIT, what="the controller"):
            self.catch_up()
        while not self.shell.stop.is_set():
            item = inbox.get(IDLE_CHECK)
            self.send_crowd(force=item is None)
            if item is None:  # quiet for a while: a reached target may have gone unheard
                self.settle()
                continue
            kind, payload = item
            if kind == "decision":
                record = self.core.heard_decision(payload)
                if record is not None:
                    self.follower.heard(record)
                    self.fill_gaps()
                continue
            event = self.core.heard_event(payload)
            if event is not None and event.kind != "started":
                if event.kind == "reached":
                    self.heard[f"{event.run}:{event.task}"] = event
                self.settle()

    def send_crowd(self, force: bool = False) -> None:
        """The crowd model, when it changed, at most every CROWD_EVERY s (or now: `force`)."""
        if self.publish_crowd is None:
            return
        model = self.core.crowd.model
        revision, when = self._crowd_sent
        now = time.monotonic()
        if model is None or model.revision == revision:
            return
        if force or now - when >= CROWD_EVERY:
            self._crowd_sent = (model.revision, now)
            self.publish_crowd(model)

    def fill_gaps(self) -> None:
        """The gaps and conflicts the live decisions showed, settled by the log now."""
        for run, first, last, settle in self.follower.gaps.drain():
            self.follower.catch_up(run, first, last, settle)

    def catch_up(self) -> bool:
        """Learn what the controller's log has; False if the controller did not answer."""
        info = self.current.now()
        if info is None:
            return False
        fill = self.follower.catch_up
        for model in self.core.catch_up(info.run, self.controller.tasks, fill):
            self.publish(model)
        return True

    def settle(self) -> None:
        """Learn from the controller's log; a reached target heard but never found there is
        learned as heard only once no controller answers (a mission that ended without
        --linger leaves nobody to ask)."""
        asked = self.shell.alive("controller") and self.catch_up()
        unlearned = any(k not in self.core.keeper.model.learned for k in self.heard)
        if not asked or (unlearned and not self.shell.alive("controller")):
            # nobody to ask, or the controller left while it was asked (its log's last
            # answers may be lost with it): what was heard is all there is
            for event in list(self.heard.values()):
                if self.core.learn_event(event, None):
                    self.publish(self.core.keeper.model)
        learned = self.core.keeper.model.learned
        for key in [k for k in self.heard if k in learned]:
            del self.heard[key]
        while len(self.heard) > HEARD_KEPT:
            del self.heard[next(iter(self.heard))]
