"""Small Menge scenario folders written by the tests themselves."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

Point = tuple[float, float]

PROFILES = """
  <AgentProfile name="robot">
    <Common r="0.1" external="1"/>
  </AgentProfile>
  <AgentProfile name="walker" inherits="robot">
    <Common external="0"/>
  </AgentProfile>
"""


def obstacle(vertices: Sequence[Point], closed: bool = True) -> str:
    rows = "".join(f'\n    <Vertex p_x="{x}" p_y="{y}"/>' for x, y in vertices)
    return f'  <Obstacle closed="{int(closed)}">{rows}\n  </Obstacle>\n'


def group(profile: str, agents: Sequence[Point]) -> str:
    rows = "".join(f'\n      <Agent p_x="{x}" p_y="{y}"/>' for x, y in agents)
    return (
        f'  <AgentGroup>\n    <ProfileSelector type="const" name="{profile}"/>\n'
        f'    <Generator type="explicit">{rows}\n    </Generator>\n  </AgentGroup>\n'
    )


def scene(obstacles: str, groups: str, profiles: str = PROFILES) -> str:
    return (
        f'<?xml version="1.0"?>\n<Experiment version="2.0">\n{profiles}{groups}'
        f'  <ObstacleSet type="explicit" class="1">\n{obstacles}  </ObstacleSet>\n</Experiment>\n'
    )


def segments(*walls: tuple[float, float, float, float]) -> str:
    return "".join(obstacle([(a, b), (c, d)]) for a, b, c, d in walls)


#: A 10 x 8 m building (one closed polygon, x 1..11, y 1..9) on a 12 x 10 m floor, split
#: by a wall at x = 6 with a 1.2 m door (y 4.4..5.6).
BUILDING = obstacle([(1, 1), (11, 1), (11, 9), (1, 9)])
DOOR_WALL = segments((6, 1, 6, 4.4), (6, 5.6, 6, 9))


def write_folder(
    root: Path,
    scene_xml: str,
    confs: dict[str, str] | None = None,
    dimensions: str | None = "# width height granularity\n12 10 0.5\n",
    scene_name: str | None = None,
) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / (scene_name or f"{root.name}S.xml")).write_text(scene_xml)
    if dimensions is not None:
        (root / "dimensions.conf").write_text(dimensions)
    for rel, text in (confs or {}).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root
