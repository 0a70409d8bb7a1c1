"""The walking benchmark: does a trained policy walk where it is told to, on flat ground?

Three commands in turn, each for 10 s from a standing start: forward 0.5 m/s, sideways 0.3 m/s,
yaw 0.5 rad/s. 32 robots, the deterministic policy, the run's own task with the evaluation
protocol's changes (no noise, randomisation or pushes), random headings and spawn points.

For each command: how far each robot went along the command (metres for the linear commands, the
angle turned for yaw), as a fraction of commanded speed × duration; the RMS velocity error after
the first second (the start from rest is not tracking); how many fell (base contact).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from morphbench import rundir
from morphbench.evaluate.protocol import evaluation_env, run_task, yaw_frame_velocities
from morphbench.evaluate.settings import WALK_ROBOTS, WALK_SEED, Protocol
from morphbench.morphology import Morphology
from morphbench.train.policy import load_policy


@dataclasses.dataclass(frozen=True)
class WalkCommand:
    name: str
    command: tuple[float, float, float]
    """vx, vy [m/s], ωz [rad/s] in the base's yaw frame."""


WALK_COMMANDS = (
    WalkCommand("forward", (0.5, 0.0, 0.0)),
    WalkCommand("sideways", (0.0, 0.3, 0.0)),
    WalkCommand("yaw", (0.0, 0.0, 0.5)),
)
DURATION_S = 10.0
SETTLE_S = 1.0
"""The RMS error leaves out the first second: accelerating from rest is not tracking."""


@dataclasses.dataclass(frozen=True)
class Targets:
    """The walking benchmark's targets for the quick preset."""

    forward_fraction: float = 0.9
    """Of the commanded forward distance, on average over robots."""
    rms_error_mps: float = 0.15
    """RMS planar velocity error of the forward and sideways commands."""
    falls: int = 0


def walk_one(policy: Callable, env, reset, step, command: WalkCommand, robots: int, duration_s: float,
             seed: int) -> dict:
    """One command for `duration_s`: distance along it, RMS velocity error and falls."""
    state = reset(jax.random.split(jax.random.PRNGKey(seed), robots))
    state = env.set_command(state, jnp.asarray(command.command, jnp.float32))
    # Index 0 is the start (after reset), so poses and velocities stay aligned step by step.
    qpos, qvel = [np.asarray(state.pipeline_state.qpos)], [np.asarray(state.pipeline_state.qvel)]
    fell = np.zeros(robots, bool)
    for _ in range(env.config.steps(duration_s)):
        state = step(state, policy(state.obs))
        physics = jax.device_get(state.pipeline_state)
        qpos.append(physics.qpos)
        qvel.append(physics.qvel)
        fell |= np.asarray(state.done) > 0
    qpos, qvel = np.stack(qpos), np.stack(qvel)
    vx, vy, wz, yaw = yaw_frame_velocities(qpos, qvel)
    start_yaw = yaw[0]
    vx, vy, wz = vx[1:], vy[1:], wz[1:]  # the start is at rest: tracking is measured after it
    commanded = np.asarray(command.command)
    settle = env.config.steps(SETTLE_S) if duration_s > 2 * SETTLE_S else 0  # short runs: every step
    if command.name == "yaw":
        turned = np.unwrap(yaw, axis=0)
        along = turned[-1] - turned[0]
        error = wz - commanded[2]
        target = commanded[2] * duration_s
    else:
        direction = commanded[:2] / np.linalg.norm(commanded[:2])
        moved = qpos[-1, :, :2] - qpos[0, :, :2]
        # The command's direction in the world at the start, from each robot's initial heading.
        cos, sin = np.cos(start_yaw), np.sin(start_yaw)
        world = np.stack([cos * direction[0] - sin * direction[1], sin * direction[0] + cos * direction[1]], -1)
        along = np.sum(moved * world, axis=-1)
        error = np.hypot(vx - commanded[0], vy - commanded[1])
        target = float(np.linalg.norm(commanded[:2])) * duration_s
    rms = float(np.sqrt(np.mean(np.square(error[settle:]))))
    return {
        "command": command.name, "vx_mps": commanded[0], "vy_mps": commanded[1], "wz_radps": commanded[2],
        "target": target, "unit": "rad" if command.name == "yaw" else "m",
        "mean_along": float(along.mean()), "min_along": float(along.min()),
        "fraction": float(along.mean() / target), "rms_error": rms,
        "rms_unit": "rad/s" if command.name == "yaw" else "m/s", "fell": int(fell.sum()), "robots": robots,
    }


def verdict(results: list[dict], targets: Targets = Targets()) -> tuple[bool, list[str]]:
    """Whether the targets are met, and a sentence for each that is not."""
    misses = []
    by_name = {r["command"]: r for r in results}
    forward = by_name.get("forward")
    if forward and forward["fraction"] < targets.forward_fraction:
        shown = ".0%" if f"{forward['fraction']:.0%}" != f"{targets.forward_fraction:.0%}" else ".1%"  # not "90% < 90%"
        misses.append(f"forward distance {forward['fraction']:{shown}} of commanded < {targets.forward_fraction:.0%}")
    for name in ("forward", "sideways"):
        if name in by_name and by_name[name]["rms_error"] > targets.rms_error_mps:
            misses.append(f"{name} RMS error {by_name[name]['rms_error']:.3f} m/s > {targets.rms_error_mps} m/s")
    falls = sum(r["fell"] for r in results)
    if falls > targets.falls:
        misses.append(f"{falls} falls")
    return not misses, misses


def walk_benchmark(run: rundir.RunLike, which: str = "latest", robots: int = WALK_ROBOTS,
                   duration_s: float = DURATION_S, seed: int = WALK_SEED, commands: tuple[WalkCommand, ...] = WALK_COMMANDS,
                   action: str = Protocol.action) -> dict:
    """Run every command on the run's policy (acting by `action`, as `load_policy`); returns
    {stroke_m, results, met, misses}."""
    run = rundir.read_run(run)
    morphology = run.body
    env, reset, step, _ = evaluation_env(morphology, "flat", 0, run_task(run), spawn_at_centre=False)
    policy = load_policy(run, which, action)
    results = [walk_one(policy, env, reset, step, command, robots, duration_s, seed) for command in commands]
    met, misses = verdict(results)
    return {"stroke_m": morphology.stroke_m, "morphology": morphology.record(), "checkpoint": which, "action": action,
            "duration_s": duration_s, "results": results, "met": met, "misses": misses}


def format_results(summary: dict) -> str:
    body = Morphology.from_record(summary).describe()  # a walk.json before bodies had more than a stroke: plain Spot's
    # walk.json files from before the policy acted by its mean acted by the mode.
    lines = [f"{body}, {summary['checkpoint']} checkpoint acting by its {summary.get('action', 'mode')}, "
             f"{summary['duration_s']:g} s per command"]
    for r in summary["results"]:
        lines.append(
            f"  {r['command']:<8} {r['mean_along']:6.2f} {r['unit']} of {r['target']:.1f} ({r['fraction']:5.0%}, "
            f"worst {r['min_along']:.2f})  RMS error {r['rms_error']:.3f} {r['rms_unit']}  fell {r['fell']}/{r['robots']}")
    lines.append("  targets met" if summary["met"] else "  targets not met: " + "; ".join(summary["misses"]))
    return "\n".join(lines)


def write_results(run: rundir.RunLike, summary: dict) -> Path:
    from morphbench.files import write_text_atomically

    path = rundir.directory_of(run) / rundir.WALK
    write_text_atomically(path, json.dumps(summary, indent=2))
    return path
