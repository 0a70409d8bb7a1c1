"""The paper's evaluation protocol (section IV-B) and the tidy tables it writes.

For each terrain: a 5 × 5 tiling at the evaluation parameters, the robot spawned at the centre
tile's platform, one random (vx, vy, ωz) command for the first half and another for the second,
no noise, pushes or randomisation, the deterministic policy. Runs of one terrain go in parallel.
Commands come from the seed alone, so every morphology evaluated with the same seed gets the same
commands and headings, run by run.

Power is sampled once per control step (50 Hz): the actuator forces of the step's last physics
substep times the joint velocities at its end. The same samples give each run's knee torque
beyond the SDK's angle-dependent limit (`knee.py`).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from morphbench import robot_names as names
from morphbench import rundir
from morphbench.env import make_env
from morphbench.env.config import CommandConfig
from morphbench.evaluate.cot import cost_of_transport
from morphbench.evaluate.knee import knee_excess
from morphbench.evaluate.parts import FinishedParts, evaluation_key
from morphbench.evaluate.settings import Protocol, evaluation_task
from morphbench.files import existing_output_folder, remove_stale_temporaries, write_atomically
from morphbench.morphology import Morphology
from morphbench.terrain.generators import EVALUATION_KINDS
from morphbench.train.policy import load_policy

MIN_COMMAND_SPEED_MPS = 0.3
"""Commands slower than this are drawn again, so the CoT's mean speed is never near zero."""
COT_COLUMNS = rundir.COT_COLUMNS


def evaluation_commands(seed: int, runs: int, ranges: CommandConfig = CommandConfig()) -> np.ndarray:
    """[runs, 2, 3] commands (first half, second half) from the training ranges."""
    rng = np.random.default_rng(seed)
    low = np.array([ranges.vx_mps[0], ranges.vy_mps[0], ranges.wz_radps[0]])
    high = np.array([ranges.vx_mps[1], ranges.vy_mps[1], ranges.wz_radps[1]])
    commands = np.empty((runs, 2, 3))
    for index in np.ndindex(runs, 2):
        while True:
            command = rng.uniform(low, high)
            if np.hypot(command[0], command[1]) >= MIN_COMMAND_SPEED_MPS:
                commands[index] = command
                break
    return commands


def run_task(run: rundir.RunRecord) -> tuple[tuple[str, object], ...]:
    """The task a run trained on, with the protocol's changes (`settings.TASK_CHANGES`), hashable."""
    return tuple(sorted(evaluation_task(dict(run.task_overrides)).items()))


@functools.lru_cache(maxsize=16)
def evaluation_env(body: Morphology | float, terrain: str, seed: int, task: tuple[tuple[str, object], ...],
                   spawn_at_centre: bool = True):
    """The env of a run's body (`RunRecord.body`, or a stroke of plain Spot) and task (`run_task`)
    on `terrain` ('eval:KIND' or a training terrain), and its compiled functions (cached: compiling
    takes seconds)."""
    morphology = body if isinstance(body, Morphology) else Morphology(body)
    env = make_env(morphology, terrain, "mujoco", seed=seed,
                   **{**dict(task), "spawn_at_centre": spawn_at_centre, "terrain_seed": seed})
    return env, jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step)), jax.jit(jax.vmap(env.base_height_m))


def _rotation_matrices(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = (quat / np.linalg.norm(quat, axis=-1, keepdims=True)).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def yaw_frame_velocities(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, ...]:
    """vx, vy [m/s] of the base in its yaw frame, ωz [rad/s] about world z, and the yaw [rad]."""
    shape = qpos.shape[:-1]
    rotation = _rotation_matrices(qpos[..., 3:7].reshape(-1, 4)).reshape(shape + (3, 3))
    yaw = np.arctan2(rotation[..., 1, 0], rotation[..., 0, 0])
    cos, sin = np.cos(yaw), np.sin(yaw)
    vx = cos * qvel[..., 0] + sin * qvel[..., 1]  # the free joint's linear velocity is in the world frame
    vy = -sin * qvel[..., 0] + cos * qvel[..., 1]
    wz = np.einsum("...ij,...j->...i", rotation, qvel[..., 3:6])[..., 2]  # its angular velocity in the body's
    return vx, vy, wz, yaw


def second_command_step(config, duration_s: float) -> int:
    """The control step at which a run of `duration_s` switches to its second command: half-way."""
    return config.steps(duration_s) // 2


def rollout(policy: Callable, body: Morphology | float, kind: str, runs: int, duration_s: float, seed: int,
            task: tuple[tuple[str, object], ...], level: int | None = None) -> dict:
    """Run the protocol on one terrain with the run's body and task (`run_task`); per-step arrays
    [T, runs, ...]. level: the tiling at that training level instead of the evaluation parameters."""
    terrain = f"eval:{kind}" if level is None else f"eval:{kind}:{level}"
    env, reset, step, base_height = evaluation_env(body, terrain, seed, task)
    commands = evaluation_commands(seed, runs, env.config.commands)
    state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(seed), runs)), jnp.asarray(commands[:, 0]))
    steps, switch = env.config.steps(duration_s), second_command_step(env.config, duration_s)
    layout = env.layout
    log = {k: [] for k in ("qpos", "qvel", "force", "foot_pos", "fell", "command", "base_height")}
    for t in range(steps):
        if t == switch:
            state = env.set_command(state, jnp.asarray(commands[:, 1]))
        command = np.asarray(state.info["command"])
        state = step(state, policy(state.obs))
        physics = jax.device_get(state.pipeline_state)
        log["qpos"].append(physics.qpos)
        log["qvel"].append(physics.qvel)
        log["force"].append(physics.sensordata[:, layout.actuator_force_adr])
        log["foot_pos"].append(physics.sensordata[:, layout.foot_pos_adr])  # [runs, 4, 3], world frame
        # A fall is a termination; the time limit (a truncation) is not.
        log["fell"].append((np.asarray(state.done) > 0) & (np.asarray(state.info["truncation"]) == 0))
        log["command"].append(command)
        log["base_height"].append(np.asarray(base_height(state.pipeline_state.qpos)))
    data = {k: np.stack(v) for k, v in log.items()}
    data.update(env=env, dt=env.config.control_dt_s)
    return data


def tables(data: dict, kind: str, seed: int, stroke_m: float) -> tuple[list[dict], pd.DataFrame]:
    """CoT rows and the tracking time series of one terrain; a run is cut where it fell."""
    env, dt = data["env"], data["dt"]
    layout = env.layout
    qpos, qvel = data["qpos"], data["qvel"]
    steps, runs = data["fell"].shape
    vx, vy, wz, _ = yaw_frame_velocities(qpos, qvel)
    speed = np.hypot(qvel[..., 0], qvel[..., 1])
    joint_velocity = qvel[..., layout.joint_qvel_adr]
    joints = names.actuated_joint_names(stroke_m > 0)
    slides = [(name, adr) for name, adr in zip(joints, layout.joint_qpos_adr) if name.endswith(names.SLIDE_JOINT_SUFFIX)]
    knees = [index for index, name in enumerate(joints) if name.endswith(f"_{names.KNEE_JOINT_SUFFIX}")]
    knee_angle = qpos[..., layout.joint_qpos_adr[knees]]
    rows, frames = [], []
    for run in range(runs):
        falls = np.flatnonzero(data["fell"][:, run])
        fell = falls.size > 0
        end = int(falls[0]) + 1 if fell else steps
        cot = (cost_of_transport(data["force"][:end, run], joint_velocity[:end, run], layout.total_mass_kg,
                                 speed[:end, run]) if speed[:end, run].mean() > 0 else float("nan"))
        knee_share, knee_peak = knee_excess(data["force"][:end, run][:, knees], knee_angle[:end, run])
        rows.append({"terrain": kind, "run": run, "seed": seed, "stroke_m": stroke_m, "cot": cot,
                     "mean_speed_mps": float(speed[:end, run].mean()),
                     "distance_m": float(speed[:end, run].sum() * dt), "fell": bool(fell),
                     "duration_s": end * dt, "knee_over_limit_share": knee_share,
                     "knee_peak_over_limit": knee_peak})
        frame = pd.DataFrame({
            "t": (np.arange(end) + 1) * dt, "terrain": kind, "run": run,
            "cmd_vx": data["command"][:end, run, 0], "cmd_vy": data["command"][:end, run, 1],
            "cmd_wz": data["command"][:end, run, 2],
            "vx": vx[:end, run], "vy": vy[:end, run], "wz": wz[:end, run],
            "base_height": data["base_height"][:end, run], "desired_height": env.config.desired_base_height_m,
        })
        for name, adr in slides:
            frame[name] = qpos[:end, run, adr]
        frames.append(frame)
    return rows, pd.concat(frames, ignore_index=True)


def evaluate(run: rundir.RunLike, terrains: tuple[str, ...] = EVALUATION_KINDS, runs: int = Protocol.runs,
             duration_s: float = Protocol.duration_s, seed: int = Protocol.seed, which: str = Protocol.checkpoint,
             print_fn: Callable[[str], None] = functools.partial(print, flush=True),
             adapt_policy: Callable[[Callable], Callable] | None = None, action: str = Protocol.action) -> Path:
    """Evaluate a trained run; writes RUN_DIR/eval/cot.csv and RUN_DIR/eval/tracking.parquet.
    adapt_policy wraps the loaded policy, for analyses that change what it sees
    (docs/experiments/scripts/blind_scan.py)."""
    run = rundir.read_run(run)
    existing_output_folder(run.directory / rundir.EVAL, "evaluation")  # before the rollouts, not after
    checked = Protocol(",".join(terrains), runs, duration_s, seed, which, action).checked()
    runs, duration_s, seed = checked.runs, checked.duration_s, checked.seed
    policy = load_policy(run, which, action)
    if adapt_policy is not None:
        policy = adapt_policy(policy)
    morphology, task = run.body, run_task(run)
    out = run.directory / rundir.EVAL
    # An adapted policy is not the checkpoint's: its parts are never kept.
    parts = FinishedParts(out, "protocol", None if adapt_policy is not None else evaluation_key(run, which, task, {
        "runs": runs, "duration_s": duration_s, "seed": seed, "action": action}))
    cot_rows, tracking = [], []
    for number, kind in enumerate(terrains, 1):
        finished = parts.get(kind)
        if finished:
            rows, frame = finished["cot"].to_dict("records"), finished["tracking"]
        else:
            rows, frame = tables(rollout(policy, morphology, kind, runs, duration_s, seed, task), kind, seed,
                                 morphology.stroke_m)
            parts.put(kind, {"cot": pd.DataFrame(rows, columns=COT_COLUMNS), "tracking": frame})
        cot_rows += rows
        tracking.append(frame)
        fell = sum(r["fell"] for r in rows)
        stood = [r["cot"] for r in rows if not r["fell"] and np.isfinite(r["cot"])]
        mean_cot = float(np.mean(stood)) if stood else float("nan")
        print_fn(f"[{number}/{len(terrains)}] {kind:<17} CoT {mean_cot:6.3f} (runs that stood)  "
                 f"speed {np.mean([r['mean_speed_mps'] for r in rows]):.2f} m/s  fell {fell}/{runs}"
                 + ("  (kept from an interrupted evaluation)" if finished else ""))
    out.mkdir(exist_ok=True)
    # protocol.json is the evaluation's commit: it goes first and comes back last, so a killed or
    # failed write leaves cot.csv and tracking.parquet without it, which every reader takes as no
    # evaluation (and a sweep redoes), never as a mix of two evaluations.
    (out / rundir.PROTOCOL).unlink(missing_ok=True)
    remove_stale_temporaries(out, [rundir.COT, rundir.TRACKING, rundir.PROTOCOL])
    cot = pd.DataFrame(cot_rows, columns=COT_COLUMNS)
    write_atomically(out / rundir.COT, lambda tmp: cot.to_csv(tmp, index=False))
    series = pd.concat(tracking, ignore_index=True)
    write_atomically(out / rundir.TRACKING, lambda tmp: series.to_parquet(tmp, index=False))
    write_atomically(out / rundir.PROTOCOL, lambda tmp: tmp.write_text(json.dumps(
        {"terrains": list(terrains), "runs": runs, "duration_s": duration_s, "seed": seed, "checkpoint": which,
         "action": action, "min_command_speed_mps": MIN_COMMAND_SPEED_MPS}, indent=2)))
    parts.clear()
    print_fn(f"{int(cot['fell'].sum())} of {len(cot)} runs fell (kept in cot.csv, flagged in 'fell'); "
             f"wrote {out / 'cot.csv'} and {out / 'tracking.parquet'}")
    return out
