"""Reward terms on hand-made states, the weighting, and the observation layout."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from morphbench.env.config import RewardScales, TaskConfig, apply_overrides
from morphbench.env.observation import assemble, observation_parts, observation_size, part_slices
from morphbench.env.rewards import REWARD_TERMS, RewardInputs, total_reward
from morphbench.errors import MorphbenchError


def _standing(**changes) -> RewardInputs:
    """A robot standing still, level, at the desired height, commanded to stand."""
    base = RewardInputs(
        command=jnp.zeros(3), base_lin_vel=jnp.zeros(3), base_ang_vel=jnp.zeros(3),
        gravity=jnp.array([0.0, 0.0, -1.0]), base_height_m=jnp.asarray(0.47),
        normalised_force=jnp.zeros(16), action=jnp.zeros(16), last_action=jnp.zeros(16),
        leg_contacts=jnp.zeros(8), first_contact=jnp.zeros(4, bool), air_time_s=jnp.zeros(4),
        swing_peak_m=jnp.zeros(4), landed=jnp.zeros(4, bool), foot_clearance_m=jnp.zeros(4),
        foot_speed_mps=jnp.zeros(4), tracking_sigma=0.5, desired_base_height_m=0.47, air_time_target_s=0.5,
        swing_height_target_m=0.1,
    )
    return base._replace(**{k: jnp.asarray(v) for k, v in changes.items()})


def _weighted(name: str, inputs: RewardInputs) -> float:
    return float(REWARD_TERMS[name](inputs)) * getattr(RewardScales(), name)


def test_tracking_rewards_peak_at_perfect_tracking():
    perfect = _standing(command=[0.5, -0.2, 0.3], base_lin_vel=[0.5, -0.2, 0.0], base_ang_vel=[0, 0, 0.3])
    assert float(REWARD_TERMS["tracking_lin_vel"](perfect)) == pytest.approx(1.0)
    assert float(REWARD_TERMS["tracking_ang_vel"](perfect)) == pytest.approx(1.0)
    lagging = perfect._replace(base_lin_vel=jnp.array([0.0, -0.2, 0.0]), base_ang_vel=jnp.zeros(3))
    assert float(REWARD_TERMS["tracking_lin_vel"](lagging)) == pytest.approx(np.exp(-0.25 / 0.25))
    assert float(REWARD_TERMS["tracking_ang_vel"](lagging)) == pytest.approx(np.exp(-0.09 / 0.25))
    assert _weighted("tracking_lin_vel", lagging) > 0 and _weighted("tracking_ang_vel", lagging) > 0


@pytest.mark.parametrize(
    "term, bad",
    [
        ("base_height", {"base_height_m": 0.37}),
        ("orientation", {"gravity": [0.0, np.sin(0.3), -np.cos(0.3)]}),
        ("lin_vel_z", {"base_lin_vel": [0.0, 0.0, 0.4]}),
        ("ang_vel_xy", {"base_ang_vel": [0.5, -0.5, 0.0]}),
        ("torques", {"normalised_force": np.full(16, 0.5)}),
        ("action_rate", {"action": np.full(16, 0.2)}),
        ("collision", {"leg_contacts": [0, 1, 0, 0, 2, 0, 0, 0]}),
    ],
)
def test_penalties_are_zero_when_ideal_and_negative_otherwise(term, bad):
    assert float(REWARD_TERMS[term](_standing())) == pytest.approx(0.0)
    assert _weighted(term, _standing(**bad)) < 0


def test_penalty_values_on_hand_computed_cases():
    assert float(REWARD_TERMS["base_height"](_standing(base_height_m=0.37))) == pytest.approx(0.01)
    assert float(REWARD_TERMS["orientation"](_standing(gravity=[0.6, 0.0, -0.8]))) == pytest.approx(0.36)
    assert float(REWARD_TERMS["torques"](_standing(normalised_force=np.full(16, 0.5)))) == pytest.approx(4.0)
    assert float(REWARD_TERMS["collision"](_standing(leg_contacts=[0, 1, 0, 0, 2, 0, 0, 0]))) == 2.0


def test_yaw_is_free():
    turned = _standing(command=[0, 0, 1.0], base_ang_vel=[0, 0, 1.0])
    assert float(REWARD_TERMS["ang_vel_xy"](turned)) == 0.0 and float(REWARD_TERMS["orientation"](turned)) == 0.0


def test_feet_air_time_rewards_long_steps_when_asked_to_move():
    walking = dict(command=[0.6, 0.0, 0.0], first_contact=[True, False, False, False])
    assert float(REWARD_TERMS["feet_air_time"](_standing(**walking, air_time_s=[0.7, 0, 0, 0]))) == pytest.approx(0.2)
    assert float(REWARD_TERMS["feet_air_time"](_standing(**walking, air_time_s=[0.3, 0, 0, 0]))) == pytest.approx(-0.2)
    standing_still = dict(walking, command=[0.05, 0.0, 0.0])
    assert float(REWARD_TERMS["feet_air_time"](_standing(**standing_still, air_time_s=[0.7, 0, 0, 0]))) == 0.0


def test_feet_swing_height_charges_each_touch_down_by_how_far_its_peak_missed():
    walking = dict(command=[0.6, 0.0, 0.0], landed=[True, True, False, False])
    term = REWARD_TERMS["feet_swing_height"]
    # (0.03 / 0.1 − 1)² + (0.15 / 0.1 − 1)² = 0.49 + 0.25; feet still in the air are not charged yet
    assert float(term(_standing(**walking, swing_peak_m=[0.03, 0.15, 0.01, 0.0]))) == pytest.approx(0.74)
    assert float(term(_standing(**walking, swing_peak_m=[0.1, 0.1, 0.0, 0.0]))) == pytest.approx(0.0)
    standing_still = dict(walking, command=[0.05, 0.0, 0.0])
    assert float(term(_standing(**standing_still, swing_peak_m=[0.03, 0.0, 0.0, 0.0]))) == 0.0
    assert RewardScales().feet_swing_height == 0.0  # off unless a recipe asks for it


def test_feet_clearance_charges_moving_feet_off_the_swing_height_and_not_planted_ones():
    term = REWARD_TERMS["feet_clearance"]
    # a foot swinging at 1 m/s, 3 cm up: 0.07 × 1; one dragged at 0.25 m/s: 0.1 × 0.5; two planted
    dragging = _standing(foot_clearance_m=[0.03, 0.0, 0.0, 0.0], foot_speed_mps=[1.0, 0.25, 0.0, 0.0])
    assert float(term(dragging)) == pytest.approx(0.07 + 0.05)
    assert float(term(_standing(foot_clearance_m=[0.1, 0.0, 0.0, 0.0], foot_speed_mps=[2.0, 0, 0, 0]))) == 0.0
    assert float(term(_standing())) == 0.0 and RewardScales().feet_clearance == 0.0


def test_total_is_weight_times_dt_clipped_at_zero():
    inputs = _standing(command=[1.0, 0, 0], base_height_m=0.05, base_lin_vel=[0.0, 0, 0])  # sagging: penalties win
    scales = RewardScales()
    total, weighted = total_reward(inputs, scales, 0.02, clip_at_zero=False)
    for name, value in weighted.items():
        assert float(value) == pytest.approx(float(REWARD_TERMS[name](inputs)) * getattr(scales, name) * 0.02)
    assert float(total) == pytest.approx(sum(float(v) for v in weighted.values()))
    assert float(total) < 0
    clipped, _ = total_reward(inputs, scales, 0.02, clip_at_zero=True)
    assert float(clipped) == 0.0
    _, without = total_reward(inputs, dataclasses.replace(scales, base_height=0.0), 0.02, False)
    assert "base_height" not in without and set(without) == set(weighted) - {"base_height"}


def test_observation_layout_is_the_papers():
    for joints, size in ((16, 291), (12, 279)):
        parts = observation_parts(joints, TaskConfig())
        assert observation_size(parts) == size
        assert [p.name for p in parts] == ["command", "joint_pos", "joint_vel", "last_action", "gravity",
                                           "base_lin_vel", "base_ang_vel", "heights"]
        assert part_slices(parts)["heights"] == slice(size - 231, size)


def test_observation_noise_stays_within_its_amplitude_and_switches_off():
    noisy = observation_parts(12, TaskConfig())
    quiet = observation_parts(12, apply_overrides(TaskConfig(), {"noise.enabled": False}))
    values = {p.name: jnp.zeros(p.size) for p in noisy}
    keys = jax.random.split(jax.random.PRNGKey(0), 50)
    samples = np.stack([assemble(noisy, values, k) for k in keys])
    slices = part_slices(noisy)
    for part in noisy:
        block = samples[:, slices[part.name]]
        assert np.abs(block).max() <= part.noise * part.scale + 1e-6
        assert (np.abs(block).max() > 0.5 * part.noise * part.scale) == (part.noise > 0)
    np.testing.assert_array_equal(assemble(quiet, values, keys[0]), np.zeros(279))


def test_scan_offset_noise_moves_the_whole_scan_by_one_bounded_draw():
    plain = apply_overrides(TaskConfig(), {"noise.height_m": 0.0})
    shifted = apply_overrides(plain, {"noise.height_offset_m": 0.1})
    parts, plain_parts = observation_parts(12, shifted), observation_parts(12, plain)
    values = {p.name: jnp.full(p.size, 0.02) for p in parts}
    heights = part_slices(parts)["heights"]
    keys = jax.random.split(jax.random.PRNGKey(1), 200)
    samples = np.stack([assemble(parts, values, k) for k in keys])
    unshifted = np.asarray(assemble(plain_parts, values, keys[0]))
    scan = samples[:, heights]
    # One offset per draw: every point moves together, within ±0.1 m (× the scale of 5).
    np.testing.assert_allclose(scan, np.broadcast_to(scan[:, :1], scan.shape), atol=1e-6)
    offsets = scan[:, 0] - unshifted[heights][0]
    assert np.abs(offsets).max() <= 0.5 + 1e-5 and np.abs(offsets).max() > 0.45
    assert abs(offsets.mean()) < 0.06  # centred on the truth (200 draws of U[−0.5, 0.5])
    # The other parts keep their own noise, drawn as without the offset.
    np.testing.assert_array_equal(samples[0, :heights.start], unshifted[:heights.start])
    quiet = apply_overrides(shifted, {"noise.enabled": False})
    assert all(p.offset_noise == 0 for p in observation_parts(12, quiet))


def test_unknown_override_is_a_clear_error():
    with pytest.raises(MorphbenchError, match="Unknown setting 'noise.loud'"):
        apply_overrides(TaskConfig(), {"noise.loud": True})
    assert apply_overrides(TaskConfig(), {"rewards.torques": 0.0}).rewards.torques == 0.0
