"""The objects: exact geometry of the five shapes, the catalog, their model files, the pose error
and the contact materials. Imports only numpy, scipy, pydrake's math and ``adagrasp_drake.paths``.

``objects.get(name)`` and ``objects.catalog()`` are the usual way in; the shape classes are here too.
"""

from adagrasp_drake.objects.shapes import (  # noqa: F401
    BLOCK_FRICTION_TABLE, DEFAULT_FRICTION_FINGERTIP, DEFAULT_FRICTION_TABLE, FRUSTUM_MESH_SEGMENTS, OBJECT_RGBA, PLASTIC_DENSITY, WOOD_DENSITY, Circle, Cuboid, Cylinder, Frustum, ObjectModel, Polygon, Prism, RayHit, Sphere, catalog, get, make, ray_intersection_world, write_model_files,
)
