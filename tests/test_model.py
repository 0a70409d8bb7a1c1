"""The Spot templates and the xacro → URDF → MJCF pipeline, checked against the reference sheet."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import yourdfpy

from morphbench import robot_names as names
from morphbench.errors import MorphbenchError
from morphbench.model import ModelConfig, compile_model, render_urdf, summarize
from morphbench.morphology import MIN_SLIDE_INERTIA_KG, MIN_SLIDER_MASS_KG, PLAIN_SPOT, Morphology

# ../shared/reference/spot.md, front-left leg; right legs negate y, hind legs negate the hip's x.
HIP_ORIGIN = (0.29785, 0.055, 0.0)
UPPER_LEG_ORIGIN = (0.0, 0.110945, 0.0)
KNEE_ORIGIN = (0.025, 0.0, -0.3205)
FOOT_CENTRE = (0.0, 0.0, -0.3365)
RANGES = {"hx": (-0.785398, 0.785398), "hy": (-0.898845, 2.295108), "kn": (-2.7929, -0.254801)}
RIGHT_HY_UPPER = 2.24506
MENAGERIE_TOTAL_MASS_KG = 50.34
SIGNS = {"fl": (1, 1), "fr": (1, -1), "hl": (-1, 1), "hr": (-1, -1)}  # (front, left)


def _joint_types(model: mujoco.MjModel) -> list[int]:
    return [int(t) for t in model.jnt_type]


def test_plain_spot_has_twelve_actuators_and_no_slides(spot_models):
    model = spot_models[0.0]
    assert model.nu == 12
    assert mujoco.mjtJoint.mjJNT_SLIDE not in _joint_types(model)
    assert [model.actuator(i).name for i in range(model.nu)] == list(
        names.actuated_joint_names(has_slide=False)
    )


def test_paper_variant_has_sixteen_actuators_and_four_slides(spot_models):
    model = spot_models[0.15]
    assert model.nu == 16
    slides = [i for i, t in enumerate(model.jnt_type) if t == mujoco.mjtJoint.mjJNT_SLIDE]
    assert [model.joint(i).name for i in slides] == [f"{leg}_ext" for leg in names.LEGS]
    np.testing.assert_allclose(model.jnt_range[slides], [[0.0, 0.15]] * 4, atol=1e-9)
    assert all(model.jnt_limited[slides])


@pytest.mark.parametrize("stroke", [0.05, 0.15, 0.30])
def test_full_slide_moves_the_foot_by_exactly_the_stroke(stroke):
    model = compile_model(Morphology(stroke))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEYFRAME).id)
    for leg in names.LEGS:
        qadr = model.jnt_qposadr[model.joint(f"{leg}_ext").id]
        feet = []
        for extension in (0.0, stroke):
            data.qpos[qadr] = extension
            mujoco.mj_kinematics(model, data)
            feet.append(data.site(names.foot_site(leg)).xpos.copy())
        assert np.linalg.norm(feet[1] - feet[0]) == pytest.approx(stroke, abs=1e-9)
        # ... and straight along the lower leg, away from the knee.
        knee = data.joint(f"{leg}_kn").xanchor
        assert np.linalg.norm(feet[1] - knee) == pytest.approx(
            np.linalg.norm(feet[0] - knee) + stroke, abs=1e-9
        )


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_leg_kinematics_match_the_reference_sheet(spot_models, stroke):
    model = spot_models[stroke]
    for leg, (front, left) in SIGNS.items():
        np.testing.assert_allclose(
            model.body(f"{leg}_hip").pos,
            [front * HIP_ORIGIN[0], left * HIP_ORIGIN[1], 0.0],
            atol=1e-3,
        )
        np.testing.assert_allclose(
            model.body(f"{leg}_uleg").pos, [0.0, left * UPPER_LEG_ORIGIN[1], 0.0], atol=1e-3
        )
        np.testing.assert_allclose(model.body(f"{leg}_lleg").pos, KNEE_ORIGIN, atol=1e-3)
        # The foot centre in the lower-leg frame, with the slide (if any) retracted.
        data = mujoco.MjData(model)
        data.qpos[3] = 1.0
        mujoco.mj_kinematics(model, data)
        lleg = data.body(f"{leg}_lleg")
        foot_in_lleg = lleg.xmat.reshape(3, 3).T @ (data.site(names.foot_site(leg)).xpos - lleg.xpos)
        np.testing.assert_allclose(foot_in_lleg, FOOT_CENTRE, atol=1e-3)
        # Zero pose: the foot is straight below the sum of all offsets.
        expected = np.array(
            [front * HIP_ORIGIN[0] + KNEE_ORIGIN[0], left * (HIP_ORIGIN[1] + UPPER_LEG_ORIGIN[1]),
             KNEE_ORIGIN[2] + FOOT_CENTRE[2]]
        )
        np.testing.assert_allclose(data.site(names.foot_site(leg)).xpos, expected, atol=1e-3)


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_joint_ranges_are_radians_from_the_reference(spot_models, stroke):
    model = spot_models[stroke]
    for leg, (_, left) in SIGNS.items():
        for suffix, (low, high) in RANGES.items():
            if suffix == "hy" and left == -1:
                high = RIGHT_HY_UPPER
            np.testing.assert_allclose(model.joint(f"{leg}_{suffix}").range, [low, high], atol=1e-4)


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_passive_losses_are_playgrounds_on_revolute_joints_and_none_on_slides(spot_models, stroke):
    # docs/model.md: the revolute drives follow MuJoCo Playground's Spot XML (damping 2 N·m·s/rad,
    # frictionloss 0.2 N·m); no source gives a slide's, so it has none.
    model = spot_models[stroke]
    for i in range(model.nu):
        joint = model.actuator(i).trnid[0]
        slide = model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_SLIDE
        dof = model.jnt_dofadr[joint]
        expected = (0.0, 0.0) if slide else (2.0, pytest.approx(0.2))
        assert (model.dof_damping[dof], model.dof_frictionloss[dof]) == expected, model.joint(joint).name


def test_total_mass_is_the_documented_one(spot_models):
    # docs/model.md: Menagerie's 50.34 kg; each prismatic leg adds a 0.5 kg stator and 0.1 kg slider.
    assert summarize(Morphology(0.0), spot_models[0.0]).total_mass_kg == pytest.approx(
        MENAGERIE_TOTAL_MASS_KG, abs=1e-9
    )
    assert summarize(Morphology(0.15), spot_models[0.15]).total_mass_kg == pytest.approx(
        MENAGERIE_TOTAL_MASS_KG + 4 * (0.5 + 0.1), abs=1e-9
    )
    heavier = compile_model(Morphology(0.15, actuator_mass_kg=1.0))
    assert heavier.body(names.BASE_BODY).subtreemass[0] == pytest.approx(50.34 + 4 * 1.1)


def test_slide_force_is_a_template_argument(spot_models):
    # The slide's force limit (Morphology.slide_force_n) reaches the compiled actuators; the
    # revolute drives keep the URDF's limits.
    def slide_force_ranges(model):
        return [tuple(model.actuator(f"{leg}_ext").forcerange) for leg in names.LEGS]

    assert slide_force_ranges(spot_models[0.15]) == [(-500.0, 500.0)] * 4
    stronger = compile_model(Morphology(0.15, slide_force_n=1200.0))
    assert slide_force_ranges(stronger) == [(-1200.0, 1200.0)] * 4
    np.testing.assert_array_equal(stronger.actuator_forcerange[[0, 1, 2]], spot_models[0.15].actuator_forcerange[[0, 1, 2]])
    assert Morphology(0.15, slide_force_n=1200.0).name == "spot_stroke_150mm_force_1200N"


def test_the_slides_moving_mass_and_reflected_inertia_are_body_parameters(spot_models):
    # Morphology.slider_mass_kg reaches the foot links through the templates, slide_armature_kg
    # the slide joints' armature; the revolute joints and the rest of the body stay as they were.
    def slides(model):
        return [model.joint(f"{leg}_ext") for leg in names.LEGS]

    default = spot_models[0.15]
    assert [default.body_mass[j.bodyid[0]] for j in slides(default)] == pytest.approx([0.1] * 4)
    assert [default.dof_armature[j.dofadr[0]] for j in slides(default)] == [1.0] * 4
    heavier = compile_model(Morphology(0.15, slider_mass_kg=0.4, slide_armature_kg=2.5))
    assert [heavier.body_mass[j.bodyid[0]] for j in slides(heavier)] == pytest.approx([0.4] * 4)
    assert [heavier.dof_armature[j.dofadr[0]] for j in slides(heavier)] == [2.5] * 4
    assert heavier.body(names.BASE_BODY).subtreemass[0] == pytest.approx(52.74 + 4 * 0.3)
    revolute = [i for i in range(heavier.njnt) if heavier.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    np.testing.assert_array_equal(heavier.dof_armature[heavier.jnt_dofadr[revolute]],
                                  default.dof_armature[default.jnt_dofadr[revolute]])
    assert Morphology(0.15, slider_mass_kg=0.4, slide_armature_kg=2.5).name == (
        "spot_stroke_150mm_slider_400g_armature_2500g")


@pytest.mark.parametrize("slider_mass_kg", [MIN_SLIDER_MASS_KG, MIN_SLIDE_INERTIA_KG])
def test_the_lightest_slide_allowed_still_holds_home(slider_mass_kg):
    # The bound on slider mass plus armature is where the stiff slide drive stops ringing at the
    # 5 ms step (0.1 kg in all swings the standing slides at over 1 m/s), whether the inertia is
    # the rod's mass or the drive's reflected inertia (none, for a direct linear motor).
    body = Morphology(0.15, slider_mass_kg=slider_mass_kg, slide_armature_kg=MIN_SLIDE_INERTIA_KG - slider_mass_kg)
    model = compile_model(body)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    data.ctrl[:] = model.keyframe("home").ctrl
    slides = [model.joint(f"{leg}_ext").dofadr[0] for leg in names.LEGS]
    fastest = 0.0
    for _ in range(400):
        mujoco.mj_step(model, data)
        fastest = max(fastest, np.abs(data.qvel[slides]).max())
    assert np.all(np.isfinite(data.qpos)) and data.qpos[2] > 0.44
    assert fastest < 0.5


def test_a_slide_lighter_than_the_bound_is_refused():
    with pytest.raises(MorphbenchError, match="slider mass plus the slide armature"):
        Morphology(0.15, slider_mass_kg=0.1, slide_armature_kg=0.05)


def test_foot_radius_is_a_template_argument():
    model = compile_model(Morphology(0.0, foot_radius_m=0.05))
    for leg in names.LEGS:
        assert model.geom(names.foot_geom(leg)).size[0] == pytest.approx(0.05)


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_holding_home_for_two_seconds_keeps_the_base_up(spot_models, stroke):
    model = spot_models[stroke]
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEYFRAME).id)
    np.testing.assert_allclose(data.ctrl, data.qpos[7:])  # ctrl holds the pose in qpos
    lowest = np.inf
    for _ in range(round(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        lowest = min(lowest, data.qpos[2])
    base_z_axis_up = data.xmat[model.body(names.BASE_BODY).id].reshape(3, 3)[2, 2]
    assert base_z_axis_up > math.cos(math.radians(5.0))
    assert lowest > 0.35
    assert np.abs(data.qvel).max() < 0.05  # it has come to rest, not still falling
    touching = {model.geom(c.geom2).name for c in data.contact[: data.ncon]}
    assert touching == {names.foot_geom(leg) for leg in names.LEGS}


def test_home_pose_is_the_same_standing_height_for_every_stroke(spot_models):
    for model in spot_models.values():
        assert model.key(names.HOME_KEYFRAME).qpos[2] == pytest.approx(ModelConfig().home_base_height_m)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_kinematics(model, data)
        for leg in names.LEGS:  # each foot sphere touches z = 0 straight below its hip axis
            foot = data.site(names.foot_site(leg)).xpos
            # 1e-5 m: the MJCF writer keeps six significant digits of each angle.
            assert foot[2] - model.geom(names.foot_geom(leg)).size[0] == pytest.approx(0.0, abs=1e-5)
            assert foot[0] == pytest.approx(data.joint(f"{leg}_hy").xanchor[0], abs=1e-5)


def test_actuators_are_pd_with_the_urdf_effort_limits(spot_models):
    config = ModelConfig()
    for stroke, model in spot_models.items():
        for i in range(model.nu):
            joint = model.joint(model.actuator_trnid[i, 0])
            is_slide = model.jnt_type[joint.id] == mujoco.mjtJoint.mjJNT_SLIDE
            drive = config.slide_drive if is_slide else config.revolute_drive
            assert model.actuator_gainprm[i, 0] == drive.kp
            np.testing.assert_allclose(model.actuator_biasprm[i, :3], [0.0, -drive.kp, -drive.kv])
            effort = {"hx": 45.0, "hy": 45.0, "kn": 115.0, "ext": 500.0}[joint.name.split("_")[1]]
            np.testing.assert_allclose(model.actuator_forcerange[i], [-effort, effort])
            np.testing.assert_allclose(model.actuator_ctrlrange[i], model.jnt_range[joint.id])
            armature = PLAIN_SPOT.slide_armature_kg if is_slide else drive.armature
            assert model.dof_armature[model.jnt_dofadr[joint.id]] == armature


def test_sensors_camera_and_scene_are_present(spot_models):
    for stroke, model in spot_models.items():
        sensors = {model.sensor(i).name for i in range(model.nsensor)}
        assert {names.BASE_QUAT_SENSOR, names.BASE_GYRO_SENSOR, names.BASE_ACCEL_SENSOR,
                names.BASE_LINVEL_SENSOR, names.BASE_GLOBAL_LINVEL_SENSOR} <= sensors
        assert {names.foot_pos_sensor(leg) for leg in names.LEGS} <= sensors
        assert {names.actuator_force_sensor(j) for j in names.actuated_joint_names(stroke > 0)} <= sensors
        assert model.camera(names.TRACKING_CAMERA).id >= 0
        assert model.nlight >= 1
        assert model.geom(names.FLOOR_GEOM).type == mujoco.mjtGeom.mjGEOM_PLANE


def test_the_written_scene_has_a_sky_and_a_checker_floor_and_the_task_models_do_not(tmp_path):
    # URDF import discards visual assets at compile; `add_textures` keeps them for what is looked at.
    from morphbench.env import make_env
    from morphbench.model import GROUND_MATERIAL, write_model

    _, xml_path, _ = write_model(Morphology(0.15), tmp_path)
    model = mujoco.MjModel.from_xml_path(str(xml_path))
    assert model.ntex == 2 and model.geom(names.FLOOR_GEOM).matid[0] == model.mat(GROUND_MATERIAL).id
    assert make_env(0.15, "flat", "mujoco").physics.model.ntex == 0  # megabytes per model copy, for nothing


def test_collision_shapes_are_box_capsules_and_spheres(spot_models):
    model = spot_models[0.15]
    robot = [i for i in range(model.ngeom) if model.geom_bodyid[i] != 0]
    kinds = {model.geom(i).name: int(model.geom_type[i]) for i in robot}
    assert kinds[names.BASE_GEOM] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(model.geom(names.BASE_GEOM).size * 2, [0.85, 0.24, 0.18])
    for leg in names.LEGS:
        assert kinds[names.thigh_geom(leg)] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert kinds[names.shank_geom(leg)] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert kinds[names.foot_geom(leg)] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert kinds[names.rod_geom(leg)] == mujoco.mjtGeom.mjGEOM_CAPSULE
    assert len(robot) == 17
    plain = spot_models[0.0]
    assert plain.ngeom - 1 == 13 and all(plain.geom(i).name != names.rod_geom("fl") for i in range(plain.ngeom))
    # The robot never collides with itself: only geoms of the ground have conaffinity.
    assert all(model.geom_conaffinity[i] == 0 for i in robot)


def _segment_ends(model: mujoco.MjModel, data: mujoco.MjData, geom: str) -> np.ndarray:
    """World positions of the two ends of a capsule's surface along its axis [2, 3]."""
    g = model.geom(geom)
    reach = g.size[1] + g.size[0]
    axis = data.geom(geom).xmat.reshape(3, 3)[:, 2]
    return data.geom(geom).xpos + np.outer([-1, 1], axis) * reach


@pytest.mark.parametrize("stroke", [0.05, 0.15, 0.30])
def test_the_rod_covers_the_extended_leg_from_the_foot_to_the_shank(stroke):
    # docs/model.md: at every extension the lower leg is solid from knee to foot: the rod's capsule
    # reaches from the foot centre up past the shank's lower end, on the same axis.
    model = compile_model(Morphology(stroke))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEYFRAME).id)
    for extension in (0.0, stroke / 2, stroke):
        for leg in names.LEGS:
            data.qpos[model.jnt_qposadr[model.joint(f"{leg}_ext").id]] = extension
        mujoco.mj_kinematics(model, data)
        for leg in names.LEGS:
            rod = _segment_ends(model, data, names.rod_geom(leg))
            shank = _segment_ends(model, data, names.shank_geom(leg))
            foot = data.site(names.foot_site(leg)).xpos
            assert model.geom(names.rod_geom(leg)).size[0] == pytest.approx(0.015)
            np.testing.assert_allclose(rod[0], foot, atol=1e-6)  # starts at the foot centre
            top, shank_bottom = rod[1] - foot, shank[0] - foot
            direction = top / np.linalg.norm(top)
            np.testing.assert_allclose(np.cross(direction, shank_bottom), 0.0, atol=1e-6)  # one axis
            assert np.linalg.norm(top) >= np.linalg.norm(shank_bottom) - 1e-6  # no gap


def test_written_mjcf_says_radians(spot_mjcf):
    for xml in spot_mjcf.values():
        assert '<compiler angle="radian"' in xml


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_urdf_loads_in_an_independent_parser(tmp_path, stroke):
    path = tmp_path / "spot.urdf"
    path.write_text(render_urdf(Morphology(stroke)))
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    movable = [j for j in robot.robot.joints if j.type != "fixed"]
    assert len(movable) == (16 if stroke else 12)
    prismatic = [j for j in movable if j.type == "prismatic"]
    assert len(prismatic) == (4 if stroke else 0)
    for joint in prismatic:
        assert (joint.limit.lower, joint.limit.upper) == (0.0, stroke)
    # Forward kinematics of an independent parser agrees on the foot position at the zero pose.
    foot_link = "fl_foot" if stroke else "fl_lleg"
    foot_offset = np.array([0, 0, 0.0 if stroke else FOOT_CENTRE[2]])
    transform = robot.get_transform(foot_link, "body")
    foot = transform[:3, :3] @ foot_offset + transform[:3, 3]
    expected = [HIP_ORIGIN[0] + KNEE_ORIGIN[0], HIP_ORIGIN[1] + UPPER_LEG_ORIGIN[1],
                KNEE_ORIGIN[2] + FOOT_CENTRE[2]]
    np.testing.assert_allclose(foot, expected, atol=1e-6)
