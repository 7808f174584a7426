"""The grasp scenario and the ``adagrasp grasp`` / ``adagrasp diagram`` commands' refusals.

Every CLI case here fails validation before a simulation starts: ``cli.main`` must return 2 and
print one line ``adagrasp: error: ...`` naming the field, and write no file. An autouse fixture
replaces ``run_trial``, ``start_meshcat``, ``write_trial_plot`` and ``write_graph`` with stubs
that raise :class:`SimulationStarted`, so a case that slips past validation fails in
milliseconds instead of running a 20 s trial.
"""

import copy
import dataclasses
import json
import math
import pickle
import re
from pathlib import Path

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

import adagrasp_drake.sim.diagram
import adagrasp_drake.sim.plotting
import adagrasp_drake.sim.trial
import adagrasp_drake.sim.visualization
from adagrasp_drake import cli
from adagrasp_drake.control.finger_control import ControlGains
from adagrasp_drake.sim.scenario import (
    _RANGES,
    STRATEGIES,
    ControllerOptions,
    FaultOptions,
    PLANT_TIME_STEP,
    Scenario,
    SequenceOptions,
    _numbers,
    load_scenario,
    scenario_from_data,
    upgraded,
)
from adagrasp_drake.sim.config_data import plain_data
from adagrasp_drake.sim.scene import LayoutConfig, PoseErrorConfig, SceneConfig

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"
PREFIX = "adagrasp: error: "


class SimulationStarted(Exception):
    """Raised by the stubs: the command got past validation (it must not, in these tests)."""


@pytest.fixture(autouse=True)
def no_simulation(monkeypatch):
    """Make any trial, Meshcat, plot or diagram graph a fast, loud failure."""
    def stub(name):
        def refuse(*args, **kwargs):
            raise SimulationStarted(f"{name} was called: input passed validation")
        return refuse

    monkeypatch.setattr(adagrasp_drake.sim.trial, "run_trial", stub("run_trial"))
    monkeypatch.setattr(adagrasp_drake.sim.visualization, "start_meshcat", stub("start_meshcat"))
    monkeypatch.setattr(adagrasp_drake.sim.plotting, "write_trial_plot", stub("write_trial_plot"))
    monkeypatch.setattr(adagrasp_drake.sim.diagram, "write_graph", stub("write_graph"))


def error_line(capsys) -> str:
    """The single stderr line of a refused command (nothing on stdout), without the prefix."""
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith(PREFIX), captured.err
    assert captured.err.endswith("\n") and captured.err.count("\n") == 1, captured.err
    return captured.err[len(PREFIX):].rstrip("\n")


# --------------------------------------------------------------------------------------------
# Malformed scenario files: `adagrasp grasp FILE --html x.html --plot x.png --json`.
# (id, YAML text, substrings the message must contain)
# --------------------------------------------------------------------------------------------


MALFORMED = [
    # unknown keys
    ("unknown-top-level-key", "object: sphere_d72\nfriction: 3\n", ["friction", "unknown"]),
    ("unknown-controller-key", "controller: {foo: 1}\n", ["foo", "unknown"]),
    ("unknown-pose-error-key", "pose_error: {dx_mm: 1.0, dz_mm: 2.0}\n", ["dz_mm", "unknown"]),
    ("unknown-plant-key", "plant: {gravity: 9.81}\n", ["gravity", "unknown"]),
    ("misspelt-sequence-key", "sequence: {lift_timout_s: 5}\n", ["lift_timout_s"]),
    # wrong types
    ("list-for-int-seed", "seed: [1]\n", ["seed", "int", "list"]),
    ("list-for-float", "pose_error: {dx_mm: [1.0]}\n", ["dx_mm", "float", "list"]),
    ("mapping-for-string-object", "object: {name: sphere_d72}\n", ["object", "str", "dict"]),
    ("mapping-for-string-strategy", "strategy: {a: 1}\n", ["strategy", "str", "dict"]),
    ("number-for-string-object", "object: 5\n", ["object", "str", "int"]),
    ("bool-for-float", "controller: {contact_force_n: true}\n", ["contact_force_n", "bool"]),
    ("null-for-float", "controller: {contact_force_n: null}\n", ["contact_force_n", "None"]),
    ("float-for-int-debounce", "controller: {debounce_samples: 2.5}\n",
     ["debounce_samples", "int"]),
    pytest.param("string-for-float", "controller: {contact_force_n: abc}\n",
                 ["contact_force_n"],
                 id="string-for-float"),
    pytest.param("string-in-float-list", "layout: {table_xyz_mm: [a, 0, 0]}\n",
                 ["table_xyz_mm"],
                 id="string-in-float-list"),
    # unknown object / strategy
    ("unknown-object", "object: teapot\n", ["object", "teapot", "catalog"]),
    ("bad-pattern-object", "object: sphere_d-5\n", ["object", "sphere_d-5"]),
    ("unicode-object", "object: 球体_d72\n", ["object", "球体_d72"]),
    ("accented-object", "object: sphère_d72\n", ["object", "sphère_d72"]),
    ("zero-size-object", "object: cuboid_40x0x100\n", ["size_y"]),
    ("unknown-strategy", "strategy: nope\n", ["strategy", "nope", ", ".join(STRATEGIES)]),
    # pose error
    ("dx-outside-workspace", "pose_error: {dx_mm: 80}\n",
     ["pose_error.dx_mm = 80 is outside the workspace [-50, 50] mm"]),
    ("dx-just-outside-workspace", "pose_error: {dx_mm: -50.5}\n", ["pose_error.dx_mm", "-50.5"]),
    ("dy-outside-workspace", "pose_error: {dy_mm: 51}\n", ["pose_error.dy_mm", "workspace"]),
    ("dx-nan", "pose_error: {dx_mm: .nan}\n", ["pose_error.dx_mm", "finite", "nan"]),
    ("dy-inf", "pose_error: {dy_mm: .inf}\n", ["pose_error.dy_mm", "finite", "inf"]),
    ("dtheta-minus-inf", "pose_error: {dtheta_deg: -.inf}\n", ["pose_error.dtheta_deg", "finite"]),
    ("angle-on-rotating-sphere", "object: sphere_d72\npose_error: {dtheta_deg: 5}\n",
     ["pose_error.dtheta_deg = 5", "sphere_d72", "rotating body"]),
    ("angle-on-rotating-cylinder", "object: cylinder_d40_h200\npose_error: {dtheta_deg: -1}\n",
     ["pose_error.dtheta_deg", "rotating body"]),
    ("angle-beyond-half-period-cuboid", "object: cuboid_40x60x200\npose_error: {dtheta_deg: 95}\n",
     ["pose_error.dtheta_deg = 95", "[-90, 90] deg", "half the symmetry period"]),
    ("angle-beyond-half-period-square", "object: cuboid_40x40x160\npose_error: {dtheta_deg: 46}\n",
     ["pose_error.dtheta_deg = 46", "[-45, 45] deg"]),
    # plant
    ("time-step-negative", "plant: {time_step: -0.001}\n", ["plant.time_step", "[1e-05, 0.005] s"]),
    ("time-step-zero", "plant: {time_step: 0}\n", ["plant.time_step"]),
    ("time-step-above-5ms", "plant: {time_step: 0.006}\n", ["plant.time_step", "0.006"]),
    ("time-step-inf", "plant: {time_step: .inf}\n", ["plant.time_step", "finite"]),
    ("contact-approximation", "plant: {discrete_contact_approximation: tamsi}\n",
     ["plant.discrete_contact_approximation", "tamsi"]),
    ("contact-model", "plant: {contact_model: magic}\n", ["plant.contact_model", "magic"]),
    ("table-xyz-two-numbers", "layout: {table_xyz_mm: [600, 0]}\n",
     ["layout.table_xyz_mm", "3 finite number"]),
    ("table-xyz-nan", "layout: {table_xyz_mm: [.nan, 0, 0]}\n", ["layout.table_xyz_mm", "nan"]),
    ("object-off-table", "layout: {object_xy_mm: [301, 0]}\n", ["layout.object_xy_mm", "300"]),
    ("object-yaw", "layout: {object_yaw_deg: 200}\n", ["layout.object_yaw_deg", "180"]),
    ("layout-under-plant", "plant: {table_xyz_mm: [600, 0, 0]}\n",
     ["unknown key plant.table_xyz_mm", "moved to layout.table_xyz_mm"]),
    ("contact-surface", "plant: {contact_surface_representation: quad}\n",
     ["plant.contact_surface_representation", "polygon, triangle", "quad"]),
    ("penetration-allowance-zero", "plant: {penetration_allowance: 0}\n",
     ["plant.penetration_allowance", "[1e-06, 0.1] m"]),
    ("stiction-negative", "plant: {stiction_tolerance: -1e-4}\n", ["plant.stiction_tolerance"]),
    ("sampled-ports-a-number", "plant: {use_sampled_output_ports: 1}\n",
     ["plant.use_sampled_output_ports", "bool", "int"]),
    ("unknown-plant-field", "plant: {solver: tamsi}\n",
     ["unknown key plant.solver", "penetration_allowance"]),
    # simulator
    ("integration-scheme", "simulator: {integration_scheme: rk4}\n",
     ["simulator.integration_scheme", "runge_kutta3", "rk4"]),
    ("start-time", "simulator: {start_time: 2.0}\n", ["simulator.start_time", "[0, 0] s"]),
    ("realtime-negative", "simulator: {target_realtime_rate: -1}\n",
     ["simulator.target_realtime_rate"]),
    ("accuracy-zero", "simulator: {accuracy: 0}\n", ["simulator.accuracy"]),
    ("unknown-simulator-field", "simulator: {integrator: rk3}\n",
     ["unknown key simulator.integrator", "integration_scheme"]),
    # base files
    ("base-a-number", "base: 5\n", ["base must be a file name (str)", "int"]),
    ("base-missing", "base: nowhere.yaml\n", ["nowhere.yaml", "(the base of", "does not exist"]),
    # seed
    ("seed-negative", "seed: -1\n", ["seed", "[0, 2^32)", "-1"]),
    ("seed-2-to-the-32", "seed: 4294967296\n", ["seed", "[0, 2^32)"]),
    ("seed-non-integer", "seed: 1.5\n", ["seed", "int", "1.5"]),
    ("seed-bool", "seed: true\n", ["seed", "int", "bool"]),
    ("seed-nan", "seed: .nan\n", ["seed", "int"]),
    pytest.param("seed-string", "seed: abc\n", ["seed"],
                 id="seed-string"),
    # controller
    ("contact-force-too-large", "controller: {contact_force_n: 3}\n",
     ["controller.contact_force_n", "[0.01, 2] N", "3"]),
    ("contact-force-too-small", "controller: {contact_force_n: 0.001}\n",
     ["controller.contact_force_n", "0.001"]),
    ("contact-force-nan", "controller: {contact_force_n: .nan}\n",
     ["controller.contact_force_n", "finite"]),
    ("grasp-force-scale-zero", "controller: {grasp_force_scale: 0}\n",
     ["controller.grasp_force_scale", "[0.1, 10]"]),
    ("min-grasp-force-above-fingertip-limit", "controller: {min_grasp_force_n: 1000}\n",
     ["controller.min_grasp_force_n", "[0, 10] N"]),
    ("debounce-zero", "controller: {debounce_samples: 0}\n", ["controller.debounce_samples"]),
    ("stiffness-negative", "controller: {stiffness_n_m: -500}\n", ["controller.stiffness_n_m"]),
    ("off-force-equals-on-force", "controller: {on_force_n: 0.05, off_force_n: 0.05}\n",
     ["controller.off_force_n", "below controller.on_force_n"]),
    ("off-force-above-on-force", "controller: {on_force_n: 0.03, off_force_n: 0.04}\n",
     ["controller.off_force_n (0.04 N)", "controller.on_force_n (0.03 N)"]),
    # tactile
    ("tactile-force-noise-negative", "tactile: {force_sigma_n: -0.1}\n",
     ["tactile.force_sigma_n", "[0, 1] N"]),
    ("tactile-location-noise-negative", "tactile: {location_sigma_mm: -1}\n",
     ["tactile.location_sigma_mm"]),
    ("tactile-period-zero", "tactile: {period_s: 0}\n", ["tactile.period_s"]),
    # sequence
    ("timeout-zero", "sequence: {grasp_timeout_s: 0}\n",
     ["sequence.grasp_timeout_s", "[0.01, 600] s"]),
    ("timeout-negative", "sequence: {lift_timeout_s: -1}\n", ["sequence.lift_timeout_s"]),
    ("timeout-inf", "sequence: {pregrasp_timeout_s: .inf}\n", ["sequence.pregrasp_timeout_s"]),
    ("arm-compensations-too-many", "sequence: {max_arm_compensations: 6}\n",
     ["sequence.max_arm_compensations", "[0, 5]"]),
    ("lift-zero", "sequence: {lift_mm: 0}\n", ["sequence.lift_mm"]),
    # faults
    ("unknown-fault-key", "faults: {broken_fingers: [thumb]}\n",
     ["faults.broken_fingers", "unknown"]),
    ("unicode-fault-key", "faults: {stück_fingers: [thumb]}\n",
     ["faults.stück_fingers", "unknown"]),
    ("unknown-stuck-finger", "faults: {stuck_fingers: [pinky]}\n",
     ["faults.stuck_fingers", "'pinky'", "thumb, index, middle, ring, little"]),
    ("unicode-dead-finger", "faults: {dead_sensor_fingers: [拇指]}\n",
     ["faults.dead_sensor_fingers", "'拇指'", "thumb, index, middle, ring, little"]),
    ("capitalised-finger", "faults: {stuck_fingers: [Thumb]}\n",
     ["faults.stuck_fingers", "'Thumb'"]),
    ("finger-twice", "faults: {dead_sensor_fingers: [ring, ring]}\n",
     ["faults.dead_sensor_fingers", "twice"]),
    ("string-for-finger-list", "faults: {stuck_fingers: thumb}\n",
     ["faults.stuck_fingers", "list of names", "str"]),
    ("number-in-finger-list", "faults: {dead_sensor_fingers: [1]}\n",
     ["faults.dead_sensor_fingers", "list of names"]),
    ("null-finger-list", "faults: {stuck_fingers: null}\n", ["faults.stuck_fingers", "None"]),
    ("friction-scale-zero", "faults: {friction_scale: 0}\n",
     ["faults.friction_scale", "[0.05, 1]", "0"]),
    ("friction-scale-above-nominal", "faults: {friction_scale: 1.5}\n",
     ["faults.friction_scale", "[0.05, 1]", "1.5"]),
    ("friction-scale-nan", "faults: {friction_scale: .nan}\n", ["faults.friction_scale", "finite"]),
    ("mass-scale-below-nominal", "faults: {mass_scale: 0.5}\n", ["faults.mass_scale", "[1, 20]"]),
    ("mass-scale-extreme", "faults: {mass_scale: 1.0e+300}\n", ["faults.mass_scale", "1e+300"]),
    ("mass-scale-string", "faults: {mass_scale: heavy}\n", ["faults.mass_scale", "float", "heavy"]),
    ("faults-section-a-list", "faults: [thumb]\n", ["faults", "dict", "list"]),
    # missing values, extreme values, unicode elsewhere
    ("object-without-value", "object:\n", ["object", "str", "None"]),
    ("empty-object-name", "object: ''\n", ["object", "catalog"]),
    ("unicode-strategy", "strategy: adaptivé\n", ["strategy", "adaptivé"]),
    ("table-xyz-empty", "layout: {table_xyz_mm: []}\n", ["layout.table_xyz_mm", "3 finite number"]),
    ("object-xy-one-number", "layout: {object_xy_mm: [5]}\n", ["layout.object_xy_mm"]),
    ("contact-force-extreme", "controller: {contact_force_n: 1.0e+308}\n",
     ["controller.contact_force_n", "[0.01, 2] N", "1e+308"]),
    ("dx-extreme", "pose_error: {dx_mm: -1.0e+300}\n", ["pose_error.dx_mm", "workspace"]),
    # files that are not a mapping of sections
    ("root-is-a-list", "- object\n- sphere_d72\n", ["root", "dict"]),
    ("root-is-a-scalar", "sphere_d72\n", ["root", "dict"]),
    pytest.param("yaml-syntax-error", "object: [sphere_d72\n", ["scenario file"],
                 id="yaml-syntax-error"),
    pytest.param("yaml-tab-indent", "object:\tsphere_d72\n", ["scenario file"],
                 id="yaml-tab-indent"),
    pytest.param("null-section", "pose_error: null\n", ["pose_error"], id="null-section"),
    pytest.param("list-section", "pose_error: [1, 2]\n", ["pose_error"], id="list-section"),
    pytest.param("scalar-section", "controller: 5\n", ["controller"], id="scalar-section"),
]


MALFORMED = [pytest.param(*case, id=case[0]) if type(case) is tuple else case
             for case in MALFORMED]


@pytest.mark.parametrize("name, text, expected", MALFORMED)
def test_malformed_scenario_file_exits_2_naming_the_field(tmp_path, capsys, name, text,
                                                          expected):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(text, encoding="utf-8")
    html, plot = tmp_path / "x.html", tmp_path / "x.png"
    argv = ["grasp", str(scenario), "--html", str(html), "--plot", str(plot), "--json"]
    assert cli.main(argv) == 2
    message = error_line(capsys)
    assert str(scenario) in message, "the message names the scenario file"
    for part in expected:
        assert part in message, f"{part!r} not in {message!r}"
    assert not html.exists() and not plot.exists()
    assert list(tmp_path.iterdir()) == [scenario]


def test_the_table_holds_at_least_30_malformed_scenarios():
    assert len(MALFORMED) >= 30


def test_off_force_rule_names_the_scenario_fields(tmp_path, capsys):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text("controller: {on_force_n: 0.05, off_force_n: 0.05}\n")
    assert cli.main(["grasp", str(scenario)]) == 2
    message = error_line(capsys)
    assert "controller.off_force_n" in message and "controller.on_force_n" in message


def test_non_utf8_scenario_file_names_the_file(tmp_path, capsys):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_bytes(b"object: \xff\xfe\n")
    assert cli.main(["grasp", str(scenario)]) == 2
    assert str(scenario) in error_line(capsys)


def test_missing_scenario_file_exits_2(tmp_path, capsys):
    missing = tmp_path / "nosuch.yaml"
    assert cli.main(["grasp", str(missing), "--html", str(tmp_path / "x.html")]) == 2
    message = error_line(capsys)
    assert str(missing) in message and "does not exist" in message
    assert list(tmp_path.iterdir()) == []


def test_a_folder_as_scenario_file_exits_2(tmp_path, capsys):
    assert cli.main(["grasp", str(tmp_path)]) == 2
    assert str(tmp_path) in error_line(capsys)


# --------------------------------------------------------------------------------------------
# Command-line overrides, on the default scenario or a shipped one.
# --------------------------------------------------------------------------------------------

OVERRIDES = [
    (["--object", "nosuch"], ["object", "nosuch"]),
    (["--object", "球体"], ["object", "球体"]),
    (["--strategy", "nope"], ["strategy", "nope"]),
    (["--strategy", "Adaptive"], ["strategy", "Adaptive"]),
    (["--dx-mm", "80"], ["pose_error.dx_mm = 80 is outside the workspace [-50, 50] mm"]),
    (["--dy-mm", "-50.5"], ["pose_error.dy_mm = -50.5"]),
    (["--dx-mm", "nan"], ["pose_error.dx_mm", "nan"]),
    (["--dy-mm", "inf"], ["pose_error.dy_mm", "inf"]),
    (["--dtheta-deg", "10"], ["pose_error.dtheta_deg = 10", "sphere_d72", "rotating body"]),
    (["--object", "cuboid_40x60x200", "--dtheta-deg", "95"],
     ["pose_error.dtheta_deg", "[-90, 90]"]),
    (["--seed", "-1"], ["seed", "[0, 2^32)", "-1"]),
    (["--seed", str(2**32)], ["seed", "[0, 2^32)"]),
    # a shipped scenario file, made invalid by the override
    ([str(DIAGRAMS / "grasp_block.yaml"), "--object", "sphere_d72"],
     ["pose_error.dtheta_deg = 30", "rotating body"]),
    ([str(DIAGRAMS / "grasp_block.yaml"), "--dtheta-deg", "91"], ["pose_error.dtheta_deg = 91"]),
    ([str(DIAGRAMS / "grasp_sphere_finger.yaml"), "--dx-mm", "51"], ["pose_error.dx_mm = 51"]),
    ([str(DIAGRAMS / "grasp_cylinder.yaml"), "--strategy", "nope"], ["strategy", "nope"]),
    ([str(DIAGRAMS / "grasp_sphere_arm.yaml"), "--seed", "-5"], ["seed"]),
]


def _override_id(argv):
    return " ".join(Path(a).name if a.endswith(".yaml") else a for a in argv)


@pytest.mark.parametrize("argv, expected", [pytest.param(*case, id=_override_id(case[0]))
                                            for case in OVERRIDES])
def test_bad_override_exits_2_naming_the_field(tmp_path, capsys, argv, expected):
    html, plot = tmp_path / "x.html", tmp_path / "x.png"
    assert cli.main(["grasp", *argv, "--html", str(html), "--plot", str(plot)]) == 2
    message = error_line(capsys)
    for part in expected:
        assert part in message, f"{part!r} not in {message!r}"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["--seed", "1.5"], ["--dx-mm", "abc"], ["--colour", "red"]])
def test_unparsable_option_is_an_argparse_usage_error(capsys, argv):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["grasp", *argv])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert re.search(r"^adagrasp( grasp)?: error: .*" + re.escape(argv[0]), err, re.MULTILINE), err


def test_override_fixes_nothing_in_an_invalid_file(tmp_path, capsys):
    """The file is validated on its own, before the command line's overrides."""
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text("strategy: nope\n")
    assert cli.main(["grasp", str(scenario), "--strategy", "adaptive"]) == 2
    assert "strategy" in error_line(capsys)


# --------------------------------------------------------------------------------------------
# Output paths: checked after the scenario, before any simulation.
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("option", ["--html", "--plot"])
def test_grasp_output_in_a_missing_folder_exits_2(tmp_path, capsys, option):
    out = tmp_path / "nonexistent" / "dir" / ("x.html" if option == "--html" else "x.png")
    assert cli.main(["grasp", option, str(out)]) == 2
    message = error_line(capsys)
    assert message.startswith(f"{option}: folder ") and "does not exist" in message
    assert str(out.parent) in message
    assert list(tmp_path.iterdir()) == []


def test_grasp_html_in_nonexistent_root_folder_exits_2(capsys):
    assert not Path("/nonexistent").exists()
    assert cli.main(["grasp", "--html", "/nonexistent/dir/x.html"]) == 2
    assert "--html" in error_line(capsys)


def test_grasp_scenario_error_is_reported_before_the_output_folder(tmp_path, capsys):
    assert cli.main(["grasp", "--strategy", "nope", "--html", str(tmp_path / "no" / "x.html")]) == 2
    assert error_line(capsys).startswith("strategy")


@pytest.mark.parametrize("option", ["--html", "--plot"])
def test_grasp_output_that_is_a_folder_exits_2_before_the_trial(tmp_path, capsys, option):
    assert cli.main(["grasp", option, str(tmp_path)]) == 2
    assert option in error_line(capsys)


def test_diagram_out_in_a_missing_folder_exits_2(tmp_path, capsys):
    out = tmp_path / "nonexistent" / "dir" / "g.dot"
    assert cli.main(["diagram", "--out", str(out)]) == 2
    message = error_line(capsys)
    assert message.startswith("--out: folder ") and str(out.parent) in message
    assert not out.parent.exists()


def test_diagram_out_in_nonexistent_root_folder_exits_2(capsys):
    assert cli.main(["diagram", "--out", "/nonexistent/dir/g.dot"]) == 2
    assert "--out" in error_line(capsys)


def test_diagram_out_that_is_a_folder_exits_2(tmp_path, capsys):
    assert cli.main(["diagram", "--out", str(tmp_path)]) == 2
    assert "--out" in error_line(capsys)


# --------------------------------------------------------------------------------------------
# Scenario, its parts and load_scenario, directly.
# --------------------------------------------------------------------------------------------

def test_default_scenario_is_valid():
    scenario = Scenario()
    assert scenario.validate() is scenario
    assert scenario.object == "sphere_d72" and scenario.strategy == "adaptive"
    assert scenario.seed == 0 and scenario.pose_error == PoseErrorConfig()


def test_every_number_has_a_range_and_its_default_lies_in_it():
    paths = {path for path, _ in _numbers(Scenario())}
    assert paths == set(_RANGES), "a _RANGES key without a field, or a field without a range"
    for path, value in _numbers(Scenario()):
        low, high, _ = _RANGES[path]
        assert low <= value <= high, path


def _set(scenario: Scenario, path: str, value) -> None:
    section, name = path.split(".")
    part = getattr(scenario, section)
    if isinstance(getattr(part, name), list):
        value = [value] * len(getattr(part, name))
    setattr(part, name, value)


def _outside(path: str):
    low, high, _ = _RANGES[path]
    integer = isinstance(dict(_numbers(Scenario()))[path], int)
    step = 1 if integer else max(1e-6, 1e-3 * max(abs(low), abs(high) if math.isfinite(high)
                                                  else 0.0))
    values = []
    if math.isfinite(low):
        values.append(low - step)
    if math.isfinite(high):
        values.append(high + step)
    return values


OUT_OF_RANGE = [(path, value) for path in _RANGES for value in _outside(path)]


@pytest.mark.parametrize("path, value", OUT_OF_RANGE)
def test_value_just_outside_its_range_is_rejected_naming_the_field(path, value):
    scenario = Scenario()
    _set(scenario, path, value)
    with pytest.raises(ValueError, match=rf"^{path.replace('.', '[.]')} must be a finite number"):
        scenario.validate()


@pytest.mark.parametrize("path", [p for p in _RANGES if not p.startswith("pose_error.")])
@pytest.mark.parametrize("end", ["low", "high"])
def test_value_at_its_range_limit_is_accepted(path, end):
    low, high, _ = _RANGES[path]
    if (path, end) == ("controller.off_force_n", "high"):
        pytest.skip("off_force_n = 5 N can never be below on_force_n (at most 5 N)")
    scenario = Scenario()
    # exact: the limit is the very constant validate() compares with (and scene.MAX_TIME_STEP,
    # the table's 300 mm, are the same literals)
    _set(scenario, path, low if end == "low" else high)
    if (path, end) == ("controller.on_force_n", "low"):
        scenario.controller.off_force_n = _RANGES["controller.off_force_n"][0]
    assert scenario.validate() is scenario


def test_the_touch_threshold_is_at_least_three_force_sigmas_and_a_held_force_three_more():
    tactile = Scenario().tactile
    assert tactile.threshold() == pytest.approx(0.045)  # 3 x 0.015 N, above the 0.02 N default
    assert tactile.held_force_floor() == pytest.approx(0.09)
    tactile.force_sigma_n = 0.002
    assert tactile.threshold() == tactile.on_threshold_n == 0.02
    assert tactile.held_force_floor() == pytest.approx(0.026)
    tactile.ideal = True
    assert tactile.sigmas() == (0.0, 0.0, 0.0)
    assert tactile.threshold() == 0.02 and tactile.held_force_floor() == 0.0


def test_realistic_sensing_is_the_default():
    tactile = Scenario().tactile
    assert not tactile.ideal
    assert tactile.sigmas() == pytest.approx((0.001, 0.015, 0.002))
    approach = Scenario().controller.approach(tactile.held_force_floor())
    assert approach.min_contact_force == pytest.approx(0.09)


@pytest.mark.parametrize("path, value", [
    ("seed", True), ("seed", 1.0), ("seed", "1"), ("controller.contact_force_n", True),
    ("pose_error.dx_mm", False),
    pytest.param("controller.contact_force_n", "0.5", id="string-in-a-float-field"),
])
def test_validate_rejects_bools_and_non_numbers(path, value):
    scenario = Scenario()
    if path == "seed":
        scenario.seed = value
    else:
        _set(scenario, path, value)
    with pytest.raises((ValueError, TypeError)):
        scenario.validate()


def test_validate_rejects_a_list_holding_a_non_number():
    scenario = Scenario()
    scenario.layout.table_xyz_mm = [600.0, "x", 0.0]
    with pytest.raises(ValueError, match=r"layout\.table_xyz_mm must be a list of numbers"):
        scenario.validate()


def test_validate_rejects_a_fractional_count():
    scenario = Scenario()
    scenario.controller.debounce_samples = 2.5
    try:
        scenario.validate()
    except ValueError as error:
        assert "controller.debounce_samples" in str(error)
    else:
        raise AssertionError("debounce_samples = 2.5 was accepted")


def test_validate_reports_the_control_gains_rule():
    scenario = Scenario()
    scenario.controller.on_force_n, scenario.controller.off_force_n = 0.03, 0.04
    with pytest.raises(ValueError, match=r"^controller\.off_force_n \(0\.04 N\) must be below "
                                         r"controller\.on_force_n \(0\.03 N\)"):
        scenario.validate()


def test_scene_config_carries_the_plant_and_layout_as_copies():
    scenario = Scenario(object="cuboid_40x60x200",
                        pose_error=PoseErrorConfig(dx_mm=3.0, dy_mm=-4.0, dtheta_deg=10.0),
                        plant=MultibodyPlantConfig(time_step=0.0015,
                                                   discrete_contact_approximation="lagged",
                                                   contact_model="point"),
                        layout=LayoutConfig(table_xyz_mm=[550.0, 10.0, -5.0],
                                            object_xy_mm=[20.0, -30.0], object_yaw_deg=45.0))
    config = scenario.scene_config()
    assert isinstance(config, SceneConfig)
    # exact: scene_config() copies the fields
    assert config == SceneConfig(object="cuboid_40x60x200",
                                 pose_error=PoseErrorConfig(3.0, -4.0, 10.0),
                                 plant=copy.deepcopy(scenario.plant),
                                 layout=LayoutConfig([550.0, 10.0, -5.0], [20.0, -30.0], 45.0))
    assert config.plant is not scenario.plant and config.layout is not scenario.layout
    assert config.layout.table_xyz_mm is not scenario.layout.table_xyz_mm
    config.plant.time_step = 0.001
    assert scenario.plant.time_step == 0.0015
    obj, error = config.validated()
    assert obj.name == "cuboid_40x60x200"
    assert error.dx == pytest.approx(0.003) and error.dtheta == pytest.approx(math.radians(10))


def test_scene_config_uses_the_scenario_time_step_not_the_scene_default():
    assert Scenario().scene_config().plant.time_step == PLANT_TIME_STEP == 0.002
    assert SceneConfig().plant.time_step == 0.001


def test_the_plant_is_drakes_config_with_this_packages_settings():
    plant = Scenario().plant
    assert isinstance(plant, MultibodyPlantConfig)
    assert (plant.discrete_contact_approximation, plant.contact_model) == \
        ("sap", "hydroelastic_with_fallback")
    assert plant.use_sampled_output_ports is False
    assert isinstance(Scenario().simulator, SimulatorConfig)


def test_equality_compares_drakes_structs_by_their_fields():
    assert Scenario() == Scenario()
    other = Scenario()
    other.plant.penetration_allowance = 0.002
    assert other != Scenario()
    other = Scenario()
    other.simulator.target_realtime_rate = 1.0
    assert other != Scenario()


def test_every_drake_plant_and_simulator_option_is_reachable(tmp_path):
    path = tmp_path / "drake.yaml"
    path.write_text("plant: {penetration_allowance: 0.002, stiction_tolerance: 0.001, "
                    "contact_surface_representation: triangle, use_sampled_output_ports: true, "
                    "sap_near_rigid_threshold: 0.5}\n"
                    "simulator: {integration_scheme: runge_kutta2, max_step_size: 0.01, "
                    "accuracy: 0.001, target_realtime_rate: 2.0, publish_every_time_step: true}\n")
    scenario = load_scenario(path)
    p, s = scenario.plant, scenario.simulator
    assert (p.penetration_allowance, p.stiction_tolerance, p.sap_near_rigid_threshold) == \
        (0.002, 0.001, 0.5)
    assert p.contact_surface_representation == "triangle" and p.use_sampled_output_ports
    assert p.time_step == PLANT_TIME_STEP  # unnamed fields keep the package's defaults
    assert (s.integration_scheme, s.max_step_size, s.accuracy, s.target_realtime_rate) == \
        ("runge_kutta2", 0.01, 0.001, 2.0)
    assert s.publish_every_time_step


def test_a_base_file_gives_the_defaults_its_own_keys_override(tmp_path):
    (tmp_path / "shared").mkdir()
    (tmp_path / "shared" / "base.yaml").write_text(
        "object: cylinder_d60_h80\ncontroller: {contact_force_n: 0.2, overtravel_mm: 20}\n"
        "plant: {time_step: 0.001, penetration_allowance: 0.002}\n"
        "layout: {table_xyz_mm: [550, 0, 0], object_xy_mm: [10, 10]}\n")
    (tmp_path / "trial.yaml").write_text(
        "base: shared/base.yaml\ncontroller: {overtravel_mm: 25}\nplant: {time_step: 0.0015}\n"
        "layout: {object_xy_mm: [5, 0]}\n")
    scenario = load_scenario(tmp_path / "trial.yaml")
    assert scenario.object == "cylinder_d60_h80"
    # sections merge key by key
    assert (scenario.controller.contact_force_n, scenario.controller.overtravel_mm) == (0.2, 25.0)
    assert (scenario.plant.time_step, scenario.plant.penetration_allowance) == (0.0015, 0.002)
    # lists are replaced whole
    assert scenario.layout.table_xyz_mm == [550.0, 0.0, 0.0]
    assert scenario.layout.object_xy_mm == [5.0, 0.0]
    assert scenario.sequence == SequenceOptions()
    # the base alone is itself a scenario
    assert load_scenario(tmp_path / "shared" / "base.yaml").controller.overtravel_mm == 20.0


def test_a_base_chain_and_a_bad_value_in_a_base(tmp_path):
    (tmp_path / "a.yaml").write_text("controller: {contact_force_n: 0.3}\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nsequence: {lift_mm: 40}\n")
    (tmp_path / "c.yaml").write_text("base: b.yaml\nseed: 7\n")
    scenario = load_scenario(tmp_path / "c.yaml")
    assert (scenario.controller.contact_force_n, scenario.sequence.lift_mm, scenario.seed) == \
        (0.3, 40.0, 7)
    (tmp_path / "a.yaml").write_text("controller: {contact_farce_n: 0.3}\n")
    with pytest.raises(ValueError, match=r"a\.yaml' \(the base of .*b\.yaml'\): unknown key "
                                         r"controller\.contact_farce_n"):
        load_scenario(tmp_path / "c.yaml")


def test_bases_in_a_circle_are_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nseed: 1\n")
    with pytest.raises(ValueError, match="its bases run in a circle"):
        load_scenario(tmp_path / "a.yaml")
    (tmp_path / "self.yaml").write_text("base: self.yaml\n")
    with pytest.raises(ValueError, match="its bases run in a circle"):
        load_scenario(tmp_path / "self.yaml")


def test_plain_data_loads_back_equal_and_an_older_layout_is_upgraded():
    scenario = Scenario(object="cuboid_40x60x200", seed=3,
                        layout=LayoutConfig(object_xy_mm=[20.0, -30.0], object_yaw_deg=45.0))
    scenario.plant.time_step = 0.0015
    data = plain_data(scenario)
    assert json.loads(json.dumps(data)) == data
    assert scenario_from_data(data) == scenario
    older = {k: v for k, v in data.items() if k not in ("layout", "simulator")}
    older["plant"] = {"time_step": 0.0015, "discrete_contact_approximation": "sap",
                      "contact_model": "hydroelastic_with_fallback",
                      "table_xyz_mm": [600.0, 0.0, 0.0], "object_xy_mm": [20.0, -30.0],
                      "object_yaw_deg": 45.0}
    assert upgraded(data) is data
    assert scenario_from_data(older) == scenario


def test_controller_defaults_give_the_default_gains():
    # exact: the options' defaults are ControlGains' own defaults, copied back by gains()
    assert ControllerOptions().gains() == ControlGains()


def test_controller_options_map_onto_the_gains():
    options = ControllerOptions(stiffness_n_m=800.0, damping_ns_m=20.0, mass_kg=0.2,
                                force_ki_1_s=5.0, on_force_n=0.08, off_force_n=0.03,
                                debounce_samples=4, grasp_time_s=0.3)
    gains = options.gains()
    # exact: gains() copies the fields, the rest are ControlGains' defaults
    assert (gains.stiffness, gains.damping, gains.mass, gains.force_ki) == (800.0, 20.0, 0.2, 5.0)
    assert (gains.on_force, gains.off_force, gains.debounce, gains.grasp_time) == (
        0.08, 0.03, 4, 0.3)
    default = ControlGains()
    for name in ("force_kp", "tip_compliance", "tip_reference_force", "touch_fraction",
                 "lost_samples"):
        assert getattr(gains, name) == getattr(default, name), name


def test_controller_gains_refuse_off_force_at_or_above_on_force():
    with pytest.raises(ValueError, match="off_force"):
        ControllerOptions(on_force_n=0.05, off_force_n=0.05).gains()


SHIPPED = {
    "grasp_sphere_finger.yaml": ("sphere_d72", (15.0, -10.0, 0.0)),
    "grasp_sphere_arm.yaml": ("sphere_d72", (25.0, -10.0, 0.0)),
    "grasp_cylinder.yaml": ("cylinder_d40_h200", (-12.0, -10.0, 0.0)),
    "grasp_block.yaml": ("block_31x62x100", (-5.0, 5.0, 30.0)),
}


def test_every_shipped_grasp_scenario_is_listed_here():
    assert sorted(p.name for p in DIAGRAMS.glob("grasp_*.yaml")) == sorted(SHIPPED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_scenario_loads_valid_with_its_object_and_pose_error(name):
    scenario = load_scenario(DIAGRAMS / name)
    obj, (dx, dy, dtheta) = SHIPPED[name]
    assert isinstance(scenario, Scenario)
    assert scenario.object == obj
    assert scenario.pose_error == PoseErrorConfig(dx_mm=dx, dy_mm=dy, dtheta_deg=dtheta)
    assert scenario.strategy == "adaptive" and scenario.seed == 0
    assert scenario.validate() is scenario
    # nothing else is set: the rest are the defaults
    assert dataclasses.replace(scenario, object="sphere_d72", pose_error=PoseErrorConfig()) \
        == Scenario()


def test_load_scenario_accepts_a_string_path():
    scenario = load_scenario(str(DIAGRAMS / "grasp_block.yaml"))
    assert scenario.object == "block_31x62x100"


def test_empty_mapping_gives_the_defaults(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("{}\n")
    assert load_scenario(path) == Scenario()


@pytest.mark.parametrize("text", ["", "# only a comment\n", "---\n"])
def test_empty_file_gives_the_defaults_or_a_clear_error(tmp_path, text):
    """An empty file is either the default scenario or refused with a message naming the file
    (today: refused, "YAML root was a <class 'NoneType'> but should have been a dict")."""
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    try:
        scenario = load_scenario(path)
    except ValueError as error:
        message = str(error)
        assert str(path) in message
        assert "root" in message or "empty" in message
    else:
        assert scenario == Scenario() and scenario.validate() is scenario


def test_partial_file_keeps_the_other_defaults(tmp_path):
    path = tmp_path / "partial.yaml"
    path.write_text("controller: {contact_force_n: 0.2}\nsequence: {lift_mm: 50}\n")
    scenario = load_scenario(path)
    assert scenario.controller.contact_force_n == 0.2 and scenario.sequence.lift_mm == 50.0
    assert scenario.controller.approach_speed_mm_s == ControllerOptions().approach_speed_mm_s
    assert scenario.object == "sphere_d72"
    assert plain_data(scenario.plant) == plain_data(Scenario().plant)


def test_dumped_scenario_loads_back_equal(tmp_path):
    original = Scenario(object="cuboid_40x40x160", strategy="impedance", seed=7,
                        pose_error=PoseErrorConfig(1.0, 2.0, -20.0))
    original.tactile.force_sigma_n = 0.01
    original.faults = FaultOptions(dead_sensor_fingers=["thumb"], stuck_fingers=["ring", "little"],
                                   friction_scale=0.5, mass_scale=2.0)
    path = tmp_path / "dump.yaml"
    path.write_text(yaml_dump_typed(original))
    # exact: Drake's YAML writes each float in a form that reads back to the same double
    assert load_scenario(path) == original


def test_yaml_load_typed_raises_runtime_error_and_load_scenario_a_value_error(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("controller: {contact_force_nn: 0.2}\n")
    with pytest.raises(RuntimeError, match="contact_force_nn"):
        yaml_load_typed(schema=Scenario, filename=str(path))
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    assert not isinstance(info.value, RuntimeError)
    assert str(path) in str(info.value) and "contact_force_nn" in str(info.value)


def test_load_scenario_wrong_type_message_names_field_and_types(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("sequence: {max_arm_compensations: 1.5}\n")
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    message = str(info.value)
    for part in (str(path), "sequence.max_arm_compensations", "(int)", "float", "1.5"):
        assert part in message, part


def test_load_scenario_range_message_names_file_field_range_and_value(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("controller: {contact_force_n: 2.5}\n")
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    assert str(info.value) == (f"scenario file {str(path)!r}: controller.contact_force_n must be "
                               "a finite number in [0.01, 2] N, got 2.5")


def test_load_scenario_missing_file(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_scenario(tmp_path / "nosuch.yaml")


def test_a_scenario_and_a_scene_config_pickle_through_their_plain_data():
    scenario = Scenario(object="cuboid_40x60x200", seed=5)
    scenario.plant.penetration_allowance = 0.002
    scenario.simulator.target_realtime_rate = 1.0
    copy_ = pickle.loads(pickle.dumps(scenario))
    assert copy_ == scenario and copy_ is not scenario
    assert copy_.plant.penetration_allowance == 0.002
    assert pickle.loads(pickle.dumps(scenario.scene_config())) == scenario.scene_config()
