"""Every object of the database rests still on the table: no rolling on mesh facets, no creep."""

import pytest

from adagrasp_drake import objects
from adagrasp_drake.sim.rest import rest_drift
from adagrasp_drake.sim.scene import PoseErrorConfig, SceneConfig

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

NAMES = [o.name for o in objects.catalog()]


@pytest.mark.parametrize("name", NAMES)
def test_object_moves_less_than_0_1_mm_in_1_s_after_settling(name):
    obj = objects.get(name)
    # A non-trivial placement: shifted, and turned where the shape allows it.
    error = PoseErrorConfig(dx_mm=7.0, dy_mm=-4.0, dtheta_deg=0.0 if obj.rotating else 17.0)
    drift = rest_drift(SceneConfig(object=name, pose_error=error))
    assert drift.horizontal < 1e-4, f"{name} moved {drift.horizontal * 1000:.3f} mm"
    # It rests on the table top, not sunk into it and not floating.
    assert abs(drift.height_change) < 2e-3


@pytest.mark.parametrize("rpy", [(0.3, 0.7, 0.2), (1.1, 0.2, 2.0)])
def test_a_sphere_turned_any_way_rests_still(rpy):
    """A grasped sphere comes back rolled: its mesh facets must not make it creep (SAP solver)."""
    assert rest_drift(SceneConfig(object="sphere_d72"), rpy=rpy).horizontal < 1e-4
