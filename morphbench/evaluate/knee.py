"""How far the knees' torque goes beyond what Spot's knee can give at its angle.

The model limits every knee to a constant 115 N·m (its force range). The real knee is driven
through a linkage, so its peak torque depends on the angle (Boston Dynamics' Spot SDK,
`knee_torque_limits.md`; Isaac Lab's Spot uses that table). MuJoCo offers no force limit that
depends on a joint's position, so the engines keep the constant and every evaluation measures
the excess instead: the share of (control step, knee) samples whose |torque| is above the table
at that angle, and the largest |torque| / table ratio. A share near zero says the constant never
helped the gait; a large one says the policy leans on torque the real knee does not have.
"""

from __future__ import annotations

import numpy as np

KNEE_PEAK_TORQUE_NM = ((-2.5, 62.0), (-1.65, 110.0), (-1.44, 113.0), (-0.25, 31.0))
"""(knee angle [rad], peak |torque| [N·m]): the four points of the SDK's table in the reference
sheet (`shared/reference/spot.md`), in ascending angle; linear between them, held beyond them."""


def knee_limit_nm(angle_rad: np.ndarray) -> np.ndarray:
    """The SDK's peak knee torque at these angles [N·m]."""
    angles, torques = np.asarray(KNEE_PEAK_TORQUE_NM).T
    return np.interp(angle_rad, angles, torques)


def knee_excess(torque_nm: np.ndarray, angle_rad: np.ndarray) -> tuple[float, float]:
    """(share of samples above the table, largest |torque| / table) of knee samples [..., knees]."""
    ratio = np.abs(torque_nm) / knee_limit_nm(angle_rad)
    if ratio.size == 0:
        return float("nan"), float("nan")
    return float(np.mean(ratio > 1.0)), float(ratio.max())
