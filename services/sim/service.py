"""The simulator as a Zenoh service: `sim/act`, `sim/reset`, `sim/world`, `sim/state`.

A thin shell over `Simulator`: queries are answered on worker threads, one lock keeps
the robot's state consistent, and a refused request changes nothing.
"""

from __future__ import annotations

import argparse
import logging
import math
import threading
import time
from collections.abc import Callable

import msgspec

from common.actions import Action as ActionRecord
from common.actions import ActionNameError, parse_action
from common.keys import Keys
from common.records import Pose, ResetRequest, SensorState
from common.service import (
    JSON,
    Reply,
    Request,
    close_session,
    decode_payload,
    encode_like,
    open_session,
    serve_queries,
    stop_event_on_signals,
)
from common.validation import RecordError
from common.zenoh_conf import add_zenoh_arguments, router_of, session_config
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import (
    WorldError,
    default_world,
    load_world,
    parse_world,
    shipped_world_path,
)

log = logging.getLogger("whynav.sim")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", help="world file or shipped world name (default: office)")
    add_zenoh_arguments(parser)
    parser.add_argument("--profile", default="paper", help="action table: paper or semaforr-2021")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor and motion noise")
    parser.add_argument("--range-noise", type=float, default=0.0, metavar="SD_M")
    parser.add_argument("--motion-noise", type=float, default=0.0, metavar="SD_FRACTION")
    parser.add_argument("--turn-noise", type=float, default=0.0, metavar="SD_RAD")
    parser.add_argument("--time-step", type=float, default=0.05, metavar="S")
    parser.add_argument(
        "--realtime", action="store_true", help="pace actions in wall-clock time for live viewing"
    )


def _float_parameter(request: Request, name: str) -> float | None:
    text = request.parameters.get(name)
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise RecordError("bad_parameter", f"{name}: {text!r} is not a number", name) from None


def parse_act(request: Request) -> ActionRecord:
    """An action from the payload (Action as MessagePack or JSON) or `?action=forward:4`."""
    if request.payload:
        return decode_payload(request, ActionRecord)
    name = request.parameters.get("action")
    if name is None:
        raise RecordError("missing_action", "action: give an Action payload or ?action=", "action")
    try:
        action = parse_action(name)
    except ActionNameError as e:
        raise RecordError("unknown_action", f"action: {e}", "action") from None
    magnitude = _float_parameter(request, "magnitude")
    if magnitude is not None:
        action = ActionRecord(action.kind, action.index, magnitude)
    return action


def parse_reset(request: Request) -> ResetRequest:
    if request.payload:
        return decode_payload(request, ResetRequest)
    x, y, theta = (_float_parameter(request, k) for k in ("x", "y", "theta"))
    pose = None
    if x is not None or y is not None:
        if x is None or y is None:
            raise RecordError("bad_pose", "pose: give both x and y", "pose")
        pose = Pose(x, y, theta or 0.0)
    world = None
    if "world" in request.parameters:
        path = shipped_world_path(request.parameters["world"])
        if path is None:
            raise RecordError(
                "unknown_world", f"world: no shipped world {request.parameters['world']!r}", "world"
            )
        world = msgspec.json.decode(path.read_bytes())
    return ResetRequest(pose=pose, world=world)


class SimService:
    """Owns the simulator; every method runs on a worker thread, never in a callback."""

    def __init__(
        self, sim: Simulator, publish: Callable[[SensorState], None], realtime: bool = False
    ) -> None:
        self.sim = sim
        self.publish = publish
        self.realtime = realtime
        self.lock = threading.Lock()

    def act(self, request: Request) -> Reply:
        action = parse_act(request)
        with self.lock:
            began = time.monotonic()
            before = self.sim.time
            result = self.sim.act(action)
            self.publish(result.state)
            if self.realtime:
                wait = (result.time - before) - (time.monotonic() - began)
                if wait > 0:
                    time.sleep(wait)
        return encode_like(request, result)

    def reset(self, request: Request) -> Reply:
        ask = parse_reset(request)
        world = None
        if ask.world is not None:
            try:
                world = parse_world(ask.world)
            except WorldError as e:
                raise RecordError("bad_world", f"world: {e}", "world") from None
        with self.lock:
            state = self.sim.reset(ask.pose, world)
            self.publish(state)
        return encode_like(request, state)

    def current(self, request: Request) -> Reply:
        """The state now (the same as the last one published on sim/state)."""
        with self.lock:
            return encode_like(request, self.sim.state)

    def scan(self, request: Request) -> Reply:
        """A scan from a hypothetical pose (?x=;y=;theta= or a Pose payload); nothing moves."""
        if request.payload:
            pose = decode_payload(request, Pose)
        else:
            x, y, theta = (_float_parameter(request, k) for k in ("x", "y", "theta"))
            if x is None or y is None:
                raise RecordError("bad_pose", "pose: give x and y (and theta)", "pose")
            pose = Pose(x, y, theta or 0.0)
        with self.lock:
            return encode_like(request, self.sim.scan_at(pose))

    def world(self, request: Request) -> Reply:
        with self.lock:
            return Reply(self.sim.world.to_json(), JSON)


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s sim %(levelname)s %(message)s")
    try:
        world = load_world(args.world) if args.world else default_world()
    except WorldError as e:
        log.error("%s", e)
        return 2
    for name, value in (("time-step", args.time_step),):
        if not (math.isfinite(value) and value > 0):
            log.error("--%s must be a positive number", name)
            return 2
    config = SimConfig(
        profile=args.profile, time_step=args.time_step, range_noise=args.range_noise,
        motion_noise=args.motion_noise, turn_noise=args.turn_noise, seed=args.seed,
    )  # fmt: skip
    keys = Keys(args.robot)
    stop = stop_event_on_signals()
    session = open_session(session_config(args))
    workers: list[threading.Thread] = []
    try:
        publisher = session.declare_publisher(keys.sim_state)
        encoder = msgspec.msgpack.Encoder()
        service = SimService(
            Simulator(world, config),
            publish=lambda state: publisher.put(encoder.encode(state)),
            realtime=args.realtime,
        )
        routes = {
            keys.sim_act: service.act,
            keys.sim_reset: service.reset,
            keys.sim_world: service.world,
            keys.sim_state: service.current,
            keys.sim_scan: service.scan,
        }
        for key, handler in routes.items():
            workers.append(serve_queries(session.declare_queryable(key), handler, f"sim:{key}"))
        token = session.liveliness().declare_token(keys.alive("sim"))
        service.publish(service.sim.state)
        log.info("serving %s on %s (world %s)", keys.prefix, router_of(args), world.name)
        stop.wait()
        token.undeclare()
    finally:  # closing the session undeclares the queryables and ends their workers
        close_session(session, workers)
    log.info("stopped")
    return 0
