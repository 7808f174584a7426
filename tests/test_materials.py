"""Tests of the contact materials: Drake's friction combination and the geometry coefficients."""

import pytest
from object_samples import CATALOG

from adagrasp_drake import objects
from adagrasp_drake.objects import materials


def test_partner_friction_inverts_drakes_combination():
    for target, known in ((0.5, 1.0), (0.3, 1.0), (1.0, 1.0), (0.2, 0.15), (1.9, 1.0), (0.0, 0.7)):
        partner = materials.partner_friction(target, known)
        assert materials.combined_friction(partner, known) == pytest.approx(target, rel=1e-14)
    # exact: 2 * 1 * 1 / 2, and the explicit 0.0 for two frictionless surfaces
    assert materials.combined_friction(1.0, 1.0) == 1.0
    assert materials.combined_friction(0.5, 1.5) == pytest.approx(0.75)
    assert materials.combined_friction(0.0, 0.0) == 0.0
    assert materials.partner_friction(0.5, 1.0) == pytest.approx(1.0 / 3.0)
    unreachable = r"target friction 2\.0 cannot be reached with a partner of mu_known 1\.0"
    with pytest.raises(ValueError, match=unreachable):
        materials.partner_friction(2.0, 1.0)
    with pytest.raises(ValueError, match=r"mu1 must be a finite number >= 0, got -1"):
        materials.combined_friction(-1, 1.0)


def test_object_and_table_geometry_frictions_reproduce_the_pair_coefficients():
    for obj in CATALOG:
        mu_object = materials.object_geometry_friction(obj)
        mu_table = materials.table_geometry_friction(obj)
        fingertip_pair = materials.combined_friction(mu_object, materials.FINGERTIP_MU)
        assert fingertip_pair == pytest.approx(obj.friction_fingertip, rel=1e-14)
        table_pair = materials.combined_friction(mu_object, mu_table)
        assert table_pair == pytest.approx(obj.friction_table, rel=1e-14)
    block = objects.get("block_31x62x100")
    assert materials.object_geometry_friction(block) == 1.0  # exact: 1 * 1 / (2 - 1)
    assert materials.table_geometry_friction(block) == pytest.approx(0.3 / 1.7, rel=1e-14)
