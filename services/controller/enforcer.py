"""ENFORCER, the tier-1 rule that follows a plan: after VICTORY, before the vetoes.

It moves toward the current waypoint when it can see it and can drive to it, and only
with an action the vetoes would let through. Where the original (tier2.md §3) is weak,
it is stricter or does more:

- "can see" is not enough: the straight line to the waypoint must be clear of the
  inflated grid, and before it turns toward the waypoint the AvoidWalls corridor on that
  bearing must allow a move (else it would turn toward a gap it cannot drive through and
  tier 3 would turn away again: the Victory deadlock of semaforr.md §9.2);
- a waypoint outside the laser's field of view (behind the robot) is turned toward when
  the grid has seen the whole line to it free: the original waits for tier 3 to turn;
- a forward move never passes the waypoint and never drifts more than
  `lateral_tolerance` sideways off the line to it (a long move with a small heading
  error would swing wide past a door jamb);
- heading errors within `turn_tolerance` are driven, larger ones turned by the turn
  closest to the error, so that it converges instead of swinging back and forth.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from common.actions import ActionTable
from services.controller.perception import Scan, wrap
from services.controller.tier1 import Geometry, not_opposite
from services.controller.tier2.params import FollowParams

ENFORCER = "enforcer"
#: The laser's visibility test, as Victory's (semaforr.md §1).
VISIBLE_EPSILON = 0.05


def enforcer(scan: Scan, point: tuple[float, float], geometry: Geometry, kmax: int,
             history: list[str], clear: Callable[[tuple[float, float]], bool],
             seen: Callable[[tuple[float, float]], bool], params: FollowParams,
             ) -> str | None:  # fmt: skip
    """The action toward `point` (the current waypoint), or None (abstain).

    `clear(p)`: the straight line from the robot to p is clear of the inflated grid.
    `seen(p)`: every cell of that line has been seen (for a point behind the robot)."""
    profile = geometry.profile
    table: ActionTable = profile.actions
    dx, dy = point[0] - scan.x, point[1] - scan.y
    distance = math.hypot(dx, dy)
    if distance > params.visible_range or distance == 0.0:
        return None
    phi = wrap(math.atan2(dy, dx) - scan.theta)
    in_view = scan.angle_min <= phi <= scan.angle_min + (scan.n - 1) * scan.angle_increment
    if in_view:
        if not scan.can_see_point(point[0], point[1], VISIBLE_EPSILON) or not clear(point):
            return None
    elif not (clear(point) and seen(point)):
        return None
    if abs(phi) > params.turn_tolerance:
        if in_view and geometry.kmax(scan, centre=phi) < 1:
            return None
        side = "left" if phi > 0 else "right"
        j = min(range(len(table.turn)), key=lambda i: (abs(table.turn[i] - abs(phi)), i))
        name = f"{side}:{j + 1}"
        if not_opposite(history, (name,)):
            return None
        return name
    if not in_view:
        return None
    along = distance * math.cos(phi)
    sideways = abs(math.sin(phi))
    reach = along if sideways < 1e-9 else min(along, params.lateral_tolerance / sideways)
    k = max((i + 1 for i, m in enumerate(table.forward) if m <= reach + 1e-9), default=0)
    k = min(k, kmax)
    return f"forward:{k}" if k >= 1 else None
