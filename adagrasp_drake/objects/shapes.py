"""The object model and the five solid shapes: sphere, cylinder, frustum (and cone), cuboid, prism.

Every object is a frozen dataclass in SI units (m, kg, kg/m^3) with its own frame O: origin at the
centre of the bottom face, +z up the object's axis (the object stands on its bottom face). Mass
properties, the exact signed distance, closest surface points, ray hits and horizontal
cross-sections come from the analytic solid (:mod:`adagrasp_drake.objects.geometry`), never from a
mesh. Sizes appear in millimetres only in names (``sphere_d72``, ``cuboid_40x60x200``) and in
:meth:`ObjectModel.describe`.
"""

from __future__ import annotations

import abc
import math
import re
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Callable, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from adagrasp_drake.objects import materials
from adagrasp_drake.objects.geometry import (
    Circle, Polygon, RayHit, Span, as_points, extruded_query, extruded_ray_spans, first_crossing,
    ray_direction, ray_origin, revolved_query, revolved_ray_spans, sphere_query, sphere_ray_spans,
)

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

_NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")
_COMMON_FIELDS = ("name", "density", "friction_table", "friction_fingertip")


def _mm_text(x_m: float) -> str:
    """A length in metres as millimetres for a name: ``0.072`` -> ``72``, ``0.0555`` -> ``55.5``."""
    return f"{round(x_m * 1000.0, 6):.6f}".rstrip("0").rstrip(".")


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
    """True for bodies symmetric about z (sphere, cylinder, frustum): pose errors have no angle."""
    _MAY_BE_ZERO: ClassVar[frozenset[str]] = frozenset()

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
        """Rotational inertia about Cm in O's axes (kg m^2), 3x3, from the analytic formula."""

    @property
    @abc.abstractmethod
    def max_distance_from_com(self) -> float:
        """ρ (m): the largest distance from Cm to any point of the body (at a vertex or rim)."""

    @property
    @abc.abstractmethod
    def symmetry_period(self) -> float | None:
        """Smallest turn about z (rad) mapping the body onto itself; None for rotating bodies."""

    @property
    def max_dtheta(self) -> float:
        """Largest distinguishable yaw error (rad): half the symmetry period, 0 if rotating."""
        period = self.symmetry_period
        return 0.0 if period is None else 0.5 * period

    @abc.abstractmethod
    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (N,), closest surface points (N, 3) and outward normals (N, 3) in O."""

    def signed_distance(self, p_O: ArrayLike) -> np.ndarray | float:
        """Exact signed distance (m) from points in O to the solid: < 0 inside, 0 on the surface.

        ``p_O`` is one point (3,) (returns a float) or (N, 3) (returns (N,)), in m. Raises
        ValueError for any other shape of input.
        """
        points, single = as_points(p_O)
        sd = self._query(points)[0]
        return float(sd[0]) if single else sd

    def closest_surface_point(self, p_O: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The closest surface point (m, in O) to each point of ``p_O`` and its outward unit normal.

        ``p_O`` is (3,) or (N, 3); returns arrays of the same shape. Outside the body the normal is
        the direction from the surface point to the query point (which is what decides at edges and
        vertices); on or inside it is the normal of the nearest face (the first in a tie). Raises
        ValueError for any other shape of input.
        """
        points, single = as_points(p_O)
        _, closest, normals = self._query(points)
        return (closest[0], normals[0]) if single else (closest, normals)

    @abc.abstractmethod
    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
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
        origin = ray_origin(origin_O, "origin_O")
        direction = ray_direction(direction_O, "direction_O")
        return first_crossing(origin, direction, self._ray_spans(origin, direction))

    @abc.abstractmethod
    def _section(self, z: float) -> Circle | Polygon:
        """The cross-section at a height already checked to lie in [0, height]."""

    def cross_section(self, z: float) -> Circle | Polygon:
        """The horizontal section of the solid at height ``z`` (m) in O (the estimation's model).

        Rotating bodies give a :class:`Circle` of the radius at that height, cuboids and prisms a
        :class:`Polygon` of their side faces. Raises ValueError if ``z`` is outside [0, height].
        """
        z = float(z)
        if not 0.0 <= z <= self.height:
            raise ValueError(
                f"z must be in [0, {self.height!r}] m (the object's height), got {z!r}"
            )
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


@dataclass(frozen=True)
class Sphere(ObjectModel):
    """A solid sphere of ``radius`` (m) resting on its lowest point, the origin of O."""

    shape: ClassVar[str] = "sphere"
    rotating: ClassVar[bool] = True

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
        return sphere_query(points, self.p_OCm, self.radius)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
        return sphere_ray_spans(origin, direction, self.p_OCm, self.radius)

    def _section(self, z: float) -> Circle:
        return Circle(math.sqrt(max(0.0, self.radius**2 - (z - self.radius) ** 2)))


@dataclass(frozen=True)
class Cylinder(ObjectModel):
    """A solid circular cylinder of ``radius`` and ``height`` (m), axis along z from z = 0."""

    shape: ClassVar[str] = "cylinder"
    rotating: ClassVar[bool] = True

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
        return revolved_query(points, self.radius, self.radius, self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
        return revolved_ray_spans(origin, direction, self.radius, self.radius, self.height)

    def _section(self, z: float) -> Circle:
        return Circle(self.radius)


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
        # Stacked discs: dI_zz = r^2/2 dm, dI_xx about O's x = (r^2/4 + z^2) dm; then shift to Cm.
        _, _, t2r2, r4 = self._moments()
        h, rho = self.height, self.density
        izz = 0.5 * rho * math.pi * h * r4
        ixx_O = 0.5 * izz + rho * math.pi * h**3 * t2r2
        ixx = ixx_O - self.mass * self.p_OCm[2] ** 2
        return np.diag([ixx, ixx, izz])

    @property
    def max_distance_from_com(self) -> float:
        zc = self.p_OCm[2]
        return max(
            math.hypot(self.bottom_radius, zc), math.hypot(self.top_radius, self.height - zc)
        )

    @property
    def symmetry_period(self) -> float | None:
        return None

    def _query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return revolved_query(points, self.bottom_radius, self.top_radius, self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
        a, b, h = self.bottom_radius, self.top_radius, self.height
        return revolved_ray_spans(origin, direction, a, b, h)

    def _section(self, z: float) -> Circle:
        return Circle(self.bottom_radius + (self.top_radius - self.bottom_radius) * z / self.height)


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
        return extruded_query(points, self._section(0.0), self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
        return extruded_ray_spans(origin, direction, self._section(0.0), self.height)

    def _section(self, z: float) -> Polygon:
        hx, hy = 0.5 * self.size_x, 0.5 * self.size_y
        return Polygon(
            vertices=[(hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)],
            normals=[(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)],
            offsets=[hx, hy, hx, hy],
        )


@dataclass(frozen=True)
class Prism(ObjectModel):
    """A solid equilateral triangular prism (m): a ``side`` triangle extruded along z to ``height``.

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
        return extruded_query(points, self._section(0.0), self.height)

    def _ray_spans(self, origin: np.ndarray, direction: np.ndarray) -> list[Span]:
        return extruded_ray_spans(origin, direction, self._section(0.0), self.height)

    def _section(self, z: float) -> Polygon:
        circumradius = self.side / math.sqrt(3.0)
        half_side, half_root3, back = 0.5 * self.side, 0.5 * math.sqrt(3.0), -0.5 * circumradius
        return Polygon(
            vertices=[(circumradius, 0.0), (back, half_side), (back, -half_side)],
            normals=[(0.5, half_root3), (-1.0, 0.0), (0.5, -half_root3)],
            offsets=[0.5 * circumradius] * 3,
        )


def ray_intersection_world(
    obj: ObjectModel, X_WO: RigidTransform, origin_W: ArrayLike, direction_W: ArrayLike
) -> RayHit | None:
    """The first hit of a World-frame ray on ``obj`` posed at ``X_WO`` (a pydrake RigidTransform).

    ``origin_W`` (m) and ``direction_W`` (normalised) are 3-vectors in World; the ray is taken into
    O, hit with :meth:`ObjectModel.ray_intersection`, and the hit's point and normal are taken back
    into World (``t`` in m, ``face`` and ``from_inside`` are unchanged). Returns None on a miss.
    Raises ValueError naming ``origin_W`` unless it is a finite 3-vector, or ``direction_W``
    unless it is a finite non-zero 3-vector.
    """
    origin = ray_origin(origin_W, "origin_W")
    direction = ray_direction(direction_W, "direction_W")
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
