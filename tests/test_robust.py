"""Robust grasp quality: pose-error distributions, Monte Carlo probability of force closure and
mean dQ of the direct and compensated kinematic grasps, the Wilson interval, input checks."""

import json
import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError
from adagrasp_drake.grasp.robust import ErrorDistribution, robust_quality, wilson_interval

SPHERE = "sphere_d72"
BLOCK = "block_31x62x100"
SAMPLES = 200


def _without_wall_time(document: dict) -> dict:
    return {key: ({k: v for k, v in value.items() if k != "wall_time_s"}
                  if isinstance(value, dict) else value) for key, value in document.items()}


@pytest.fixture(scope="module")
def sphere():
    return objects.get(SPHERE)


@pytest.fixture(scope="module")
def sphere_10mm(sphere):
    return robust_quality(sphere, ErrorDistribution("uniform", 10.0), samples=SAMPLES, seed=0)


def test_the_same_seed_gives_the_same_result(sphere, sphere_10mm):
    again = robust_quality(sphere, ErrorDistribution("uniform", 10.0), samples=SAMPLES, seed=0)
    # exact: the same function on the same input in one process
    assert again.errors == sphere_10mm.errors
    assert _without_wall_time(again.to_json()) == _without_wall_time(sphere_10mm.to_json())
    for mode in ("direct", "compensated"):
        assert getattr(again, mode).regions == getattr(sphere_10mm, mode).regions
        np.testing.assert_array_equal(getattr(again, mode).dq, getattr(sphere_10mm, mode).dq)


def test_another_seed_draws_other_samples(sphere):
    distribution = ErrorDistribution("uniform", 10.0)
    first = distribution.sample(sphere, 50, np.random.default_rng(0))
    second = distribution.sample(sphere, 50, np.random.default_rng(1))
    assert first != second
    assert first == distribution.sample(sphere, 50, np.random.default_rng(0))  # exact: same seed


@pytest.mark.parametrize("kind", ["uniform", "gaussian"])
def test_a_zero_width_distribution_reproduces_the_zero_error_grasp(sphere, kind):
    simulator = GraspSimulator(sphere, planned_grasp(SPHERE))
    direct_zero = simulator.simulate(PoseError())
    compensated_zero = simulator.simulate(PoseError(), estimate=PoseError())
    assert direct_zero.region == "fc"  # the plan holds at zero error
    result = robust_quality(sphere, ErrorDistribution(kind, 0.0), samples=20, seed=4)
    # exact: zero widths give u * 0.0 + 0.0 = 0.0; p_fc is a count over 20, and the zero-error
    # grasp is force closure with a wide margin (dq about -0.46)
    assert all(e == PoseError() for e in result.errors)
    assert result.direct.p_fc == float(direct_zero.region == "fc") == 1.0
    assert result.compensated.p_fc == float(compensated_zero.region == "fc")
    assert result.direct.mean_dq == pytest.approx(direct_zero.dq)


def test_compensation_holds_the_sphere_at_least_as_often_at_a_10mm_box(sphere_10mm):
    assert sphere_10mm.compensated.p_fc >= sphere_10mm.direct.p_fc
    assert 0.0 < sphere_10mm.direct.p_fc < 1.0  # the box reaches beyond the direct fc region


def test_statistics_match_the_per_sample_outcomes(sphere_10mm):
    assert sphere_10mm.samples == len(sphere_10mm.errors) == SAMPLES
    for mode in (sphere_10mm.direct, sphere_10mm.compensated):
        assert len(mode.regions) == len(mode.dq) == SAMPLES
        # exact: integer counts (finite.mean() sums 0/1 exactly) over the same n, one division
        assert mode.p_fc == sum(r == "fc" for r in mode.regions) / SAMPLES
        assert mode.out_fraction == sum(r == "out" for r in mode.regions) / SAMPLES
        finite = np.isfinite(mode.dq)
        assert mode.finite_fraction == finite.mean()
        assert mode.mean_dq_finite == pytest.approx(mode.dq[finite].mean())
        assert (mode.mean_dq == math.inf) == (not finite.all())
        fc = np.array([r == "fc" for r in mode.regions])
        assert np.all(mode.dq[fc] < 0.0)
        assert mode.wall_time_s > 0.0


def test_uniform_samples_fill_the_box(sphere_10mm):
    shifts = np.array([[e.dx, e.dy, e.dtheta] for e in sphere_10mm.errors])
    assert np.all(np.abs(shifts[:, :2]) <= 0.010)  # |u| < 1 times 0.010 rounds to at most 0.010
    assert np.all(shifts[:, 2] == 0.0)  # exact: the angle width is 0.0
    assert np.abs(shifts[:, :2]).max() > 0.009


@pytest.mark.parametrize("successes, trials", [(0, 10), (3, 10), (10, 10), (1, 1), (120, 200)])
def test_the_wilson_interval_contains_the_estimate_and_lies_in_the_unit_interval(successes, trials):
    low, high = wilson_interval(successes, trials)
    assert 0.0 <= low <= successes / trials <= high <= 1.0
    assert low < high


def test_the_wilson_interval_has_its_textbook_value():
    # 95 % Wilson interval of 0 in 10 (Agresti & Coull 1998): [0, 0.2775]
    low, high = wilson_interval(0, 10)
    # exact: the code clamps the lower end to [0, p] = [0, 0]
    assert low == 0.0 and high == pytest.approx(0.27753, abs=1e-5)
    low, high = wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.23659, 0.76341), abs=1e-5)


def test_the_result_carries_its_wilson_interval(sphere_10mm):
    for mode in (sphere_10mm.direct, sphere_10mm.compensated):
        # exact: the same function on the same integers
        assert mode.p_fc_interval == wilson_interval(round(mode.p_fc * SAMPLES), SAMPLES)


def test_gaussian_samples_are_clipped_to_the_workspace():
    block = objects.get(BLOCK)
    wide = ErrorDistribution("gaussian", 40.0, angle_deg=80.0)
    errors = wide.sample(block, 2000, np.random.default_rng(2))
    values = np.array([[e.dx, e.dy, e.dtheta] for e in errors])
    assert np.all(np.abs(values[:, :2]) <= MAX_SHIFT)
    assert np.all(np.abs(values[:, 2]) <= block.max_dtheta)
    # clipped, not redrawn (exact: np.clip returns the limits themselves)
    assert np.any(np.abs(values[:, :2]) == MAX_SHIFT)
    assert np.any(np.abs(values[:, 2]) == block.max_dtheta)
    for error in errors:
        error.validate(block)


def test_gaussian_samples_have_the_given_spread(sphere):
    errors = ErrorDistribution("gaussian", 5.0).sample(sphere, 4000, np.random.default_rng(3))
    values = np.array([[e.dx, e.dy] for e in errors])
    assert np.std(values, axis=0) == pytest.approx([0.005, 0.005], rel=0.05)


def test_a_sphere_takes_no_angle_error(sphere):
    distribution = ErrorDistribution("uniform", 5.0, angle_deg=5.0)
    with pytest.raises(ValueError, match="angle_deg.*rotating"):
        robust_quality(sphere, distribution, samples=10)
    with pytest.raises(ValueError, match="angle_deg"):
        distribution.sample(sphere, 10, np.random.default_rng(0))


def test_a_block_takes_angle_errors_within_its_symmetry():
    block = objects.get(BLOCK)
    result = robust_quality(block, ErrorDistribution("uniform", 5.0, angle_deg=10.0),
                            samples=100, seed=1)
    angles = np.array([e.dtheta for e in result.errors])
    assert np.all(np.abs(angles) <= math.radians(10.0))
    assert np.abs(angles).max() > math.radians(9.0)
    assert 0.0 <= result.direct.p_fc <= 1.0 and 0.0 <= result.compensated.p_fc <= 1.0
    limit = math.degrees(block.max_dtheta)
    with pytest.raises(ValueError, match=f"angle_deg.*{limit:g}"):
        ErrorDistribution("uniform", 5.0, angle_deg=limit + 1.0).validate(block)


@pytest.mark.parametrize("kwargs, field", [
    ({"kind": "normal", "shift_mm": 5.0}, "kind"),
    ({"kind": "uniform", "shift_mm": -1.0}, "shift_mm"),
    ({"kind": "uniform", "shift_mm": math.nan}, "shift_mm"),
    ({"kind": "gaussian", "shift_mm": math.inf}, "shift_mm"),
    ({"kind": "uniform", "shift_mm": 50.5}, "shift_mm"),
    ({"kind": "uniform", "shift_mm": "5"}, "shift_mm"),
    ({"kind": "uniform", "shift_mm": 5.0, "angle_deg": math.nan}, "angle_deg"),
    ({"kind": "gaussian", "shift_mm": 5.0, "angle_deg": -2.0}, "angle_deg"),
])
def test_a_bad_distribution_is_rejected_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ErrorDistribution(**kwargs)


def test_the_workspace_edge_is_a_valid_uniform_box():
    assert ErrorDistribution("uniform", MAX_SHIFT * 1000.0).shift_m == pytest.approx(MAX_SHIFT)


@pytest.mark.parametrize("samples", [0, -5, 1.5, True])
def test_a_bad_sample_count_is_rejected_naming_samples(sphere, samples):
    with pytest.raises(ValueError, match="samples"):
        robust_quality(sphere, ErrorDistribution("uniform", 5.0), samples=samples)


def test_a_bad_seed_or_distribution_is_rejected(sphere):
    with pytest.raises(ValueError, match="seed"):
        robust_quality(sphere, ErrorDistribution("uniform", 5.0), samples=10, seed=-1)
    with pytest.raises(ValueError, match="distribution"):
        robust_quality(sphere, {"kind": "uniform", "shift_mm": 5.0}, samples=10)


def test_to_json_is_plain_json_in_mm_and_degrees(sphere_10mm):
    document = json.loads(json.dumps(sphere_10mm.to_json(), allow_nan=False))
    assert document["object"] == SPHERE
    assert document["distribution"] == {"kind": "uniform", "shift_mm": 10.0, "angle_deg": 0.0}
    assert document["samples"] == SAMPLES and document["seed"] == 0
    for mode in ("direct", "compensated"):
        entry = document[mode]
        assert entry["p_fc"] == getattr(sphere_10mm, mode).p_fc  # exact: JSON round-trips floats
        low, high = entry["p_fc_ci95"]
        assert 0.0 <= low <= entry["p_fc"] <= high <= 1.0
        assert set(entry) == {"mode", "p_fc", "p_fc_ci95", "mean_dq", "mean_dq_finite",
                              "finite_fraction", "out_fraction", "wall_time_s"}


def test_the_robust_command_prints_json_and_refuses_bad_input(capsys):
    from adagrasp_drake.cli import main

    assert main(["robust", "--object", "sphere_d72", "--shift-mm", "5", "--samples", "50",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["samples"] == 50 and 0.0 <= result["direct"]["p_fc"] <= 1.0
    for bad in (["--shift-mm", "-1"], ["--distribution", "normal"], ["--samples", "0"],
                ["--angle-deg", "5"]):
        assert main(["robust", "--object", "sphere_d72", *bad]) == 2
        assert capsys.readouterr().err.startswith("adagrasp: error:")
