"""The compensation table (the shipped YAML file) and the decision: thresholds, sectors and
angles."""

import math
from pathlib import Path

import pytest

from adagrasp_drake import objects
from adagrasp_drake.grasp.compensation import (COMPENSATION_COMMAND, ObjectCompensation, decide,
                                               load_compensation_table, rule_for, shipped_table,
                                               write_compensation_table)
from adagrasp_drake.objects.pose import PoseError

TABLE = Path(__file__).resolve().parent.parent / "diagrams" / "compensation.yaml"


def _rule(**kwargs):
    fields = dict(object="test", eps1_mm=5.0, eps2_mm=15.0, theta_eps_deg=10.0)
    fields.update(kwargs)
    return ObjectCompensation(**fields)


def test_three_intervals_on_the_shift():
    rule = _rule()
    assert decide(rule, PoseError(0.004, 0.0), rotating=True).action == "none"
    # at eps1 exactly: exact, hypot(0, y) = |y| and 5.0 / 1000 == 0.005
    assert decide(rule, PoseError(0.0, 0.005), rotating=True).action == "none"
    assert decide(rule, PoseError(0.006, 0.0), rotating=True).action == "fingers"
    # At eps2 exactly: hypot(0, y) = |y| and 15.0 / 1000 == 0.015, so the boundary is exact.
    # (A 9-12-15 mm shift would depend on the last bit of hypot: 0.009² + 0.012² > 0.015².)
    assert decide(rule, PoseError(0.0, 0.015), rotating=True).action == "fingers"
    # The Euclidean shift (14.9 mm), not |dx| + |dy| (20.8 mm), is compared with eps2.
    assert decide(rule, PoseError(0.0089, 0.0119), rotating=True).action == "fingers"
    far = decide(rule, PoseError(0.012, 0.012), rotating=True)
    assert far.action == "arm" and "eps2 = 15 mm" in far.reason


def test_an_angle_beyond_theta_eps_moves_the_arm_even_without_a_shift():
    rule = _rule()
    assert decide(rule, PoseError(dtheta=math.radians(9.0)), rotating=False).action == "none"
    turned = decide(rule, PoseError(dtheta=math.radians(-11.0)), rotating=False)
    assert turned.action == "arm" and "theta_eps" in turned.reason
    assert decide(rule, PoseError(dtheta=math.radians(30.0)), rotating=True).action == "none"


def test_the_shift_direction_picks_its_sector():
    rule = _rule(sector_eps1_mm=[0.0, 5.0, 10.0, 5.0, 0.0, 5.0, 10.0, 5.0],
                 sector_eps2_mm=[5.0, 15.0, 30.0, 15.0, 5.0, 15.0, 30.0, 15.0])
    along_x = decide(rule, PoseError(0.008, 0.0), rotating=True)
    along_y = decide(rule, PoseError(0.0, 0.008), rotating=True)
    assert along_x.action == "arm" and "0 deg sector" in along_x.reason
    assert along_y.action == "none" and "90 deg sector" in along_y.reason
    assert decide(rule, PoseError(0.0, -0.02), rotating=True).action == "fingers"  # 270 deg


def test_the_compensation_table_loads_typed_and_covers_the_catalog():
    table = load_compensation_table(TABLE)
    assert table.step_mm == 5.0 and table.range_mm == 40.0  # exact: numbers read from the file
    assert len(table.sector_directions_deg) == 8
    names = [r.object for r in table.objects] + [f.object for f in table.failures]
    assert sorted(names) == sorted(o.name for o in objects.catalog())
    for rule in table.objects:
        assert 0.0 <= rule.eps1_mm <= rule.eps2_mm <= table.range_mm, rule.object
        assert len(rule.sector_eps1_mm) == len(rule.sector_eps2_mm) == 8
        assert (rule.theta_eps_deg is None) == objects.get(rule.object).rotating
    assert TABLE.read_text().startswith("# Compensation rules")
    assert COMPENSATION_COMMAND in TABLE.read_text()


def test_the_shipped_table_written_again_is_the_shipped_file_byte_for_byte(tmp_path):
    path = write_compensation_table(shipped_table(), tmp_path / "compensation.yaml")
    assert path.read_bytes() == TABLE.read_bytes()


def test_the_shipped_table_has_a_rule_for_every_catalog_object():
    table = shipped_table()
    for obj in objects.catalog():
        rule = rule_for(obj.name, table)
        assert 0.0 <= rule.eps1_mm <= rule.eps2_mm
        assert (rule.theta_eps_deg is None) == obj.rotating


def test_unknown_object_and_non_finite_estimate_are_rejected():
    with pytest.raises(ValueError, match="teapot"):
        rule_for("teapot")
    with pytest.raises(ValueError, match="estimate.dx"):
        decide(_rule(), PoseError(float("nan"), 0.0), rotating=True)
