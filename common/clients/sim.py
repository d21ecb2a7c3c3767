"""The simulator over Zenoh, as a Robot (common/robot.py): the controller drives it exactly as
an in-process Simulator. An action the simulator does not answer is carried out again once it
is back (a fresh simulator is first put back where the decision was made)."""

from __future__ import annotations

import logging
from collections.abc import Callable

import msgspec

from common.actions import Action
from common.records import ActResult, LaserGeometry, Pose, ResetRequest, SensorState
from common.shell import Shell
from common.validation import error_from_reply

log = logging.getLogger("whynav.controller")


class SimGone(Exception):
    """The simulator did not answer."""


class SimClient:
    """The controller's side of the simulator's keys."""

    def __init__(self, shell: Shell, timeout: float) -> None:
        self.shell = shell
        self.keys = shell.keys
        self.timeout = timeout
        self._laser: LaserGeometry | None = None
        self._last: SensorState | None = None

    def _get(
        self, key: str, payload: bytes | None = None, meanwhile: Callable[[], None] | None = None
    ) -> bytes:
        replies = self.shell.get(key, payload=payload, timeout=self.timeout, meanwhile=meanwhile)
        for reply in replies:
            if reply.ok is not None:
                return reply.ok.payload.to_bytes()
            if reply.err is not None:
                raise error_from_reply(reply.err.payload.to_bytes(), "sim_error")
        raise SimGone(key)

    def _state(self, data: bytes) -> SensorState:
        state = msgspec.msgpack.decode(data, type=SensorState)
        self._laser = state.laser
        self._last = state
        return state

    @property
    def laser(self) -> LaserGeometry:
        if self._laser is None:
            self.sense()
        assert self._laser is not None
        return self._laser

    def wait(self) -> None:
        """Until the simulator is there (Stopped if the controller is told to stop)."""
        self.shell.wait_for("sim", what="the simulator")

    def sense(self) -> SensorState:
        return self._state(self._get(self.keys.sim_state))

    def reset(self, pose: Pose | None = None) -> SensorState:
        return self._state(
            self._get(self.keys.sim_reset, msgspec.msgpack.encode(ResetRequest(pose=pose)))
        )

    def scan_at(self, pose: Pose) -> SensorState:
        data = self._get(self.keys.sim_scan, msgspec.msgpack.encode(pose))
        return msgspec.msgpack.decode(data, type=SensorState)

    def world(self) -> dict[str, object]:
        data = msgspec.json.decode(self._get(self.keys.sim_world))
        assert isinstance(data, dict)
        return data

    def act(self, action: Action, meanwhile: Callable[[], None] | None = None) -> ActResult:
        """Carry out `action` (`meanwhile` called once the request is sent); if the simulator
        is gone, pause until it is back, put the robot back where the decision was made if it
        came back fresh, and try again."""
        before = self._last
        request = msgspec.msgpack.encode(action)
        while True:
            try:
                data = self._get(self.keys.sim_act, request, meanwhile)
                result = msgspec.msgpack.decode(data, type=ActResult)
                self._last = result.state
                return result
            except SimGone:
                log.warning("the simulator stopped answering; pausing")
            # `meanwhile` ran with the first request: a retry tells nothing again (the
            # controller's would publish its record twice)
            meanwhile = None
            self.wait()
            try:
                now = self.sense()
                if before is not None and now.pose != before.pose:
                    if now.seq != 0:  # it acted before it went away: that was the action
                        return ActResult(
                            action=action.name,
                            moved=0.0,
                            turned=0.0,
                            collided=False,
                            time=now.time,
                            state=now,
                        )
                    self.reset(before.pose)  # a fresh simulator: back where the decision was
            except SimGone:
                continue
            log.info("the simulator is back; resuming")
