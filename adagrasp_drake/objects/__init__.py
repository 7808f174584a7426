"""The objects: exact geometry of the five shapes, the catalog, their model files, the pose error
and the contact materials. Imports only numpy, scipy, pydrake's math and ``adagrasp_drake.paths``.

``objects.get(name)`` and ``objects.catalog()`` are the usual way in; the shape classes are here
too. The modules, lowest first: ``materials`` (friction rule), ``geometry`` (the analytic math),
``shapes`` (the shape classes), ``catalog`` (the named objects), ``model_files`` (SDF and OBJ text);
``pose`` (the pose error) stands apart.
"""

from adagrasp_drake.objects.catalog import BLOCK_FRICTION_TABLE, catalog, get, make  # noqa: F401
from adagrasp_drake.objects.geometry import Circle, Polygon, RayHit  # noqa: F401
from adagrasp_drake.objects.model_files import (  # noqa: F401
    FRUSTUM_MESH_SEGMENTS, OBJECT_RGBA, mesh_text, sdf_text, write_model_files,
)
from adagrasp_drake.objects.shapes import (  # noqa: F401
    DEFAULT_FRICTION_FINGERTIP, DEFAULT_FRICTION_TABLE, PLASTIC_DENSITY, WOOD_DENSITY, Cuboid,
    Cylinder, Frustum, ObjectModel, Prism, Sphere, ray_intersection_world,
)
