"""Analytic geometry of the shapes in the object frame O (m): what the shape classes compute with.

Exact distance queries (signed distance, closest surface point, outward normal) of a sphere, of the
solid of revolution of a frustum's profile and of an extruded convex polygon; a ray's line clipped
against each face of such a convex solid (one :class:`Span` per face) and its first surface
crossing; and the value types the shapes return: :class:`Circle` and :class:`Polygon`
cross-sections and :class:`RayHit`. NumPy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

_ON_SURFACE_TOL = 1e-12
"""Points closer than this (m) outside a body get the face normal, not a noisy direction."""

_GRAZE_REL_TOL = 1e-12
"""A ray meets a curved face if its quadratic's discriminant is >= -this times the terms' size."""

_RAY_SURFACE_TOL = 1e-12
"""Faces a ray meets within this (m) of each other are one edge hit, and an origin this near the
surface is on it."""


@dataclass(frozen=True)
class Circle:
    """A horizontal cross-section of a rotating body: a circle of ``radius`` (m) about the axis."""

    radius: float


@dataclass(frozen=True, eq=False)
class Polygon:
    """A horizontal cross-section of a cuboid or prism in the O frame's xy plane (m).

    ``vertices`` (K, 2) run counter-clockwise; face k joins vertex k to vertex k+1 (cyclically) and
    is the line ``normals[k] · p = offsets[k]`` with ``normals`` (K, 2) outward unit vectors, so the
    inside is ``normals · p <= offsets``. The arrays are read-only; compare polygons with
    ``numpy.allclose`` on the arrays.
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray

    def __post_init__(self) -> None:
        for name in ("vertices", "normals", "offsets"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        k = self.vertices.shape[0]
        if (
            self.vertices.shape != (k, 2)
            or self.normals.shape != (k, 2)
            or self.offsets.shape != (k,)
        ):
            raise ValueError(
                "Polygon needs vertices (K, 2), normals (K, 2) and offsets (K,), got "
                f"{self.vertices.shape}, {self.normals.shape}, {self.offsets.shape}"
            )


@dataclass(frozen=True, eq=False)
class RayHit:
    """Where a ray first meets a solid's surface, in the frame the ray was given in (O or World).

    ``t`` (m) is the distance from the ray's origin along its unit direction (>= 0), ``point`` (3,)
    the hit ``origin + t * direction`` (m) and ``normal`` (3,) the outward unit normal of the face
    hit. ``face`` labels that face: "side", "bottom" or "top" on cylinders and frustums (a cone's
    apex is "side"), "side" everywhere on a sphere, and "side_k", "bottom" or "top" on cuboids and
    prisms with k the index of the face in ``cross_section(z).normals``. ``from_inside`` is True
    when the ray starts in the solid: the hit is then where the ray leaves it, and the normal still
    points out of the solid. The arrays are read-only; compare hits with ``numpy.allclose``.
    """

    t: float
    point: np.ndarray
    normal: np.ndarray
    face: str
    from_inside: bool

    def __post_init__(self) -> None:
        for name in ("point", "normal"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)


def as_points(p_O: ArrayLike) -> tuple[np.ndarray, bool]:
    """``p_O`` as an (N, 3) float array and whether it was a single (3,) point."""
    points = np.asarray(p_O, dtype=float)
    if points.shape == (3,):
        return points[np.newaxis, :], True
    if points.ndim == 2 and points.shape[1] == 3:
        return points, False
    raise ValueError(f"p_O must have shape (3,) or (N, 3), got {points.shape}")


def _closest_on_segments(
    points: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """For (N, 2) points, the closest point on any of K 2-D segments and its distance."""
    edges = ends - starts
    rel = points[:, np.newaxis, :] - starts[np.newaxis, :, :]
    t = np.clip(np.sum(rel * edges, axis=-1) / np.sum(edges * edges, axis=-1), 0.0, 1.0)
    feet = starts + t[..., np.newaxis] * edges
    dist = np.linalg.norm(points[:, np.newaxis, :] - feet, axis=-1)
    best = np.argmin(dist, axis=1)
    rows = np.arange(points.shape[0])
    return feet[rows, best], dist[rows, best]


def _convex_query(
    points: np.ndarray,
    face_normals: np.ndarray,
    face_offsets: np.ndarray,
    outside_closest: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance, closest point and normal for a convex body given by faces ``n·p <= w``.

    ``outside_closest`` holds each point's exact closest point on the body, used when the point is
    outside (the normal is then the direction from it to the point). Inside or on the surface the
    nearest face decides: the signed distance is minus the distance to its plane, the closest point
    is the foot of the perpendicular and the normal is the face's. Works in any dimension.
    """
    excess = points @ face_normals.T - face_offsets
    worst = np.max(excess, axis=1)
    gap = points - outside_closest
    outside_dist = np.linalg.norm(gap, axis=1)
    outside = worst > 0.0
    sd = np.where(outside, outside_dist, worst)
    nearest = np.argmax(excess, axis=1)
    face_n = face_normals[nearest]
    face_q = points - worst[:, np.newaxis] * face_n
    by_direction = outside & (outside_dist > _ON_SURFACE_TOL)
    safe = np.where(by_direction, outside_dist, 1.0)[:, np.newaxis]
    normals = np.where(by_direction[:, np.newaxis], gap / safe, face_n)
    closest = np.where(by_direction[:, np.newaxis], outside_closest, face_q)
    return sd, closest, normals


def sphere_query(
    points: np.ndarray, centre: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact distance query of a solid sphere of ``radius`` (m) about ``centre``; +z at centre."""
    gap = points - centre
    dist = np.linalg.norm(gap, axis=1)
    away = (dist > 0.0)[:, np.newaxis]
    safe = np.where(dist > 0.0, dist, 1.0)[:, np.newaxis]
    normals = np.where(away, gap / safe, [0.0, 0.0, 1.0])
    return dist - radius, centre + radius * normals, normals


def revolved_query(
    points: np.ndarray, bottom_radius: float, top_radius: float, height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact distance query of the solid of revolution of the (r, z) profile of a frustum.

    The nearest surface point of a body of revolution lies in the query point's meridian half-plane,
    so the query is the 2-D one of the profile polygon (0,0), (a,0), (b,h), (0,h) without its edge
    on the axis, which is no surface. On the axis the meridian +x is used.
    """
    a, b, h = bottom_radius, top_radius, height
    xy = points[:, :2]
    r = np.linalg.norm(xy, axis=1)
    radial = np.where(
        (r > 0.0)[:, np.newaxis], xy / np.where(r > 0.0, r, 1.0)[:, np.newaxis], [1.0, 0.0]
    )
    rz = np.column_stack([r, points[:, 2]])
    slant = math.hypot(h, a - b)
    normals = [(0.0, -1.0), (h / slant, (a - b) / slant)]
    offsets = [0.0, h * a / slant]
    starts = [(0.0, 0.0), (a, 0.0)]
    ends = [(a, 0.0), (b, h)]
    if b > 0.0:
        normals.append((0.0, 1.0))
        offsets.append(h)
        starts.append((b, h))
        ends.append((0.0, h))
    feet, _ = _closest_on_segments(rz, np.array(starts), np.array(ends))
    sd, closest_rz, normals_rz = _convex_query(rz, np.array(normals), np.array(offsets), feet)
    closest = np.column_stack([closest_rz[:, :1] * radial, closest_rz[:, 1]])
    normal = np.column_stack([normals_rz[:, :1] * radial, normals_rz[:, 1]])
    return sd, closest, normal


def extruded_query(
    points: np.ndarray, polygon: Polygon, height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact distance query of a convex polygon (in xy) extruded from z = 0 to z = height.

    The body is the product of the polygon and an interval, so its closest point is the polygon's
    closest point in xy with z clamped to the interval.
    """
    xy = points[:, :2]
    feet, _ = _closest_on_segments(xy, polygon.vertices, np.roll(polygon.vertices, -1, axis=0))
    inside_xy = np.max(xy @ polygon.normals.T - polygon.offsets, axis=1) <= 0.0
    feet = np.where(inside_xy[:, np.newaxis], xy, feet)
    outside_closest = np.column_stack([feet, np.clip(points[:, 2], 0.0, height)])
    k = polygon.normals.shape[0]
    face_normals = np.vstack(
        [np.column_stack([polygon.normals, np.zeros(k)]), [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]
    )
    face_offsets = np.concatenate([polygon.offsets, [0.0, height]])
    return _convex_query(points, face_normals, face_offsets, outside_closest)


class Span(NamedTuple):
    """The part ``[enter, leave]`` of a ray's line (parameter in m) inside one face's region.

    The region is the face's half-space, or for a curved face the solid bounded by its quadric;
    the solid is the intersection of its faces' regions. ``normal`` maps a point of the face (m, in
    O) to its outward unit normal. An empty part has ``enter`` +inf and ``leave`` -inf.
    """

    enter: float
    leave: float
    face: str
    normal: Callable[[np.ndarray], np.ndarray]


def _finite_vector3(value: ArrayLike) -> np.ndarray | None:
    """``value`` as a new finite (3,) float array, or None if it is not one."""
    try:
        vector = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        return None
    return vector


def ray_origin(value: ArrayLike, name: str) -> np.ndarray:
    """A ray's origin as a (3,) float array (m), else ValueError naming ``name``."""
    vector = _finite_vector3(value)
    if vector is None:
        raise ValueError(f"{name} must be a finite 3-vector (m), got {value!r}")
    return vector


def ray_direction(value: ArrayLike, name: str) -> np.ndarray:
    """A ray's direction normalised to a unit (3,) array, else ValueError naming ``name``."""
    vector = _finite_vector3(value)
    scale = 0.0 if vector is None else float(np.max(np.abs(vector)))
    if scale == 0.0:
        raise ValueError(
            f"{name} must be a finite, non-zero 3-vector (any length, it is normalised), "
            f"got {value!r}"
        )
    vector = vector / scale
    return vector / np.linalg.norm(vector)


def _plane_span(
    normal: np.ndarray, offset: float, origin: np.ndarray, direction: np.ndarray, face: str
) -> Span:
    """The part of the line ``origin + s * direction`` in the half-space ``normal · p <= offset``.

    A line lying in the plane is inside it (it touches the face).
    """
    rate = float(normal @ direction)
    slack = offset - float(normal @ origin)
    face_normal = np.array(normal, dtype=float)
    if rate > 0.0:
        return Span(-math.inf, slack / rate, face, lambda _: face_normal)
    if rate < 0.0:
        return Span(slack / rate, math.inf, face, lambda _: face_normal)
    if slack >= 0.0:
        return Span(-math.inf, math.inf, face, lambda _: face_normal)
    return Span(math.inf, -math.inf, face, lambda _: face_normal)


def _nearest_on_line(
    origin: np.ndarray, direction: np.ndarray, centre: np.ndarray
) -> tuple[float, np.ndarray]:
    """The parameter s (m) and the point of the line ``origin + s * direction`` nearest ``centre``.

    Quadratics set up from this point instead of a far origin keep their roots accurate to the
    object's size, not the origin's distance.
    """
    start = float((centre - origin) @ direction)
    return start, origin + start * direction


def _quadratic_roots(a: float, half_b: float, c: float) -> tuple[float, float] | None:
    """The real roots s1 <= s2 of ``a s^2 + 2 half_b s + c`` (``a`` non-zero), or None.

    A discriminant below zero by no more than :data:`_GRAZE_REL_TOL` of its terms is roundoff of
    a tangent line and gives the double root. The roots come from the cancellation-free formula.
    """
    disc = half_b * half_b - a * c
    if disc < 0.0:
        if disc < -_GRAZE_REL_TOL * (half_b * half_b + abs(a * c)):
            return None
        disc = 0.0
    q = -(half_b + math.copysign(math.sqrt(disc), half_b))
    if q == 0.0:
        return 0.0, 0.0
    r1, r2 = q / a, c / q
    return min(r1, r2), max(r1, r2)


def sphere_ray_spans(
    origin: np.ndarray, direction: np.ndarray, centre: np.ndarray, radius: float
) -> list[Span]:
    """The one face span of a ray on a solid sphere of ``radius`` (m) about ``centre``: "side"."""
    start, near = _nearest_on_line(origin, direction, centre)
    gap = near - centre
    roots = _quadratic_roots(1.0, float(gap @ direction), float(gap @ gap) - radius**2)
    if roots is None:
        enter, leave = math.inf, -math.inf
    else:
        enter, leave = start + roots[0], start + roots[1]

    def normal(point: np.ndarray) -> np.ndarray:
        return (point - centre) / np.linalg.norm(point - centre)

    return [Span(enter, leave, "side", normal)]


def revolved_ray_spans(
    origin: np.ndarray,
    direction: np.ndarray,
    bottom_radius: float,
    top_radius: float,
    height: float,
) -> list[Span]:
    """Face spans of a ray on a frustum (a cylinder if the radii are equal): side, bottom, top.

    The side's region is the single cone ``|xy| <= w(z) = a + (b - a) z / h`` (or cylinder) around
    the axis, which is all that matters in 0 <= z <= h, where w >= 0. Along the line
    ``|xy|^2 - w^2`` is a quadratic in s: with a positive leading term it is <= 0 between its
    roots; with a negative one (the line steeper than the cone) on two half-lines, one in each
    nappe of the double cone, and the one where w grows is kept; with a zero one (the line along a
    generator, or a cylinder's axis) it is linear. A line whose three coefficients all vanish to
    :data:`_GRAZE_REL_TOL` of their terms lies on the side and touches it all along. A cone's apex
    belongs to its side (its top plane only cuts off the upper nappe).
    """
    a, b, h = bottom_radius, top_radius, height
    start, near = _nearest_on_line(origin, direction, np.array([0.0, 0.0, 0.5 * h]))
    slope = (b - a) / h
    w0 = a + slope * near[2]
    w1 = slope * direction[2]
    quad = direction[0] ** 2 + direction[1] ** 2 - w1 * w1
    half_b = near[0] * direction[0] + near[1] * direction[1] - w0 * w1
    const = near[0] ** 2 + near[1] ** 2 - w0 * w0
    slant = math.hypot(h, a - b)

    def side_normal(point: np.ndarray) -> np.ndarray:
        r = math.hypot(point[0], point[1])
        cos, sin = (point[0] / r, point[1] / r) if r > 0.0 else (1.0, 0.0)
        return np.array([h * cos / slant, h * sin / slant, (a - b) / slant])

    terms_quad = direction[0] ** 2 + direction[1] ** 2 + w1 * w1
    terms_half_b = abs(near[0] * direction[0]) + abs(near[1] * direction[1]) + abs(w0 * w1)
    terms_const = near[0] ** 2 + near[1] ** 2 + w0 * w0
    on_side = (
        abs(quad) <= _GRAZE_REL_TOL * terms_quad
        and abs(half_b) <= _GRAZE_REL_TOL * terms_half_b
        and abs(const) <= _GRAZE_REL_TOL * terms_const
    )
    if on_side:
        enter, leave = -math.inf, math.inf
    elif quad == 0.0:
        if half_b == 0.0:
            enter, leave = (-math.inf, math.inf) if const <= 0.0 else (math.inf, -math.inf)
        elif half_b > 0.0:
            enter, leave = -math.inf, start - const / (2.0 * half_b)
        else:
            enter, leave = start - const / (2.0 * half_b), math.inf
    else:
        roots = _quadratic_roots(quad, half_b, const)
        if roots is None:
            enter, leave = math.inf, -math.inf
        elif quad > 0.0:
            enter, leave = start + roots[0], start + roots[1]
        elif w1 > 0.0:
            enter, leave = start + roots[1], math.inf
        else:
            enter, leave = -math.inf, start + roots[0]
    top = _plane_span(np.array([0.0, 0.0, 1.0]), h, origin, direction, "top")
    return [
        Span(enter, leave, "side", side_normal),
        _plane_span(np.array([0.0, 0.0, -1.0]), 0.0, origin, direction, "bottom"),
        top if b > 0.0 else top._replace(face="side", normal=side_normal),
    ]


def extruded_ray_spans(
    origin: np.ndarray, direction: np.ndarray, polygon: Polygon, height: float
) -> list[Span]:
    """Face spans of a ray on a convex polygon extruded over [0, height]: side_k..., bottom, top."""
    spans = [
        _plane_span(np.array([nx, ny, 0.0]), float(w), origin, direction, f"side_{k}")
        for k, ((nx, ny), w) in enumerate(zip(polygon.normals, polygon.offsets))
    ]
    spans.append(_plane_span(np.array([0.0, 0.0, -1.0]), 0.0, origin, direction, "bottom"))
    spans.append(_plane_span(np.array([0.0, 0.0, 1.0]), height, origin, direction, "top"))
    return spans


def first_crossing(
    origin: np.ndarray, direction: np.ndarray, spans: list[Span]
) -> RayHit | None:
    """Clip the ray against every face's span of a convex solid: its first surface crossing or None.

    The line is in the solid on [max enter, min leave]. If that interval is empty or behind the
    origin the ray misses; if it starts at t >= 0 the hit is the entry, else (the origin is in the
    solid) the exit; an origin within :data:`_RAY_SURFACE_TOL` of either end is on the surface and
    hits at t = 0. The face is the first span whose bound is within :data:`_RAY_SURFACE_TOL` of
    the hit, so an edge hit gets one label whatever the roundoff.
    """
    enter = max(span.enter for span in spans)
    leave = min(span.leave for span in spans)
    if not enter <= leave or leave < -_RAY_SURFACE_TOL:
        return None
    from_inside = bool(enter < -_RAY_SURFACE_TOL)
    if from_inside:
        t = leave if leave > _RAY_SURFACE_TOL else 0.0
        span = next(s for s in spans if s.leave <= leave + _RAY_SURFACE_TOL)
    else:
        t = enter if enter > _RAY_SURFACE_TOL else 0.0
        span = next(s for s in spans if s.enter >= enter - _RAY_SURFACE_TOL)
    point = origin + t * direction
    normal = span.normal(point)
    return RayHit(t=float(t), point=point, normal=normal, face=span.face, from_inside=from_inside)
