"""Planar geometry of the planner's bodies: SE(2) poses, box footprints, and pymunk shape queries.

Pure functions (no Space involved), so that validity and contact tests depend on poses only.
"""

from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk_cffi import lib as _cp


def box(cx: float, cy: float, sx: float, sy: float) -> list[tuple[float, float]]:
    hx, hy = sx / 2, sy / 2
    return [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]


def pose_transform(x: float, y: float, yaw: float) -> pymunk.Transform:
    c, s = math.cos(yaw), math.sin(yaw)
    return pymunk.Transform(a=c, b=s, c=-s, d=c, tx=x, ty=y)


def box_distance(dx: float, dy: float, c: float, sn: float, hx: float, hy: float) -> float:
    """Distance of a point (dx, dy from the box centre) to a box of half sizes hx, hy at yaw (c, sn)."""
    u, v = abs(c * dx + sn * dy) - hx, abs(-sn * dx + c * dy) - hy
    return math.hypot(max(u, 0.0), max(v, 0.0))


def penetration_depth(a: pymunk.Shape, b: pymunk.Shape) -> float:
    """How deep two shapes overlap (0 when apart), from their cached poses.

    Calls Chipmunk's cpShapesCollide directly: pymunk 7.4's `Shape.shapes_collide` asserts
    ("likely a bug in Pymunk") when the shapes do not touch, and it builds Python objects we
    do not need in this hot path.
    """
    pts = _cp.cpShapesCollide(a._shape, b._shape)
    n = pts.count
    if n == 0:
        return 0.0
    d = pts.points[0].distance if n == 1 else min(pts.points[0].distance, pts.points[1].distance)
    return max(0.0, -d)


def wrap(a: float) -> float:
    """Yaw in [-pi, pi) for OMPL's SE(2); angles already inside are kept bit-exact."""
    if -math.pi <= a < math.pi:
        return a
    return (a + math.pi) % (2 * math.pi) - math.pi


def relative(parent, child) -> tuple[float, float, float]:
    """Pose of `child` in the frame of `parent` (both (x, y, yaw))."""
    c, s = math.cos(parent[2]), math.sin(parent[2])
    dx, dy = child[0] - parent[0], child[1] - parent[1]
    return (c * dx + s * dy, -s * dx + c * dy, child[2] - parent[2])


def compose(parent, rel) -> list[float]:
    """World pose of a body at pose `rel` in the frame of `parent`."""
    c, s = math.cos(parent[2]), math.sin(parent[2])
    return [parent[0] + c * rel[0] - s * rel[1], parent[1] + s * rel[0] + c * rel[1], wrap(parent[2] + rel[2])]
