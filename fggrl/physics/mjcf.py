"""The MJCF of a hexapod, generated from the hardware spec and its ``[physics]`` table.

A free-floating box body with its centre of mass at the body frame's origin (the model's centre of
gravity, section 2), six legs of three hinge joints each (coxa yaw, femur pitch, tibia pitch; the
spec's mounts, links and limits, the angle conventions of fggrl.hardware.kinematics), one position
actuator per joint (the servo: its torque clamped at the stall torque, and the motor's back-EMF line
as the joint's damping, stall torque / no-load speed, so a joint never turns faster than the
datasheet's no-load speed), a ball foot at each tibia's end, and a floor. The robot's geoms touch the
floor, never each other. Contacts are condim 3 (sliding friction only: no torsional or rolling
coefficient is written, since condim 3 ignores them), and a foot's contact uses the foot's friction
(geom priority), so a randomised robot's drawn friction is the friction MuJoCo applies.

The robot senses as the paper's robot does: the body's switches (``[physics.switches]``) are the
rollers of levers beneath the body (the lever drawn, touching nothing; the roller a rigid sphere whose
lowest point hangs ``reach_cm`` below the underside), each inside a site with a ``<touch>`` sensor (``switchN``, N = 1.. in the order of
the hardware spec's inputs); each foot has a touch sensor too (``footN``), for the lifted-foot rule.
A ``Variation`` (fggrl.physics.variation) builds the robot as drawn within the spec's tolerances: its
link lengths, masses, friction and floor slope (gravity turned); its servo offsets and backlash are
the controller's (fggrl.physics.robot).

World frame: the floor is z = 0; at rest the hips are ``standing height + foot radius`` above it, so a
foot whose centre is at the serial robot's ground target (z = -standing height in the body frame)
touches the floor.
"""

from __future__ import annotations

from fggrl.hardware.spec import JOINTS, Hardware
from fggrl.physics.spec import Physics
from fggrl.physics.variation import NOMINAL, Variation

CM = 0.01
LINK_RADIUS_M = 0.004  # capsule radius of the drawn links: touches only matter for a robot lying down
ROBOT, FLOOR = 2, 1  # contype bits: robot geoms collide with the floor and not with each other
# MuJoCo combines two geoms' friction by taking the larger, unless one geom has the higher priority: then its own
# is used. The feet have it, so a foot's drawn friction is the contact's, whatever the floor's.
FOOT_PRIORITY = 1
SITE_MARGIN = 1.05  # a touch sensor's site encloses its geom: contacts on the geom's surface fall within it


def joint_name(leg: int, joint: str) -> str:
    return f"leg{leg}_{joint}"


def hip_height_m(hw: Hardware, phys: Physics) -> float:
    """Height of the hip plane above the floor when the feet stand on their ground targets."""
    return hw.standing_height_cm * CM + phys.foot_radius_m


def _f(*xs: float) -> str:
    return " ".join(f"{x:.9g}" for x in xs)


def servo_gains(phys: Physics, var: Variation, leg: int, k: int) -> tuple[float, float, float]:
    """(kp, kv, stall torque) of joint ``k`` of ``leg``'s servo on robot ``var``: its battery's torque and speed
    (fggrl.physics.spec.Physics.servo_at), its gain's scatter."""
    torque, speed = phys.servo_at(var.battery_v)
    return torque / phys.saturation_rad * var.gain_scale[leg - 1][k], torque / speed, torque


def _leg(hw: Hardware, phys: Physics, number: int, var: Variation) -> str:
    lh = hw.leg(number)
    kv = [servo_gains(phys, var, number, k)[1] for k in range(3)]
    mc, mf, mt = (m * k for m, k in zip(phys.link_masses_kg, var.mass_scale[1 + 3 * (number - 1):4 + 3 * (number - 1)]))
    (cl, ch), (fl, fh), (tl, th) = lh.limits
    c, f, t = lh.coxa_cm * CM, lh.femur_cm * CM, lh.tibia_cm * CM
    r = LINK_RADIUS_M
    names = {j: joint_name(number, j) for j in JOINTS}
    return f"""
      <body name="{names['coxa']}" pos="{_f(*(x * CM for x in lh.mount))}" euler="0 0 {lh.yaw:.12g}">
        <joint name="{names['coxa']}" axis="0 0 1" range="{_f(cl, ch)}" damping="{kv[0]:.9g}"/>
        <geom type="capsule" fromto="0 0 0 {_f(c)} 0 0" size="{r}" mass="{mc}"/>
        <body name="{names['femur']}" pos="{_f(c)} 0 0">
          <joint name="{names['femur']}" axis="0 -1 0" range="{_f(fl, fh)}" damping="{kv[1]:.9g}"/>
          <geom type="capsule" fromto="0 0 0 {_f(f)} 0 0" size="{r}" mass="{mf}"/>
          <body name="{names['tibia']}" pos="{_f(f)} 0 0">
            <joint name="{names['tibia']}" axis="0 -1 0" range="{_f(tl, th)}" damping="{kv[2]:.9g}"/>
            <geom type="capsule" fromto="0 0 0 {_f(t)} 0 0" size="{r}" mass="{mt}"/>
            <geom name="foot{number}" type="sphere" pos="{_f(t)} 0 0" size="{_f(phys.foot_radius_m)}" mass="0"
                  priority="{FOOT_PRIORITY}" friction="{_f(phys.foot_friction + var.friction)}"/>
            <site name="foot{number}" pos="{_f(t)} 0 0" size="{_f(phys.foot_radius_m * SITE_MARGIN)}"/>
          </body>
        </body>
      </body>"""


def switch_name(k: int) -> str:
    """The k-th body switch (1..), its geom, site and touch sensor: the k-th of the hardware spec's inputs."""
    return f"switch{k}"


def switch_centre_z_m(phys: Physics) -> float:
    """Height of a switch's roller centre in the body frame: its lowest point ``reach`` below the underside."""
    return -phys.body_size_m[2] / 2 - phys.switch_reach_m + phys.switch_radius_m


def _switches(phys: Physics) -> str:
    z = switch_centre_z_m(phys)
    r = phys.switch_radius_m
    return "".join(f"""
      <geom name="{switch_name(k)}_lever" type="capsule" fromto="{_f(x, y, -phys.body_size_m[2] / 2, x, y, z)}"
            size="0.0015" mass="0" contype="0" conaffinity="0" rgba="0.7 0.7 0.7 1"/>
      <geom name="{switch_name(k)}" type="sphere" pos="{_f(x, y, z)}" size="{_f(r)}" mass="0" rgba="0.9 0.2 0.1 1"/>
      <site name="{switch_name(k)}" pos="{_f(x, y, z)}" size="{_f(r * SITE_MARGIN)}"/>"""
                   for k, (x, y) in enumerate(phys.switches_m, start=1))


def mjcf(hw: Hardware, phys: Physics, name: str = "hexapod", variation: Variation = NOMINAL) -> str:
    """The MJCF text of the robot of ``hw`` with the physics of ``phys``, standing level above the floor;
    with ``variation``, the robot as drawn within the spec's tolerances (the controller still uses ``hw``)."""
    w, length, h = phys.body_size_m
    built = variation.built(hw)
    legs = "".join(_leg(built, phys, n, variation) for n in range(1, 7))
    gains = {(n, k): servo_gains(phys, variation, n, k) for n in range(1, 7) for k in range(3)}
    actuators = "\n".join(
        f'    <position name="{joint_name(n, j)}" joint="{joint_name(n, j)}" kp="{gains[n, k][0]:.9g}" '
        f'forcerange="{_f(-gains[n, k][2], gains[n, k][2])}" ctrlrange="{_f(*hw.leg(n).limits[k])}"/>'
        for n in range(1, 7) for k, j in enumerate(JOINTS))
    c = variation.contact_scale
    contact = (f'solref="{_f(phys.contact_timeconst_s * c, phys.contact_dampratio)}" '
               f'solimp="{_f(*phys.contact_impedance, phys.contact_width_m * c)}"')
    sensors = "\n".join([f'    <touch name="{switch_name(k)}" site="{switch_name(k)}"/>'
                         for k in range(1, len(phys.switches_m) + 1)]
                        + [f'    <touch name="foot{n}" site="foot{n}"/>' for n in range(1, 7)])
    body_mass = phys.body_mass_kg * variation.mass_scale[0]
    gravity = "" if variation.floor_slope_rad == 0 else f' gravity="{_f(*variation.gravity())}"'
    source = phys.servo_source.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;").replace("--", "- -")
    return f"""<mujoco model="{name}">
  <!-- servos: {source} -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{phys.timestep_s:.9g}" integrator="implicitfast" cone="{phys.contact_cone}"{gravity}/>
  <default>
    <joint armature="{phys.armature_kgm2:.9g}"/>
    <geom contype="{ROBOT}" conaffinity="{FLOOR}" condim="3" friction="{_f(phys.foot_friction)}" {contact}/>
  </default>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.55 0.6 0.65" rgb2="0.45 0.5 0.55" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="50 50"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1" contype="{FLOOR}" conaffinity="{ROBOT}" material="floor"/>
    <body name="body" pos="0 0 {hip_height_m(hw, phys):.9g}">
      <freejoint name="body"/>
      <geom name="body" type="box" size="{_f(w / 2, length / 2, h / 2)}" mass="{body_mass:.9g}" rgba="0.3 0.35 0.5 1"/>{_switches(phys)}{legs}
    </body>
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <sensor>
{sensors}
  </sensor>
</mujoco>
"""


__all__ = ["mjcf", "joint_name", "switch_name", "hip_height_m", "servo_gains", "switch_centre_z_m"]
