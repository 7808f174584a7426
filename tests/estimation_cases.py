"""Contact layouts and helpers shared by the estimation tests: synthetic contacts on an object's
true surface, and the checks of an exact estimate."""

import pytest
from pydrake.math import RigidTransform, RotationMatrix

IDENTITY = RigidTransform()
YAWED = RigidTransform(RotationMatrix.MakeZRotation(0.7), [0.55, -0.12, 0.03])
"""A nominal object pose turned 40 degrees and away from the world origin."""

# Rotating bodies: (azimuth deg, height m) on the side surface, in the true object frame.
SPHERE_4 = ((0.0, 0.041), (110.0, 0.028), (200.0, 0.046), (290.0, 0.036))
CYLINDER_4 = ((0.0, 0.090), (120.0, 0.110), (200.0, 0.100), (280.0, 0.095))
FRUSTUM_4 = ((10.0, 0.030), (130.0, 0.060), (250.0, 0.045), (300.0, 0.070))
CONE_3 = ((0.0, 0.030), (120.0, 0.050), (240.0, 0.040))
# Cuboids and prisms: (face, fraction along the face, height m); cuboid faces +x, +y, -x, -y.
CUBOID_5 = ((2, 0.3, 0.10), (2, 0.7, 0.10), (0, 0.3, 0.10), (0, 0.7, 0.10), (3, 0.5, 0.10))
"""Two fingertips on each long side of the 40 x 60 cuboid, one on an end (three faces)."""
CUBOID_4_FACES = ((2, 0.5, 0.10), (0, 0.25, 0.12), (0, 0.75, 0.08), (1, 0.5, 0.10), (3, 0.5, 0.11))
THUMB_VS_FINGERS = ((2, 0.5, 0.10),
                    (0, 0.15, 0.10), (0, 0.38, 0.10), (0, 0.62, 0.10), (0, 0.85, 0.10))
"""The thumb on the -x face against four fingers on the +x face: parallel normals only."""
PRISM_5 = ((0, 0.3, 0.06), (0, 0.7, 0.06), (1, 0.3, 0.06), (1, 0.7, 0.06), (2, 0.5, 0.06))
PRISM_6 = tuple((face, s, 0.06) for face in range(3) for s in (0.25, 0.75))


def world_contacts(obj, points_O, error, X_WO_nominal=IDENTITY):
    """World points and outward normals of object-frame surface points at the true pose."""
    X_WO = X_WO_nominal.multiply(error.transform())
    _, normals_O = obj.closest_surface_point(points_O)
    return X_WO.multiply(points_O.T).T, normals_O @ X_WO.rotation().matrix().T, X_WO


def angle_error(obj, estimate, error):
    """Estimated minus true angle, wrapped into the symmetry period (rad)."""
    period = obj.symmetry_period
    if period is None:
        return estimate.dtheta - error.dtheta
    diff = estimate.dtheta - error.dtheta
    return diff - period * round(diff / period)


def assert_exact(obj, estimate, error):
    """A valid estimate equal to ``error`` within 1e-8 (m, rad) that fits the contacts exactly."""
    assert estimate.valid, estimate.reason
    assert estimate.dx == pytest.approx(error.dx, abs=1e-8)
    assert estimate.dy == pytest.approx(error.dy, abs=1e-8)
    assert abs(angle_error(obj, estimate, error)) < 1e-8
    assert estimate.residual_rms < 1e-8
