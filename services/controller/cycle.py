"""The SemaFORR decision cycle: tier 1, then (no mandate) the tier-3 vote
(docs/semaforr.md §2.4, §3, §4); with a profile that has a tier 2 (`plan`), tier 2 first turns
the target into the current waypoint, and the tier-1 Enforcer (after Victory, before the
vetoes) follows it.

A profile that looks at people (`social`) also hears what the people detector reports: it
learns the crowd model from it, gives way first of all (tier 1: `give_way`, `keep_right`),
lets no rule or vote choose a motion AvoidPeople vetoes (Victory and the Enforcer abstain
rather than drive at someone), and lets the crowd Advisors vote. Without people (or with a
profile that does not look at them) the cycle is exactly the one before.

Pure: a scan, a target and the cycle's own memory in; one decision out. Randomness only
from the seeded generator it was handed (ties between totals, and between plans).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import msgspec
import numpy as np
import numpy.typing as npt

from common.actions import PAUSE, parse_action
from common.people import CrowdModel, PeopleSeen
from common.records import LaserGeometry, Plan, Pose
from services.controller.advisors.base import Advisor
from services.controller.advisors.commonsense import COMMONSENSE
from services.controller.advisors.crowd import CROWD
from services.controller.advisors.spatial import spatial_advisors
from services.controller.crowd_params import people_control
from services.controller.enforcer import ENFORCER
from services.controller.people_safety import Yielding, people_vetoes, yielding
from services.controller.perception import Scan
from services.controller.profile import ControllerProfile, PeopleRules
from services.controller.situation import Mode, Situation, expected_positions
from services.controller.tier1 import Geometry, avoid_walls, not_opposite, victory
from services.controller.tier2.tier_two import Measures, TierTwo
from services.spatial_model.crowd import CrowdKeeper
from services.spatial_model.queries import ModelIndex

TIE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Decision:
    """One decision, with everything its record needs."""

    action: str
    tier: Literal["victory", "enforcer", "give_way", "keep_right", "tier3"]
    mode: Mode
    goal: tuple[float, float]
    candidates: tuple[str, ...]
    vetoes: dict[str, str]
    comments: dict[str, dict[str, float]]
    kmax: int
    timings: dict[str, float] = field(default_factory=dict)
    #: The tier-2 plan this decision followed (profiles with a tier 2), else None.
    plan: Plan | None = None
    #: What the people detector reported, for a profile that looks at people (else None),
    #: whom a give_way / keep_right decision yielded to, and the crowd model's revision.
    people: PeopleSeen | None = None
    yielded_to: tuple[int, ...] = ()
    crowd_revision: int | None = None


def normalise(values: np.ndarray) -> np.ndarray:
    """Rescale to [0, 10]: the best gets 10, the worst 0; all equal (or one) gets 0."""
    low, high = float(values.min()), float(values.max())
    if len(values) < 2 or high == low or not np.isfinite(high - low):
        return np.zeros_like(values)
    return np.clip(10.0 * (values - low) / (high - low), 0.0, 10.0)  # no 10.000000000000002


class DecisionCycle:
    """Tier 1, tier 2 (when the profile has one) and tier 3, with the memory they keep."""

    def __init__(
        self,
        profile: ControllerProfile,
        seed: int = 0,
        advisors: Sequence[Advisor] | None = None,
        tier_two: TierTwo | None = None,
        walls: npt.NDArray[np.float64] | None = None,
    ) -> None:
        """`walls`: the world's true walls, used only by a tier 2 whose grid is set to be
        built from them (a comparison, never the default)."""
        self.profile = profile
        self.geometry = Geometry.of(profile)
        self.rng = np.random.default_rng(seed)
        if advisors is None:
            advisors = [COMMONSENSE[n] for n in profile.commonsense]
            advisors += spatial_advisors(profile.spatial, profile.trailer.visible_epsilon)
            advisors += [CROWD[n] for n in profile.crowd]
        self.advisors: list[Advisor] = list(advisors)
        self.people_rules: PeopleRules | None = profile.people
        #: Decisions in a row in which AvoidPeople left no move forward (hemmed in), in which
        #: the robot gave way, and still to go without giving way (its patience ran out).
        self.hemmed = 0
        self.waited = 0
        self.impatient = 0
        #: The crowd model learned from what the robot perceives (a profile with people); the
        #: learner service learns the same one from the decision log.
        self.crowd_learner: CrowdKeeper | None = None
        if profile.people is not None:
            self.crowd_learner = CrowdKeeper(profile.people.learner, seed)
        if tier_two is None and profile.tier2 is not None:
            body = Measures(
                profile.robot_radius, profile.corridor_half_width, profile.target_radius
            )
            tier_two = TierTwo(profile.tier2, body, self.geometry, self.rng, walls)
        self.tier_two = tier_two
        self.new_target()

    def new_target(self) -> None:
        """A task begins: turn first, forget this trip's decisions and places."""
        self.rotate_mode = True
        for advisor in self.advisors:
            reset = getattr(advisor, "reset", None)
            if reset is not None:
                reset()  # the Trailer forgets its chosen trail
        if self.tier_two is not None:
            self.tier_two.new_target()
        self.history: list[str] = []
        #: The places the Explorer remembers, the first `_count` rows (grown by doubling: a
        #: target of 1,500 decisions does not copy its list into an array every decision).
        self._places = np.empty((64, 2), dtype=np.float64)
        self._count = 0
        self._unique: set[tuple[float, float]] = set()
        self._last_pose: tuple[float, float, float] | None = None

    @property
    def visited(self) -> np.ndarray:
        return self._places[: self._count]

    def _visit(self, x: float, y: float) -> None:
        if self._count == len(self._places):
            self._places = np.concatenate([self._places, np.empty_like(self._places)])
        self._places[self._count] = (x, y)
        self._count += 1

    def _remember(self, pose: tuple[float, float, float]) -> None:
        memory = self.profile.explorer_memory
        if memory == "decision" or (memory == "pose_change" and pose != self._last_pose):
            self._visit(pose[0], pose[1])
        elif memory == "unique":
            place = (round(pose[0], 2), round(pose[1], 2))
            if place not in self._unique:
                self._unique.add(place)
                self._visit(*place)
        self._last_pose = pose

    def _chose(self, action: str) -> None:
        self.history.append(action)
        self.rotate_mode = parse_action(action).kind in ("forward", "pause")

    def replay(
        self,
        pose: tuple[float, float, float],
        action: str,
        scan: Scan | None = None,
        people: PeopleSeen | None = None,
    ) -> None:
        """Take back the memory of a decision made before (a run carried on from its log);
        with its scan, tier 2's grid sees it again too, and with its people the crowd model."""
        self._remember(pose)
        self._chose(action)
        self.see(scan, people)

    def see(self, scan: Scan | None, people: PeopleSeen | None = None) -> None:
        """A scan (and what the detector reported) from a decision of an earlier target (a
        run carried on): tier 2's grid, and the crowd model."""
        if scan is None:
            return
        seen = self._people(people)
        if self.tier_two is not None:
            self.tier_two.observe(self._grid_scan(scan, seen))
        self._learn_crowd(scan, seen)

    def _people(self, people: PeopleSeen | None) -> PeopleSeen | None:
        """What the detector reports, for a profile that looks at people."""
        return people if self.people_rules is not None else None

    def _learn_crowd(self, scan: Scan, people: PeopleSeen | None) -> CrowdModel | None:
        if self.crowd_learner is None or people is None:
            return None
        laser = LaserGeometry(
            beams=scan.n,
            angle_min=scan.angle_min,
            angle_increment=scan.angle_increment,
            range_max=scan.range_max,
        )
        pose = Pose(scan.x, scan.y, scan.theta)
        return self.crowd_learner.observe(people, pose, scan.ranges, laser)

    def _grid_scan(self, scan: Scan, people: PeopleSeen | None) -> Scan:
        """The scan tier 2's grid sees: without the beams that end on a perceived person."""
        rules = self.people_rules
        if rules is None or people is None or not people.people or not rules.grid_without_people:
            return scan
        return without_people(scan, people, rules.person_reach)

    def decide(
        self,
        scan: Scan,
        target: tuple[float, float],
        model: ModelIndex | None = None,
        people: PeopleSeen | None = None,
    ) -> Decision:
        """Choose the next action toward `target` and remember it; `people`: what the people
        detector reports (read only by a profile that looks at people)."""
        start = time.perf_counter()
        timings: dict[str, float] = {}
        seen = self._people(people)
        crowd = self._learn_crowd(scan, seen)
        kmax = self.geometry.kmax(scan)
        if self.tier_two is not None:  # the walls it remembers, too
            margin = self.profile.avoid_walls.side_margin
            kmax = self.tier_two.safe_kmax(scan, kmax, self.profile.move, margin)
        mode: Mode = "turn" if self.rotate_mode else "move"
        every = self.profile.actions.names
        near = self._people_vetoes(scan, every, seen)
        mandate = victory(scan, target, self.geometry, kmax)  # Victory keeps the real target
        if mandate in near:
            mandate = None  # Victory abstains rather than drive at someone
        yields = self._yielding(scan, seen)
        if yields is not None:
            yield_vetoes = avoid_walls(kmax, every) | not_opposite(self.history, every) | near
            if yields.action in yield_vetoes and not yields.can_wait:
                # The step aside is vetoed and waiting would leave someone walking into the
                # robot: no mandate, the others pick its way under AvoidPeople.
                yields = None
        guidance = None
        if self.tier_two is not None:
            if self.people_rules is not None:  # the crowd planners plan over what was learned
                self.tier_two.planner.crowd = crowd
            mandated = mandate is not None or yields is not None
            grid_scan = self._grid_scan(scan, seen)
            guidance = self.tier_two.guide(
                scan, target, model, kmax, self.history, mandated, grid_scan=grid_scan
            )
            timings.update(guidance.timings)
        self._remember((scan.x, scan.y, scan.theta))
        plan = guidance.plan if guidance is not None else None
        if yields is not None:
            # Giving way comes first: nothing else moves the robot while someone crosses.
            vetoes = yield_vetoes
            action = yields.action if yields.action not in vetoes else PAUSE
            rule = yields.rule if action == yields.action else "give_way"
            decision = Decision(action, rule, mode, target, every, vetoes, {}, kmax, timings, plan)
            decision = replace(decision, yielded_to=yields.people)
        elif mandate is not None:
            # VICTORY chose among every action, whatever the alternation would have offered.
            decision = Decision(
                mandate, "victory", mode, target, every, {}, {}, kmax, timings, plan
            )
        elif guidance is not None and guidance.mandate is not None and guidance.mandate not in near:
            assert guidance.point is not None
            vetoes = avoid_walls(kmax, every) | not_opposite(self.history, every)
            decision = Decision(
                guidance.mandate,
                ENFORCER,
                mode,
                guidance.point,
                every,
                vetoes | near,
                {},
                kmax,
                timings,
                plan,
            )
        else:
            goal = guidance.goal if guidance is not None else target
            decision = self._vote(scan, goal, mode, kmax, model, timings, plan, seen, near, crowd)
        if seen is not None:
            revision = crowd.revision if crowd is not None else None
            decision = replace(decision, people=seen, crowd_revision=revision)
        timings["decide_ms"] = (time.perf_counter() - start) * 1e3
        self._chose(decision.action)
        return decision

    def _people_vetoes(
        self, scan: Scan, actions: tuple[str, ...], people: PeopleSeen | None
    ) -> dict[str, str]:
        """AvoidPeople's vetoes; hemmed in for long (every move forward vetoed, decision
        after decision), with the least margin and the people taken as standing, so that
        people pressed round the robot do not keep it there for ever."""
        rules = self.people_rules
        if rules is None or not rules.avoid or people is None or not people.people:
            self.hemmed = 0
            return {}
        table = self.profile.actions
        radius = self.profile.robot_radius
        safety = people_control().safety
        hemmed = self.hemmed >= safety.stuck_after
        if hemmed:
            safety = msgspec.structs.replace(safety, margin=safety.stuck_margin, growth=0.0)
        still = hemmed and safety.stuck_still
        near = people_vetoes(
            scan.x, scan.y, scan.theta, actions, people, table, safety, radius, still
        )
        moves = [a for a in actions if parse_action(a).kind == "forward"]
        self.hemmed = self.hemmed + 1 if all(a in near for a in moves) else 0
        return near

    def _yielding(self, scan: Scan, people: PeopleSeen | None) -> Yielding | None:
        """GiveWay's mandate, unless the robot has given way so long that it now picks its
        way through (a stream of people that never ends)."""
        rules = self.people_rules
        if rules is None or not rules.give_way or people is None or not people.people:
            self.waited = 0
            return None
        safety = people_control().safety
        if self.impatient > 0:
            self.impatient -= 1
            return None
        table = self.profile.actions
        radius = self.profile.robot_radius
        found = yielding(scan.x, scan.y, scan.theta, people, table, robot_radius=radius)
        self.waited = self.waited + 1 if found is not None else 0
        if self.waited > safety.patience:
            self.waited, self.impatient = 0, safety.impatient_for
            return None
        return found

    def _vote(
        self,
        scan: Scan,
        goal: tuple[float, float],
        mode: Mode,
        kmax: int,
        model: ModelIndex | None,
        timings: dict[str, float],
        plan: Plan | None = None,
        people: PeopleSeen | None = None,
        near: dict[str, str] | None = None,
        crowd: CrowdModel | None = None,
    ) -> Decision:
        table = self.profile.actions
        mode_set = table.turn_set if mode == "turn" else table.move_set
        vetoes = avoid_walls(kmax, mode_set) | not_opposite(self.history, mode_set)
        if near:
            vetoes |= {a: v for a, v in near.items() if a in mode_set and a not in vetoes}
        candidates = tuple(a for a in mode_set if a not in vetoes)
        if candidates == (PAUSE,) or not candidates:
            return Decision(PAUSE, "tier3", mode, goal, (PAUSE,), vetoes, {}, kmax, timings, plan)
        px, py, turns = expected_positions(scan, candidates, table)
        situation = Situation(
            scan, goal, mode, candidates, px, py, turns, self.visited, model, people, crowd
        )
        comments: dict[str, dict[str, float]] = {}
        total = np.zeros(len(candidates))
        for advisor in self.advisors:
            if advisor.turns_only and mode != "turn":
                continue
            began = time.perf_counter()
            raw = advisor.values(situation)
            timings[advisor.name] = (time.perf_counter() - began) * 1e3
            if raw is None:
                continue
            strengths = normalise(np.asarray(raw, dtype=np.float64))
            total += strengths
            comments[advisor.name] = dict(zip(candidates, strengths.tolist(), strict=True))
        if comments:
            best = np.flatnonzero(total >= total.max() - TIE_TOLERANCE)
        else:
            best = np.arange(len(candidates))
        choice = int(best[0] if len(best) == 1 else self.rng.choice(best))
        return Decision(
            candidates[choice],
            "tier3",
            mode,
            goal,
            candidates,
            vetoes,
            comments,
            kmax,
            timings,
            plan,
        )


def without_people(scan: Scan, people: PeopleSeen, reach: float) -> Scan:
    """The scan with every beam that ends within `reach` of a perceived person made "no
    information" (NaN): what a map built from scans keeps of a floor with people walking."""
    ex, ey = scan.endpoints
    xy = np.array([(p.x, p.y) for p in people.people], dtype=np.float64)
    d2 = (ex[:, None] - xy[None, :, 0]) ** 2 + (ey[:, None] - xy[None, :, 1]) ** 2
    on_person = (d2 <= reach * reach).any(axis=1) & (scan.ranges < scan.range_max)
    if not on_person.any():
        return scan
    ranges = np.where(on_person, np.nan, scan.ranges)
    return Scan(
        scan.x, scan.y, scan.theta, ranges, scan.angle_min, scan.angle_increment, scan.range_max
    )
