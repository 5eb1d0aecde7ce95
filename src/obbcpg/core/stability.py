"""Static stability of the hexapod: feet from hips, the support polygon and the stability margin.

Body frame (m): x forward, y to the left, origin midway between the middle legs' hips.
Leg `leg` has its hip at (hip_x of its row, +hip_y left / -hip_y right) and, at hip angle
phi (positive forward), its foot at

    foot = hip + leg_length * (sin phi, +cos phi left / -cos phi right)

(the leg perpendicular to the body at phi = 0, as in core.legs). The support polygon is
the convex hull of the stance feet; the stability margin is the signed distance of the
centre of mass (com_x, 0) to its boundary (Ting et al. 1994's static stability margin):

- 3 or more feet down, hull a polygon: inside, the distance to the nearest edge (> 0);
  outside (or on an edge), minus the distance to the polygon (<= 0);
- 2 feet down (or all stance feet on one line): minus the distance to the segment;
- 1 foot down: minus the distance to that foot;
- no foot down: minus the distance to the nearest foot of all six (nothing supports the body).

So margin > 0 means statically stable, and its size is how far the centre of mass may move
before the body tips. The arithmetic is plain IEEE double, in this order, so that other
implementations (the reference generator, a C model) give the same bits.
"""

from __future__ import annotations

import math
from typing import Sequence

#: Leg name -> (row parameter giving its hip's x, side: +1 left, -1 right).
HIP_OF = {leg: ({"1": "hip_x_front", "2": "hip_x_middle", "3": "hip_x_hind"}[leg[1]], 1.0 if leg[0] == "L" else -1.0)
          for leg in ("L1", "L2", "L3", "R1", "R2", "R3")}

Point = tuple[float, float]


def hip_rows(params, legs: Sequence[str]) -> list[tuple[float, float]]:
    """(hip x (m, body frame), side: +1 left, -1 right) of each of `legs`; params: a LegParams."""
    return [(getattr(params, HIP_OF[leg][0]), HIP_OF[leg][1]) for leg in legs]


def feet(params, legs: Sequence[str], angles: Sequence[float],
         rows: Sequence[tuple[float, float]] | None = None) -> list[Point]:
    """Foot positions (m, body frame) of `legs` at hip angles `angles` (rad); params: a LegParams;
    rows: their `hip_rows`, when the caller keeps them."""
    length, half_width = params.leg_length, params.hip_y
    sin, cos = math.sin, math.cos
    return [(hip_x + length * sin(phi), side * (half_width + length * cos(phi)))
            for (hip_x, side), phi in zip(rows or hip_rows(params, legs), angles)]


def _chain(points, chain: list[Point]) -> list[Point]:
    """One chain of Andrew's monotone chain over `points` (sorted): pops the last point while
    (a - o) x (p - o) <= 0 for the last two o, a (not a counter-clockwise turn)."""
    for p in points:
        px, py = p
        while len(chain) >= 2:
            (ox, oy), (ax, ay) = chain[-2], chain[-1]
            if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0:
                break
            chain.pop()
        chain.append(p)
    return chain


def convex_hull(points: Sequence[Point]) -> list[Point]:
    """The hull's corners counter-clockwise (Andrew's monotone chain); points on an edge are dropped."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts
    return _chain(pts, [])[:-1] + _chain(reversed(pts), [])[:-1]


def _distance(p: Point, q: Point) -> float:
    dx, dy = p[0] - q[0], p[1] - q[1]
    return math.sqrt(dx * dx + dy * dy)


def segment_distance(p: Point, a: Point, b: Point) -> float:
    """Distance (m) from p to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
    t = min(1.0, max(0.0, t))
    return _distance(p, (a[0] + t * dx, a[1] + t * dy))


def signed_margin(support: Sequence[Point], com: Point) -> float:
    """Signed distance (m) of `com` to the convex hull of the support points (module docstring);
    `support` must not be empty."""
    hull = convex_hull(support)
    if len(hull) == 1:
        return -_distance(com, hull[0])
    if len(hull) == 2:
        return -segment_distance(com, hull[0], hull[1])
    edges = list(zip(hull, hull[1:] + hull[:1]))
    # Inside: the distance to the nearest edge's line, (b - a) x (com - a) / |a - b|; the least
    # as min() takes it (the first, then any smaller).
    cx, cy = com
    sqrt, inside = math.sqrt, None
    for (ax, ay), (bx, by) in edges:
        distance = ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) / sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by))
        if inside is None or distance < inside:
            inside = distance
    if inside > 0:
        return inside
    return -min(segment_distance(com, a, b) for a, b in edges)


def stability_margin(params, legs: Sequence[str], angles: Sequence[float], stance: Sequence[bool],
                     rows: Sequence[tuple[float, float]] | None = None) -> float:
    """The stability margin (m) of the body with these hip angles (rad) and phases (True = foot down);
    rows: the legs' `hip_rows`, when the caller keeps them."""
    positions = feet(params, legs, angles, rows)
    com = (params.com_x, 0.0)
    support = [p for p, down in zip(positions, stance) if down]
    if not support:
        return -min(_distance(com, p) for p in positions)
    return signed_margin(support, com)
