"""Plants shared by the tests: parsing and finalizing a plant is the slow part."""

import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake.paths import make_parser


@pytest.fixture(scope="session")
def hand_plant():
    """The hand alone, its palm welded to the world: (plant, plant context)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(discrete_contact_approximation="lagged"), builder
    )
    parser = make_parser(plant)
    parser.AddModels(url="package://adagrasp_models/hand/hand.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("palm_flange"))
    plant.Finalize()
    return plant, plant.CreateDefaultContext()
