"""adagrasp-drake: adaptive multi-fingered grasping under object pose uncertainty, in Drake.

The layers, lowest first (each subpackage's docstring says what it may import):
``objects`` (the shapes, catalog, model files, pose error), ``robot`` (hand, joints, kinematics,
arm IK), ``grasp`` (Q-distance, forces, planned grasps, quality maps, the compensation rule)
and ``sensing`` (contact points, pose-error estimation), ``control`` (the finger law, the grasp
state machine, the messages between systems), ``systems`` (the Drake LeafSystems), ``sim``
(scenario, diagram, trial and its judge), ``campaign`` (success-rate campaigns); ``cli`` on top.

The names a script needs are here, imported when first used, so that ``import adagrasp_drake``
stays instant::

    import adagrasp_drake as ag
    scenario = ag.load_scenario("diagrams/grasp_sphere_finger.yaml")
    result, log = ag.run_trial(scenario)
"""

from importlib import import_module

__version__ = "0.1.0"

_PUBLIC = {
    "get_object": "adagrasp_drake.objects:get",
    "catalog": "adagrasp_drake.objects:catalog",
    "ObjectModel": "adagrasp_drake.objects:ObjectModel",
    "PoseError": "adagrasp_drake.objects.pose:PoseError",
    "q_distance": "adagrasp_drake.grasp.quality:q_distance",
    "grasp_forces": "adagrasp_drake.grasp.forces:grasp_forces",
    "planned_grasp": "adagrasp_drake.grasp.planning:planned_grasp",
    "plan_grasp": "adagrasp_drake.grasp.planning:plan_grasp",
    "decide": "adagrasp_drake.grasp.compensation:decide",
    "rule_for": "adagrasp_drake.grasp.compensation:rule_for",
    "estimate_pose_error": "adagrasp_drake.sensing.estimation:estimate_pose_error",
    "Scenario": "adagrasp_drake.sim.scenario:Scenario",
    "PoseErrorConfig": "adagrasp_drake.sim.scene:PoseErrorConfig",
    "load_scenario": "adagrasp_drake.sim.scenario:load_scenario",
    "build_grasp_diagram": "adagrasp_drake.sim.diagram:build_grasp_diagram",
    "run_trial": "adagrasp_drake.sim.trial:run_trial",
    "CampaignConfig": "adagrasp_drake.campaign.plan:CampaignConfig",
    "load_campaign": "adagrasp_drake.campaign.plan:load_campaign",
    "plan_trials": "adagrasp_drake.campaign.plan:plan_trials",
    "run_campaign": "adagrasp_drake.campaign.execution:run_campaign",
    "run_manifest": "adagrasp_drake.manifest:run_manifest",
    "ArmController": "adagrasp_drake.systems.arm_controller:ArmController",
    "HybridFingerController": "adagrasp_drake.systems.finger_controller:HybridFingerController",
    "TactileSensor": "adagrasp_drake.systems.tactile:TactileSensor",
    "ContactPoseEstimator": "adagrasp_drake.systems.pose_estimator:ContactPoseEstimator",
    "GraspSupervisor": "adagrasp_drake.systems.supervisor:GraspSupervisor",
    "FingertipColors": "adagrasp_drake.systems.fingertip_colors:FingertipColors",
}
"""Public name -> ``module:attribute`` it stands for."""

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    """Import a public name on first use (PEP 562)."""
    target = _PUBLIC.get(name)
    if target is None:
        raise AttributeError(f"module 'adagrasp_drake' has no attribute {name!r}")
    module, _, attribute = target.partition(":")
    value = getattr(import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
