"""A run in Foxglove's own messages: the robot's pose (PoseInFrame, and a FrameTransform so the
3D panel can follow it), its scan (LaserScan), a scene (the robot's disc and heading, the target,
a label with the decision and why) and the explanations and task events as log lines (Log).

Pure functions of the records, as JSON-ready dicts shaped by `schemas/` (derived from
foxglove-sdk's own definitions): every field is written, since Foxglove fills in no defaults
for JSON, and times are `{sec, nsec}`.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any, Final

import msgspec

from common.data_files import shipped_toml
from common.records import DecisionRecord, Explanation, LaserGeometry, TaskEvent

Message = dict[str, Any]
Color = tuple[float, float, float, float]

#: Foxglove's log levels (foxglove.Log.Level).
INFO: Final = 2
WARNING: Final = 3


class Frames(msgspec.Struct, frozen=True):
    world: str
    robot: str


class RobotLook(msgspec.Struct, frozen=True):
    radius: float
    height: float
    color: Color
    arrow_length: float
    arrow_color: Color


class TargetLook(msgspec.Struct, frozen=True):
    diameter: float
    color: Color


class TextLook(msgspec.Struct, frozen=True):
    font_size: float
    height: float
    color: Color


class Scene(msgspec.Struct, frozen=True):
    """How a run is drawn (scene.toml)."""

    frames: Frames
    robot: RobotLook
    target: TargetLook
    text: TextLook
    #: The geometry of scans in records written before they carried one.
    laser: LaserGeometry


@cache
def load_scene() -> Scene:
    return shipped_toml("services.log_export", "scene.toml", Scene)


def timestamp(ns: int) -> Message:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _vector(x: float, y: float, z: float = 0.0) -> Message:
    return {"x": x, "y": y, "z": z}


def _yaw(theta: float) -> Message:
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)}


def _pose(x: float, y: float, theta: float = 0.0, z: float = 0.0) -> Message:
    return {"position": _vector(x, y, z), "orientation": _yaw(theta)}


def _color(rgba: Color) -> Message:
    r, g, b, a = rgba
    return {"r": r, "g": g, "b": b, "a": a}


def pose_in_frame(pose: tuple[float, float, float], ns: int, scene: Scene) -> Message:
    """foxglove.PoseInFrame: the robot on the floor."""
    return {"timestamp": timestamp(ns), "frame_id": scene.frames.world, "pose": _pose(*pose)}


def frame_transform(pose: tuple[float, float, float], ns: int, scene: Scene) -> Message:
    """foxglove.FrameTransform: world -> robot, for a 3D panel that follows the robot."""
    x, y, theta = pose
    return {
        "timestamp": timestamp(ns),
        "parent_frame_id": scene.frames.world,
        "child_frame_id": scene.frames.robot,
        "translation": _vector(x, y),
        "rotation": _yaw(theta),
    }


def laser_scan(
    pose: tuple[float, float, float],
    ranges: list[float],
    laser: LaserGeometry | None,
    ns: int,
    scene: Scene,
) -> Message:
    """foxglove.LaserScan in the world frame from the robot's pose, so it is drawn where it was
    taken without the transform tree. Bearings are relative to the heading, as the records'."""
    geometry = laser or scene.laser
    end = geometry.angle_min + (len(ranges) - 1) * geometry.angle_increment
    return {
        "timestamp": timestamp(ns),
        "frame_id": scene.frames.world,
        "pose": _pose(*pose),
        "start_angle": geometry.angle_min,
        "end_angle": end,
        "ranges": ranges,
        "intensities": [],
    }


def _entity(ident: str, ns: int, scene: Scene, metadata: dict[str, str]) -> Message:
    """A SceneEntity with every field, no primitives yet; it lasts until replaced."""
    return {
        "timestamp": timestamp(ns),
        "frame_id": scene.frames.world,
        "id": ident,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": k, "value": v} for k, v in metadata.items()],
        "arrows": [],
        "cubes": [],
        "spheres": [],
        "cylinders": [],
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }


def label(record: DecisionRecord, why: str | None) -> str:
    """The text over the robot: the decision, its action, and why when known."""
    head = f"#{record.decision} {record.chosen}"
    return f"{head}\n{why}" if why else head


def scene_update(record: DecisionRecord, ns: int, scene: Scene, why: str | None) -> Message:
    """foxglove.SceneUpdate: the robot (disc, heading, label) and its target, replacing the
    previous decision's (same entity ids); a decision without a target deletes the target."""
    assert record.pose is not None, "a scene needs the robot's pose"
    x, y, theta = record.pose
    look = scene.robot
    about = {"decision": str(record.decision), "tier": str(record.tier), "action": record.chosen}
    robot = _entity("robot", ns, scene, about)
    width = 2 * look.radius
    robot["cylinders"].append(
        {
            "pose": _pose(x, y, theta, look.height / 2),
            "size": _vector(width, width, look.height),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": _color(look.color),
        }
    )
    robot["arrows"].append(
        {
            "pose": _pose(x, y, theta, look.height),
            "shaft_length": 0.7 * look.arrow_length,
            "shaft_diameter": 0.05,
            "head_length": 0.3 * look.arrow_length,
            "head_diameter": 0.12,
            "color": _color(look.arrow_color),
        }
    )
    text = scene.text
    robot["texts"].append(
        {
            "pose": _pose(x, y, 0.0, text.height),
            "billboard": True,
            "font_size": text.font_size,
            "scale_invariant": True,
            "color": _color(text.color),
            "text": label(record, why),
        }
    )
    update: Message = {"deletions": [], "entities": [robot]}
    if record.target is None:
        update["deletions"].append({"timestamp": timestamp(ns), "type": 0, "id": "target"})
    else:
        tx, ty = record.target
        target = _entity("target", ns, scene, {"task": str(record.task)})
        size = scene.target.diameter
        target["spheres"].append(
            {
                "pose": _pose(tx, ty, 0.0, size / 2),
                "size": _vector(size, size, size),
                "color": _color(scene.target.color),
            }
        )
        update["entities"].append(target)
    return update


def log(level: int, message: str, name: str, ns: int) -> Message:
    """foxglove.Log: a line of the Log panel."""
    return {
        "timestamp": timestamp(ns),
        "level": level,
        "message": message,
        "name": name,
        "file": "",
        "line": 0,
    }


def why_text(explanation: Explanation) -> str:
    """Why, and how sure: the answers a person reads first."""
    answers = explanation.answers
    return " ".join(part for part in (answers.why, answers.confidence) if part)


def explanation_log(explanation: Explanation, ns: int) -> Message:
    action = f" ({explanation.action})" if explanation.action else ""
    message = f"decision {explanation.decision}{action}: {why_text(explanation)}"
    return log(INFO, message, "why", ns)


def task_log(event: TaskEvent, ns: int) -> Message:
    """A target's life as a log line; an abandoned target is a warning."""
    target = f"target {event.task + 1}"
    if event.kind == "started":
        where = f" at ({event.target[0]:g}, {event.target[1]:g})" if event.target else ""
        message = f"{target} started{where}"
    elif event.kind == "mission_done":
        message = f"mission done after decision {event.decision}"
    else:
        message = f"{target} {event.kind} after {event.decisions} decisions"
    level = WARNING if event.kind == "abandoned" else INFO
    return log(level, message, "mission", ns)
