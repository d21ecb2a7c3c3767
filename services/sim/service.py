"""The simulator as a Zenoh service: `sim/act`, `sim/reset`, `sim/world`, `sim/state`, and on
a floor with people `sim/people` (the robot's people detector) and `sim/people_truth` (every
person, for metrics and the live view only).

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
from pathlib import Path

import msgspec

from common.actions import Action as ActionRecord
from common.actions import ActionNameError, action_set_names, parse_action
from common.exit_codes import USAGE
from common.people import Contact, PeopleSeen, PeopleTruth
from common.priority import add_priority_argument, apply_priority
from common.records import COORDINATE_LIMIT, Pose, ResetRequest, SensorState
from common.requests import JSON, Reply, Request, decode_payload, encode_like
from common.shell import Shell, configure_logging, run_service
from common.validation import RecordError
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.sim.people.spec import (
    PeopleError,
    PeopleSpec,
    check_people,
    load_people,
    people_beside,
)
from services.sim.people.track_log import TrackWriter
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
    people = parser.add_mutually_exclusive_group()
    people.add_argument(
        "--people",
        metavar="FILE",
        help="the people of the world (whynav-people/1 JSON; default: the world file's "
        "NAME.people.json beside it, when there is one)",
    )
    people.add_argument(
        "--no-people", action="store_true", help="an empty floor, even if the world has people"
    )
    parser.add_argument(
        "--tracks",
        metavar="FILE",
        help="on a floor with people, log the robot's pose, its contacts and everyone's "
        "position after every action (the social metrics are measured from it)",
    )
    add_zenoh_arguments(parser, service=True)
    add_priority_argument(parser)
    parser.add_argument(
        "--actions",
        default="paper",
        choices=action_set_names(),
        help="the robot's action set (default: %(default)s)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor and motion noise")
    parser.add_argument(
        "--range-noise",
        type=float,
        default=0.0,
        metavar="SD_M",
        help="standard deviation of each laser range (m)",
    )
    parser.add_argument(
        "--motion-noise",
        type=float,
        default=0.0,
        metavar="SD_FRACTION",
        help="standard deviation of a move, as a fraction of its length",
    )
    parser.add_argument(
        "--turn-noise",
        type=float,
        default=0.0,
        metavar="SD_RAD",
        help="standard deviation of a turn (rad)",
    )
    parser.add_argument(
        "--time-step", type=float, default=0.05, metavar="S", help="physics step of a move (s)"
    )
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="pace actions in wall-clock time for live viewing (the same as --speed 1)",
    )
    parser.add_argument(
        "--speed",
        type=float,
        metavar="FACTOR",
        help="pace actions at FACTOR simulated seconds per wall-clock second (0.5: half speed)",
    )


def _float_parameter(request: Request, name: str) -> float | None:
    text = request.parameters.get(name)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or abs(value) > COORDINATE_LIMIT:
        raise RecordError("bad_parameter", f"{name}: {text[:40]!r} is not a finite number", name)
    return value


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


def parse_people_field(data: object) -> PeopleSpec:
    """The `people` of a reset request, checked (the error names what is wrong)."""
    try:
        spec = msgspec.convert(data, PeopleSpec)
    except msgspec.ValidationError as e:
        raise RecordError("bad_people", f"people: {e}", "people") from None
    try:
        return check_people(spec)
    except PeopleError as e:
        raise RecordError("bad_people", f"people: {e}", "people") from None


class SimService:
    """Owns the simulator; every method runs on a worker thread, never in a callback."""

    def __init__(
        self,
        sim: Simulator,
        publish: Callable[[SensorState], None],
        speed: float | None = None,
        publish_people: Callable[[PeopleSeen, PeopleTruth], None] | None = None,
        tracks: TrackWriter | None = None,
    ) -> None:
        self.sim = sim
        self._publish_state = publish
        self._publish_people = publish_people
        self.tracks = tracks
        #: Simulated seconds per wall-clock second, or None: as fast as it goes.
        self.speed = speed
        self.lock = threading.Lock()

    def publish(self, state: SensorState) -> None:
        """The state, and on a floor with people what the detector saw and everyone's truth."""
        self._publish_state(state)
        truth = self.sim.truth()
        if self._publish_people is not None and truth is not None:
            self._publish_people(state.people or PeopleSeen(time=state.time), truth)

    def act(self, request: Request) -> Reply:
        action = parse_act(request)
        with self.lock:
            began = time.monotonic()
            before = self.sim.time
            result = self.sim.act(action)
            self.publish(result.state)
            self._track(result.contacts, result.collided)
            if self.speed is not None:
                wait = (result.time - before) / self.speed - (time.monotonic() - began)
                if wait > 0:
                    time.sleep(wait)  # pacing the robot, the point of --speed
        return encode_like(request, result)

    def reset(self, request: Request) -> Reply:
        ask = parse_reset(request)
        world = None
        if ask.world is not None:
            try:
                world = parse_world(ask.world)
            except WorldError as e:
                raise RecordError("bad_world", f"world: {e}", "world") from None
        if ask.people is not None and world is None:
            raise RecordError(
                "bad_people", "people: a reset brings people only with a new world", "people"
            )
        people = parse_people_field(ask.people) if ask.people is not None else None
        with self.lock:
            state = self.sim.reset(ask.pose, world, people)
            self.publish(state)
            self._track(reset=True)
        return encode_like(request, state)

    def track_start(self) -> None:
        """The first sample of the track log: where everything starts."""
        with self.lock:
            self._track(reset=True)

    def _track(
        self, contacts: list[Contact] | None = None, collided: bool = False, reset: bool = False
    ) -> None:
        truth = self.sim.truth()
        if self.tracks is not None and truth is not None:
            sim = self.sim
            self.tracks.add(sim.time, sim.state.pose, truth, contacts, collided, reset)

    def people(self, request: Request) -> Reply:
        """What the detector reports now (an empty report on a floor without people)."""
        with self.lock:
            state = self.sim.state
            return encode_like(request, state.people or PeopleSeen(time=state.time))

    def people_truth(self, request: Request) -> Reply:
        """Everyone on the floor now (metrics and the live view; nobody on an empty floor)."""
        with self.lock:
            truth = self.sim.truth()
            return encode_like(request, truth or PeopleTruth(time=self.sim.time))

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
    configure_logging("sim")
    log.info("%s", apply_priority(args.priority))  # before Zenoh starts its threads
    try:
        world = load_world(args.world) if args.world else default_world()
    except WorldError as e:
        log.error("%s", e)
        return e.code
    if not (math.isfinite(args.time_step) and args.time_step > 0):
        log.error("--time-step must be a positive number of seconds")
        return USAGE
    speed = args.speed if args.speed is not None else (1.0 if args.realtime else None)
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        log.error("--speed must be a positive factor (1 = real time)")
        return USAGE
    config = SimConfig(
        actions=args.actions,
        time_step=args.time_step,
        range_noise=args.range_noise,
        motion_noise=args.motion_noise,
        turn_noise=args.turn_noise,
        seed=args.seed,
    )
    try:
        people = world_people(args.world, args.people, args.no_people)
        sim = Simulator(world, config, people)
    except PeopleError as e:
        log.error("%s", e)
        return e.code
    except RecordError as e:
        log.error("%s", e.message)
        return USAGE
    if sim.people is not None:
        log.info("%d people on the floor", int(sim.people.crowd.present.sum()))
    tracks = TrackWriter(args.tracks) if args.tracks and sim.people is not None else None
    return serve(sim, ZenohOptions.from_args(args), speed=speed, tracks=tracks)


def world_people(
    world: str | None, people: str | None, no_people: bool = False
) -> PeopleSpec | None:
    """The people a world is run with: the file given, else the one beside the world file."""
    if no_people:
        return None
    if people is not None:
        return load_people(people)
    if world is None:
        return None
    path = Path(world) if Path(world).is_file() else shipped_world_path(world)
    return people_beside(path) if path is not None else None


def serve(
    sim: Simulator,
    options: ZenohOptions,
    *,
    speed: float | None = None,
    tracks: TrackWriter | None = None,
) -> int:
    """Serve the simulator's keys until stopped."""
    try:
        return run_service("sim", options, lambda shell: _serve(shell, sim, speed, tracks))
    finally:
        if tracks is not None:
            tracks.close()


def _serve(shell: Shell, sim: Simulator, speed: float | None, tracks: TrackWriter | None) -> None:
    keys = shell.keys
    publisher = shell.publisher(keys.sim_state, lossless=False)
    seen_out = shell.publisher(keys.sim_people, lossless=False)
    truth_out = shell.publisher(keys.sim_people_truth, lossless=False)
    encoder = msgspec.msgpack.Encoder()

    def people(seen: PeopleSeen, truth: PeopleTruth) -> None:
        seen_out.put(encoder.encode(seen))
        truth_out.put(encoder.encode(truth))

    service = SimService(
        sim, lambda state: publisher.put(encoder.encode(state)), speed, people, tracks
    )
    routes = {
        keys.sim_act: service.act,
        keys.sim_reset: service.reset,
        keys.sim_world: service.world,
        keys.sim_state: service.current,
        keys.sim_scan: service.scan,
        keys.sim_people: service.people,
        keys.sim_people_truth: service.people_truth,
    }
    for key, handler in routes.items():
        shell.serve(key, handler, ahead=key == keys.sim_act)  # acting is the control loop
    shell.announce()
    service.publish(sim.state)
    service.track_start()
    log.info("serving %s on %s (world %s)", keys.prefix, shell.options.router, sim.world.name)
    shell.run()
