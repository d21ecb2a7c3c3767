"""A plan's reasons say only what its record and the learned model hold: the planners that
prefer what the model knows (places, trails, traffic) are cited only where the plan's known
shares show the way goes through more of it; the route warns of a crowded stretch only where
the plan records one. Checked word for word on hand-made plans, on a fresh run's first plans,
made by the real controller over the real simulator, and on tier 2's plan with a crowd model."""

from __future__ import annotations

import numpy as np

from common.people import CrowdModel
from common.records import DecisionRecord, Plan, SensorState, TaskEvent
from services.controller.cycle import DecisionCycle
from services.controller.drive import Hooks, drive
from services.controller.mission import Mission
from services.controller.profile import load_controller_profile
from services.controller.tier1 import Geometry
from services.controller.tier2.tier_two import Measures, TierTwo
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import default_world
from services.spatial_model.keeper import ModelKeeper
from services.why.profile import load_profile
from services.why.replies import answer
from tests.controller.scenes import scan_in
from tests.controller.test_tier2_planning import l_corridor, look_around
from tests.why.plans import contrast, decision

PAPER = load_profile("paper")
#: Every phrase a planner of the model may say, in the paper profile.
MODEL_PLANNERS = ("regions", "trails", "conveyors", "skeleton", "hallways")
MODEL_PHRASES = [
    PAPER.plan.objective(name).phrase(strong, metres_known=False)  # type: ignore[union-attr]
    for name in MODEL_PLANNERS
    for strong in (False, True)
]


def why_this_way(**fields: object) -> str:
    followed = contrast(
        {"distance": 10.0, "trails": 0.0, "conveyors": 0.0},
        {"distance": 0.0, "trails": 10.0, "conveyors": 10.0},
        length=21.0,
        alternative_length=20.0,
        **fields,
    )
    _, answers = answer(decision(followed), PAPER, "plan", None)
    assert answers.plan is not None
    return answers.plan.why


def test_scores_that_favour_a_way_for_its_length_alone_are_not_a_known_route() -> None:
    """Both ways off every trail and conveyor: the trails and conveyors planners still score
    mine best (the model weighs both alike, so the objective follows the metres), but mine
    follows no route the robot knows."""
    nothing = {"trails": 0.0, "conveyors": 0.0}
    said = why_this_way(known=nothing, alternative_known=nothing)
    assert not any(phrase in said for phrase in MODEL_PHRASES), said
    assert said == (
        "Although there may be a way that is about 1 meter shorter, I think my way is better "
        "overall."
    )


def test_a_way_that_really_follows_a_trail_says_so_and_how_much() -> None:
    some = why_this_way(
        known={"trails": 0.3, "conveyors": 0.0}, alternative_known={"trails": 0.0, "conveyors": 0.0}
    )
    assert "follows a route I know" in some and "route I know well" not in some
    assert "travel" not in some
    most = why_this_way(
        known={"trails": 0.9, "conveyors": 0.8}, alternative_known={"trails": 0.1, "conveyors": 0.1}
    )
    assert "follows a route I know well" in most and "the areas I travel most" in most


def test_a_plan_without_known_shares_cites_no_model() -> None:
    said = why_this_way(known={}, alternative_known={})
    assert not any(phrase in said for phrase in MODEL_PHRASES), said


def test_a_fresh_runs_first_plans_cite_only_what_the_model_holds() -> None:
    """The plan profile on the office floor from nothing: before its first target is reached
    the model holds nothing, and no plan may speak of places, routes or traffic it knows;
    after, a plan may, only as far as its known shares say."""
    world = default_world()
    profile = load_controller_profile("plan")
    keeper = ModelKeeper()
    sim = Simulator(world, SimConfig(actions=profile.actions.name, seed=1))
    cycle = DecisionCycle(profile, seed=1)
    targets = world.targets("default")[:3]
    mission = Mission(targets, cycle, model=lambda: (keeper.index, keeper.model.revision))
    records: list[DecisionRecord] = []

    def decided(record: DecisionRecord) -> None:
        keeper.observe_record(record)
        records.append(record)

    drive(sim, mission, sim.state, Hooks(events=lambda e, s: _learn(keeper, e, s), decided=decided))
    planned = [r for r in records if r.plan is not None and r.plan.replanned]
    assert planned, "the plan profile made no plan"
    for record in planned:
        assert record.plan is not None
        _, answers = answer(record, PAPER, "plan", None)
        assert answers.plan is not None
        said = answers.plan.why
        cited = [p for p in MODEL_PHRASES if p in said]
        if record.task == 0 or not record.plan.known:
            assert not cited, (record.decision, said)
        for phrase in cited:
            planner = next(
                n
                for n in MODEL_PLANNERS
                if phrase in [PAPER.plan.objective(n).phrase(s, False) for s in (False, True)]  # type: ignore[union-attr]
            )
            mine = record.plan.known.get(planner, 0.0)
            theirs = record.plan.alternative_known.get(planner, 0.0)
            assert abs(mine - theirs) >= 0.1, (record.decision, phrase, mine, theirs)


def _learn(keeper: ModelKeeper, events: list[TaskEvent], state: SensorState) -> SensorState:
    for event in events:
        keeper.observe_event(event)
    return state


def _l_corridor_plan(crowd: CrowdModel | None) -> Plan:
    """The social tier 2's plan from (1, 1) round the corner of an L corridor to (9, 9), with
    `crowd` set on its planner as the cycle sets it."""
    social = load_controller_profile("social")
    assert social.tier2 is not None
    body = Measures(social.robot_radius, social.corridor_half_width, social.target_radius)
    t2 = TierTwo(social.tier2, body, Geometry.of(social), np.random.default_rng(0))
    t2.planner.crowd = crowd
    walls = l_corridor()
    look_around(t2, walls, 1.0, 1.0)
    made = t2.guide(scan_in(walls, 1.0, 1.0, 0.0), (9.0, 9.0), None, 0, [], mandated=True).plan
    assert made is not None
    return made


def test_the_route_warns_of_the_crowd_the_plan_was_made_with() -> None:
    """Tier 2 plans with a crowd model in which the corridor's far leg (x 8 ... 10, y 6 ... 8)
    holds 3 people a look: the route says that leg goes through a crowded stretch; without
    the model the same route is worded as before."""
    density = [0.0] * 25
    density[3 * 5 + 4] = 3.0
    crowd = CrowdModel(
        origin_x=0.0,
        origin_y=0.0,
        cell=2.0,
        width=5,
        height=5,
        observations=5,
        density=density,
        exposures=[5.0] * 25,
    )
    for model, said in (
        (crowd, " through a crowded stretch"),
        (None, ""),
    ):
        made = _l_corridor_plan(model)
        record = decision(made, pose=(1.0, 1.0, 0.0), target=(9.0, 9.0))
        _, answers = answer(record, PAPER, "route", None)
        assert answers.route == (
            "We will go straight about 8 meters, turn left at the corner, then go about "
            f"8 meters{said} to reach our target."
        )
