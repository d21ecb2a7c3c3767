"""The `[tier2]` section of a controller profile, parsed into typed, checked fields.

Every table refuses keys it does not know, and every value outside its range is refused
with the field's dotted name, so that a typo in a profile never passes silently.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import msgspec

from common.validation import dotted

PLANNERS = ("distance", "regions", "trails", "conveyors", "skeleton")
#: The crowd planners (tier2/crowd_planners.py, the `social` profile): only a profile that
#: looks at people lists them.
CROWD_PLANNERS = ("density", "risk", "flow")


class Tier2Error(ValueError):
    """A `[tier2]` section that cannot be used, naming the field."""


#: The ranges the parameters' types hold (msgspec refuses a value outside, naming the field).
Positive = Annotated[float, msgspec.Meta(gt=0)]
NonNegative = Annotated[float, msgspec.Meta(ge=0)]
Factor = Annotated[float, msgspec.Meta(ge=1)]
Count = Annotated[int, msgspec.Meta(ge=0)]
Some = Annotated[int, msgspec.Meta(ge=1)]


class GridParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The occupancy grid built from the robot's scans."""

    #: Where the walls come from: "scans" (the robot's own) or "walls" (the world's true
    #: walls: an upper bound for comparison, never a default).
    source: Literal["scans", "walls"] = "scans"
    #: Cell side (m).
    cell: Annotated[float, msgspec.Meta(ge=0.05, le=0.5)] = 0.1
    #: Log-odds steps (integers): a hit weighs more than a miss, so that beams grazing a
    #: wall at a shallow angle do not wipe it out.
    hit: Some = 4
    miss: Count = 1
    #: Log-odds bounds and the level from which a cell counts as occupied.
    clamp_low: int = -20
    clamp_high: int = 40
    occupied_at: int = 1
    #: A beam clears the cells it crosses up to this far before its end (m).
    end_gap: float = 0.05
    #: Margin kept around everything seen, and added when the grid has to grow (m).
    margin: Positive = 4.0
    grow_margin: Positive = 10.0
    #: The most cells the grid may hold; beyond that it stops growing and clips.
    max_cells: Annotated[int, msgspec.Meta(ge=10_000)] = 60_000_000

    def __post_init__(self) -> None:
        if not self.clamp_low < 0 < self.occupied_at <= self.clamp_high:
            raise ValueError("need clamp_low < 0 < occupied_at <= clamp_high")


class CostParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Inflation and the soft cost for nearness to walls."""

    #: Cells nearer a wall than the robot's radius plus this are lethal (m). AvoidWalls
    #: keeps a corridor of the radius plus its 0.1 m buffer clear: a passage narrower than
    #: that is one tier 1 will not drive through.
    inflation_margin: NonNegative = 0.105
    #: The wall-nearness cost falls to 0 at this distance from a wall (m).
    cost_radius: Positive = 1.0
    #: The cost at the edge of the lethal zone, added to 1 per metre; it falls
    #: quadratically to 0 at `cost_radius`.
    wall_weight: NonNegative = 3.0
    #: Added per metre through cells never seen (0: the pure freespace assumption).
    unknown_cost: NonNegative = 0.0


class ModelPlannerParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """How the planners that prefer the spatial model weigh the floor off what it knows."""

    #: regions: multiplier outside every learned region (1 inside, and near an exit).
    outside_regions: Factor = 3.0
    #: regions: an exit makes the floor within this distance count as inside (m).
    exit_radius: Positive = 0.75
    #: trails: within this distance of a learned trail the floor counts as on it (m).
    trail_width: Positive = 1.0
    #: trails: multiplier off every trail.
    off_trail: Factor = 3.0
    #: conveyors: multiplier where no trail went; where some did, 1 + 1 / count.
    no_conveyor: Factor = 3.0
    #: skeleton: within this distance of a region-exit-region edge counts as on it (m).
    skeleton_width: Positive = 1.0
    #: skeleton: multiplier off the skeleton.
    off_skeleton: Factor = 3.0
    #: The model planners' A* weighs its heuristic by this (> 1: it searches far less and
    #: returns a route at most this many times its optimum; the distance planner's is 1).
    heuristic_weight: Factor = 1.5


class VoteParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Which planners vote, and how their scores are combined (docs/controller.md, "Tier 2")."""

    planners: tuple[str, ...] = PLANNERS
    #: A candidate whose length exceeds the distance planner's by more than this factor
    #: is not put to the vote: min-max normalisation erases magnitudes, so without a bound
    #: a route twice as long can win on a planner's small preference.
    max_detour: Factor = 1.25
    #: The replanning reasons on which every planner proposes a route; on the others
    #: ("blocked", "no_progress", "budget": the route is repaired while the robot is under
    #: way, against the grid as it has grown) only the distance planner does, and every
    #: planner still scores its route.
    full_vote_on: tuple[str, ...] = ("new_target",)

    def __post_init__(self) -> None:
        if not self.planners or self.planners[0] != "distance":
            raise ValueError("planners must start with 'distance' (the shortest plan)")
        known = PLANNERS + CROWD_PLANNERS
        unknown = [p for p in self.planners if p not in known]
        if unknown:
            raise ValueError(f"unknown planners {unknown}; known: {', '.join(known)}")
        if len(set(self.planners)) != len(self.planners):
            raise ValueError("planners are listed twice")
        reasons = ("new_target", "blocked", "no_progress", "budget")
        if any(r not in reasons for r in self.full_vote_on):
            raise ValueError(f"full_vote_on: reasons are {', '.join(reasons)}")


class RouteParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Waypoints from a path, and the landmarks a route description names."""

    #: Line-of-sight shortcuts keep this much more than the lethal distance from walls,
    #: or as much as the path they replace kept, whichever is less (m).
    shortcut_margin: NonNegative = 0.15
    #: doorway: the passage across the route is at most this wide (m) ...
    door_width: Positive = 1.6
    #: ... and this far before and after it along the route it is wider by `door_widening`.
    door_flank: Positive = 0.8
    door_widening: Positive = 0.4
    #: corner: the route turns by at least this much (rad) with a wall within
    #: `corner_distance` on the inside of the turn.
    corner_turn: Positive = 0.35
    corner_distance: Positive = 1.2
    #: Doorways narrower than this get a line-up point on their axis `lineup` m before
    #: (down to `lineup_min` where the floor is short) and an exit point `exit` m after.
    thread_width: Positive = 1.0
    lineup: Positive = 0.8
    lineup_min: Positive = 0.5
    exit: Positive = 0.6


class FollowParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The Enforcer and when a waypoint counts as passed."""

    #: A waypoint is reached within this distance (m).
    reach_radius: Positive = 0.5
    #: How many later waypoints are tried for a straight, visible shortcut each decision.
    lookahead: Count = 6
    #: The Enforcer only pursues a waypoint it can see within this range (m).
    visible_range: Positive = 20.0
    #: Heading errors up to this are driven, larger ones turned (rad).
    turn_tolerance: Positive = 0.125
    #: A forward move may drift at most this far sideways off the line to the waypoint (m).
    lateral_tolerance: Positive = 0.2
    #: The Enforcer drives a straight line only if it keeps the AvoidWalls corridor's
    #: half-width plus this from every wall on the grid (the grid is sampled per cell).
    drive_margin: NonNegative = 0.03
    #: A tight door's line-up point counts as reached this near (m), or once the robot
    #: stands within `thread_cone` (rad) of the door's axis, at most `thread_range` (m)
    #: before it; from there the door is threaded: the heading line must pass within
    #: `thread_offset` (m) of the centre, and a move may go `thread_through` (m) past it.
    lineup_radius: Positive = 0.12
    #: Threading begins at least this far before the door; nearer and not aimed, the
    #: robot goes back to the line-up point (it cannot move backwards).
    thread_min: Positive = 0.5
    thread_range: Positive = 1.6
    thread_cone: Positive = 0.15
    thread_offset: Positive = 0.012
    thread_through: Positive = 0.6


class ReplanParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """When a plan is made again."""

    #: Replan after this many decisions on one plan ("budget").
    every: Some = 60
    #: Replan when the remaining route has not shrunk by `progress_min` m over
    #: `progress_window` decisions ("no_progress").
    progress_window: Some = 40
    progress_min: Positive = 0.5
    #: Where the robot made no progress toward a waypoint it could not reach (a doorway
    #: too tight for AvoidWalls, a gap the grid shows but tier 1 will not drive), the floor
    #: within `strike_radius` costs `strike_cost` more per metre from then on, so that the
    #: next plan tries another way if there is one. At most `max_strikes` are kept.
    strike_radius: Positive = 0.6
    strike_cost: NonNegative = 30.0
    max_strikes: Count = 500
    #: A newly seen wall across the route replans ("blocked") only within this many metres
    #: along the route from the robot.
    block_horizon: Positive = 10.0
    #: After this many no-progress replans in a row within 2 m of one another, tier 3 alone
    #: drives for `explore_for` decisions (0: never), then tier 2 plans again.
    stuck_after: Some = 3
    explore_for: Count = 40


class ClosedParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Memory of the ways found closed for one target (tier2/closed.py): where a seen wall
    blocked the route, the unseen floor around costs more for the rest of the target."""

    #: Added per metre through never seen cells near a place found closed (0: no memory).
    cost: NonNegative = 4.0
    #: The penalised radius around each closed place: `radius` for the first, `growth` more
    #: for every further one, at most `max_radius` (m).
    radius: Positive = 4.0
    growth: NonNegative = 1.0
    max_radius: Positive = 10.0
    #: The first `after` closed places of a target earn nothing (the radius counts from the
    #: next): a door or two found closed may be ordinary exploring. 2 measured no better on
    #: hunter-10 shuffled (path / shortest median 1.35 against 1.45, p90 4.36 against 4.10).
    after: Count = 0
    #: The most closed places kept per target (0: none).
    max_points: Count = 64
    #: A blocked route's place counts as closed only when the route planned instead keeps
    #: farther than this from it (nearer, the wall only moved the route over) (m).
    away: Positive = 2.0


class OscillationParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Plans that alternate (tier2/oscillation.py): a new plan for the target essentially
    the same as one made `lag` plans or more before, with a different one between."""

    #: How many of the target's last plans are compared with a new one (0: never detect).
    memory: Count = 4
    #: Two routes are essentially the same when every point of each is within this of the
    #: other (a symmetric Hausdorff distance over points every `step` m) (m).
    same_within: Positive = 1.5
    step: Positive = 0.5
    #: After an alternation, the plan is kept for this many decisions: no budget or
    #: no-progress replan, only a seen wall across it replans.
    commit_for: Count = 150


class Tier2Params(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    grid: GridParams = GridParams()
    cost: CostParams = CostParams()
    model: ModelPlannerParams = ModelPlannerParams()
    vote: VoteParams = VoteParams()
    route: RouteParams = RouteParams()
    follow: FollowParams = FollowParams()
    replan: ReplanParams = ReplanParams()
    closed: ClosedParams = ClosedParams()
    oscillation: OscillationParams = OscillationParams()


def parse_tier2(data: Any) -> Tier2Params:
    """The `[tier2]` table as typed parameters; an unknown key or a bad value is refused
    with its dotted name (e.g. "tier2.follow: unknown key 'reach'")."""
    try:
        return msgspec.convert(data, Tier2Params)
    except msgspec.ValidationError as e:
        raise Tier2Error(dotted(e, "tier2")) from None


def with_overrides(params: Tier2Params, pairs: list[str]) -> Tier2Params:
    """`table.key=value` pairs (e.g. `grid.cell=0.15`, `vote.planners=distance,trails`)
    applied to the parameters, each checked as the profile's own values are."""
    data = msgspec.to_builtins(params)
    for pair in pairs:
        name, sep, value = pair.partition("=")
        table, dot, key = name.partition(".")
        if not sep or not dot or table not in data or key not in data[table]:
            raise Tier2Error(f"{pair!r}: expected TABLE.KEY=VALUE naming a [tier2] parameter")
        old = data[table][key]
        if isinstance(old, (list, tuple)):
            data[table][key] = [v for v in value.split(",") if v]
        elif isinstance(old, bool):
            data[table][key] = value.lower() in ("1", "true", "yes")
        elif isinstance(old, int):
            data[table][key] = int(value)
        elif isinstance(old, float):
            data[table][key] = float(value)
        else:
            data[table][key] = value
    return parse_tier2(data)
