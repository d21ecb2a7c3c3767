"""The simulator's pure core: one world, one Freight body, one laser, a seeded RNG.

No Zenoh and no wall clock here: an action goes in, an ActResult comes out, and the
same world, start, seed and actions always give the same trajectory.

A world may have people (a PeopleSpec, saved beside its file): then every reset starts them
afresh from the seed (services/sim/people/session.py), the robot's moves, turns and pauses
step them, the laser sees them, the sensor state carries the people detector's report, and
an action's result its contacts with people. Without people nothing of that runs, and the
simulator is exactly what it was.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from common.actions import Action, ActionSet, action_set
from common.people import PeopleSeen, PeopleTruth
from common.records import ActResult, LaserGeometry, Pose, SensorState
from common.units import place
from common.validation import RecordError
from services.sim.body import Body, Motion
from services.sim.laser import Laser, LaserSpec
from services.sim.people.session import PeopleOnFloor
from services.sim.people.spec import PeopleError, PeopleSpec
from services.sim.world import ROBOT_RADIUS, World, point_segment_distances


@dataclass(frozen=True)
class SimConfig:
    """Physics, sensor and noise settings. Noise is off by default."""

    #: The action set the robot has (common/data/action_sets.toml).
    actions: str = "paper"
    time_step: float = 0.05
    max_speed: float = 1.0
    turn_rate: float = 1.5
    radius: float = ROBOT_RADIUS
    #: Standard deviation of each beam's range (m).
    range_noise: float = 0.0
    #: Standard deviation of a move's distance, as a fraction of the distance.
    motion_noise: float = 0.0
    #: Standard deviation of a turn's angle (rad).
    turn_noise: float = 0.0
    seed: int = 0


def people_seed(seed: int, resets: int) -> int:
    """The crowd's seed after the `resets`-th reset of a simulator seeded `seed`."""
    return int(np.random.SeedSequence([seed, resets, 0x9E0]).generate_state(1)[0])


class Simulator:
    def __init__(
        self, world: World, config: SimConfig | None = None, people: PeopleSpec | None = None
    ) -> None:
        """`people`: the world's people (None, or a spec of nobody: an empty floor)."""
        self.config = config or SimConfig()
        self.table: ActionSet = action_set(self.config.actions)
        self.spec = LaserSpec()
        self._resets = 0
        self.seq = -1
        self.people_spec = people if people is not None and people.people else None
        self.people: PeopleOnFloor | None = None
        self._load(world)
        self.reset()

    def _load(self, world: World) -> None:
        self.world = world
        self.caster = Laser(world.walls, self.spec)
        c = self.config
        self.body = Body(
            world.walls,
            c.radius,
            time_step=c.time_step,
            max_speed=c.max_speed,
            turn_rate=c.turn_rate,
        )

    # ------------------------------------------------------------------ commands

    def reset(
        self,
        pose: Pose | None = None,
        world: World | None = None,
        people: PeopleSpec | None = None,
    ) -> SensorState:
        """Place the robot (default: the world's start); a new world replaces the old one,
        and its people (`people`; a new world without them has nobody). The people, if any,
        start afresh from their spec and the seed.

        A pose inside a wall, outside the bounds or on a person is refused and changes
        nothing."""
        target_world = world or self.world
        pose = pose or target_world.start
        self._check_pose(pose, target_world)
        spec = self.people_spec if world is None else people
        spec = spec if spec is not None and spec.people else None
        if spec is not None:
            self._check_clear_of_people(pose, spec)
        saved = (self.world, self.caster, self.body, self.body.pose)
        if world is not None:
            self._load(world)
        self.body.place(pose)
        crowd = None
        if spec is not None:
            try:
                seed = people_seed(self.config.seed, self._resets + 1)
                crowd = PeopleOnFloor(self.world, spec, self.body, seed=seed)
            except PeopleError as e:
                self.world, self.caster, self.body = saved[:3]
                self.body.place(saved[3])
                raise RecordError("bad_people", f"people: {e}", "people") from None
        self.people_spec = spec
        self.people = crowd
        self._resets += 1
        self.rng = np.random.default_rng([self.config.seed, self._resets])
        self.time = 0.0
        self.seq += 1
        self._state = self._sense()
        return self._state

    def act(self, action: Action, meanwhile: Callable[[], None] | None = None) -> ActResult:
        """Execute one action; an action the action set does not have moves nothing.
        `meanwhile` (the Robot contract) is called first: in-process nothing overlaps."""
        if meanwhile is not None:
            meanwhile()
        magnitude = self._magnitude(action)
        motion = self._execute(action, magnitude)
        self.time += motion.duration
        self.seq += 1
        self._state = self._sense()
        contacts = self.people.take_contacts() if self.people is not None else []
        return ActResult(
            action=action.name,
            moved=motion.moved,
            turned=motion.turned,
            collided=motion.collided,
            time=self.time,
            state=self._state,
            contacts=contacts,
        )

    @property
    def state(self) -> SensorState:
        return self._state

    def sense(self) -> SensorState:
        """What the robot senses now (the Robot contract)."""
        return self._state

    @property
    def laser(self) -> LaserGeometry:
        return self.spec.geometry

    def scan_at(self, pose: Pose) -> SensorState:
        """What the robot would sense at `pose` (noise-free), without moving it: the walls,
        and the people where they are now."""
        self._check_pose(pose, self.world)
        ranges = self.caster.scan(pose.x, pose.y, pose.theta)
        seen = None
        if self.people is not None:
            ranges, seen = self.people.see(pose, ranges, self.laser, noise=False)
        return self._state_of(pose, ranges, seen)

    def truth(self) -> PeopleTruth | None:
        """Everyone on the floor now (metrics and the live view only), None without people."""
        return self.people.truth() if self.people is not None else None

    # ------------------------------------------------------------------ internals

    def _check_pose(self, pose: Pose, world: World) -> None:
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.theta)):
            raise RecordError("bad_pose", f"pose: {pose} is not finite", "pose")
        x0, y0, x1, y1 = world.bounds
        if not (x0 <= pose.x <= x1 and y0 <= pose.y <= y1):
            raise RecordError(
                "outside_floor",
                f"pose: {place(pose.x, pose.y)} lies outside the floor of {world.name}, which "
                f"spans x {x0:g} to {x1:g} m and y {y0:g} to {y1:g} m",
                "pose",
            )
        gap = float(point_segment_distances(pose.x, pose.y, world.walls).min())
        if gap < self.config.radius:
            raise RecordError(
                "inside_wall",
                f"pose: {place(pose.x, pose.y)} is {gap:.2f} m from a wall; the robot (radius "
                f"{self.config.radius} m) does not fit there",
                "pose",
            )

    def _check_clear_of_people(self, pose: Pose, spec: PeopleSpec) -> None:
        for i, q in enumerate(spec.people):
            gap = math.hypot(q.x - pose.x, q.y - pose.y) - q.radius - self.config.radius
            if gap < 0:
                raise RecordError(
                    "on_person",
                    f"pose: {place(pose.x, pose.y)} overlaps person {i}, who starts at "
                    f"{place(q.x, q.y)}",
                    "pose",
                )

    def _magnitude(self, action: Action) -> float:
        table = self.table
        if action.kind == "pause":
            return 0.0
        values = table.forward if action.kind == "forward" else table.turn
        if action.magnitude is None:
            if not 1 <= action.index <= len(values):
                raise RecordError(
                    "unknown_action",
                    f"action: {action.name!r} is not an action of the {table.name} action set "
                    f"(index 1..{len(values)})",
                    "action",
                )
            return values[action.index - 1]
        m = action.magnitude
        if not math.isfinite(m) or m <= 0.0:
            raise RecordError(
                "bad_magnitude", f"magnitude: {m!r} must be a finite number above 0", "magnitude"
            )
        if action.kind == "forward":
            if m > max(values) + 1e-9:
                raise RecordError(
                    "bad_magnitude",
                    f"magnitude: {m} m is beyond the longest move of the {table.name} "
                    f"action set ({max(values)} m)",
                    "magnitude",
                )
            return m
        if not any(abs(m - v) <= 1e-6 for v in values):
            raise RecordError(
                "bad_magnitude",
                f"magnitude: {m} rad is not a turn of the {table.name} action set "
                f"({', '.join(str(v) for v in values)})",
                "magnitude",
            )
        return m

    def _execute(self, action: Action, magnitude: float) -> Motion:
        c = self.config
        people = self.people
        if action.kind == "pause":
            if people is not None:
                return people.pause(self.body, c.time_step)
            return Motion(0.0, 0.0, False, c.time_step)
        if action.kind == "forward":
            distance = magnitude
            if c.motion_noise > 0:
                distance = max(0.0, distance * (1.0 + self.rng.normal(0.0, c.motion_noise)))
            if people is not None:
                return people.drive(self.body, distance)
            return self.body.drive(distance)
        angle = magnitude if action.kind == "left" else -magnitude
        if c.turn_noise > 0:
            angle += float(self.rng.normal(0.0, c.turn_noise))
        if people is not None:
            return people.turn(self.body, angle)
        return self.body.turn(angle)

    def _sense(self) -> SensorState:
        pose = self.body.pose
        ranges = self.caster.scan(pose.x, pose.y, pose.theta)
        seen = None
        if self.people is not None:
            # People are bodies in the beams; the detector reads the beams that end on them.
            ranges, seen = self.people.see(pose, ranges, self.laser)
        if self.config.range_noise > 0:
            noisy = ranges + self.rng.normal(0.0, self.config.range_noise, ranges.shape)
            ranges = np.where(ranges >= self.spec.range_max, ranges, noisy)
            ranges = np.clip(ranges, 0.0, self.spec.range_max)
        return self._state_of(pose, ranges, seen)

    def _state_of(
        self, pose: Pose, ranges: np.ndarray, people: PeopleSeen | None = None
    ) -> SensorState:
        return SensorState(
            pose=pose,
            ranges=ranges.tolist(),
            angle_min=self.spec.angle_min,
            angle_increment=self.spec.angle_increment,
            range_max=self.spec.range_max,
            time=self.time,
            seq=self.seq,
            world=self.world.name,
            people=people,
        )
