"""Robust grasp quality: how likely the planned grasp holds when the object's pose is uncertain.

Weisz and Allen (ICRA 2012, "Pose error robust grasping from contact wrench space metrics") rate a
grasp not by its quality at the nominal pose but by the probability that it is still force closure
when the object is off by an error drawn from a known distribution. Here that score is computed
without dynamics: :func:`robust_quality` draws pose errors from an :class:`ErrorDistribution`
(a uniform box or a Gaussian in ``Δx``, ``Δy``, ``Δθ``) and runs the kinematic grasp simulation
behind the grasp-quality maps (:mod:`adagrasp_drake.grasp.kinematic_grasp`,
:mod:`adagrasp_drake.grasp.maps`) on every sample, vectorised through
:meth:`GraspSimulator.simulate_many`. Two grasps are rated on the same samples, as in the maps:
*direct* (the fingers follow their planned lines, no compensation) and *compensated* (finger targets
replanned with the estimate equal to the true error: finger compensation with a perfect estimate).
Each yields the probability of force closure (the fraction of samples in region "fc") with its 95 %
Wilson interval, the mean dQ and the fraction of samples whose hand interferes with the object
("out"). A sample costs 1-3 ms of wall time per mode (``wall_time_s`` records it), where a dynamic
grasp trial (:mod:`adagrasp_drake.sim.trial`) takes tens of seconds.

dQ is the signed Q-distance of the contacts the fingers make (:mod:`adagrasp_drake.grasp.quality`,
``< 0`` is force closure, more negative is better), ``inf`` when fewer than two fingers touch. It is
computed for "out" samples too: there it rates the contacts the fingers would make if the hand
could stand where it interferes, so the means below include those samples.

Lengths are m and angles rad inside; the distribution is typed, and :meth:`RobustQuality.to_json`
written, in mm and degrees (fields named ``_mm`` and ``_deg``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from adagrasp_drake.grasp.kinematic_grasp import OVERTRAVEL, GraspSimulator
from adagrasp_drake.grasp.maps import MODES
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.grasp.planning import GraspPlan, planned_grasp
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError

KINDS = ("uniform", "gaussian")
"""The error distributions: a uniform box, and independent Gaussians clipped to the workspace."""

SAMPLES = 2000
"""Default number of Monte Carlo samples of :func:`robust_quality`."""

WILSON_Z = 1.959963984540054
"""The standard normal quantile of the two-sided 95 % Wilson interval."""

SIMULATION_CHUNK = 500
"""Samples per :meth:`GraspSimulator.simulate_many` call: its vectorised interference pass holds
about ``chunk x 3000`` palm points (about 35 MB of coordinates here), whatever the sample
count."""


def _check_number(name: str, value, unit: str) -> float:
    """``value`` as a float if it is a finite number >= 0, else a ValueError naming ``name``."""
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or not math.isfinite(value) or value < 0.0):
        raise ValueError(f"{name} must be a finite number >= 0 {unit}, got {value!r}")
    return float(value)


def _check_count(name: str, value) -> int:
    """``value`` if it is an integer >= 1, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class ErrorDistribution:
    """A distribution of the object's pose error (:class:`PoseError`), in the user's units.

    ``kind`` is one of :data:`KINDS`. For "uniform", ``Δx`` and ``Δy`` are uniform on
    ``[-shift_mm, shift_mm]`` (at most ``MAX_SHIFT`` = 50 mm, the workspace) and ``Δθ`` on
    ``[-angle_deg, angle_deg]``; for "gaussian", ``shift_mm`` and ``angle_deg`` are the standard
    deviations of independent zero-mean Gaussians, and each sample is clipped to the workspace
    (:meth:`sample`). ``angle_deg`` must be 0 for rotating bodies and, for a uniform box, at most
    the object's ``max_dtheta`` (checked by :meth:`validate`, which needs the object). Raises
    ``ValueError`` naming the field and its allowed range.
    """

    kind: str
    shift_mm: float
    angle_deg: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        shift = _check_number("shift_mm", self.shift_mm, "mm")
        angle = _check_number("angle_deg", self.angle_deg, "degrees")
        limit_mm = MAX_SHIFT * 1000.0
        if self.kind == "uniform" and shift > limit_mm + 1e-9:
            raise ValueError(f"shift_mm = {shift:g} must lie in [0, {limit_mm:g}] mm for a uniform "
                             "box (the workspace)")
        object.__setattr__(self, "shift_mm", shift)
        object.__setattr__(self, "angle_deg", angle)

    @property
    def shift_m(self) -> float:
        """``shift_mm`` in m."""
        return self.shift_mm / 1000.0

    @property
    def angle_rad(self) -> float:
        """``angle_deg`` in rad."""
        return math.radians(self.angle_deg)

    def validate(self, obj: ObjectModel) -> ErrorDistribution:
        """Check the angle against ``obj``; return self. Raises ``ValueError`` naming
        ``angle_deg`` if ``obj`` is a rotating body and the angle is not 0, or if a uniform box is
        wider than half the object's symmetry period."""
        if obj.rotating:
            if self.angle_deg != 0.0:
                raise ValueError(f"angle_deg = {self.angle_deg:g}: {obj.name} is a rotating body "
                                 "and takes no angle error (allowed: 0)")
        elif self.kind == "uniform" and self.angle_rad > obj.max_dtheta + 1e-12:
            limit = math.degrees(obj.max_dtheta)
            raise ValueError(f"angle_deg = {self.angle_deg:g} must lie in [0, {limit:g}] degrees "
                             f"for a uniform box on {obj.name} (half its symmetry period)")
        return self

    def sample(self, obj: ObjectModel, count: int, rng: np.random.Generator) -> list[PoseError]:
        """``count`` pose errors (m, rad) drawn from the distribution with ``rng``, for ``obj``.

        Drawn in one vectorised call: three columns ``(Δx, Δy, Δθ)`` of ``rng.uniform(-1, 1)`` or
        ``rng.standard_normal`` scaled by the widths, whatever the widths, so a seed gives the same
        stream for every distribution of its kind. Gaussian samples are clipped to the valid
        workspace, ``|Δx|, |Δy| <= MAX_SHIFT`` and ``|Δθ| <= obj.max_dtheta`` (the clipped mass
        lands on the boundary); uniform samples lie inside it already. Every sample passes
        :meth:`PoseError.validate` for ``obj``. Raises ``ValueError`` naming ``count`` unless it is
        an integer >= 1, or as :meth:`validate`.
        """
        count = _check_count("count", count)
        self.validate(obj)
        if self.kind == "uniform":
            unit = rng.uniform(-1.0, 1.0, size=(count, 3))
        else:
            unit = rng.standard_normal(size=(count, 3))
        widths = np.array([self.shift_m, self.shift_m, self.angle_rad])
        limits = np.array([MAX_SHIFT, MAX_SHIFT, obj.max_dtheta])
        values = np.clip(unit * widths, -limits, limits) + 0.0  # + 0.0: -0.0 becomes 0.0
        return [PoseError(float(dx), float(dy), float(dtheta)) for dx, dy, dtheta in values]

    def to_json(self) -> dict:
        return {"kind": self.kind, "shift_mm": self.shift_mm, "angle_deg": self.angle_deg}


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``successes / trials`` (95 % for the
    default ``z``): always inside [0, 1] and containing the estimate, also at 0 and 1. Raises
    ``ValueError`` naming the field unless ``trials >= 1`` and ``0 <= successes <= trials``."""
    trials = _check_count("trials", trials)
    if (isinstance(successes, bool) or not isinstance(successes, (int, np.integer))
            or not 0 <= successes <= trials):
        raise ValueError(f"successes must be an integer in [0, {trials}], got {successes!r}")
    p = successes / trials
    z2 = z * z / trials
    centre = (p + z2 / 2.0) / (1.0 + z2)
    half = z / (1.0 + z2) * math.sqrt(p * (1.0 - p) / trials + z2 / (4.0 * trials))
    return max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half))


def _finite_or_none(value: float) -> float | None:
    """``value`` for JSON: None where it is not finite."""
    return float(value) if math.isfinite(value) else None


@dataclass(frozen=True, eq=False)
class ModeQuality:
    """The Monte Carlo rating of one grasp mode (one of :data:`maps.MODES`).

    ``regions`` and ``dq`` hold each sample's region and dQ, in sample order. ``p_fc`` is the
    fraction in "fc" and ``p_fc_interval`` its 95 % Wilson interval; ``mean_dq`` the mean dQ over
    all samples (``inf`` as soon as one sample has fewer than two contacts), ``mean_dq_finite`` the
    mean over the samples with a finite dQ (NaN if none), ``finite_fraction`` their share;
    ``out_fraction`` the share in "out" (those count in both means, see the module docstring).
    ``wall_time_s`` is the time the simulation and the statistics of this mode took, s.
    """

    mode: str
    regions: tuple[str, ...]
    dq: np.ndarray
    p_fc: float
    p_fc_interval: tuple[float, float]
    mean_dq: float
    mean_dq_finite: float
    finite_fraction: float
    out_fraction: float
    wall_time_s: float

    def to_json(self) -> dict:
        """The statistics as a plain dict (non-finite means as None)."""
        return {
            "mode": self.mode,
            "p_fc": self.p_fc,
            "p_fc_ci95": list(self.p_fc_interval),
            "mean_dq": _finite_or_none(self.mean_dq),
            "mean_dq_finite": _finite_or_none(self.mean_dq_finite),
            "finite_fraction": self.finite_fraction,
            "out_fraction": self.out_fraction,
            "wall_time_s": self.wall_time_s,
        }


@dataclass(frozen=True, eq=False)
class RobustQuality:
    """The robust quality of ``object_name``'s planned grasp under ``distribution``: ``samples``
    pose errors (``errors``, m and rad) drawn with ``numpy.random.default_rng(seed)``, rated
    ``direct`` and ``compensated`` (:class:`ModeQuality`)."""

    object_name: str
    distribution: ErrorDistribution
    samples: int
    seed: int
    errors: tuple[PoseError, ...]
    direct: ModeQuality
    compensated: ModeQuality

    def to_json(self) -> dict:
        """Everything but the per-sample data as a plain dict, in mm and degrees."""
        return {
            "object": self.object_name,
            "distribution": self.distribution.to_json(),
            "samples": self.samples,
            "seed": self.seed,
            "overtravel_mm": OVERTRAVEL * 1000.0,
            **{mode: getattr(self, mode).to_json() for mode in MODES},
        }


def _rate(simulator: GraspSimulator, errors: list[PoseError], mode: str) -> ModeQuality:
    """Simulate ``errors`` in ``mode`` (compensated: estimate = error) and summarise them."""
    start = time.perf_counter()
    regions: list[str] = []
    dq: list[float] = []
    for begin in range(0, len(errors), SIMULATION_CHUNK):
        chunk = errors[begin:begin + SIMULATION_CHUNK]
        for grasp in simulator.simulate_many(chunk, chunk if mode == "compensated" else None):
            regions.append(grasp.region)
            dq.append(grasp.dq)
    dq_array = np.array(dq, dtype=float)
    finite = np.isfinite(dq_array)
    n = len(errors)
    fc = sum(r == "fc" for r in regions)
    return ModeQuality(
        mode=mode,
        regions=tuple(regions),
        dq=dq_array,
        p_fc=fc / n,
        p_fc_interval=wilson_interval(fc, n),
        mean_dq=float(np.mean(dq_array)),
        mean_dq_finite=float(np.mean(dq_array[finite])) if finite.any() else math.nan,
        finite_fraction=float(np.count_nonzero(finite)) / n,
        out_fraction=sum(r == "out" for r in regions) / n,
        wall_time_s=time.perf_counter() - start,
    )


def robust_quality(obj: ObjectModel, distribution: ErrorDistribution, *, samples: int = SAMPLES,
                   seed: int = 0, plan: GraspPlan | None = None) -> RobustQuality:
    """The probability of force closure and mean dQ of ``plan`` (default:
    ``planned_grasp(obj.name)``) on ``obj`` under ``distribution``, by Monte Carlo.

    ``samples`` pose errors are drawn with ``numpy.random.default_rng(seed)``
    (:meth:`ErrorDistribution.sample`), so the result is deterministic for a seed; one
    :class:`GraspSimulator` (overtravel :data:`OVERTRAVEL`) rates them all, direct and compensated
    with a perfect estimate, in vectorised :meth:`GraspSimulator.simulate_many` calls of
    :data:`SIMULATION_CHUNK` samples. Raises ``ValueError`` naming ``samples`` or ``seed`` unless
    they are integers >= 1 and >= 0, ``distribution`` if it is not an :class:`ErrorDistribution`,
    ``angle_deg`` as :meth:`ErrorDistribution.validate`, or as :class:`GraspSimulator` and
    :func:`planned_grasp` (a plan for another object, an object that does not plan).
    """
    samples = _check_count("samples", samples)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not isinstance(distribution, ErrorDistribution):
        raise ValueError(f"distribution must be an ErrorDistribution, got {distribution!r}")
    distribution.validate(obj)
    simulator = GraspSimulator(obj, planned_grasp(obj.name) if plan is None else plan,
                               overtravel=OVERTRAVEL)
    errors = distribution.sample(obj, samples, np.random.default_rng(int(seed)))
    rated = {mode: _rate(simulator, errors, mode) for mode in MODES}
    return RobustQuality(obj.name, distribution, samples, int(seed), tuple(errors),
                         rated["direct"], rated["compensated"])
