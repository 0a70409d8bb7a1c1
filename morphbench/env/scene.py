"""The task's MuJoCo scene (robot + height field + contact sensors) and where things are in it.

The scene carries only the sensors the task reads (feet, actuator forces, contacts): the base's
IMU sensors of the robot model are taken out, since MuJoCo evaluates every sensor at every
substep and the accelerometer alone costs a post-constraint pass; the task reads the base state
from qpos and qvel.

`SceneLayout` turns names into addresses once, so the task code indexes arrays without ever
calling MuJoCo's name lookups.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from morphbench import robot_names as names
from morphbench.model import ModelConfig, build_spec, home_joint_positions
from morphbench.morphology import Morphology
from morphbench.terrain.maps import TerrainMap, attach_to_spec


def contact_sensor(geom: str) -> str:
    """Number of contacts between a robot geom and the terrain (0 or more)."""
    return f"{geom}_contact"


def build_task_model(
    morphology: Morphology, terrain: TerrainMap, model_config: ModelConfig = ModelConfig(),
    dropped_sensors: tuple[str, ...] = names.BASE_IMU_SENSORS,
) -> mujoco.MjModel:
    """dropped_sensors: the robot model's sensors the task does not read (a benchmark and a test
    put them back to measure what they cost)."""
    return task_spec(morphology, terrain, model_config, dropped_sensors).compile()


def task_spec(
    morphology: Morphology, terrain: TerrainMap, model_config: ModelConfig = ModelConfig(),
    dropped_sensors: tuple[str, ...] = names.BASE_IMU_SENSORS,
) -> mujoco.MjSpec:
    """The task's scene before compiling (`build_task_model`), for a caller that adds to it."""
    spec = build_spec(morphology, model_config)
    for sensor in dropped_sensors:
        spec.delete(spec.sensor(sensor))
    attach_to_spec(spec, terrain.heightfield, friction=model_config.floor_friction)
    watched = [names.BASE_GEOM] + [
        geom(leg) for leg in names.LEGS
        for geom in (names.foot_geom,) + names.lower_leg_geoms(morphology.has_slide)
    ]
    for geom in watched:
        sensor = spec.add_sensor(
            name=contact_sensor(geom),
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_GEOM,
            objname=geom,
            reftype=mujoco.mjtObj.mjOBJ_GEOM,
            refname=names.TERRAIN_GEOM,
        )
        sensor.intprm[0] = 1  # data = "found": the number of matching contacts
        sensor.intprm[1] = 0  # no reduction
        sensor.intprm[2] = 1  # one slot
    return spec


def _sensor_slice(model: mujoco.MjModel, name: str) -> np.ndarray:
    sensor = model.sensor(name)
    return np.arange(sensor.adr[0], sensor.adr[0] + sensor.dim[0])


@dataclasses.dataclass(frozen=True)
class SceneLayout:
    """Addresses and constants of one compiled task model (numpy; static under jit)."""

    nq: int
    nv: int
    nu: int
    nsensordata: int
    physics_dt_s: float
    default_joint_pos: np.ndarray
    """Home pose in actuator order [rad or m]."""
    action_scale: np.ndarray
    """Per actuator: target = default + action_scale × action."""
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    effort_limit: np.ndarray
    """Per actuator force limit [N·m or N]."""
    joint_qpos_adr: np.ndarray
    joint_qvel_adr: np.ndarray
    foot_pos_adr: np.ndarray  # [4, 3]
    foot_radius_m: float
    foot_contact_adr: np.ndarray  # [4]
    leg_contact_adr: np.ndarray  # [8] thighs and shanks, [12] with the rods of a body with a slide
    base_contact_adr: int
    actuator_force_adr: np.ndarray  # [nu]
    base_body: int
    terrain_geom: int
    base_mass_kg: float
    total_mass_kg: float

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        morphology: Morphology,
        action_scale_rad: float,
        slide_action_scale_fraction: float,
        model_config: ModelConfig = ModelConfig(),
    ) -> "SceneLayout":
        joints = names.actuated_joint_names(morphology.has_slide)
        joint_ids = [model.joint(j).id for j in joints]
        is_slide = np.array([model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE for j in joint_ids])
        scale = np.where(is_slide, slide_action_scale_fraction * morphology.stroke_m, action_scale_rad)
        base = model.body(names.BASE_BODY).id
        return cls(
            nq=model.nq,
            nv=model.nv,
            nu=model.nu,
            nsensordata=model.nsensordata,
            physics_dt_s=float(model.opt.timestep),
            default_joint_pos=home_joint_positions(model, morphology, model_config),
            action_scale=scale,
            ctrl_low=model.actuator_ctrlrange[:, 0].copy(),
            ctrl_high=model.actuator_ctrlrange[:, 1].copy(),
            effort_limit=model.actuator_forcerange[:, 1].copy(),
            joint_qpos_adr=model.jnt_qposadr[joint_ids].copy(),
            joint_qvel_adr=model.jnt_dofadr[joint_ids].copy(),
            foot_pos_adr=np.stack([_sensor_slice(model, names.foot_pos_sensor(leg)) for leg in names.LEGS]),
            foot_radius_m=float(model.geom_size[model.geom(names.foot_geom(names.LEGS[0])).id, 0]),
            foot_contact_adr=np.array(
                [_sensor_slice(model, contact_sensor(names.foot_geom(leg)))[0] for leg in names.LEGS]
            ),
            leg_contact_adr=np.array(
                [
                    _sensor_slice(model, contact_sensor(geom(leg)))[0]
                    for leg in names.LEGS
                    for geom in names.lower_leg_geoms(morphology.has_slide)
                ]
            ),
            base_contact_adr=int(_sensor_slice(model, contact_sensor(names.BASE_GEOM))[0]),
            actuator_force_adr=np.concatenate(
                [_sensor_slice(model, names.actuator_force_sensor(j)) for j in joints]
            ),
            base_body=base,
            terrain_geom=model.geom(names.TERRAIN_GEOM).id,
            base_mass_kg=float(model.body_mass[base]),
            total_mass_kg=float(model.body_subtreemass[base]),
        )
