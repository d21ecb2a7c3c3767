"""The `social` decision cycle on hand-made encounters: giving way comes first, no rule and no
vote chooses a motion AvoidPeople vetoes, the crowd Advisors vote, and the crowd model is
learned from what the detector reports. Without people it is the `plan` cycle exactly."""

from __future__ import annotations

import hashlib
import math

import msgspec
import numpy as np

from common.actions import parse_action
from common.people import PeopleSeen, PersonSeen
from common.records import DecisionRecord
from services.controller.crowd_params import people_control
from services.controller.cycle import DecisionCycle, without_people
from services.controller.drive import Hooks, drive
from services.controller.mission import Mission
from services.controller.profile import load_controller_profile
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import default_world
from tests.controller.scenes import box, scan_in

SOCIAL = load_controller_profile("social")
PLAN = load_controller_profile("plan")
ROOM = box(20, 20)


def seen(*people: tuple[float, float, float, float], time: float = 0.0) -> PeopleSeen:
    return PeopleSeen(
        time=time, people=[PersonSeen(k, x, y, h, s) for k, (x, y, h, s) in enumerate(people)]
    )


def test_social_is_plan_plus_the_crowd_and_the_rules_for_people() -> None:
    assert SOCIAL.tier2 is not None and PLAN.tier2 is not None
    planners = SOCIAL.tier2.vote.planners
    assert planners == (*PLAN.tier2.vote.planners, "density", "risk", "flow")
    same_vote = msgspec.structs.replace(SOCIAL.tier2.vote, planners=PLAN.tier2.vote.planners)
    assert msgspec.structs.replace(SOCIAL.tier2, vote=same_vote) == PLAN.tier2
    assert SOCIAL.commonsense == PLAN.commonsense and SOCIAL.spatial == PLAN.spatial
    assert len(SOCIAL.crowd) == 11 and PLAN.crowd == () and PLAN.people is None
    assert SOCIAL.people is not None and SOCIAL.people.avoid and SOCIAL.people.give_way


def _digest(profile_name: str, targets: int) -> tuple[str, int]:
    world = default_world()
    profile = load_controller_profile(profile_name)
    sim = Simulator(world, SimConfig(actions=profile.actions.name, seed=2))
    mission = Mission(world.targets("default")[:targets], DecisionCycle(profile, seed=2))
    h = hashlib.sha256()
    count = 0

    def decided(r: DecisionRecord) -> None:
        nonlocal count
        plan = msgspec.structs.replace(r.plan, planning_ms=0.0) if r.plan else None
        h.update(msgspec.msgpack.encode(msgspec.structs.replace(r, timings={}, plan=plan)))
        count += 1

    drive(sim, mission, sim.state, Hooks(decided=decided))
    return h.hexdigest(), count


def test_on_a_floor_without_people_social_decides_as_plan_does() -> None:
    social, plan = _digest("social", 2), _digest("plan", 2)
    assert social == plan and plan[1] > 10


def test_a_profile_without_people_rules_ignores_the_detector() -> None:
    scan = scan_in(ROOM, 5, 10, 0.0)
    crossing = seen((7.0, 8.0, math.pi / 2, 1.2))
    plain, told = DecisionCycle(PLAN, seed=1), DecisionCycle(PLAN, seed=1)
    a, b = plain.decide(scan, (15, 10)), told.decide(scan, (15, 10), people=crossing)
    assert (a.action, a.tier, a.vetoes) == (b.action, b.tier, b.vetoes)
    assert b.people is None and b.crowd_revision is None


def test_someone_crossing_ahead_makes_the_robot_wait_first_of_all() -> None:
    # The target is in plain view (Victory would drive at it), and someone walks across.
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 5, 10, 0.0)
    d = cycle.decide(scan, (15, 10), people=seen((7.0, 8.5, math.pi / 2, 1.2)))
    assert (d.action, d.tier, d.yielded_to) == ("pause", "give_way", (0,))
    assert d.people is not None and [p.id for p in d.people.people] == [0]


def test_someone_head_on_makes_the_robot_keep_right() -> None:
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 5, 10, 0.0)
    d = cycle.decide(scan, (15, 10), people=seen((9.0, 10.0, math.pi, 1.2)))
    assert (d.action, d.tier, d.yielded_to) == ("right:1", "keep_right", (0,))


def test_head_on_too_close_to_step_aside_the_robot_is_not_told_to_wait() -> None:
    # 3 m ahead at 1.2 m/s: the step to the right is vetoed, and standing they would walk
    # into the robot, so giving way mandates nothing (no "I waited because someone was
    # crossing"); what is left is chosen under AvoidPeople.
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 5, 10, 0.0)
    d = cycle.decide(scan, (15, 10), people=seen((8.0, 10.0, math.pi, 1.2)))
    assert d.tier not in ("give_way", "keep_right") and d.yielded_to == ()
    assert d.vetoes.get("right:1") == "AvoidPeople"


def test_the_robot_drives_out_of_the_way_of_someone_walking_at_its_side() -> None:
    # Someone 1.5 m to its right walks straight at it: it does not stand in their way.
    for turn_first in (True, False):
        cycle = DecisionCycle(SOCIAL, seed=1)
        cycle.rotate_mode = turn_first
        scan = scan_in(ROOM, 5, 10, 0.0)
        d = cycle.decide(scan, (15, 10), people=seen((5.0, 8.5, math.pi / 2, 1.0)))
        assert parse_action(d.action).kind == "forward" and d.action not in d.vetoes


def test_victory_abstains_rather_than_drive_at_someone_standing_in_the_way() -> None:
    # Someone stands (not walking: no giving way) between the robot and its visible target.
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 5, 10, 0.0)
    d = cycle.decide(scan, (9, 10), people=seen((6.2, 10.0, 0.0, 0.0)))
    assert d.tier != "victory"
    assert parse_action(d.action).kind != "forward"
    # With the robot alone, Victory drives.
    alone = DecisionCycle(SOCIAL, seed=1).decide(scan, (9, 10))
    assert alone.tier == "victory" and alone.action.startswith("forward")


def test_the_vote_never_offers_what_avoid_people_vetoed() -> None:
    cycle = DecisionCycle(SOCIAL, seed=1)
    cycle.rotate_mode = False  # the move half of the alternation
    scan = scan_in(ROOM, 5, 10, 0.0)
    d = cycle.decide(scan, (-50, -50), people=seen((6.6, 10.0, 0.0, 0.0)))
    vetoed = {a for a, v in d.vetoes.items() if v == "AvoidPeople"}
    assert vetoed and not vetoed & set(d.candidates)
    assert d.tier == "tier3"


def test_the_crowd_advisors_vote_while_someone_is_perceived() -> None:
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 10, 10, 0.0)
    # Someone to the left, walking away: no giving way, nothing vetoed near the robot.
    d = cycle.decide(scan, (-50, -50), people=seen((10.0, 13.0, math.pi / 2, 0.8)))
    assert d.tier == "tier3"
    assert "Interpersonal" in d.comments and "Visible" in d.comments
    # Interpersonal prefers turning away from them (right) to turning towards them (left).
    row = d.comments["Interpersonal"]
    assert row["right:4"] > row["left:4"]


def test_the_crowd_model_is_learned_from_the_detector_once_a_second() -> None:
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 10, 10, 0.0)
    revisions = []
    for k in range(6):
        d = cycle.decide(scan, (-50, -50), people=seen((14.0, 10.0, 0.0, 0.0), time=0.4 * k))
        revisions.append(d.crowd_revision)
    assert revisions == [1, 1, 1, 2, 2, 2]  # times 0, 0.4, 0.8 | 1.2, 1.6, 2.0
    learner = cycle.crowd_learner
    assert learner is not None and learner.learner is not None
    model = learner.learner.model()
    cell = model.cell_index(14.0, 10.0)
    assert cell is not None and model.density[cell] == 1.0


def test_the_crowd_grid_grows_with_what_the_robot_sees_and_keeps_what_it_learned() -> None:
    cycle = DecisionCycle(SOCIAL, seed=1)
    person = (14.0, 10.0, 0.0, 0.0)
    cycle.decide(scan_in(box(60, 20), 10, 10, 0.0), (-50, -50), people=seen(person))
    learner = cycle.crowd_learner
    assert learner is not None and learner.learner is not None
    before = learner.learner.grid.cells
    cycle.decide(scan_in(box(60, 20), 40, 10, 0.0), (-50, -50), people=seen(time=5.0))
    grid = learner.learner.grid
    assert grid.cells > before
    model = learner.learner.model()
    cell = model.cell_index(14.0, 10.0)
    assert cell is not None and model.density[cell] == 1.0


def test_tier_twos_grid_leaves_out_the_beams_that_end_on_people() -> None:
    scan = scan_in(ROOM, 5, 10, 0.0)
    hit = np.array(scan.ranges)
    ahead = scan.index(0.0)
    hit[ahead - 3 : ahead + 4] = 2.0  # a person 2 m ahead takes seven beams
    crowded = type(scan)(
        scan.x, scan.y, scan.theta, hit, scan.angle_min, scan.angle_increment, scan.range_max
    )
    filtered = without_people(crowded, seen((7.2, 10.0, 0.0, 0.0)), 0.45)
    gone = np.isnan(filtered.ranges)
    assert gone[ahead - 3 : ahead + 4].all() and gone.sum() == 7


def test_hemmed_in_for_long_the_robot_gets_room_to_move_off() -> None:
    # Two people pressed against the robot ahead and to its right, walking at it: every
    # motion is vetoed (the robot waits). Once hemmed in for `stuck_after` decisions, they are
    # taken as standing where they are, and it takes the long turn to the left, now free.
    cycle = DecisionCycle(SOCIAL, seed=1)
    scan = scan_in(ROOM, 10, 10, 0.0)
    pressed = seen((10.75, 10.0, math.pi, 0.3), (10.0, 9.25, math.pi / 2, 0.3))
    stuck_after = people_control().safety.stuck_after
    for _ in range(stuck_after):
        d = cycle.decide(scan, (15, 10), people=pressed)
        assert d.action == "pause" and d.vetoes.get("left:4") == "AvoidPeople"
    d = cycle.decide(scan, (15, 10), people=pressed)
    assert d.action == "left:4" and "left:4" not in d.vetoes
