"""The object database: the 30 catalog objects, lookup and parsing by name, and ``make`` by shape.

Names carry the sizes in millimetres (``sphere_d72``, ``cylinder_d40_h200``,
``frustum_d60_d30_h100``, ``cone_d60_h100``, ``cuboid_40x60x200``, ``prism_s50_h120``); the
catalog holds six objects per shape, the paper's among them (see models/objects/README.md).
"""

from __future__ import annotations

import re
from typing import Callable

from adagrasp_drake.objects.shapes import Cuboid, Cylinder, Frustum, ObjectModel, Prism, Sphere

BLOCK_FRICTION_TABLE = 0.3
"""Object-table Coulomb coefficient of the paper's building block (lacquered wood)."""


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
    """The object a pattern name describes (sizes in mm, shape defaults), or None if none does."""
    for _, pattern, build in _NAME_PATTERNS:
        match = pattern.fullmatch(name)
        if match:
            return build(*(float(g) for g in match.groups()), name=name)
    return None


def _build_catalog() -> tuple[ObjectModel, ...]:
    """The 30 catalog objects: six per shape, the paper's among them (models/objects/README.md)."""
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
            f"object must be a catalog name or match one of {patterns} (sizes in mm), "
            f"got {name!r}; catalog: {', '.join(_BY_NAME)}"
        )
    return parsed


def make(shape: str, name: str | None = None, **dims_m: float) -> ObjectModel:
    """A new object of ``shape`` ("sphere", "cylinder", "frustum", "cuboid", "prism"), sizes in m.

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
