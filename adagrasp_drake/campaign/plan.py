"""A success-rate campaign: which trials to run, each one's pose error and seed.

A :class:`CampaignConfig` (typed YAML, ``diagrams/campaign_paper.yaml``) names the objects, the
pose-error ranges, the trials per cell and the strategies. :func:`plan_trials` expands it into
one :class:`TrialSpec` per (object, range, trial, strategy): the pose error of trial ``k`` of an
(object, range) cell is drawn from a generator seeded by (campaign seed, object, range, ``k``)
alone, so every strategy meets the same errors and a trial is the same however many others run,
in whatever order, on whichever machine.

Pose errors: the shift ``Δp`` uniform in the range's ``[shift_min_mm, shift_max_mm]``, its
direction uniform in [0, 360) deg; non-rotating bodies also turn by ``Δθ`` uniform in
``±angle_max_deg``, clipped to the body's symmetry half-period. An error that puts the object
inside the open hand where a trial starts (the kinematic grasp's
:meth:`~adagrasp_drake.grasp.kinematic_grasp.GraspSimulator.start_overlap`, deeper than
:data:`START_OVERLAP_M`) is redrawn, since no strategy could act on it; each trial records how
many were redrawn before its own. With no ``ranges`` given, each
object gets three from its compensation rule (``diagrams/compensation.yaml``): ``small``
``[0, ε1]``, ``medium`` ``(ε1, ε2]``, ``large`` ``(ε2, 50]`` mm, turns up to ``θε`` in the first
two and to the symmetry limit in the last.

No ``from __future__ import annotations`` here: ``yaml_load_typed`` needs the real types.
"""

import hashlib
import json
import math
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from adagrasp_drake import objects
from adagrasp_drake.grasp.compensation import rule_for
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError
from adagrasp_drake.sim.config_data import from_plain_data, plain_data
from adagrasp_drake.sim.scenario import STRATEGIES, Scenario, _check_types, _first_line, upgraded
from adagrasp_drake.sim.scene import PoseErrorConfig

PAPER_OBJECTS = (
    "sphere_d50", "sphere_d60", "sphere_d72", "sphere_d80",
    "cylinder_d35_h150", "cylinder_d40_h200", "cylinder_d50_h120", "cylinder_d60_h80",
    "cuboid_30x45x90", "cuboid_50x50x100", "cuboid_60x80x70", "block_31x62x100",
    "cone_d60_h100", "frustum_d40_d70_h90", "frustum_d60_d30_h100",
)
"""The default 15 objects: four spheres, four cylinders, four cuboids, three cones/frustums."""

PER_TRIAL = ("object", "pose_error", "strategy", "seed")
"""Scenario fields the campaign sets for each trial; the base ``scenario`` may not set them."""

MAX_SHIFT_MM = MAX_SHIFT * 1000.0
START_OVERLAP_M = 0.0005
"""How deep (m) the open hand may reach into the object at a trial's start before the drawn error
is redrawn: half the trial's own ``adagrasp_drake.sim.trial.START_OVERLAP`` (1 mm), since the
kinematic capsules under-reach the simulated ones by up to 0.3 mm (a Φ50 x 120 cylinder the
kinematics put 0.99 mm into the thumb overlapped it by 1.2 mm in the trial)."""
MAX_REDRAWS = 1000


@dataclass
class ErrorRange:
    """A named band of shift magnitudes (mm) and the largest turn (deg, non-rotating bodies)."""

    name: str = ""
    shift_min_mm: float = 0.0
    shift_max_mm: float = 0.0
    angle_max_deg: float = 0.0


@dataclass
class CampaignConfig:
    """A campaign (see the module docstring). ``trial_time_limit_s`` is the wall-clock limit of
    one trial; past it the trial is stopped and recorded as ``timeout``. ``scenario`` is the base
    of every trial (controller, tactile, sequence, plant options)."""

    objects: list[str] = field(default_factory=lambda: list(PAPER_OBJECTS))
    strategies: list[str] = field(default_factory=lambda: ["force_coordination", "adaptive"])
    trials_per_cell: int = 6
    seed: int = 0
    ranges: list[ErrorRange] = field(default_factory=list)
    trial_time_limit_s: float = 900.0
    scenario: Scenario = field(default_factory=Scenario)

    def validate(self) -> "CampaignConfig":
        """Check every field; return self, or raise ValueError naming the field and its range."""
        if not self.objects:
            raise ValueError("objects must name at least one object")
        for i, name in enumerate(self.objects):
            try:
                objects.get(name)
                rule_for(name)
            except ValueError as error:
                raise ValueError(f"objects[{i}]: {error}") from None
        if len(set(self.objects)) != len(self.objects):
            raise ValueError(f"objects must not repeat a name, got {self.objects}")
        if not self.strategies:
            raise ValueError(f"strategies must name at least one of {', '.join(STRATEGIES)}")
        for i, name in enumerate(self.strategies):
            if name not in STRATEGIES:
                raise ValueError(f"strategies[{i}] must be one of {', '.join(STRATEGIES)}, "
                                 f"got {name!r}")
        if len(set(self.strategies)) != len(self.strategies):
            raise ValueError(f"strategies must not repeat a name, got {self.strategies}")
        if not 1 <= self.trials_per_cell <= 1000:
            raise ValueError(f"trials_per_cell must be an integer in [1, 1000], got "
                             f"{self.trials_per_cell!r}")
        if not 0 <= self.seed < 2**32:
            raise ValueError(f"seed must be an integer in [0, 2^32), got {self.seed!r}")
        if not (math.isfinite(self.trial_time_limit_s) and 1.0 <= self.trial_time_limit_s <= 86400):
            raise ValueError(f"trial_time_limit_s must be a number in [1, 86400] s, got "
                             f"{self.trial_time_limit_s!r}")
        names = [r.name for r in self.ranges]
        for i, r in enumerate(self.ranges):
            _check_range(r, f"ranges[{i}]")
        if len(set(names)) != len(names):
            raise ValueError(f"ranges must have distinct names, got {names}")
        try:
            self.scenario.validate()
        except ValueError as error:
            raise ValueError(f"scenario: {error}") from None
        return self

    def to_json(self) -> str:
        """The whole configuration as canonical JSON (what a results store records, and what
        :func:`config_from_json` reads back)."""
        return json.dumps(plain_data(self), sort_keys=True, separators=(",", ":"))

    def digest(self) -> str:
        """A hash of :meth:`to_json`: a results store holds one campaign."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]


def _check_range(r: ErrorRange, where: str) -> None:
    if not r.name or not r.name.replace("_", "").replace("-", "").isalnum():
        raise ValueError(f"{where}.name must be a non-empty word (letters, digits, _ or -), "
                         f"got {r.name!r}")
    for key in ("shift_min_mm", "shift_max_mm"):
        value = getattr(r, key)
        if not (math.isfinite(value) and 0.0 <= value <= MAX_SHIFT_MM):
            raise ValueError(f"{where}.{key} must be a number in [0, {MAX_SHIFT_MM:g}] mm (the "
                             f"workspace), got {value!r}")
    if r.shift_min_mm > r.shift_max_mm:
        raise ValueError(f"{where} is empty: shift_min_mm = {r.shift_min_mm:g} exceeds "
                         f"shift_max_mm = {r.shift_max_mm:g}")
    if not (math.isfinite(r.angle_max_deg) and 0.0 <= r.angle_max_deg <= 180.0):
        raise ValueError(f"{where}.angle_max_deg must be a number in [0, 180] deg, got "
                         f"{r.angle_max_deg!r}")


def load_campaign(path: str | Path) -> CampaignConfig:
    """A validated :class:`CampaignConfig` from YAML. Raises ValueError naming the file and the
    field for a missing file, malformed YAML, an unknown key, a wrong type or a bad value."""
    from pydrake.common.yaml import yaml_load_typed

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"campaign file {str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8")
        data = yaml.safe_load(text) if text.strip() else {}
        _check_campaign_types(data)
        config = yaml_load_typed(schema=CampaignConfig, data=text) if data else CampaignConfig()
        return config.validate()
    except (RuntimeError, ValueError, TypeError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise ValueError(f"campaign file {str(path)!r}: {_first_line(error)}") from None


def config_from_json(text: str) -> CampaignConfig:
    """The :class:`CampaignConfig` a results store recorded (:meth:`CampaignConfig.to_json`; an
    older store's scenario layout is :func:`~adagrasp_drake.sim.scenario.upgraded`)."""
    data = json.loads(text)
    if isinstance(data.get("scenario"), dict):
        data["scenario"] = upgraded(data["scenario"])
    return from_plain_data(CampaignConfig, data)


def _check_campaign_types(data) -> None:
    """The file's keys and types, before the typed loader (whose messages name no field), and no
    per-trial scenario field in the base scenario."""
    _check_types(data, CampaignConfig, "", root="the campaign")
    for name in PER_TRIAL:
        if name in data.get("scenario", {}):
            raise ValueError(f"scenario.{name} is set per trial by the campaign; remove it (set "
                             f"objects, ranges, strategies, seed instead)")


def object_ranges(name: str, config: CampaignConfig) -> list[ErrorRange]:
    """The pose-error ranges of object ``name``: the configured ones, else its rule's three."""
    if config.ranges:
        return list(config.ranges)
    rule = rule_for(name)
    obj = objects.get(name)
    theta = 0.0 if obj.rotating else min(rule.theta_eps_deg or 0.0, math.degrees(obj.max_dtheta))
    full = 0.0 if obj.rotating else math.degrees(obj.max_dtheta)
    eps1, eps2 = min(rule.eps1_mm, MAX_SHIFT_MM), min(rule.eps2_mm, MAX_SHIFT_MM)
    return [ErrorRange("small", 0.0, eps1, theta), ErrorRange("medium", eps1, eps2, theta),
            ErrorRange("large", eps2, MAX_SHIFT_MM, full)]


@dataclass(frozen=True)
class TrialSpec:
    """One planned trial: its key in the results store and its whole scenario."""

    key: str
    object: str
    error_range: str
    index: int
    strategy: str
    scenario: Scenario
    redraws: int = 0


def draw_error(config: CampaignConfig, name: str, band: ErrorRange, index: int,
               attempt: int = 0) -> tuple[PoseErrorConfig, int]:
    """Trial ``index``'s pose error (mm, deg) in ``band`` for object ``name``, and its scenario
    seed: a function of (campaign seed, object, range, index, ``attempt``) only (the first
    attempt's is that of a campaign planned before redraws existed)."""
    entropy = [config.seed, zlib.crc32(name.encode()), zlib.crc32(band.name.encode()), index]
    entropy += [attempt] if attempt else []
    rng = np.random.default_rng(np.random.SeedSequence(entropy))
    shift = rng.uniform(band.shift_min_mm, band.shift_max_mm)
    heading = rng.uniform(0.0, 2.0 * math.pi)
    turn = rng.uniform(-1.0, 1.0)
    seed = int(rng.integers(0, 2**32))
    obj = objects.get(name)
    limit = 0.0 if obj.rotating else min(band.angle_max_deg, math.degrees(obj.max_dtheta))
    dx = float(np.clip(round(shift * math.cos(heading), 3), -MAX_SHIFT_MM, MAX_SHIFT_MM)) + 0.0
    dy = float(np.clip(round(shift * math.sin(heading), 3), -MAX_SHIFT_MM, MAX_SHIFT_MM)) + 0.0
    return PoseErrorConfig(dx_mm=dx, dy_mm=dy, dtheta_deg=round(turn * limit, 3) + 0.0), seed


def _drawn_clear(config: CampaignConfig, name: str, band: ErrorRange, index: int,
                 simulator: GraspSimulator) -> tuple[PoseErrorConfig, int, int]:
    """:func:`draw_error` redrawn until the object stands clear of the open hand at the start:
    the error, its seed and how many draws were rejected. Raises ValueError after
    :data:`MAX_REDRAWS`."""
    for attempt in range(MAX_REDRAWS):
        error, seed = draw_error(config, name, band, index, attempt)
        true = PoseError.from_user(error.dx_mm, error.dy_mm, error.dtheta_deg)
        if not simulator.start_overlap(true, START_OVERLAP_M):
            return error, seed, attempt
    raise ValueError(f"ranges: {name} in {band.name!r}: {MAX_REDRAWS} drawn errors all put the "
                     "object inside the open hand; narrow the range")


def plan_trials(config: CampaignConfig) -> list[TrialSpec]:
    """Every trial of the campaign, in a fixed order (object, range, trial, strategy)."""
    specs = []
    for name in config.objects:
        simulator = GraspSimulator(objects.get(name), planned_grasp(name),
                                   descent=config.scenario.sequence.approach_height_mm / 1000.0)
        for band in object_ranges(name, config):
            for index in range(config.trials_per_cell):
                error, seed, redraws = _drawn_clear(config, name, band, index, simulator)
                for strategy in config.strategies:
                    scenario = replace(config.scenario, object=name, pose_error=error,
                                       strategy=strategy, seed=seed)
                    specs.append(TrialSpec(f"{name}/{band.name}/{index}/{strategy}", name,
                                           band.name, index, strategy, scenario, redraws))
    return specs
