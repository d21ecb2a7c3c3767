"""The simulator with people (services/sim/people/session.py through Simulator's hooks):
moves and turns among people, the scan with people in it, the detector's report in the
sensor state, contacts in the action's result, and the metrics."""

from __future__ import annotations

import numpy as np
import pytest

from common.actions import Action
from common.records import Pose
from common.validation import RecordError
from services.sim.people.metrics import social_metrics
from services.sim.people.spec import PeopleSpec
from services.sim.people.tracks import TrackRecorder
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import World
from tests.sim.people.scenes import person, room, walk_to


def PeopleSimulator(world: World, spec: PeopleSpec, config: SimConfig | None = None) -> Simulator:
    return Simulator(world, config, people=spec)


def test_a_run_among_people_keeps_one_clock_and_sees_them() -> None:
    world = room(16, 8, start=(2, 4))
    spec = walk_to((14, 4), [person(8, 1.5, speed=0.8), person(12, 6, speed=0.8)])
    sim = PeopleSimulator(world, spec)
    assert sim.people is not None
    recorder = TrackRecorder()
    recorder.add(sim.time, sim.state.pose, sim.people.truth())
    seen_ever: set[int] = set()
    for action in [
        Action("forward", 3),
        Action("pause"),
        Action("left", 1),
        Action("right", 1),
        Action("forward", 4),
        Action("forward", 4),
    ]:
        sim.act(action)
        assert sim.people.crowd.time == pytest.approx(sim.time, abs=0.026)
        recorder.add(sim.time, sim.state.pose, sim.people.truth())
        assert sim.state.people is not None
        seen_ever |= {p.id for p in sim.state.people.people}
    assert seen_ever == {0, 1}
    walls_only = sim.caster.scan(sim.state.pose.x, sim.state.pose.y, sim.state.pose.theta)
    assert np.asarray(sim.state.ranges).min() <= walls_only.min()
    m = social_metrics(recorder.tracks(), goal=(14.0, 4.0), walls=world.walls)
    assert m.collisions_robot_on_person == m.collisions_person_on_robot == 0
    assert m.path_length_m == pytest.approx(0.8 + 1.6 + 1.6, abs=1e-6)
    assert m.min_distance_to_person_m is not None and m.min_distance_to_person_m > 0


def test_the_same_seed_gives_the_same_run_and_reset_restarts_the_people() -> None:
    world = room(16, 8, start=(2, 4))
    spec = walk_to((14, 4), [person(8, 1.5), person(12, 6)])

    def run() -> list[float]:
        sim = PeopleSimulator(world, spec, SimConfig(seed=4))
        for _ in range(3):
            sim.act(Action("forward", 4))
        assert sim.people is not None
        return sim.people.crowd.positions.ravel().tolist()

    assert run() == run()
    sim = PeopleSimulator(world, spec)
    sim.act(Action("forward", 4))
    sim.reset()
    assert sim.people is not None and sim.people.crowd.time == 0.0
    assert sim.people.crowd.positions[0].tolist() == [8.0, 1.5]


def test_a_floor_without_people_senses_and_acts_as_before() -> None:
    world = room(16, 8, start=(2, 4))
    plain = Simulator(world)
    empty = Simulator(world, people=PeopleSpec())
    for sim in (plain, empty):
        assert sim.people is None and sim.truth() is None
    for action in [Action("forward", 3), Action("left", 2), Action("pause")]:
        a, b = plain.act(action), empty.act(action)
        assert a == b
        assert a.contacts == [] and a.state.people is None


def test_the_robot_driving_into_a_standing_person_is_its_contact() -> None:
    world = room(16, 8, start=(2, 4))
    spec = walk_to((5, 4), [person(5, 4, speed=0.0)])
    sim = PeopleSimulator(world, spec)
    kinds = []
    for _ in range(3):
        kinds += [c.kind for c in sim.act(Action("forward", 4)).contacts]
    assert kinds == ["robot_on_person"]
    assert sim.state.pose.x == pytest.approx(5 - 0.25 - sim.config.radius, abs=0.02)


def test_a_reset_onto_a_person_is_refused_and_changes_nothing() -> None:
    world = room(16, 8, start=(2, 4))
    sim = PeopleSimulator(world, walk_to((14, 4), [person(8, 4, speed=0.0)]))
    sim.act(Action("forward", 3))
    before = sim.state
    with pytest.raises(RecordError) as e:
        sim.reset(Pose(8.2, 4.0, 0.0))
    assert e.value.code == "on_person" and e.value.field == "pose"
    assert sim.state == before


def test_a_hypothetical_scan_sees_the_people_and_changes_nothing() -> None:
    world = room(16, 8, start=(2, 4))
    spec = walk_to((14, 4), [person(8, 1.5), person(12, 6)])
    one, two = PeopleSimulator(world, spec), PeopleSimulator(world, spec)
    looked = one.scan_at(Pose(6.0, 4.0, 0.0))
    assert looked.people is not None and {p.id for p in looked.people.people} == {0, 1}
    for _ in range(3):
        assert one.act(Action("forward", 4)) == two.act(Action("forward", 4))
