"""Cost of Transport, as the paper defines it (eq. 2)."""

from __future__ import annotations

import numpy as np

from morphbench.errors import MorphbenchError

STANDARD_GRAVITY = 9.81


def cost_of_transport(force, velocity, total_mass_kg: float, speed_mps, g: float = STANDARD_GRAVITY) -> float:
    """Dimensionless CoT = mean_t Σ_i max(force_i · velocity_i, 0) / (M g mean_t speed).

    force, velocity: [T, n_actuators] — torque [N·m] and joint rate [rad/s] for revolute joints,
    force [N] and slide rate [m/s] for prismatic ones; only positive mechanical power counts
    (negative power, braking, is not recovered). speed_mps: [T] base horizontal speed.
    """
    force, velocity, speed = np.asarray(force, float), np.asarray(velocity, float), np.asarray(speed_mps, float)
    if force.shape != velocity.shape or force.ndim != 2 or speed.shape != force.shape[:1]:
        raise MorphbenchError(
            f"force and velocity must be [T, n] and speed [T]; got {force.shape}, {velocity.shape}, {speed.shape}."
        )
    if total_mass_kg <= 0 or g <= 0:
        raise MorphbenchError("The total mass and g must be positive.")
    mean_speed = float(speed.mean())
    if mean_speed <= 0:
        raise MorphbenchError("The mean speed is zero: the Cost of Transport is undefined.")
    positive_power = np.maximum(force * velocity, 0.0).sum(axis=1)
    return float(positive_power.mean() / (total_mass_kg * g * mean_speed))
