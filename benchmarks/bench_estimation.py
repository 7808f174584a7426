"""Accuracy of the pose-error estimator against the Cramér-Rao bound, per shape and contact noise.

Run by hand: ``python benchmarks/bench_estimation.py``. For one object per shape, a fixed layout
of five fingertip contacts on the true surface (the thumb opposite four fingers on rotating bodies;
three faces of the cuboid and the prism), a grid of true pose errors (Δx, Δy in -30..30 mm, Δθ in
a few values for cuboid and prism) and isotropic Gaussian contact noise of σ = 0, 0.5, 1 and 2 mm
(fixed seed), it prints the RMS and largest position error (mm) and angle error (deg) of the valid
estimates next to the Cramér-Rao RMS bounds of the layout, with the number of refused estimates and
rejected contacts. Cuboid and prism run twice: from points only, and with measured normals (3°
noise) that fix each contact's face. The outlier threshold is max(3 mm, 4σ).
"""

import math
import time

import numpy as np

from adagrasp_drake import objects
from adagrasp_drake.sensing.cramer_rao import cramer_rao_bound
from adagrasp_drake.sensing.estimation import (
    DEFAULT_OUTLIER_THRESHOLD,
    Contact,
    estimate_pose_error,
    side_surface_points,
)
from adagrasp_drake.objects.pose import PoseError
from pydrake.math import RigidTransform, RotationMatrix

SIGMAS_MM = (0.0, 0.5, 1.0, 2.0)
SHIFTS_MM = (-30.0, -15.0, 0.0, 15.0, 30.0)
NORMAL_NOISE = math.radians(3.0)
"""Std (rad) of the measured normals' direction noise."""
ROTATING_TRIALS = 8
"""Noisy trials per pose of a rotating body (it has 25 poses, a polygon 125)."""
X_WO_NOMINAL = RigidTransform(RotationMatrix.MakeZRotation(0.4), [0.6, -0.1, 0.0])

FINGER_AZIMUTHS_DEG = (180.0, -40.0, -13.0, 13.0, 40.0)
"""Thumb, then four fingers spread over 80 degrees on the opposite side."""
CASES = (
    # name, layout (azimuth deg, height m) or (face, fraction along it, height m), angles deg
    ("sphere_d72", tuple(zip(FINGER_AZIMUTHS_DEG, (0.032, 0.040, 0.042, 0.042, 0.040))), (0.0,)),
    ("cylinder_d40_h200", tuple((a, 0.100) for a in FINGER_AZIMUTHS_DEG), (0.0,)),
    ("frustum_d60_d30_h100", tuple((a, 0.050) for a in FINGER_AZIMUTHS_DEG), (0.0,)),
    ("cuboid_40x60x200",
     ((2, 0.3, 0.10), (2, 0.7, 0.10), (0, 0.3, 0.10), (0, 0.7, 0.10), (3, 0.5, 0.10)),
     (-60.0, -20.0, 0.0, 20.0, 60.0)),
    ("prism_s50_h120",
     ((0, 0.3, 0.06), (0, 0.7, 0.06), (1, 0.3, 0.06), (1, 0.7, 0.06), (2, 0.5, 0.06)),
     (-50.0, -20.0, 0.0, 20.0, 50.0)),
)


def world_contacts(obj, points_O, error):
    """World points, world outward normals and the true pose for object-frame surface points."""
    X_WO = X_WO_NOMINAL.multiply(error.transform())
    _, normals_O = obj.closest_surface_point(points_O)
    return X_WO.multiply(points_O.T).T, normals_O @ X_WO.rotation().matrix().T, X_WO


def run(obj, layout, angles_deg, sigma, with_normals, rng):
    """Errors (position m, angle rad) of the valid estimates, refusals and rejected contacts."""
    points_O = side_surface_points(obj, layout)
    trials = ROTATING_TRIALS if obj.rotating and sigma > 0.0 else 1
    threshold = max(DEFAULT_OUTLIER_THRESHOLD, 4.0 * sigma)
    position, angle, refused, rejected = [], [], 0, 0
    for dx in SHIFTS_MM:
        for dy in SHIFTS_MM:
            for dtheta in angles_deg:
                error = PoseError.from_user(dx, dy, dtheta)
                points, normals, _ = world_contacts(obj, points_O, error)
                for _ in range(trials):
                    noisy = points + rng.normal(0.0, sigma, points.shape)
                    contacts = noisy
                    if with_normals:
                        turned = normals + rng.normal(0.0, NORMAL_NOISE, normals.shape)
                        turned /= np.linalg.norm(turned, axis=1, keepdims=True)
                        contacts = [Contact(p, n) for p, n in zip(noisy, turned)]
                    estimate = estimate_pose_error(obj, X_WO_NOMINAL, contacts,
                                                   outlier_threshold=threshold)
                    rejected += len(estimate.rejected)
                    if not estimate.valid:
                        refused += 1
                        continue
                    position.append(math.hypot(estimate.dx - error.dx, estimate.dy - error.dy))
                    turn = estimate.dtheta - error.dtheta
                    if obj.symmetry_period is not None:
                        turn -= obj.symmetry_period * round(turn / obj.symmetry_period)
                    angle.append(abs(turn))
    return np.array(position), np.array(angle), refused, rejected


def bounds(obj, layout, sigma):
    """Cramér-Rao RMS bounds of the layout: position (m) and angle (rad; 0 for rotating bodies)."""
    if sigma == 0.0:
        return 0.0, 0.0
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, layout), PoseError())
    covariance = cramer_rao_bound(obj, X_WO, points, sigma)
    angle = 0.0 if obj.rotating else math.sqrt(covariance[2, 2])
    return math.sqrt(np.trace(covariance[:2, :2])), angle


def main() -> None:
    rng = np.random.default_rng(20240611)
    header = (f"{'object':<21} {'input':<7} {'σ mm':>5} {'n':>5} {'refused':>7} {'rej':>4} "
              f"{'pos rms':>8} {'pos max':>8} {'CRB pos':>8} {'rms/CRB':>7} "
              f"{'ang rms°':>8} {'ang max°':>8} {'CRB ang°':>8}")
    print(header)
    print("-" * len(header))
    start = time.perf_counter()
    for name, layout, angles_deg in CASES:
        obj = objects.get(name)
        for with_normals in (False,) if obj.rotating else (False, True):
            for sigma_mm in SIGMAS_MM:
                sigma = sigma_mm / 1000.0
                position, angle, refused, rejected = run(obj, layout, angles_deg, sigma,
                                                         with_normals, rng)
                crb_position, crb_angle = bounds(obj, layout, sigma)
                rms = math.sqrt(np.mean(position**2)) if len(position) else math.nan
                ratio = f"{rms / crb_position:7.2f}" if crb_position else f"{'-':>7}"
                print(f"{name:<21} {'normals' if with_normals else 'points':<7} {sigma_mm:>5.1f} "
                      f"{len(position) + refused:>5d} {refused:>7d} {rejected:>4d} "
                      f"{rms * 1000:>8.3f} {np.max(position) * 1000:>8.3f} "
                      f"{crb_position * 1000:>8.3f} {ratio} "
                      f"{math.degrees(math.sqrt(np.mean(angle**2))):>8.3f} "
                      f"{math.degrees(np.max(angle)):>8.3f} {math.degrees(crb_angle):>8.3f}")
    print(f"\n{time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
