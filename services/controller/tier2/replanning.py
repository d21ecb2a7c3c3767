"""When to plan again, and why: a new target; a wall seen since planning across the rest of the
route ("blocked"); a remaining route that has not shrunk for a while ("no_progress", which
also strikes the place, and after a few in one spot leaves the trap to tier 3 for a while);
and a budget of decisions (the grid has changed since: a shorter way may have opened, a
guessed one closed)."""

from __future__ import annotations

import math

from services.controller.tier2.closed import blocking_point
from services.controller.tier2.follower import Follower
from services.controller.tier2.grid import GridMap
from services.controller.tier2.params import ReplanParams

Point = tuple[float, float]
#: Near the robot and near the goal a route may pass the lethal margin (the robot stands
#: there; the goal was moved off a wall): the blocked test skips this much (m).
END_SKIP = 0.3
#: No-progress replans within this distance of each other count as one trap (m).
STUCK_DISTANCE = 2.0


class Replanning:
    """The bookkeeping of when to plan again, per target, and the places plans got stuck at
    (kept across targets: the floor does not change)."""

    def __init__(self, params: ReplanParams, drive: float, lethal: float) -> None:
        self.params = params
        #: A route is blocked where a leg comes nearer a wall than this (the half-width of the
        #: corridor AvoidWalls keeps a straight drive in); its first leg, from where the robot
        #: stood, only past the lethal margin it may stand in.
        self.drive = drive
        self.lethal = lethal
        self.strikes: list[Point] = []
        #: Where the last "blocked" reason found the route closed (None: no such reason).
        self.closed_at: Point | None = None
        self.new_target()

    def new_target(self) -> None:
        self._target: Point | None = None
        #: Decisions since the last plan, the least remaining length seen, and when.
        self._since = 0
        self._best = math.inf
        self._best_at = 0
        #: No-progress replans in a row within a short distance of each other, where the
        #: last one was, and how many decisions tier 3 still explores on its own.
        self._stuck, self._stuck_at = 0, (math.inf, math.inf)
        self._explore, self._explored = 0, False

    def exploring(self) -> bool:
        """Whether tier 3 goes on alone at this decision (it counts one decision off)."""
        if self._explore <= 0:
            return False
        self._explore -= 1
        self._explored = self._explore == 0  # then plan again at once
        return True

    def reason(self, here: Point, target: Point, follower: Follower, grid: GridMap) -> str:
        """Why this decision must plan ("" when it need not)."""
        r = self.params
        self.closed_at = None
        if self._target != target:
            return "new_target"
        if self._explored:
            self._explored = False
            return "no_progress"  # back from exploring on its own
        if follower.route is None:
            return "budget" if self._since >= r.every else ""
        if self._blocked(here, follower, grid):
            return "blocked"
        if self._since - self._best_at >= r.progress_window:
            return "no_progress"
        if self._since >= r.every:
            return "budget"
        return ""

    def planned(self, target: Point) -> None:
        """A plan was made (or tried) for `target`: the counts begin again."""
        self._target = target
        self._since = 0
        self._best, self._best_at = math.inf, 0

    def followed(self) -> None:
        """A decision followed the plan without planning."""
        self._since += 1

    def progress(self, left: float) -> None:
        """The route left from where the robot is now: progress when it has shrunk."""
        if left < self._best - self.params.progress_min:
            self._best, self._best_at = left, self._since

    def no_progress(self, here: Point, follower: Follower) -> bool:
        """The plan made no progress: strike the place; True when tier 3 is to leave it on its
        own (after `stuck_after` such replans near one another), the route then dropped."""
        self._strike(here, follower)
        r = self.params
        near = math.dist(here, self._stuck_at) < STUCK_DISTANCE
        self._stuck = self._stuck + 1 if near else 1
        self._stuck_at = here
        if self._stuck < r.stuck_after or r.explore_for == 0:
            return False
        self._stuck = 0
        self._explore = r.explore_for
        follower.follow(None)
        return True

    def _strike(self, here: Point, follower: Follower) -> None:
        """Remember where the plan could not be followed: the current waypoint when it is
        near (the robot could not get to it), else the route a metre ahead."""
        r = self.params
        if r.max_strikes == 0 or follower.route is None:
            return
        point = follower.point(follower.current)
        if math.dist(here, point) > 2.5:
            f = 1.0 / max(math.dist(here, point), 1e-9)
            point = (here[0] + f * (point[0] - here[0]), here[1] + f * (point[1] - here[1]))
        self.strikes.append(point)
        del self.strikes[: -r.max_strikes]

    def _blocked(self, here: Point, follower: Follower, grid: GridMap) -> bool:
        """A wall seen since planning crosses the rest of the planned route within the
        horizon. The planned legs are tested, not the line from wherever the robot has
        drifted to (that is the Enforcer's concern), and blockages farther along the route
        than `block_horizon` wait until the robot gets nearer (or the budget replans)."""
        assert follower.route is not None
        pts = follower.route.points
        current = follower.current
        horizon = self.params.block_horizon
        travelled = math.dist(here, follower.point(current))
        for k in range(current, len(pts) - 1):
            a = (float(pts[k, 0]), float(pts[k, 1]))
            b = (float(pts[k + 1, 0]), float(pts[k + 1, 1]))
            if k > current:
                travelled += math.dist(a, b)
            if k == len(pts) - 2:  # the last leg: stop short of the goal
                length = math.dist(a, b)
                if length <= END_SKIP:
                    break
                f = (length - END_SKIP) / length
                b = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
            if k == 0:  # from where the robot stood: past the margin it may stand in
                clear = grid.clear_from(a, b, self.drive, self.lethal)
            else:
                clear = grid.clear(a, b, self.drive)
            if not clear:
                self.closed_at = blocking_point(grid, a, b, self.drive)
                return True
            if travelled > horizon:
                break
        return False
