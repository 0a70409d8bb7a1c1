"""Names of Spot's bodies, joints, geoms, sites and sensors: the one place code finds them.

Everything in morphbench looks model elements up by these names, never by numeric id. The names
of links and joints are the ones the xacro templates write; the rest are added by `morphbench.model`.
"""

LEGS = ("fl", "fr", "hl", "hr")  # front-left, front-right, hind-left, hind-right
KNEE_JOINT_SUFFIX = "kn"
REVOLUTE_JOINT_SUFFIXES = ("hx", "hy", KNEE_JOINT_SUFFIX)  # hip ab/adduction, hip flexion, knee
SLIDE_JOINT_SUFFIX = "ext"  # the added prismatic joint, foot extension

BASE_BODY = "body"
ROOT_JOINT = "root"
BASE_GEOM = "body_box"
FLOOR_GEOM = "floor"  # the flat plane of a model written by `morphbench model`
TERRAIN_GEOM = "terrain"  # the height field that replaces it on rough terrain
IMU_SITE = "imu"
TRACKING_CAMERA = "track"
HOME_KEYFRAME = "home"

# Sensor names (base sensors are read in the base frame unless noted).
BASE_QUAT_SENSOR = "base_quat"  # world-frame orientation of the IMU site
BASE_GYRO_SENSOR = "base_gyro"  # angular velocity, base frame [rad/s]
BASE_ACCEL_SENSOR = "base_accel"  # linear acceleration, base frame [m/s^2]
BASE_LINVEL_SENSOR = "base_linvel"  # linear velocity, base frame [m/s]
BASE_GLOBAL_LINVEL_SENSOR = "base_global_linvel"  # linear velocity, world frame [m/s]
BASE_IMU_SENSORS = (BASE_QUAT_SENSOR, BASE_GYRO_SENSOR, BASE_ACCEL_SENSOR, BASE_LINVEL_SENSOR,
                    BASE_GLOBAL_LINVEL_SENSOR)


def leg_joint_names(leg: str, has_slide: bool) -> tuple[str, ...]:
    """Actuated joints of one leg, proximal to distal."""
    suffixes = REVOLUTE_JOINT_SUFFIXES + ((SLIDE_JOINT_SUFFIX,) if has_slide else ())
    return tuple(f"{leg}_{suffix}" for suffix in suffixes)


def actuated_joint_names(has_slide: bool) -> tuple[str, ...]:
    """All actuated joints in actuator order: leg by leg, each leg proximal to distal."""
    return tuple(name for leg in LEGS for name in leg_joint_names(leg, has_slide))


def thigh_geom(leg: str) -> str:
    return f"{leg}_thigh"


def shank_geom(leg: str) -> str:
    return f"{leg}_shank"


def rod_geom(leg: str) -> str:
    """The prismatic joint's rod, on the foot link (bodies with a slide only)."""
    return f"{leg}_rod"


def lower_leg_geoms(has_slide: bool) -> tuple:
    """The leg parts besides the feet whose contact with the terrain the task penalises: thigh and
    shank, and the rod that extends the shank on a body with a slide."""
    return (thigh_geom, shank_geom) + ((rod_geom,) if has_slide else ())


def foot_geom(leg: str) -> str:
    return f"{leg}_foot"


def foot_site(leg: str) -> str:
    """Site at the foot-sphere centre, on whichever body carries the foot."""
    return f"{leg}_foot_site"


def foot_pos_sensor(leg: str) -> str:
    """World-frame position of the foot-sphere centre [m]."""
    return f"{leg}_foot_pos"


def actuator_force_sensor(joint: str) -> str:
    """Force the joint's actuator applies: N·m for revolute joints, N for slides."""
    return f"{joint}_force"
