"""A grasp trial's scenario: a typed dataclass, read from YAML with ``yaml_load_typed``.

The object, its true pose error (mm, degrees), the strategy, the controllers' gains and forces, the
tactile sensor's thresholds and noise, the phases' timing, the seed, where things stand
(``layout:``), the injected faults (all off by default), and Drake's own settings under Drake's own
names: ``plant:`` is a ``MultibodyPlantConfig`` and ``simulator:`` a ``SimulatorConfig``. Every
field has a default, so a scenario file names only what differs (or names a ``base:`` file whose
values it overrides); an unknown key, a value of the
wrong type, NaN or a value outside its range raises ``ValueError`` naming the field
(``controller.contact_force_n``) and the allowed range. Units are in the field names (mm, deg, s,
N); :class:`Scenario` converts to SI where the systems are built.

No ``from __future__ import annotations`` here: ``yaml_load_typed`` needs the real types.
"""

import copy
import math
from dataclasses import dataclass, field, is_dataclass
from pathlib import Path
from typing import get_args, get_origin

import yaml
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.approach import FingerApproach
from adagrasp_drake.control.finger_control import ControlGains
from adagrasp_drake.control.sequence_options import SequenceOptions
from adagrasp_drake.sim.config_data import ByPlainData, config_fields, from_plain_data, plain_data
from adagrasp_drake.systems import finger_controller, tactile
from adagrasp_drake.sim.scene import LayoutConfig, PoseErrorConfig, SceneConfig, plant_config

STRATEGIES = ("impedance", "force_coordination", "adaptive")
"""``impedance``: fingers go under Cartesian impedance straight to their planned contacts, no
state-function switching, estimation or compensation; ``force_coordination``: the state-function
pre-grasp (each finger stops and holds a small force on touch), no estimation or compensation;
``adaptive``: the whole method, with tactile estimation and hierarchical compensation."""


PLANT_TIME_STEP = 0.002
"""The trial's plant time step, s: twice the scene's default. Three of the paper experiments (the
sphere at (15, -10) mm, the cylinder, the block) gave the same outcomes and estimates within
0.1 mm at 1 and 2 ms, at half the cost."""


@dataclass
class ControllerOptions:
    """The hybrid finger controller: rate, impedance, force loop, touch thresholds and the
    forces of the pre-grasp and the grasp.

    ``grasp_force_scale`` multiplies the planned grasp forces ``F_g,i`` (which already hold twice
    the weight); each is then at least ``min_grasp_force_n`` and at most the fingertip limit.
    ``lead_speed_mm_s`` is the fingers' speed from the open hand to the start of their approach
    lines (touches are detected there too) and back in a retraction, ``approach_speed_mm_s``
    along the lines.
    """

    period_s: float = finger_controller.PERIOD
    stiffness_n_m: float = ControlGains.stiffness
    damping_ns_m: float = ControlGains.damping
    mass_kg: float = ControlGains.mass
    force_ki_1_s: float = ControlGains.force_ki
    on_force_n: float = ControlGains.on_force
    off_force_n: float = ControlGains.off_force
    debounce_samples: int = ControlGains.debounce
    contact_force_n: float = FingerApproach.contact_force
    approach_speed_mm_s: float = FingerApproach.approach_speed * 1000.0
    lead_speed_mm_s: float = FingerApproach.lead_speed * 1000.0
    overtravel_mm: float = FingerApproach.overtravel * 1000.0
    refined_overtravel_mm: float = FingerApproach.refined_overtravel * 1000.0
    grasp_force_scale: float = FingerApproach.grasp_force_scale
    min_grasp_force_n: float = FingerApproach.min_grasp_force
    grasp_time_s: float = ControlGains.grasp_time

    def approach(self, force_floor: float = 0.0) -> FingerApproach:
        """The :class:`FingerApproach` these options give (SI units); no finger holds less than
        ``force_floor`` (N, :meth:`TactileOptions.held_force_floor`)."""
        return FingerApproach(contact_force=self.contact_force_n,
                              min_contact_force=max(FingerApproach.min_contact_force,
                                                    force_floor),
                              approach_speed=self.approach_speed_mm_s / 1000.0,
                              lead_speed=self.lead_speed_mm_s / 1000.0,
                              overtravel=self.overtravel_mm / 1000.0,
                              refined_overtravel=self.refined_overtravel_mm / 1000.0,
                              grasp_force_scale=self.grasp_force_scale,
                              min_grasp_force=self.min_grasp_force_n)

    def gains(self, touch_floor: float = 0.0) -> ControlGains:
        """The :class:`ControlGains` these options give; ``touch_floor`` (N) is the lowest touch
        threshold the sensor allows (:meth:`TactileOptions.threshold`)."""
        return ControlGains(stiffness=self.stiffness_n_m, damping=self.damping_ns_m,
                            mass=self.mass_kg, force_ki=self.force_ki_1_s,
                            on_force=self.on_force_n, off_force=self.off_force_n,
                            debounce=self.debounce_samples, grasp_time=self.grasp_time_s,
                            touch_floor=touch_floor)


@dataclass
class TactileOptions:
    """The fingertip sensor: sample period, touch threshold and Gaussian noise, and the
    joint-encoder noise the estimator's kinematics see.

    ``location_sigma_mm`` moves each reported contact point along the skin, ``force_sigma_n`` is
    added to each reported force of a touching fingertip (a skin below its activation reads
    zero), ``encoder_sigma_rad`` to each joint angle the estimator reads. Each is drawn from its
    own stream, keyed by the scenario's ``seed`` and the sample's (or request's) number, so a
    trial repeats exactly. The defaults are real hardware's: joint angles resolved to about
    0.1 degree (0.0017 rad, the DLR Hand II's potentiometers), contact locations to a
    millimetre, and a skin that detects 0.05 N (a capacitive fingertip skin's figure) read as
    three force-noise sigmas above zero, so sigma 0.015 N. A touch is reported from
    :meth:`threshold` on: ``on_threshold_n``, raised to three force sigmas where the noise
    demands it; a finger's held contact force is at least three sigmas above that
    (:meth:`held_force_floor`), so that its touch stays reported. ``ideal: true`` switches all
    noise off (the golden trajectories run so)."""

    period_s: float = tactile.PERIOD
    on_threshold_n: float = tactile.ON_THRESHOLD
    location_sigma_mm: float = 1.0
    force_sigma_n: float = 0.015
    encoder_sigma_rad: float = 0.002
    ideal: bool = False

    def sigmas(self) -> tuple[float, float, float]:
        """(location m, force N, encoder rad) noise sigmas in effect: zero when ``ideal``."""
        if self.ideal:
            return 0.0, 0.0, 0.0
        return self.location_sigma_mm / 1000.0, self.force_sigma_n, self.encoder_sigma_rad

    def threshold(self) -> float:
        """The normal force (N) from which a touch is reported: ``on_threshold_n``, at least
        :data:`TOUCH_SIGMAS` force sigmas (a noisy reading crosses it by chance under 0.2 % of
        the samples)."""
        return max(self.on_threshold_n, TOUCH_SIGMAS * self.sigmas()[1])

    def held_force_floor(self) -> float:
        """The smallest contact force (N) a touching finger may hold: :data:`TOUCH_SIGMAS`
        force sigmas above :meth:`threshold` (0 for the ideal sensor)."""
        sigma = self.sigmas()[1]
        return self.threshold() + TOUCH_SIGMAS * sigma if sigma else 0.0


TOUCH_SIGMAS = 3.0
"""How many force-noise sigmas a touch threshold sits above zero, and a held contact force above
the threshold."""


@dataclass
class FaultOptions:
    """Faults injected into the simulated hardware and object; the strategy is not told of them.

    ``dead_sensor_fingers``: fingers (of ``thumb, index, middle, ring, little``) whose tactile
    sensor never reports anything (no contact, no force) although the fingertip really touches.
    ``stuck_fingers``: fingers whose actuators hold the open hand whatever the controller
    commands. ``friction_scale``: every contact of the object (fingertips, table) has this many
    times the friction coefficient the object model states (and the planner and the quality
    module assume). ``mass_scale``: the object's real mass and inertia are this many times the
    model's (the planned grasp forces stay those of the model's weight).
    """

    dead_sensor_fingers: list[str] = field(default_factory=list)
    stuck_fingers: list[str] = field(default_factory=list)
    friction_scale: float = 1.0
    mass_scale: float = 1.0


@dataclass(eq=False)
class Scenario(ByPlainData):
    """One grasp trial (see the module docstring)."""

    object: str = "sphere_d72"
    pose_error: PoseErrorConfig = field(default_factory=PoseErrorConfig)
    strategy: str = "adaptive"
    seed: int = 0
    plant: MultibodyPlantConfig = field(default_factory=lambda: plant_config(PLANT_TIME_STEP))
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    controller: ControllerOptions = field(default_factory=ControllerOptions)
    tactile: TactileOptions = field(default_factory=TactileOptions)
    sequence: SequenceOptions = field(default_factory=SequenceOptions)
    faults: FaultOptions = field(default_factory=FaultOptions)

    def scene_config(self) -> SceneConfig:
        """The plant's :class:`SceneConfig` (validated with the rest by :meth:`validate`)."""
        return SceneConfig(object=self.object, pose_error=copy.deepcopy(self.pose_error),
                           plant=copy.deepcopy(self.plant), layout=copy.deepcopy(self.layout))

    def validate(self) -> "Scenario":
        """Check every field; return self, or raise ValueError naming the field and its range."""
        _check_types(plain_data(self), Scenario, "")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {', '.join(STRATEGIES)}, got "
                             f"{self.strategy!r}")
        if not 0 <= self.seed < 2**32:
            raise ValueError(f"seed must be an integer in [0, 2^32), got {self.seed!r}")
        for path, value in _numbers(self):
            low, high, unit = _RANGES.get(path, (0.0, math.inf, ""))
            if not math.isfinite(value) or not low <= value <= high:
                where = f" in [{low:g}, {high:g}]" if math.isfinite(low) else ""
                raise ValueError(f"{path} must be a finite number{where}{unit}, got {value!r}")
        for name in ("dead_sensor_fingers", "stuck_fingers"):
            _check_fingers(f"faults.{name}", getattr(self.faults, name))
        c = self.controller
        if c.off_force_n >= c.on_force_n:
            raise ValueError(f"controller.off_force_n ({c.off_force_n:g} N) must be below "
                             f"controller.on_force_n ({c.on_force_n:g} N)")
        self.scene_config().validated()
        if self.simulator.integration_scheme not in GetIntegrationSchemes():
            raise ValueError(f"simulator.integration_scheme must be one of "
                             f"{', '.join(GetIntegrationSchemes())}, got "
                             f"{self.simulator.integration_scheme!r}")
        try:
            self.controller.gains()
        except ValueError as error:
            raise ValueError(f"controller: {error}") from None
        return self


_RANGES = {
    "pose_error.dx_mm": (-math.inf, math.inf, " mm"),
    "pose_error.dy_mm": (-math.inf, math.inf, " mm"),
    "pose_error.dtheta_deg": (-math.inf, math.inf, " deg"),
    "plant.time_step": (1e-5, 0.005, " s"),
    "plant.penetration_allowance": (1e-6, 0.1, " m"),
    "plant.stiction_tolerance": (1e-6, 0.1, " m/s"),
    "plant.sap_near_rigid_threshold": (0.0, 100.0, ""),
    "layout.table_xyz_mm": (-2000.0, 2000.0, " mm"),
    "layout.object_xy_mm": (-300.0, 300.0, " mm"),
    "layout.object_yaw_deg": (-180.0, 180.0, " deg"),
    "simulator.max_step_size": (1e-6, 1.0, " s"),
    "simulator.accuracy": (1e-12, 1.0, ""),
    "simulator.start_time": (0.0, 0.0, " s"),
    "simulator.target_realtime_rate": (0.0, 1000.0, ""),
    "controller.period_s": (1e-4, 0.02, " s"),
    "controller.stiffness_n_m": (1.0, 1e5, " N/m"),
    "controller.damping_ns_m": (1e-3, 1e4, " N·s/m"),
    "controller.mass_kg": (1e-3, 10.0, " kg"),
    "controller.force_ki_1_s": (1e-3, 1e3, " 1/s"),
    "controller.on_force_n": (1e-3, 5.0, " N"),
    "controller.off_force_n": (1e-4, 5.0, " N"),
    "controller.debounce_samples": (1, 100, ""),
    "controller.contact_force_n": (0.01, 2.0, " N"),
    "controller.approach_speed_mm_s": (0.5, 50.0, " mm/s"),
    "controller.lead_speed_mm_s": (0.5, 100.0, " mm/s"),
    "controller.overtravel_mm": (1.0, 50.0, " mm"),
    "controller.refined_overtravel_mm": (1.0, 50.0, " mm"),
    "controller.grasp_force_scale": (0.1, 10.0, ""),
    "controller.min_grasp_force_n": (0.0, hand.MAX_FINGERTIP_FORCE, " N"),
    "controller.grasp_time_s": (0.01, 5.0, " s"),
    "tactile.period_s": (1e-4, 0.02, " s"),
    "tactile.on_threshold_n": (0.0, 5.0, " N"),
    "tactile.location_sigma_mm": (0.0, 20.0, " mm"),
    "tactile.force_sigma_n": (0.0, 1.0, " N"),
    "tactile.encoder_sigma_rad": (0.0, 0.1, " rad"),
    "sequence.approach_height_mm": (0.0, 300.0, " mm"),
    "sequence.palm_speed_mm_s": (1.0, 500.0, " mm/s"),
    "sequence.shake_speed_mm_s": (1.0, 1000.0, " mm/s"),
    "sequence.lift_mm": (1.0, 300.0, " mm"),
    "sequence.hold_s": (0.0, 60.0, " s"),
    "sequence.shake_mm": (0.0, 100.0, " mm"),
    "sequence.settle_s": (0.0, 5.0, " s"),
    "sequence.grasp_settle_s": (0.0, 10.0, " s"),
    "sequence.max_arm_compensations": (0, 5, ""),
    "sequence.max_search_moves": (0, 5, ""),
    "sequence.max_search_step_mm": (1.0, 50.0, " mm"),
    "sequence.max_pregrasp_push_mm": (0.1, 1000.0, " mm"),
    "faults.friction_scale": (0.05, 1.0, ""),
    "faults.mass_scale": (1.0, 20.0, ""),
}
"""Allowed (low, high, unit) per field; timeouts default to (0.01, 600) s; others [0, inf)."""
for _name in ("approach", "pregrasp", "estimate", "retract", "arm_compensation",
              "grasp", "lift", "shake"):
    _RANGES[f"sequence.{_name}_timeout_s"] = (0.01, 600.0, " s")


def _check_fingers(path: str, names: list[str]) -> None:
    """Raise ValueError unless ``names`` are distinct finger names of ``hand.FINGERS``."""
    for name in names:
        if name not in hand.FINGERS:
            raise ValueError(f"{path} must list fingers of {', '.join(hand.FINGERS)}, got "
                             f"{name!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"{path} names a finger twice: {names!r}")


def _is_number(value, kind) -> bool:
    """Whether ``value`` is of the declared number type ``kind`` (float takes ints; no bools)."""
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if kind is int else isinstance(value, (int, float))


def _numbers(config, prefix: str = ""):
    """(dotted path, value) of every number in a (nested) config whose types
    :func:`_check_types` has passed; lists of numbers give one per item; the seed is left out."""
    for name, kind in config_fields(type(config)).items():
        value = getattr(config, name)
        path = f"{prefix}{name}"
        if config_fields(kind) is not None:
            yield from _numbers(value, path + ".")
        elif kind == list[float]:
            yield from ((path, item) for item in value)
        elif kind in (int, float) and path != "seed":
            yield path, value


def _check_types(data, schema, prefix: str, root: str = "the scenario") -> None:
    """Raise ValueError naming the first key of ``data`` (parsed YAML, or a dataclass as
    ``dataclasses.asdict`` gives it) that ``schema`` (a dataclass) does not have, or whose value is
    not of the field's type; ``root`` names the whole of ``data`` in messages."""
    where = prefix.rstrip(".") or root
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping (dict) of keys to values, got "
                         f"{type(data).__name__} {data!r}")
    known = config_fields(schema)
    for key, value in data.items():
        path = f"{prefix}{key}"
        if key not in known:
            moved = (f" (it moved to layout.{key})" if where == "plant" and key in LAYOUT_FIELDS
                     else "")
            raise ValueError(f"unknown key {path}{moved}; {where} takes {', '.join(known)}")
        kind = known[key]
        if config_fields(kind) is not None:
            _check_types(value, kind, path + ".")
        elif kind == list[float]:
            if not isinstance(value, list) or not all(_is_number(v, float) for v in value):
                raise ValueError(f"{path} must be a list of numbers (float), got "
                                 f"{type(value).__name__} {value!r}")
        elif kind == list[str]:
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ValueError(f"{path} must be a list of names (str), got "
                                 f"{type(value).__name__} {value!r}")
        elif get_origin(kind) is list and is_dataclass(get_args(kind)[0]):
            if not isinstance(value, list):
                raise ValueError(f"{path} must be a list of mappings, got "
                                 f"{type(value).__name__} {value!r}")
            for i, item in enumerate(value):
                _check_types(item, get_args(kind)[0], f"{path}[{i}].")
        elif kind in (int, float) and not _is_number(value, kind):
            what = "an integer (int)" if kind is int else "a number (float)"
            raise ValueError(f"{path} must be {what}, got {type(value).__name__} {value!r}")
        elif kind is bool and not isinstance(value, bool):
            raise ValueError(f"{path} must be true or false (bool), got {type(value).__name__} "
                             f"{value!r}")
        elif kind is str and not isinstance(value, str):
            raise ValueError(f"{path} must be a string (str), got {type(value).__name__} "
                             f"{value!r}")


LAYOUT_FIELDS = ("table_xyz_mm", "object_xy_mm", "object_yaw_deg")
"""Fields a scenario kept under ``plant:`` before ``plant:`` became Drake's MultibodyPlantConfig;
they now live under ``layout:``."""


def upgraded(data: dict) -> dict:
    """A scenario's plain data (a stored trial's, a campaign's) in today's layout: the layout
    fields an older store kept under ``plant:`` move to ``layout:``; nothing else changes."""
    plant = data.get("plant")
    if not isinstance(plant, dict) or not any(name in plant for name in LAYOUT_FIELDS):
        return data
    data = dict(data, plant={k: v for k, v in plant.items() if k not in LAYOUT_FIELDS})
    data["layout"] = {**{k: plant[k] for k in LAYOUT_FIELDS if k in plant},
                      **data.get("layout", {})}
    return data


def scenario_from_data(data: dict) -> Scenario:
    """The validated :class:`Scenario` of plain data (:func:`plain_data` of one, as a store or a
    trial task keeps it; an older store's layout is :func:`upgraded`)."""
    return from_plain_data(Scenario, upgraded(data)).validate()


def load_scenario(path: str | Path) -> Scenario:
    """A validated :class:`Scenario` from a YAML file (an empty file gives the defaults). A file
    may start from another one: ``base: other.yaml`` (relative to the file) takes that file's
    scenario as the defaults its own keys override (``yaml_load_typed`` with ``defaults=``;
    sections merge key by key, lists are replaced whole). Raises ValueError naming the file and
    the field for a missing or unreadable file, malformed YAML, an unknown key, a wrong type, a
    value out of range or a circle of bases."""
    scenario, chain = _read_scenario(Path(path), ())
    try:
        return scenario.validate()
    except ValueError as error:
        raise ValueError(f"scenario file {chain}: {error}") from None


def _read_scenario(path: Path, seen: tuple[Path, ...]) -> tuple[Scenario, str]:
    """The (unvalidated) scenario of ``path`` over its bases, and the files named for messages."""
    from pydrake.common.yaml import yaml_load_typed

    name = repr(str(path)) if not seen else f"{str(path)!r} (the base of {str(seen[-1])!r})"
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise ValueError(f"scenario file {name} {what}")
    if path.resolve() in seen:
        raise ValueError(f"scenario file {name}: its bases run in a circle")
    try:
        text = path.read_text(encoding="utf-8")
        data = yaml.safe_load(text) if text.strip() else {}
        base = data.pop("base", None) if isinstance(data, dict) else None
        if base is not None and not isinstance(base, str):
            raise ValueError(f"base must be a file name (str), got {type(base).__name__} "
                             f"{base!r}")
        _check_types(data, Scenario, "")
    except (ValueError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise ValueError(f"scenario file {name}: {_first_line(error)}") from None
    defaults = Scenario()
    if base is not None:
        defaults, _ = _read_scenario(path.parent / base, seen + (path.resolve(),))
    try:
        scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(data),
                                   defaults=defaults) if data else defaults
    except (RuntimeError, ValueError, TypeError, AssertionError) as error:
        raise ValueError(f"scenario file {name}: {_first_line(error)}") from None
    return scenario, name


def _first_line(error: Exception) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__
