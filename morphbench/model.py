"""From a Morphology to a MuJoCo scene: xacro → URDF → MjSpec → MJCF.

The xacro templates say everything URDF can (geometry, masses, joint ranges, damping, effort
limits). `build_spec` adds what URDF cannot: a free base joint, capsule collision shapes, position
actuators, armature, sensors, contact filtering, physics options, floor, light, camera and the
`home` keyframe. All numbers added here live in `ModelConfig`; docs/model.md explains them.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import mujoco
import numpy as np
import xacro

from morphbench import robot_names as names
from morphbench.errors import MorphbenchError
from morphbench.files import remove_stale_temporaries, write_texts_together
from morphbench.morphology import Morphology
from morphbench.templates import spot_template


@dataclasses.dataclass(frozen=True)
class JointDrive:
    """A position actuator and the rotor inertia behind it, for one joint type."""

    kp: float
    """Position gain [N·m/rad for revolute joints, N/m for slides]."""
    kv: float
    """Velocity gain [N·m·s/rad or N·s/m]."""
    armature: float | None = None
    """Reflected rotor inertia [kg·m² or kg]; None: the body's (`Morphology.slide_armature_kg`)."""


@dataclasses.dataclass(frozen=True)
class ModelConfig:
    """Everything `build_spec` adds to the URDF. Defaults are documented in docs/model.md."""

    revolute_drive: JointDrive = JointDrive(kp=400.0, kv=20.0, armature=0.1)
    """MuJoCo Playground's Spot XML (`spot_mjx_feetonly.xml`) gains and armature for every revolute
    joint, the one source of the revolute drive (its passive losses are in the xacro): not
    Menagerie's (kp 500, kv 40, no armature, no losses). Why this source: docs/model.md."""
    slide_drive: JointDrive = JointDrive(kp=6000.0, kv=150.0)
    """Stiff enough that one leg's static load (≈130 N) sags the slide by ≈2 cm. Its armature is
    a co-design parameter of the body (`Morphology.slide_armature_kg`, 1 kg by default)."""
    timestep_s: float = 0.005
    """Physics step [s]; the task decides how many steps make one control step."""
    solver_iterations: int = 4
    """Few iterations keep MJX fast; the standing test shows they suffice."""
    line_search_iterations: int = 8
    floor_friction: float = 1.0
    robot_friction: float = 0.3
    """MuJoCo uses the larger of two touching geoms' friction: the robot carries the bottom of
    the task's randomisation range (0.3–1.25), so the ground's friction is the one that counts."""
    home_base_height_m: float = 0.50
    """Standing base height, the same for every variant: the home pose puts each foot straight
    below its hip-flexion axis at this height, with the knee pointing backwards as on Spot."""
    home_extension_fraction: float = 0.5
    """Home slide position as a fraction of the stroke: mid-stroke leaves room to extend and retract."""


@dataclasses.dataclass(frozen=True)
class ModelSummary:
    """What `morphbench model` prints about a variant."""

    name: str
    actuated_joints: int
    total_mass_kg: float
    standing_base_height_m: float
    leg_reach_m: float
    prismatic_range_m: tuple[float, float] | None

    def format(self) -> str:
        prismatic = (
            "none (no prismatic joint)"
            if self.prismatic_range_m is None
            else f"[{self.prismatic_range_m[0]:.3f}, {self.prismatic_range_m[1]:.3f}] m"
        )
        return "\n".join(
            [
                f"model                  {self.name}",
                f"actuated joints        {self.actuated_joints}",
                f"total mass             {self.total_mass_kg:.3f} kg",
                f"standing base height   {self.standing_base_height_m:.3f} m",
                f"leg reach (extended)   {self.leg_reach_m:.3f} m (hip flexion axis to foot centre)",
                f"prismatic range        {prismatic}",
            ]
        )


def render_urdf(morphology: Morphology) -> str:
    """Run the xacro templates for one variant and return the URDF text."""
    document = xacro.process_file(str(spot_template()), mappings=morphology.xacro_mappings())
    return document.toprettyxml(indent="  ")


def build_spec(
    morphology: Morphology, config: ModelConfig = ModelConfig(), urdf_text: str | None = None
) -> mujoco.MjSpec:
    """The complete scene for one variant, as an editable MjSpec (from `urdf_text` if given)."""
    spec = mujoco.MjSpec.from_string(urdf_text or render_urdf(morphology))
    spec.modelname = morphology.name
    spec.compiler.degree = False  # radians, like the URDF; the written MJCF says so explicitly
    _set_options(spec, config)
    base = spec.body(names.BASE_BODY)
    base.add_freejoint(name=names.ROOT_JOINT)
    _use_capsules(spec)
    _filter_contacts(spec, config)
    _add_drives(spec, morphology, config)
    _add_sites_and_sensors(spec, morphology)
    _add_scenery(spec, base, config)
    _add_home_keyframe(spec, morphology, config)
    return spec


def compile_model(morphology: Morphology, config: ModelConfig = ModelConfig()) -> mujoco.MjModel:
    return build_spec(morphology, config).compile()


def _set_options(spec: mujoco.MjSpec, config: ModelConfig) -> None:
    spec.option.timestep = config.timestep_s
    # implicitfast integrates joint damping and the actuators' kv implicitly, so stiff PD drives
    # on light links (the slide's foot is 0.1 kg) stay stable at 5 ms.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.iterations = config.solver_iterations
    spec.option.ls_iterations = config.line_search_iterations
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL


def _use_capsules(spec: mujoco.MjSpec) -> None:
    # URDF has no capsule, and MJX cannot collide cylinders with height fields: turn each leg
    # cylinder into the capsule with the same radius and the same overall length.
    for geom in spec.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
            radius, half_length = geom.size[0], geom.size[1]
            geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            geom.size = [radius, max(half_length - radius, 1e-4), 0.0]


def _filter_contacts(spec: mujoco.MjSpec, config: ModelConfig) -> None:
    # The robot collides with the ground only (contype 1, conaffinity 0 never matches itself);
    # ground geoms get contype 0, conaffinity 1. Few pairs keep MJX fast.
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 1, 0
        geom.condim = 3
        geom.friction = [config.robot_friction, 0.005, 0.0001]


def _add_drives(spec: mujoco.MjSpec, morphology: Morphology, config: ModelConfig) -> None:
    for joint_name in names.actuated_joint_names(morphology.has_slide):
        joint = spec.joint(joint_name)
        is_slide = joint.type == mujoco.mjtJoint.mjJNT_SLIDE
        drive = config.slide_drive if is_slide else config.revolute_drive
        joint.armature = morphology.slide_armature_kg if drive.armature is None else drive.armature
        actuator = spec.add_actuator(
            name=joint_name, target=joint_name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_position(kp=drive.kp, kv=drive.kv)
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = joint.range
        # The effort limit is the URDF's; the importer stored it as the joint's actuator force range.
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = joint.actfrcrange


def _add_sites_and_sensors(spec: mujoco.MjSpec, morphology: Morphology) -> None:
    site_type = mujoco.mjtObj.mjOBJ_SITE
    spec.body(names.BASE_BODY).add_site(name=names.IMU_SITE, pos=[0, 0, 0])
    base_sensors = [
        (names.BASE_QUAT_SENSOR, mujoco.mjtSensor.mjSENS_FRAMEQUAT),
        (names.BASE_GYRO_SENSOR, mujoco.mjtSensor.mjSENS_GYRO),
        (names.BASE_ACCEL_SENSOR, mujoco.mjtSensor.mjSENS_ACCELEROMETER),
        (names.BASE_LINVEL_SENSOR, mujoco.mjtSensor.mjSENS_VELOCIMETER),
        (names.BASE_GLOBAL_LINVEL_SENSOR, mujoco.mjtSensor.mjSENS_FRAMELINVEL),
    ]
    for sensor_name, sensor_type in base_sensors:
        spec.add_sensor(name=sensor_name, type=sensor_type, objtype=site_type, objname=names.IMU_SITE)
    for leg in names.LEGS:
        foot = spec.geom(names.foot_geom(leg))
        foot_body = spec.body(f"{leg}_foot" if morphology.has_slide else f"{leg}_lleg")
        foot_body.add_site(name=names.foot_site(leg), pos=foot.pos, size=[foot.size[0], 0, 0])
        spec.add_sensor(
            name=names.foot_pos_sensor(leg),
            type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
            objtype=site_type,
            objname=names.foot_site(leg),
        )
    for joint_name in names.actuated_joint_names(morphology.has_slide):
        spec.add_sensor(
            name=names.actuator_force_sensor(joint_name),
            type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
            objtype=mujoco.mjtObj.mjOBJ_ACTUATOR,
            objname=joint_name,
        )


def _add_scenery(spec: mujoco.MjSpec, base: mujoco.MjsBody, config: ModelConfig) -> None:
    """Floor, light and the tracking camera; the textures that make it a picture: `add_textures`."""
    spec.worldbody.add_geom(
        name=names.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        contype=0,
        conaffinity=1,
        condim=3,
        friction=[config.floor_friction, 0.005, 0.0001],
    )
    spec.worldbody.add_light(
        name="sun", pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    base.add_camera(
        name=names.TRACKING_CAMERA,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        pos=[0.0, -2.5, 1.0],
        xyaxes=[1, 0, 0, 0, 0.37, 0.93],
    )
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720


GROUND_MATERIAL = "grid"


def add_textures(spec: mujoco.MjSpec) -> None:
    """A gradient sky and a checker on the ground (the floor plane or the terrain), for a scene that
    is looked at: `morphbench model`'s MJCF and `morphbench play`. The task's physics models go
    without: URDF import discards visual assets at compile (`discardvisual`), which this turns off,
    and textures would cost each of the task's model copies megabytes for nothing."""
    spec.compiler.discardvisual = False
    spec.add_texture(
        name="skybox",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.15, 0.25, 0.4],
        width=512,
        height=512,
    )
    spec.add_texture(
        name=GROUND_MATERIAL,
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.62, 0.6, 0.55],
        rgb2=[0.48, 0.46, 0.42],
        mark=mujoco.mjtMark.mjMARK_EDGE,
        markrgb=[0.85, 0.85, 0.8],
        width=300,
        height=300,
    )
    material = spec.add_material(name=GROUND_MATERIAL, texrepeat=[1, 1], texuniform=True, reflectance=0.1)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = GROUND_MATERIAL
    for geom in spec.geoms:
        if geom.name in (names.FLOOR_GEOM, names.TERRAIN_GEOM):
            geom.material = GROUND_MATERIAL


def _add_home_keyframe(spec: mujoco.MjSpec, morphology: Morphology, config: ModelConfig) -> None:
    joint_targets = home_joint_positions(spec.compile(), morphology, config)
    qpos = np.concatenate([[0.0, 0.0, config.home_base_height_m, 1.0, 0.0, 0.0, 0.0], joint_targets])
    spec.add_key(name=names.HOME_KEYFRAME, qpos=qpos, ctrl=joint_targets)


def home_joint_positions(
    model: mujoco.MjModel, morphology: Morphology, config: ModelConfig
) -> np.ndarray:
    """The standing pose in actuator order, solved from the compiled leg geometry."""
    leg = names.LEGS[0]
    knee_offset = model.body(f"{leg}_lleg").pos  # knee in the upper-leg frame
    foot_offset = model.site(names.foot_site(leg)).pos  # foot in the frame that carries it
    extension = config.home_extension_fraction * morphology.stroke_m
    if morphology.has_slide:
        foot_offset = model.body(f"{leg}_foot").pos + foot_offset
    upper = float(np.hypot(knee_offset[0], knee_offset[2]))
    lower = float(np.linalg.norm(foot_offset)) + extension
    depth = config.home_base_height_m - morphology.foot_radius_m
    # Triangle hip axis – knee – foot, with the foot straight below the hip axis.
    cos_hip = (upper**2 + depth**2 - lower**2) / (2 * upper * depth)
    if not -1.0 <= cos_hip <= 1.0:
        raise MorphbenchError(
            f"No standing pose puts the base at {config.home_base_height_m:g} m for {morphology.name}."
        )
    hip_angle = float(np.arccos(cos_hip))  # upper leg, backwards from the vertical
    # Positive hy swings the leg backwards; the upper-leg frame's knee offset leans forwards.
    hy = hip_angle + float(np.arctan2(knee_offset[0], -knee_offset[2]))
    knee_x, knee_z = -upper * np.sin(hip_angle), -upper * np.cos(hip_angle)
    shank_angle = float(np.arctan2(knee_x, knee_z + depth))  # lower leg, backwards from vertical
    kn = shank_angle - hy
    per_leg = [0.0, hy, kn] + ([extension] if morphology.has_slide else [])
    return np.tile(per_leg, len(names.LEGS))


def summarize(morphology: Morphology, model: mujoco.MjModel) -> ModelSummary:
    home = model.key(names.HOME_KEYFRAME)
    return ModelSummary(
        name=morphology.name,
        actuated_joints=model.nu,
        total_mass_kg=float(model.body(names.BASE_BODY).subtreemass[0]),
        standing_base_height_m=float(home.qpos[2]),
        leg_reach_m=leg_reach_m(model),
        prismatic_range_m=(0.0, morphology.stroke_m) if morphology.has_slide else None,
    )


def leg_reach_m(model: mujoco.MjModel, leg: str = names.LEGS[0]) -> float:
    """Hip-flexion axis to foot centre with the knee as straight as its range allows and the
    slide fully out."""
    data = mujoco.MjData(model)
    data.qpos[3] = 1.0
    for joint_name in names.leg_joint_names(leg, has_slide=True):
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
        if joint_id < 0:
            continue
        low, high = model.jnt_range[joint_id]
        straight = {"hx": 0.0, "hy": 0.0, "kn": high, "ext": high}[joint_name.split("_")[1]]
        data.qpos[model.jnt_qposadr[joint_id]] = straight
    mujoco.mj_kinematics(model, data)
    hip_axis = data.joint(f"{leg}_hy").xanchor
    return float(np.linalg.norm(data.site(names.foot_site(leg)).xpos - hip_axis))


def write_model(
    morphology: Morphology, out_dir: str | os.PathLike, config: ModelConfig = ModelConfig()
) -> tuple[Path, Path, ModelSummary]:
    """Write `<name>.urdf` and `<name>.xml` into out_dir; nothing is written unless both are good."""
    urdf_text = render_urdf(morphology)
    spec = build_spec(morphology, config, urdf_text)
    add_textures(spec)
    model = spec.compile()
    mjcf_text = spec.to_xml()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise MorphbenchError(f"The output path {str(out)!r} exists and is not a folder.")
    try:
        out.mkdir(parents=True, exist_ok=True)
        urdf_path = out / f"{morphology.name}.urdf"
        xml_path = out / f"{morphology.name}.xml"
        remove_stale_temporaries(out, [urdf_path.name, xml_path.name])
        write_texts_together({urdf_path: urdf_text, xml_path: mjcf_text})
    except OSError as error:
        raise MorphbenchError(f"Cannot write into {str(out)!r}: {error.strerror}.") from None
    return urdf_path, xml_path, summarize(morphology, model)
