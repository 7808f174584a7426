"""The object database: five solid shapes, their analytic geometry, and their Drake model files.

Every object is a frozen dataclass in SI units (m, kg, kg/m^3) with its own frame O: origin at the
centre of the bottom face, +z up the object's axis (the object stands on its bottom face). Mass
properties, the exact signed distance, closest surface points and horizontal cross-sections come
from the analytic solid, never from a mesh; the SDFormat text and the convex OBJ meshes written for
Drake are generated from the same numbers. Sizes appear in millimetres only in names
(``sphere_d72``, ``cuboid_40x60x200``) and in :meth:`ObjectModel.describe`.
"""

from __future__ import annotations

import abc
import argparse
import math
import re
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Callable, ClassVar, Iterable, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from adagrasp_drake.objects import materials

if TYPE_CHECKING:
    from pydrake.math import RigidTransform

PLASTIC_DENSITY = 1050.0
"""Default density (kg/m^3) of spheres, cylinders, frustums and cones: solid ABS plastic."""

WOOD_DENSITY = 700.0
"""Default density (kg/m^3) of cuboids, prisms and the building block: beech wood."""

DEFAULT_FRICTION_TABLE = 0.5
"""Default object-table Coulomb coefficient."""

DEFAULT_FRICTION_FINGERTIP = 1.0
"""Default object-fingertip Coulomb coefficient (rubber fingertip skin)."""

BLOCK_FRICTION_TABLE = 0.3
"""Object-table Coulomb coefficient of the paper's building block (lacquered wood)."""

OBJECT_RGBA = (1.0, 0.45, 0.05, 1.0)
"""Diffuse colour of every object's visual: one saturated orange, so images can count its pixels."""

FRUSTUM_MESH_SEGMENTS = 64
"""Number of segments around the axis of a frustum's (or cone's) convex collision mesh."""

_ON_SURFACE_TOL = 1e-12
"""Points closer than this (m) outside a body get the face normal, not a noisy direction."""

_GRAZE_REL_TOL = 1e-12
"""A ray meets a curved face if its quadratic's discriminant is >= -this times the terms' size."""

_RAY_SURFACE_TOL = 1e-12
"""Faces a ray meets within this (m) of each other are one edge hit, and an origin this near the
surface is on it."""

_NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")
_COMMON_FIELDS = ("name", "density", "friction_table", "friction_fingertip")


def _fmt(x: float) -> str:
    """Shortest exact text of a float; integral values without a decimal point, never ``-0``."""
    x = float(x) + 0.0
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _fmt_mesh(x: float) -> str:
    """Text of a mesh coordinate (m), rounded to 1e-12 m so the file does not depend on libm."""
    return _fmt(round(float(x), 12))


def _mm_text(x_m: float) -> str:
    """A length in metres as millimetres for a name: ``0.072`` -> ``72``, ``0.0555`` -> ``55.5``."""
    return f"{round(x_m * 1000.0, 6):.6f}".rstrip("0").rstrip(".")


def _as_points(p_O: ArrayLike) -> tuple[np.ndarray, bool]:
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


def _revolved_query(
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


def _extruded_query(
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


class _Span(NamedTuple):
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


def _ray_origin(value: ArrayLike, name: str) -> np.ndarray:
    """A ray's origin as a (3,) float array (m), else ValueError naming ``name``."""
    vector = _finite_vector3(value)
    if vector is None:
        raise ValueError(f"{name} must be a finite 3-vector (m), got {value!r}")
    return vector


def _ray_direction(value: ArrayLike, name: str) -> np.ndarray:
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
) -> _Span:
    """The part of the line ``origin + s * direction`` in the half-space ``normal · p <= offset``.

    A line lying in the plane is inside it (it touches the face).
    """
    rate = float(normal @ direction)
    slack = offset - float(normal @ origin)
    face_normal = np.array(normal, dtype=float)
    if rate > 0.0:
        return _Span(-math.inf, slack / rate, face, lambda _: face_normal)
    if rate < 0.0:
        return _Span(slack / rate, math.inf, face, lambda _: face_normal)
    if slack >= 0.0:
        return _Span(-math.inf, math.inf, face, lambda _: face_normal)
    return _Span(math.inf, -math.inf, face, lambda _: face_normal)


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


def _revolved_ray_spans(
    origin: np.ndarray,
    direction: np.ndarray,
    bottom_radius: float,
    top_radius: float,
    height: float,
) -> list[_Span]:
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
        _Span(enter, leave, "side", side_normal),
        _plane_span(np.array([0.0, 0.0, -1.0]), 0.0, origin, direction, "bottom"),
        top if b > 0.0 else top._replace(face="side", normal=side_normal),
    ]


def _extruded_ray_spans(
    origin: np.ndarray, direction: np.ndarray, polygon: Polygon, height: float
) -> list[_Span]:
    """Face spans of a ray on a convex polygon extruded over [0, height]: side_k..., bottom, top."""
    spans = [
        _plane_span(np.array([nx, ny, 0.0]), float(w), origin, direction, f"side_{k}")
        for k, ((nx, ny), w) in enumerate(zip(polygon.normals, polygon.offsets))
    ]
    spans.append(_plane_span(np.array([0.0, 0.0, -1.0]), 0.0, origin, direction, "bottom"))
    spans.append(_plane_span(np.array([0.0, 0.0, 1.0]), height, origin, direction, "top"))
    return spans


def _first_crossing(
    origin: np.ndarray, direction: np.ndarray, spans: list[_Span]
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
        if self.vertices.shape != (k, 2) or self.normals.shape != (k, 2) or self.offsets.shape != (k,):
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


@dataclass(frozen=True)
class ObjectModel(abc.ABC):
    """A known rigid object: shape, size, material and the analytic geometry derived from them.

    Lengths in m, ``density`` in kg/m^3; ``friction_table`` and ``friction_fingertip`` are the
    Coulomb coefficients the simulation must produce for the object-table and object-fingertip
    pairs. All fields but the sizes are keyword-only; an empty ``name`` becomes the canonical name
    built from the sizes (``sphere_d72``; ``dataclasses.replace`` keeps the old name unless given
    ``name=""``). Every object has ``height`` (m, its total extent along z):
    a size field of each shape but the sphere, whose height is its diameter. Construction raises
    ValueError naming the field and its allowed range when a value is invalid.
    """

    shape: ClassVar[str]
    """Shape word: "sphere", "cylinder", "frustum", "cuboid" or "prism"."""
    rotating: ClassVar[bool]
    """True for bodies symmetric about z (sphere, cylinder, frustum): their pose error has no angle."""
    _MAY_BE_ZERO: ClassVar[frozenset[str]] = frozenset()
    _DRAKE_TESSELLATES: ClassVar[bool] = False
    """True for primitives Drake meshes for hydroelastic contact (they need a resolution hint)."""

    name: str = field(default="", kw_only=True)
    density: float = field(default=PLASTIC_DENSITY, kw_only=True)
    friction_table: float = field(default=DEFAULT_FRICTION_TABLE, kw_only=True)
    friction_fingertip: float = field(default=DEFAULT_FRICTION_FINGERTIP, kw_only=True)

    def __post_init__(self) -> None:
        for dim in self.dimension_names():
            if dim in self._MAY_BE_ZERO:
                self._check(dim, "a finite number >= 0 m", lambda v: v >= 0.0)
            else:
                self._check(dim, "a finite number > 0 m", lambda v: v > 0.0)
        self._check_shape()
        self._check("density", "a finite number > 0 kg/m^3", lambda v: v > 0.0)
        for coefficient in ("friction_table", "friction_fingertip"):
            self._check(coefficient, "a finite number in (0, 2)", lambda v: 0.0 < v < 2.0)
        mu_object = materials.object_geometry_friction(self)
        if self.friction_table >= 2.0 * mu_object:
            self._reject(
                "friction_table",
                f"< 2 * {mu_object!r} = {2.0 * mu_object!r} (reachable with friction_fingertip "
                f"{self.friction_fingertip!r}, see adagrasp_drake.objects.materials)",
            )
        if not self.name:
            object.__setattr__(self, "name", self._canonical_name())
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            self._reject("name", "a non-empty string of letters, digits, '_', '.' and '-'")

    def _check(self, attribute: str, allowed: str, in_range: Callable[[float], bool]) -> None:
        """Store the field as a float if it is a finite number ``in_range``, else reject it."""
        value = getattr(self, attribute)
        try:
            number = math.nan if isinstance(value, bool) else float(value)
        except (TypeError, ValueError):
            number = math.nan
        if not (math.isfinite(number) and in_range(number)):
            self._reject(attribute, allowed)
        object.__setattr__(self, attribute, number)

    def _reject(self, attribute: str, allowed: str) -> None:
        """Raise the ValueError for an invalid field, naming it, its allowed range and its value."""
        value = getattr(self, attribute)
        raise ValueError(f"{self.shape}.{attribute} must be {allowed}, got {value!r}")

    def _check_shape(self) -> None:
        """Shape-specific validation beyond the per-field ranges (none by default)."""

    @classmethod
    def dimension_names(cls) -> tuple[str, ...]:
        """The names of the size fields of this shape, in constructor order (all in m)."""
        return tuple(f.name for f in fields(cls) if f.name not in _COMMON_FIELDS)

    @abc.abstractmethod
    def _canonical_name(self) -> str:
        """The catalog-style name built from the sizes in mm."""

    @property
    @abc.abstractmethod
    def volume(self) -> float:
        """Volume of the solid (m^3)."""

    @property
    def mass(self) -> float:
        """Mass (kg): density times volume."""
        return self.density * self.volume

    @property
    @abc.abstractmethod
    def p_OCm(self) -> np.ndarray:
        """Centre of mass Cm in O (m), a 3-vector."""

    @property
    @abc.abstractmethod
    def I_Cm(self) -> np.ndarray:
        """Rotational inertia about Cm in O's axes (kg m^2), 3x3, from the analytic solid formula."""

    @property
    @abc.abstractmethod
    def max_distance_from_com(self) -> float:
        """ρ (m): the largest distance from Cm to any point of the body (attained at a vertex or rim)."""

    @property
    @abc.abstractmethod
    def symmetry_period(self) -> float | None:
        """Smallest rotation about z (rad) mapping the body onto itself; None for rotating bodies."""

    @property
    def max_dtheta(self) -> float:
        """Largest distinguishable yaw error (rad): half the symmetry period, 0 for rotating bodies."""
        period = self.symmetry_period
        return 0.0 if period is None else 0.5 * period

    @abc.abstractmethod
    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (N,), closest surface points (N, 3) and outward normals (N, 3) in O."""

    def signed_distance(self, p_O: ArrayLike) -> np.ndarray | float:
        """Exact signed distance (m) from points in O to the solid: negative inside, 0 on the surface.

        ``p_O`` is one point (3,) (returns a float) or (N, 3) (returns (N,)), in m. Raises ValueError
        for any other shape of input.
        """
        points, single = _as_points(p_O)
        sd = self._query(points)[0]
        return float(sd[0]) if single else sd

    def closest_surface_point(self, p_O: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The closest surface point (m, in O) to each point of ``p_O`` and the outward unit normal there.

        ``p_O`` is (3,) or (N, 3); returns arrays of the same shape. Outside the body the normal is the
        direction from the surface point to the query point (which is what decides at edges and
        vertices); on or inside it is the normal of the nearest face (the first in a tie). Raises
        ValueError for any other shape of input.
        """
        points, single = _as_points(p_O)
        _, closest, normals = self._query(points)
        return (closest[0], normals[0]) if single else (closest, normals)

    @abc.abstractmethod
    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        """The span of every face along the line of a unit-direction ray in O, sides first."""

    def ray_intersection(self, origin_O: ArrayLike, direction_O: ArrayLike) -> RayHit | None:
        """The first point where the ray ``origin_O + t * direction_O``, t >= 0, meets the surface.

        ``origin_O`` (m) and ``direction_O`` are 3-vectors in O; the direction is normalised, so the
        hit's ``t`` is in m. The hit is exact: the ray's line clipped against each face's plane or
        quadric in closed form. Returns None if the ray misses. A ray starting inside the solid
        returns the exit point with ``from_inside`` True; one starting on the surface (within
        1e-12 m along the ray) hits at t = 0, with ``from_inside`` True if it heads out. Touching
        counts as a hit: a ray lying in a face's plane or along a slant line of a side, through an
        edge or vertex, or tangent to a curved face (discriminant >= -1e-12 of its terms, i.e.
        roundoff of an exact tangent; any measurable clearance misses). Where two faces are met
        within 1e-12 m (an edge) the label and normal are those of the first of side faces,
        bottom, top. One ray per call (tens of microseconds). Raises ValueError naming
        ``origin_O`` unless it is a finite 3-vector, or ``direction_O`` unless it is a finite
        non-zero 3-vector.
        """
        origin = _ray_origin(origin_O, "origin_O")
        direction = _ray_direction(direction_O, "direction_O")
        return _first_crossing(origin, direction, self._ray_spans(origin, direction))

    @abc.abstractmethod
    def _section(self, z: float) -> Circle | Polygon:
        """The cross-section at a height already checked to lie in [0, height]."""

    def cross_section(self, z: float) -> Circle | Polygon:
        """The horizontal section of the solid at height ``z`` (m) in O, the model used by estimation.

        Rotating bodies give a :class:`Circle` of the radius at that height, cuboids and prisms a
        :class:`Polygon` of their side faces. Raises ValueError if ``z`` is outside [0, height].
        """
        z = float(z)
        if not 0.0 <= z <= self.height:
            raise ValueError(f"z must be in [0, {self.height!r}] m (the object's height), got {z!r}")
        return self._section(z)

    def describe(self) -> dict:
        """A JSON-safe summary: name, shape, sizes in mm, mass (kg), density (kg/m^3), frictions."""
        return {
            "name": self.name,
            "shape": self.shape,
            "dimensions_mm": {
                dim: round(getattr(self, dim) * 1000.0, 9) for dim in self.dimension_names()
            },
            "mass_kg": float(self.mass),
            "density_kg_m3": float(self.density),
            "friction_table": float(self.friction_table),
            "friction_fingertip": float(self.friction_fingertip),
        }

    @abc.abstractmethod
    def _geometry_sdf(self) -> tuple[float, str]:
        """The z of the geometry's pose in O (m) and the SDFormat ``<geometry>`` content."""

    def mesh_obj(self) -> str | None:
        """Wavefront OBJ text (m, in O) of the convex collision mesh, or None if Drake needs none."""
        return None

    def sdf(self) -> str:
        """The SDFormat 1.9 text of this object for Drake (one link ``object`` whose frame is O).

        Holds the analytic mass properties, an orange visual and a rigid hydroelastic collision
        geometry whose friction is :func:`adagrasp_drake.objects.materials.object_geometry_friction`. Frustums
        and prisms refer to ``NAME.obj`` next to the SDF file (see :meth:`mesh_obj`).
        """
        com = self.p_OCm
        inertia = self.I_Cm
        geometry_z, geometry = self._geometry_sdf()
        pose = f"<pose>0 0 {_fmt(geometry_z)} 0 0 0</pose>"
        mu = _fmt(materials.object_geometry_friction(self))
        dissipation = _fmt(materials.OBJECT_HUNT_CROSSLEY_DISSIPATION)
        hint = ""
        if self._DRAKE_TESSELLATES:
            hint = (
                "\n          <drake:mesh_resolution_hint>"
                f"{_fmt(materials.OBJECT_MESH_RESOLUTION_HINT)}</drake:mesh_resolution_hint>"
            )
        return f"""<?xml version="1.0"?>
<!-- Generated by adagrasp_drake.objects.write_model_files; do not edit. Frame O = link frame. -->
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="{self.name}">
    <link name="object">
      <inertial>
        <pose>{_fmt(com[0])} {_fmt(com[1])} {_fmt(com[2])} 0 0 0</pose>
        <mass>{_fmt(self.mass)}</mass>
        <inertia>
          <ixx>{_fmt(inertia[0, 0])}</ixx>
          <ixy>{_fmt(inertia[0, 1])}</ixy>
          <ixz>{_fmt(inertia[0, 2])}</ixz>
          <iyy>{_fmt(inertia[1, 1])}</iyy>
          <iyz>{_fmt(inertia[1, 2])}</iyz>
          <izz>{_fmt(inertia[2, 2])}</izz>
        </inertia>
      </inertial>
      <visual name="visual">
        {pose}
        <geometry>
          {geometry}
        </geometry>
        <material>
          <diffuse>{" ".join(_fmt(c) for c in OBJECT_RGBA)}</diffuse>
        </material>
      </visual>
      <collision name="collision">
        {pose}
        <geometry>
          {geometry}
        </geometry>
        <drake:proximity_properties>
          <drake:rigid_hydroelastic/>{hint}
          <drake:hunt_crossley_dissipation>{dissipation}</drake:hunt_crossley_dissipation>
          <drake:mu_dynamic>{mu}</drake:mu_dynamic>
          <drake:mu_static>{mu}</drake:mu_static>
        </drake:proximity_properties>
      </collision>
    </link>
  </model>
</sdf>
"""

    def _convex_mesh_sdf(self) -> str:
        """The ``<mesh>`` element referring to this object's OBJ file, declared convex."""
        return f"<mesh><uri>{self.name}.obj</uri><drake:declare_convex/></mesh>"


def _obj_text(
    title: str, vertices: list[tuple[float, float, float]], faces: list[tuple[int, int, int]]
) -> str:
    """Wavefront OBJ text; ``faces`` index ``vertices`` from 0 and wind counter-clockwise outside."""
    lines = [
        f"# {title}: convex collision mesh in the object frame O (m).",
        "# Generated by adagrasp_drake.objects.write_model_files; do not edit.",
    ]
    lines += [f"v {_fmt_mesh(x)} {_fmt_mesh(y)} {_fmt_mesh(z)}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Sphere(ObjectModel):
    """A solid sphere of ``radius`` (m) resting on its lowest point, the origin of O."""

    shape: ClassVar[str] = "sphere"
    rotating: ClassVar[bool] = True
    _DRAKE_TESSELLATES: ClassVar[bool] = True

    radius: float

    def _canonical_name(self) -> str:
        return f"sphere_d{_mm_text(2.0 * self.radius)}"

    @property
    def height(self) -> float:
        return 2.0 * self.radius

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def p_OCm(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.radius])

    @property
    def I_Cm(self) -> np.ndarray:
        return np.eye(3) * (0.4 * self.mass * self.radius**2)

    @property
    def max_distance_from_com(self) -> float:
        return self.radius

    @property
    def symmetry_period(self) -> float | None:
        return None

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        centre = self.p_OCm
        gap = points - centre
        dist = np.linalg.norm(gap, axis=1)
        away = (dist > 0.0)[:, np.newaxis]
        safe = np.where(dist > 0.0, dist, 1.0)[:, np.newaxis]
        normals = np.where(away, gap / safe, [0.0, 0.0, 1.0])
        return dist - self.radius, centre + self.radius * normals, normals

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        centre = self.p_OCm
        start, near = _nearest_on_line(origin, direction, centre)
        gap = near - centre
        roots = _quadratic_roots(1.0, float(gap @ direction), float(gap @ gap) - self.radius**2)
        if roots is None:
            enter, leave = math.inf, -math.inf
        else:
            enter, leave = start + roots[0], start + roots[1]

        def normal(point: np.ndarray) -> np.ndarray:
            return (point - centre) / np.linalg.norm(point - centre)

        return [_Span(enter, leave, "side", normal)]

    def _section(self, z: float) -> Circle:
        return Circle(math.sqrt(max(0.0, self.radius**2 - (z - self.radius) ** 2)))

    def _geometry_sdf(self) -> tuple[float, str]:
        return self.radius, f"<sphere><radius>{_fmt(self.radius)}</radius></sphere>"


@dataclass(frozen=True)
class Cylinder(ObjectModel):
    """A solid circular cylinder of ``radius`` and ``height`` (m), axis along z from z = 0."""

    shape: ClassVar[str] = "cylinder"
    rotating: ClassVar[bool] = True
    _DRAKE_TESSELLATES: ClassVar[bool] = True

    radius: float
    height: float

    def _canonical_name(self) -> str:
        return f"cylinder_d{_mm_text(2.0 * self.radius)}_h{_mm_text(self.height)}"

    @property
    def volume(self) -> float:
        return math.pi * self.radius**2 * self.height

    @property
    def p_OCm(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.5 * self.height])

    @property
    def I_Cm(self) -> np.ndarray:
        m, r, h = self.mass, self.radius, self.height
        side = m * (3.0 * r**2 + h**2) / 12.0
        return np.diag([side, side, 0.5 * m * r**2])

    @property
    def max_distance_from_com(self) -> float:
        return math.hypot(self.radius, 0.5 * self.height)

    @property
    def symmetry_period(self) -> float | None:
        return None

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _revolved_query(points, self.radius, self.radius, self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        return _revolved_ray_spans(origin, direction, self.radius, self.radius, self.height)

    def _section(self, z: float) -> Circle:
        return Circle(self.radius)

    def _geometry_sdf(self) -> tuple[float, str]:
        size = f"<radius>{_fmt(self.radius)}</radius><length>{_fmt(self.height)}</length>"
        return 0.5 * self.height, f"<cylinder>{size}</cylinder>"


@dataclass(frozen=True)
class Frustum(ObjectModel):
    """A solid conical frustum (m): ``bottom_radius`` at z = 0, ``top_radius`` at z = ``height``.

    ``top_radius`` 0 makes a cone with its apex up; a top wider than the bottom (a cup) is allowed;
    equal radii are a :class:`Cylinder` and rejected.
    """

    shape: ClassVar[str] = "frustum"
    rotating: ClassVar[bool] = True
    _MAY_BE_ZERO: ClassVar[frozenset[str]] = frozenset({"top_radius"})

    bottom_radius: float
    top_radius: float
    height: float

    def _check_shape(self) -> None:
        if self.top_radius == self.bottom_radius:
            allowed = "a finite number >= 0 m other than bottom_radius (equal radii: use Cylinder)"
            self._reject("top_radius", allowed)

    def _canonical_name(self) -> str:
        d_bottom, h = _mm_text(2.0 * self.bottom_radius), _mm_text(self.height)
        if self.top_radius == 0.0:
            return f"cone_d{d_bottom}_h{h}"
        return f"frustum_d{d_bottom}_d{_mm_text(2.0 * self.top_radius)}_h{h}"

    def _moments(self) -> tuple[float, float, float, float]:
        """Integrals over t = z/h in [0, 1] of r^2, t r^2, t^2 r^2 and r^4 (r linear in t)."""
        a, b = self.bottom_radius, self.top_radius
        return (
            (a * a + a * b + b * b) / 3.0,
            (a * a + 2.0 * a * b + 3.0 * b * b) / 12.0,
            (a * a + 3.0 * a * b + 6.0 * b * b) / 30.0,
            (a**4 + a**3 * b + a * a * b * b + a * b**3 + b**4) / 5.0,
        )

    @property
    def volume(self) -> float:
        return math.pi * self.height * self._moments()[0]

    @property
    def p_OCm(self) -> np.ndarray:
        r2, tr2, _, _ = self._moments()
        return np.array([0.0, 0.0, self.height * tr2 / r2])

    @property
    def I_Cm(self) -> np.ndarray:
        # Stacked discs: dI_zz = r^2/2 dm, dI_xx about O's x axis = (r^2/4 + z^2) dm; then shift to Cm.
        _, _, t2r2, r4 = self._moments()
        h, rho = self.height, self.density
        izz = 0.5 * rho * math.pi * h * r4
        ixx_O = 0.5 * izz + rho * math.pi * h**3 * t2r2
        ixx = ixx_O - self.mass * self.p_OCm[2] ** 2
        return np.diag([ixx, ixx, izz])

    @property
    def max_distance_from_com(self) -> float:
        zc = self.p_OCm[2]
        return max(math.hypot(self.bottom_radius, zc), math.hypot(self.top_radius, self.height - zc))

    @property
    def symmetry_period(self) -> float | None:
        return None

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _revolved_query(points, self.bottom_radius, self.top_radius, self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        a, b, h = self.bottom_radius, self.top_radius, self.height
        return _revolved_ray_spans(origin, direction, a, b, h)

    def _section(self, z: float) -> Circle:
        return Circle(self.bottom_radius + (self.top_radius - self.bottom_radius) * z / self.height)

    def _geometry_sdf(self) -> tuple[float, str]:
        return 0.0, self._convex_mesh_sdf()

    def mesh_obj(self) -> str:
        """OBJ text of the convex mesh: rims of :data:`FRUSTUM_MESH_SEGMENTS` vertices on the true
        surface (an apex for a cone), caps fanned from their centres, outward winding, watertight."""
        n = FRUSTUM_MESH_SEGMENTS
        angles = [2.0 * math.pi * i / n for i in range(n)]
        a, b, h = self.bottom_radius, self.top_radius, self.height
        vertices = [(a * math.cos(t), a * math.sin(t), 0.0) for t in angles]
        vertices.append((0.0, 0.0, 0.0))
        bottom_centre = n
        faces = [(bottom_centre, (i + 1) % n, i) for i in range(n)]
        if b == 0.0:
            vertices.append((0.0, 0.0, h))
            apex = n + 1
            faces += [(i, (i + 1) % n, apex) for i in range(n)]
        else:
            vertices += [(b * math.cos(t), b * math.sin(t), h) for t in angles]
            vertices.append((0.0, 0.0, h))
            top, top_centre = n + 1, 2 * n + 1
            for i in range(n):
                j = (i + 1) % n
                faces += [(i, j, top + j), (i, top + j, top + i), (top_centre, top + i, top + j)]
        return _obj_text(self.name, vertices, faces)


@dataclass(frozen=True)
class Cuboid(ObjectModel):
    """A solid box (m): ``size_x`` along x, ``size_y`` along y, ``height`` along z from z = 0."""

    shape: ClassVar[str] = "cuboid"
    rotating: ClassVar[bool] = False

    size_x: float
    size_y: float
    height: float
    density: float = field(default=WOOD_DENSITY, kw_only=True)

    def _canonical_name(self) -> str:
        return f"cuboid_{_mm_text(self.size_x)}x{_mm_text(self.size_y)}x{_mm_text(self.height)}"

    @property
    def volume(self) -> float:
        return self.size_x * self.size_y * self.height

    @property
    def p_OCm(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.5 * self.height])

    @property
    def I_Cm(self) -> np.ndarray:
        m, a, b, h = self.mass, self.size_x, self.size_y, self.height
        return np.diag([b * b + h * h, a * a + h * h, a * a + b * b]) * (m / 12.0)

    @property
    def max_distance_from_com(self) -> float:
        return 0.5 * math.sqrt(self.size_x**2 + self.size_y**2 + self.height**2)

    @property
    def symmetry_period(self) -> float | None:
        return 0.5 * math.pi if self.size_x == self.size_y else math.pi

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _extruded_query(points, self._section(0.0), self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        return _extruded_ray_spans(origin, direction, self._section(0.0), self.height)

    def _section(self, z: float) -> Polygon:
        hx, hy = 0.5 * self.size_x, 0.5 * self.size_y
        return Polygon(
            vertices=[(hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)],
            normals=[(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)],
            offsets=[hx, hy, hx, hy],
        )

    def _geometry_sdf(self) -> tuple[float, str]:
        size = " ".join(_fmt(v) for v in (self.size_x, self.size_y, self.height))
        return 0.5 * self.height, f"<box><size>{size}</size></box>"


@dataclass(frozen=True)
class Prism(ObjectModel):
    """A solid equilateral triangular prism (m): triangle of ``side``, extruded along z to ``height``.

    The triangle's centroid is on the z axis and its vertices are at 0, 120 and 240 degrees about
    it, so one vertex points along +x.
    """

    shape: ClassVar[str] = "prism"
    rotating: ClassVar[bool] = False

    side: float
    height: float
    density: float = field(default=WOOD_DENSITY, kw_only=True)

    def _canonical_name(self) -> str:
        return f"prism_s{_mm_text(self.side)}_h{_mm_text(self.height)}"

    @property
    def volume(self) -> float:
        return math.sqrt(3.0) / 4.0 * self.side**2 * self.height

    @property
    def p_OCm(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.5 * self.height])

    @property
    def I_Cm(self) -> np.ndarray:
        # Equilateral triangle plate: in-plane second moments s^2/24 per unit mass about any
        # centroidal axis (polar s^2/12); extrusion adds h^2/12 to the horizontal axes.
        m, s, h = self.mass, self.side, self.height
        horizontal = m * (s * s / 24.0 + h * h / 12.0)
        return np.diag([horizontal, horizontal, m * s * s / 12.0])

    @property
    def max_distance_from_com(self) -> float:
        return math.sqrt(self.side**2 / 3.0 + 0.25 * self.height**2)

    @property
    def symmetry_period(self) -> float | None:
        return 2.0 * math.pi / 3.0

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _extruded_query(points, self._section(0.0), self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[_Span]:
        return _extruded_ray_spans(origin, direction, self._section(0.0), self.height)

    def _section(self, z: float) -> Polygon:
        circumradius = self.side / math.sqrt(3.0)
        half_side, half_root3, back = 0.5 * self.side, 0.5 * math.sqrt(3.0), -0.5 * circumradius
        return Polygon(
            vertices=[(circumradius, 0.0), (back, half_side), (back, -half_side)],
            normals=[(0.5, half_root3), (-1.0, 0.0), (0.5, -half_root3)],
            offsets=[0.5 * circumradius] * 3,
        )

    def _geometry_sdf(self) -> tuple[float, str]:
        return 0.0, self._convex_mesh_sdf()

    def mesh_obj(self) -> str:
        """OBJ text of the convex mesh: the six vertices, two cap triangles, two per side face."""
        ring = self._section(0.0).vertices
        vertices = [(x, y, 0.0) for x, y in ring] + [(x, y, self.height) for x, y in ring]
        faces = [(0, 2, 1), (3, 4, 5)]
        for i in range(3):
            j = (i + 1) % 3
            faces += [(i, j, 3 + j), (i, 3 + j, 3 + i)]
        return _obj_text(self.name, vertices, faces)


SHAPES: dict[str, type[ObjectModel]] = {
    cls.shape: cls for cls in (Sphere, Cylinder, Frustum, Cuboid, Prism)
}
"""Shape word -> class."""

_MM = r"(\d+(?:\.\d+)?)"
_NAME_PATTERNS: tuple[tuple[str, re.Pattern[str], Callable[..., ObjectModel]], ...] = (
    ("sphere_d<D>", re.compile(rf"sphere_d{_MM}"), lambda d, **kw: Sphere(d / 2000.0, **kw)),
    (
        "cylinder_d<D>_h<H>",
        re.compile(rf"cylinder_d{_MM}_h{_MM}"),
        lambda d, h, **kw: Cylinder(d / 2000.0, h / 1000.0, **kw),
    ),
    (
        "frustum_d<D_BOTTOM>_d<D_TOP>_h<H>",
        re.compile(rf"frustum_d{_MM}_d{_MM}_h{_MM}"),
        lambda d1, d2, h, **kw: Frustum(d1 / 2000.0, d2 / 2000.0, h / 1000.0, **kw),
    ),
    (
        "cone_d<D>_h<H>",
        re.compile(rf"cone_d{_MM}_h{_MM}"),
        lambda d, h, **kw: Frustum(d / 2000.0, 0.0, h / 1000.0, **kw),
    ),
    (
        "cuboid_<X>x<Y>x<H>",
        re.compile(rf"cuboid_{_MM}x{_MM}x{_MM}"),
        lambda x, y, h, **kw: Cuboid(x / 1000.0, y / 1000.0, h / 1000.0, **kw),
    ),
    (
        "prism_s<S>_h<H>",
        re.compile(rf"prism_s{_MM}_h{_MM}"),
        lambda s, h, **kw: Prism(s / 1000.0, h / 1000.0, **kw),
    ),
)

_BLOCK_NAME = "block_31x62x100"


def _parse_name(name: str) -> ObjectModel | None:
    """The object a pattern name describes (sizes in mm, shape defaults), or None if none matches."""
    for _, pattern, build in _NAME_PATTERNS:
        match = pattern.fullmatch(name)
        if match:
            return build(*(float(g) for g in match.groups()), name=name)
    return None


def _build_catalog() -> tuple[ObjectModel, ...]:
    """The 30 catalog objects: six per shape, the paper's among them (see models/objects/README.md)."""
    names = (
        "sphere_d40", "sphere_d50", "sphere_d60", "sphere_d72", "sphere_d80", "sphere_d90",
        "cylinder_d30_h100", "cylinder_d35_h150", "cylinder_d40_h200",
        "cylinder_d50_h120", "cylinder_d60_h80", "cylinder_d80_h50",
        "frustum_d50_d30_h80", "frustum_d60_d30_h100", "frustum_d40_d70_h90",
        "cone_d40_h60", "cone_d60_h100", "cone_d80_h90",
        "cuboid_30x45x90", "cuboid_40x40x160", "cuboid_40x60x200",
        "cuboid_50x50x100", "cuboid_60x80x70", _BLOCK_NAME,
        "prism_s40_h90", "prism_s45_h180", "prism_s50_h120",
        "prism_s60_h80", "prism_s70_h150", "prism_s80_h50",
    )  # fmt: skip
    block = Cuboid(0.031, 0.062, 0.100, name=_BLOCK_NAME, friction_table=BLOCK_FRICTION_TABLE)
    return tuple(block if name == _BLOCK_NAME else _parse_name(name) for name in names)


_CATALOG = _build_catalog()
_BY_NAME = {obj.name: obj for obj in _CATALOG}


def catalog() -> tuple[ObjectModel, ...]:
    """The object database: 30 objects, six per shape, in a fixed order (shape by shape)."""
    return _CATALOG


def get(name: str) -> ObjectModel:
    """The catalog object called ``name``, else a new object parsed from a pattern name.

    Patterns take sizes in mm (integers or decimals): ``sphere_d55``, ``cylinder_d35_h150``,
    ``frustum_d70_d20_h90`` (bottom and top diameters), ``cone_d50_h80``, ``cuboid_30x45x90``,
    ``prism_s40_h90``; the new object has its shape's default density and frictions. Raises
    ValueError naming ``object`` for anything else, or naming the field for an invalid size.
    """
    if isinstance(name, str) and name in _BY_NAME:
        return _BY_NAME[name]
    parsed = _parse_name(name) if isinstance(name, str) else None
    if parsed is None:
        patterns = ", ".join(p for p, _, _ in _NAME_PATTERNS)
        raise ValueError(
            f"object must be a catalog name or match one of {patterns} (sizes in mm), got {name!r}; "
            f"catalog: {', '.join(_BY_NAME)}"
        )
    return parsed


def make(shape: str, name: str | None = None, **dims_m: float) -> ObjectModel:
    """A new object of ``shape`` ("sphere", "cylinder", "frustum", "cuboid", "prism") from sizes in m.

    ``dims_m`` are exactly the shape's size fields (e.g. ``make("cylinder", radius=0.02,
    height=0.2)``; a cone is a frustum with ``top_radius=0``); material is the shape's default (use
    the class or ``dataclasses.replace`` to change it). ``name`` defaults to the canonical name.
    Raises ValueError naming an unknown shape, an unknown or missing size, or an invalid value.
    """
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    cls = SHAPES[shape]
    expected = cls.dimension_names()
    listing = f"its dimensions (m) are {', '.join(expected)}"
    for key in dims_m:
        if key not in expected:
            raise ValueError(f"{shape} has no dimension {key!r}; {listing}")
    for key in expected:
        if key not in dims_m:
            raise ValueError(f"{shape} dimension {key!r} is missing; {listing}")
    return cls(**dims_m, name=name or "")


def ray_intersection_world(
    obj: ObjectModel, X_WO: RigidTransform, origin_W: ArrayLike, direction_W: ArrayLike
) -> RayHit | None:
    """The first hit of a World-frame ray on ``obj`` posed at ``X_WO``, a pydrake ``RigidTransform``.

    ``origin_W`` (m) and ``direction_W`` (normalised) are 3-vectors in World; the ray is taken into
    O, hit with :meth:`ObjectModel.ray_intersection`, and the hit's point and normal are taken back
    into World (``t`` in m, ``face`` and ``from_inside`` are unchanged). Returns None on a miss.
    Raises ValueError naming ``origin_W`` unless it is a finite 3-vector, or ``direction_W``
    unless it is a finite non-zero 3-vector.
    """
    origin = _ray_origin(origin_W, "origin_W")
    direction = _ray_direction(direction_W, "direction_W")
    X_OW = X_WO.inverse()
    hit = obj.ray_intersection(X_OW.multiply(origin), X_OW.rotation().multiply(direction))
    if hit is None:
        return None
    return RayHit(
        t=hit.t,
        point=X_WO.multiply(hit.point),
        normal=X_WO.rotation().multiply(hit.normal),
        face=hit.face,
        from_inside=hit.from_inside,
    )


def write_model_files(
    directory: str | Path, models: Iterable[ObjectModel] | None = None
) -> tuple[Path, ...]:
    """Write ``NAME.sdf`` (and ``NAME.obj`` for frustums and prisms) of every catalog object.

    ``models`` replaces the catalog, e.g. to write a parsed non-catalog object where Drake can find
    its mesh. Creates ``directory`` if needed and overwrites existing files; the shipped
    ``models/objects/`` is exactly the catalog's output. Returns the written paths.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for obj in _CATALOG if models is None else models:
        texts = {f"{obj.name}.sdf": obj.sdf()}
        mesh = obj.mesh_obj()
        if mesh is not None:
            texts[f"{obj.name}.obj"] = mesh
        for filename, text in texts.items():
            path = directory / filename
            path.write_text(text, encoding="utf-8", newline="\n")
            written.append(path)
    return tuple(written)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m adagrasp_drake.objects DIRECTORY`` writes the model files there."""
    parser = argparse.ArgumentParser(
        prog="python -m adagrasp_drake.objects", description="Write the catalog's SDF and OBJ files."
    )
    parser.add_argument("directory", type=Path, help="output folder, e.g. models/objects")
    args = parser.parse_args(argv)
    paths = write_model_files(args.directory)
    print(f"wrote {len(paths)} files to {args.directory}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
