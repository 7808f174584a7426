"""The DLR/HIT-Hand-II-like hand: its numbers in one place, and the SDFormat text made from them.

The hand has five identical fingers (abduction, proximal, middle and distal joints; the distal joint
follows the middle one 1:1 through ``drake:mimic``), so the model file ``models/hand/hand.sdf`` is
written by :func:`write_model_file` from the constants below rather than by hand; the kinematics
module reads the same constants. ``models/hand/README.md`` gives the provenance of each number.

Finger base frame B (``{finger}_base`` in the SDF): origin at the common origin of the abduction and
proximal axes, +z along the stretched finger, +x the side it flexes towards, +y = z × x. The
abduction joint turns about +x_B, the three flexion joints about +y of their links (positive angles
curl the finger towards +x_B).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from adagrasp_drake.objects.materials import FINGERTIP_MU

FINGERS = ("thumb", "index", "middle", "ring", "little")
"""Finger names, in the order used for every per-finger vector in the project."""

PROXIMAL_LENGTH = 0.055
"""Proximal axis to middle axis, m."""
MIDDLE_LENGTH = 0.025
"""Middle axis to distal axis, m."""
DISTAL_LENGTH = 0.025
"""Distal axis to the fingertip centre (centre of the rounded tip), m."""
FINGERTIP_RADIUS = 0.010
"""Radius of the rounded fingertip; the tip surface ends 35 mm past the distal axis, m."""
LINK_RADIUS = 0.0095
"""Radius of the proximal and middle link capsules, m."""

ABDUCTION_LIMITS = (math.radians(-15.0), math.radians(15.0))
PROXIMAL_LIMITS = (0.0, math.radians(85.0))
MIDDLE_LIMITS = (0.0, math.radians(65.0))
"""Joint limits, rad. The distal joint shares the middle joint's limits (coupled 1:1)."""

SEGMENT_MASSES = (0.0176, 0.0232, 0.0158, 0.0137)
"""Knuckle (after abduction), proximal, middle and distal segment masses, kg."""
PALM_MASS = 1.15
"""kg; with the fingers the hand weighs about 1.5 kg."""

MAX_FINGERTIP_FORCE = 10.0
"""The fingertip force limit of the hand, N."""

FINGER_EFFORT = (1.15, 1.15, 0.6)
"""Effort limits of the abduction, proximal and middle actuators of a finger, N·m."""
FINGER_GAINS = ((10.0, 0.2), (10.0, 0.2), (5.0, 0.14))
"""Implicit PD gains (p in N·m/rad, d in N·m·s/rad) of the same three actuators."""
THUMB_STRENGTH = 4.0
"""The thumb's actuators have this many times the effort limit and stiffness of a finger's."""
ROTOR_INERTIA = 1.0e-7
GEAR_RATIO = 100.0
"""Reflected rotor inertia of a finger joint = ROTOR_INERTIA * GEAR_RATIO**2 = 1e-3 kg·m²."""
JOINT_DAMPING = 0.01
"""Viscous joint damping, N·m·s/rad."""

FINGERTIP_MODULUS = 2.0e6
LINK_MODULUS = 2.0e6
PALM_MODULUS = 1.0e6
"""Hydroelastic moduli of the compliant hand geometries, Pa."""
FINGERTIP_RESOLUTION = 0.004
LINK_RESOLUTION = 0.006
PALM_RESOLUTION = 0.02
"""Mesh resolution hints, m."""
HAND_DISSIPATION = 5.0
"""Hunt-Crossley dissipation of the hand geometries, s/m."""

PALM_BOX = ((0.0, -0.003, 0.045), (0.040, 0.100, 0.090))
"""Palm block: centre and size in the palm frame P, m."""
THUMB_MOUNT_BOX = ((0.041, 0.044, 0.072), (0.042, 0.030, 0.030))
"""Block carrying the thumb base out of the palm: centre and size in P, m."""


def _finger_base_rotation(splay_deg: float) -> RotationMatrix:
    """B of a long finger: the palm frame leaned by ``splay_deg`` towards +y_P about +x_P."""
    return RotationMatrix.MakeXRotation(-math.radians(splay_deg))


def _thumb_base_rotation() -> RotationMatrix:
    """B of the thumb, from the published URDF's base rotation rpy (0.226, -1.084, 0.411).

    That rotation's x-axis is the thumb's stretched direction (our +z_B) and its z-axis the
    direction the thumb flexes, back towards the palm side the fingers curl to (our +x_B), so the
    thumb opposes the fingers.
    """
    R = RollPitchYaw(0.226, -1.084, 0.411).ToRotationMatrix().matrix()
    return RotationMatrix(np.column_stack([R[:, 2], -R[:, 1], R[:, 0]]))


FINGER_BASES: dict[str, RigidTransform] = {
    "thumb": RigidTransform(_thumb_base_rotation(), [0.0622, 0.0444, 0.0787]),
    "index": RigidTransform(_finger_base_rotation(5.0), [-0.0025, 0.0368, 0.1078]),
    "middle": RigidTransform(_finger_base_rotation(0.0), [-0.0037, 0.0100, 0.1178]),
    "ring": RigidTransform(_finger_base_rotation(-5.0), [0.0000, -0.0168, 0.1126]),
    "little": RigidTransform(_finger_base_rotation(-10.0), [0.0010, -0.0434, 0.0936]),
}
"""X_PB: each finger's base frame B in the palm frame P."""


@dataclass(frozen=True)
class FingerNames:
    """The SDF names of one finger's joints, bodies and frames."""

    finger: str

    @property
    def joints(self) -> tuple[str, str, str, str]:
        """Abduction, proximal, middle and distal joint names."""
        f = self.finger
        return (f"{f}_abduction", f"{f}_proximal", f"{f}_middle", f"{f}_distal")

    @property
    def actuated_joints(self) -> tuple[str, str, str]:
        """The three joints with an actuator (the distal joint follows the middle one)."""
        return self.joints[:3]

    @property
    def bodies(self) -> tuple[str, str, str, str]:
        """Knuckle, proximal, middle and fingertip (distal segment) body names."""
        f = self.finger
        return (f"{f}_knuckle", f"{f}_proximal_link", f"{f}_middle_link", f"{f}_fingertip")

    @property
    def fingertip_body(self) -> str:
        return self.bodies[3]

    @property
    def base_frame(self) -> str:
        return f"{self.finger}_base"

    @property
    def tip_frame(self) -> str:
        """Frame at the centre of the rounded fingertip, axes those of the fingertip body."""
        return f"{self.finger}_tip"

    @property
    def fingertip_geometry(self) -> str:
        return f"{self.finger}_fingertip_collision"


# --- SDF writing -----------------------------------------------------------------------------


def _fmt(x: float) -> str:
    return f"{x:.9g}"


def _vec(v) -> str:
    return " ".join(_fmt(float(x)) for x in v)


def _pose(X: RigidTransform) -> str:
    return _vec(list(X.translation()) + list(RollPitchYaw(X.rotation()).vector()))


def _box_inertia(mass: float, size) -> tuple[float, float, float]:
    a, b, c = size
    return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)


def _rod_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Solid cylinder along z about its centre: (Ixx, Iyy, Izz)."""
    transverse = mass * (3 * radius * radius + length * length) / 12
    return (transverse, transverse, mass * radius * radius / 2)


def _inertial(mass: float, com, inertia) -> str:
    ixx, iyy, izz = inertia
    return (
        f"      <inertial>\n        <pose>{_vec(com)} 0 0 0</pose>\n"
        f"        <mass>{_fmt(mass)}</mass>\n"
        f"        <inertia><ixx>{_fmt(ixx)}</ixx><iyy>{_fmt(iyy)}</iyy><izz>{_fmt(izz)}</izz>"
        "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>\n      </inertial>\n"
    )


def _proximity(modulus: float, resolution: float) -> str:
    return (
        "        <drake:proximity_properties>\n"
        "          <drake:compliant_hydroelastic/>\n"
        f"          <drake:hydroelastic_modulus>{_fmt(modulus)}</drake:hydroelastic_modulus>\n"
        f"          <drake:mesh_resolution_hint>{_fmt(resolution)}</drake:mesh_resolution_hint>\n"
        f"          <drake:hunt_crossley_dissipation>{_fmt(HAND_DISSIPATION)}"
        "</drake:hunt_crossley_dissipation>\n"
        f"          <drake:mu_dynamic>{_fmt(FINGERTIP_MU)}</drake:mu_dynamic>\n"
        f"          <drake:mu_static>{_fmt(FINGERTIP_MU)}</drake:mu_static>\n"
        "        </drake:proximity_properties>\n"
    )


_FINGER_COLOR = "0.25 0.27 0.30 1"
_PALM_COLOR = "0.35 0.37 0.40 1"
_TIP_COLOR = "0.15 0.45 0.85 1"


def _capsule(kind: str, name: str, center, radius: float, length: float, color: str) -> str:
    block = (
        f'      <{kind} name="{name}">\n        <pose>{_vec(center)} 0 0 0</pose>\n'
        f"        <geometry><capsule><radius>{_fmt(radius)}</radius>"
        f"<length>{_fmt(length)}</length></capsule></geometry>\n"
    )
    if kind == "visual":
        return block + f"        <material><diffuse>{color}</diffuse></material>\n      </visual>\n"
    return block


def _box(kind: str, name: str, center, size, color: str, props: str = "") -> str:
    block = (
        f'      <{kind} name="{name}">\n        <pose>{_vec(center)} 0 0 0</pose>\n'
        f"        <geometry><box><size>{_vec(size)}</size></box></geometry>\n"
    )
    if kind == "visual":
        return block + f"        <material><diffuse>{color}</diffuse></material>\n      </visual>\n"
    return block + props + "      </collision>\n"


def _joint(name: str, parent: str, child: str, axis: str, limits, effort: float,
           gains: tuple[float, float] | None, mimic: str | None = None) -> str:
    lower, upper = limits
    text = (
        f'    <joint name="{name}" type="revolute">\n      <parent>{parent}</parent>\n'
        f"      <child>{child}</child>\n      <axis>\n        <xyz>{axis}</xyz>\n"
        f"        <limit><lower>{_fmt(lower)}</lower><upper>{_fmt(upper)}</upper>"
        f"<effort>{_fmt(effort)}</effort><velocity>6</velocity></limit>\n"
        f"        <dynamics><damping>{_fmt(JOINT_DAMPING)}</damping></dynamics>\n      </axis>\n"
    )
    if gains is not None:
        text += (
            f'      <drake:controller_gains p="{_fmt(gains[0])}" d="{_fmt(gains[1])}"/>\n'
            f"      <drake:rotor_inertia>{_fmt(ROTOR_INERTIA)}</drake:rotor_inertia>\n"
            f"      <drake:gear_ratio>{_fmt(GEAR_RATIO)}</drake:gear_ratio>\n"
        )
    if mimic is not None:
        text += f'      <drake:mimic joint="{mimic}" multiplier="1" offset="0"/>\n'
    return text + "    </joint>\n"


def _link(name: str, pose_relative_to: str, z: float, body: str) -> str:
    return (
        f'    <link name="{name}">\n'
        f'      <pose relative_to="{pose_relative_to}">0 0 {_fmt(z)} 0 0 0</pose>\n'
        + body + "    </link>\n"
    )


def _finger_sdf(finger: str) -> str:
    names = FingerNames(finger)
    knuckle, proximal, middle, tip = names.bodies
    strength = THUMB_STRENGTH if finger == "thumb" else 1.0
    efforts = [e * strength for e in FINGER_EFFORT]
    gains = [(p * strength, d * math.sqrt(strength)) for p, d in FINGER_GAINS]
    m_knuckle, m_proximal, m_middle, m_tip = SEGMENT_MASSES
    r = LINK_RADIUS

    def segment(name, parent, z, mass, length, radius, color, collision, modulus, resolution):
        centre = (0, 0, length / 2)
        return _link(name, parent, z,
                     _inertial(mass, centre, _rod_inertia(mass, radius, length))
                     + _capsule("visual", "visual", centre, radius, length, color)
                     + _capsule("collision", collision, centre, radius, length, "")
                     + _proximity(modulus, resolution) + "      </collision>\n")

    text = f'    <frame name="{names.base_frame}" attached_to="palm">\n'
    text += f"      <pose>{_pose(FINGER_BASES[finger])}</pose>\n    </frame>\n"
    text += _link(knuckle, names.base_frame, 0.0,
                  _inertial(m_knuckle, (0, 0, 0), _rod_inertia(m_knuckle, 0.012, 0.024))
                  + '      <visual name="visual">\n'
                  f"        <geometry><sphere><radius>0.012</radius></sphere></geometry>\n"
                  f"        <material><diffuse>{_PALM_COLOR}</diffuse></material>\n"
                  "      </visual>\n")
    text += segment(proximal, knuckle, 0.0, m_proximal, PROXIMAL_LENGTH, r, _FINGER_COLOR,
                    "collision", LINK_MODULUS, LINK_RESOLUTION)
    text += segment(middle, proximal, PROXIMAL_LENGTH, m_middle, MIDDLE_LENGTH, r, _FINGER_COLOR,
                    "collision", LINK_MODULUS, LINK_RESOLUTION)
    text += segment(tip, middle, MIDDLE_LENGTH, m_tip, DISTAL_LENGTH, FINGERTIP_RADIUS, _TIP_COLOR,
                    names.fingertip_geometry, FINGERTIP_MODULUS, FINGERTIP_RESOLUTION)
    text += f'    <frame name="{names.tip_frame}" attached_to="{tip}">\n'
    text += f"      <pose>0 0 {_fmt(DISTAL_LENGTH)} 0 0 0</pose>\n    </frame>\n"
    j_abd, j_prox, j_mid, j_dist = names.joints
    text += _joint(j_abd, "palm", knuckle, "1 0 0", ABDUCTION_LIMITS, efforts[0], gains[0])
    text += _joint(j_prox, knuckle, proximal, "0 1 0", PROXIMAL_LIMITS, efforts[1], gains[1])
    text += _joint(j_mid, proximal, middle, "0 1 0", MIDDLE_LIMITS, efforts[2], gains[2])
    text += _joint(j_dist, middle, tip, "0 1 0", MIDDLE_LIMITS, 0.0, None, mimic=j_mid)
    return text


def sdf() -> str:
    """The SDFormat 1.9 text of the hand model (model ``hand``, palm frame ``palm_flange``)."""
    (c_palm, s_palm), (c_mount, s_mount) = PALM_BOX, THUMB_MOUNT_BOX
    palm_props = _proximity(PALM_MODULUS, PALM_RESOLUTION)
    palm = (
        '    <link name="palm">\n'
        + _inertial(PALM_MASS, c_palm, _box_inertia(PALM_MASS, s_palm))
        + _box("visual", "palm_visual", c_palm, s_palm, _PALM_COLOR)
        + _box("visual", "thumb_mount_visual", c_mount, s_mount, _PALM_COLOR)
        + _box("collision", "palm_collision", c_palm, s_palm, "", palm_props)
        + _box("collision", "thumb_mount_collision", c_mount, s_mount, "", palm_props)
        + "    </link>\n"
        '    <frame name="palm_flange" attached_to="palm">\n'
        "      <pose>0 0 0 0 0 0</pose>\n    </frame>\n"
    )
    members = ["palm"] + [b for f in FINGERS for b in FingerNames(f).bodies]
    group = '    <drake:collision_filter_group name="hand_self">\n'
    group += "".join(f"      <drake:member>{m}</drake:member>\n" for m in members)
    group += "      <drake:ignored_collision_filter_group>hand_self"
    group += "</drake:ignored_collision_filter_group>\n    </drake:collision_filter_group>\n"
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by adagrasp_drake.robot.hand.write_model_file(); edit robot/hand.py, "
        "not this file. -->\n"
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
        '  <model name="hand">\n'
        + palm
        + "".join(_finger_sdf(f) for f in FINGERS)
        + group
        + "  </model>\n</sdf>\n"
    )


def write_model_file(path: str | Path) -> Path:
    """Write :func:`sdf` to ``path`` (normally ``models/hand/hand.sdf``) and return the path."""
    path = Path(path)
    path.write_text(sdf())
    return path


if __name__ == "__main__":
    import sys

    from adagrasp_drake.paths import models_dir

    target = sys.argv[1] if len(sys.argv) > 1 else models_dir() / "hand" / "hand.sdf"
    print(write_model_file(target))
