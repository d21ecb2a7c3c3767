"""People in one simulation: the crowd, the robot's steps among it, what the laser and the
detector see, and the contacts. The one object the simulator holds when a world has people;
each of its methods stands in for one line of `Simulator`."""

from __future__ import annotations

import msgspec
import numpy as np
import numpy.typing as npt

from common.people import Contact, PeopleSeen, PeopleTruth
from common.records import LaserGeometry, Pose
from services.sim.body import Body, Motion
from services.sim.people.contacts import ContactLog
from services.sim.people.crowd import Crowd
from services.sim.people.detector import detect
from services.sim.people.motion import Walk
from services.sim.people.params import PeopleParams, people_params
from services.sim.people.scan import occlude
from services.sim.people.spec import PeopleSpec
from services.sim.world import World

FloatArray = npt.NDArray[np.float64]


class PeopleOnFloor:
    """A world's people around one robot body, from one seed."""

    def __init__(
        self,
        world: World,
        spec: PeopleSpec,
        body: Body,
        *,
        seed: int,
        params: PeopleParams | None = None,
    ) -> None:
        self.params = p = params or people_params()
        pose = body.pose
        self.crowd = Crowd(
            world, spec, seed=seed, robot=(pose.x, pose.y), robot_radius=body.radius, params=p.crowd
        )
        self.walk = Walk(self.crowd, ContactLog(body.radius, p.contacts.tolerance))
        self.rng = np.random.default_rng([seed, 0xDE7])
        self._exact = msgspec.structs.replace(
            p.detector, position_noise=0.0, heading_noise=0.0, speed_noise=0.0
        )

    # Simulator._execute: forward, turn and pause.
    def drive(self, body: Body, distance: float) -> Motion:
        return self.walk.drive(body, distance)

    def turn(self, body: Body, angle: float) -> Motion:
        return self.walk.turn(body, angle)

    def pause(self, body: Body, duration: float) -> Motion:
        self.walk.wait(body, duration)
        return Motion(0.0, 0.0, False, duration)

    # Simulator._sense and scan_at.
    def see(
        self,
        pose: Pose,
        ranges: FloatArray,
        laser: LaserGeometry,
        *,
        noise: bool = True,
    ) -> tuple[FloatArray, PeopleSeen]:
        """The scan with people in it, and what the detector reports from it; without
        `noise` (a hypothetical scan) the report is exact and draws nothing from the
        detector's generator, so asking what-ifs never changes a run."""
        crowd = self.crowd
        here = crowd.present
        ids = np.flatnonzero(here)
        scanned, hits = occlude(ranges, pose, laser, crowd.positions[here], crowd.radii[here])
        seen = detect(
            hits,
            ids,
            crowd.positions[here],
            crowd.headings[here],
            crowd.speeds[here],
            crowd.time,
            self.params.detector if noise else self._exact,
            self.rng,
        )
        return scanned, seen

    def truth(self) -> PeopleTruth:
        """Everyone on the floor: for metrics and the live view only."""
        return self.crowd.truth()

    def take_contacts(self) -> list[Contact]:
        return self.walk.take_contacts()
