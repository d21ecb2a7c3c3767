"""VICTORY, AVOIDWALLS (including "only the pause is left") and NOTOPPOSITE."""

from __future__ import annotations

import math

import numpy as np

from services.controller.cycle import DecisionCycle
from services.controller.profile import load_controller_profile
from services.controller.tier1 import Geometry, avoid_walls, not_opposite, victory
from tests.controller.scenes import box, scan_in

PAPER = load_controller_profile("paper")
SPEC = load_controller_profile("spec")
GEOMETRY = Geometry.of(PAPER)
MOVES = PAPER.actions.move_set
TURNS = PAPER.actions.turn_set


def test_victory_drives_toward_a_visible_target_without_overshooting() -> None:
    scan = scan_in(box(20, 10), 2, 5, 0.0)
    kmax = GEOMETRY.kmax(scan)
    # 2.5 m ahead: the smallest move reaching it is 3.2 m; undershoot takes 1.6 m.
    assert victory(scan, (4.5, 5), GEOMETRY, kmax) == "forward:4"
    spec = Geometry.of(SPEC)
    assert victory(scan, (4.5, 5), spec, spec.kmax(scan)) == "forward:5"


def test_victory_turns_toward_a_target_off_to_the_side() -> None:
    scan = scan_in(box(20, 10), 5, 5, 0.0)
    # 60 degrees to the left: the largest turn below 1.047 rad is 1.0 rad = left:3.
    target = (5 + 3 * math.cos(1.047), 5 + 3 * math.sin(1.047))
    assert victory(scan, target, GEOMETRY, GEOMETRY.kmax(scan)) == "left:3"
    right = (5 + 3 * math.cos(-0.3), 5 + 3 * math.sin(-0.3))
    assert victory(scan, right, GEOMETRY, GEOMETRY.kmax(scan)) == "right:1"


def test_victory_abstains_when_the_target_is_hidden() -> None:
    walls = np.vstack([box(20, 10), [[8, 0, 8, 10]]])
    scan = scan_in(walls, 2, 5, 0.0)
    assert victory(scan, (12, 5), GEOMETRY, GEOMETRY.kmax(scan)) is None


def test_victory_abstains_for_a_target_seen_through_a_gap_too_narrow_to_drive() -> None:
    """The deadlock of docs/semaforr.md §9.2: a target seen through a 0.3 m slit. Without the
    corridor check VICTORY keeps turning toward it; with it, VICTORY leaves it to tier 3."""
    walls = np.vstack([box(20, 10), [[4, 0, 4, 4.85], [4, 5.15, 4, 10]]])
    scan = scan_in(walls, 3.5, 5, 0.6)  # 0.5 m from the slit, heading 0.6 rad away from it
    target = (7, 5)
    assert scan.can_see_point(*target, 0.05)
    assert victory(scan, target, GEOMETRY, GEOMETRY.kmax(scan)) is None
    spec = Geometry.of(SPEC)
    assert victory(scan, target, spec, spec.kmax(scan)) == "right:2"


def test_avoid_walls_vetoes_moves_longer_than_kmax() -> None:
    assert avoid_walls(2, MOVES) == {f"forward:{k}": "AvoidWalls" for k in (3, 4, 5)}
    assert avoid_walls(5, MOVES) == {}
    assert avoid_walls(0, TURNS) == {}  # turns are never vetoed by AvoidWalls


def test_avoid_walls_can_leave_only_the_pause() -> None:
    scan = scan_in(box(20, 10), 19.5, 5, 0.0)  # facing a wall 0.5 m away: 0.1 m to spare
    cycle = DecisionCycle(PAPER, seed=1)
    cycle.rotate_mode = False
    decision = cycle.decide(scan, (1, 1))  # target behind: no Victory
    assert decision.tier == "tier3" and decision.action == "pause"
    assert decision.candidates == ("pause",)
    assert decision.vetoes == {f"forward:{k}": "AvoidWalls" for k in range(1, 6)}


def test_not_opposite_after_a_turn_and_a_pause() -> None:
    vetoes = not_opposite(["forward:1", "left:2", "pause"], TURNS)
    assert vetoes == {f"right:{k}": "NotOpposite" for k in range(1, 5)}
    assert not_opposite(["right:1", "pause"], TURNS) == {
        f"left:{k}": "NotOpposite" for k in range(1, 5)
    }
    assert not_opposite(["left:2", "forward:1"], TURNS) == {}
    assert not_opposite(["pause"], TURNS) == {}
