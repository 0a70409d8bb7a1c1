"""`morphbench play`: render a trained policy with MuJoCo's offscreen renderer.

Headless machines render through EGL: MuJoCo chooses its OpenGL platform when first imported,
so `MUJOCO_GL=egl` must be set before that (the CLI does; in Python, set it before importing
mujoco or morphbench.env).
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from morphbench import robot_names as names
from morphbench import rundir
from morphbench.env.scene import build_task_model
from morphbench.errors import MorphbenchError
from morphbench.evaluate.protocol import evaluation_commands, evaluation_env, run_task
from morphbench.files import write_atomically
from morphbench.morphology import Morphology
from morphbench.train.policy import load_policy, read_run_config

VIDEO_FPS = 25  # every second control step at 50 Hz
RENDER_MARGIN_M = 10.0
"""Terrain drawn beyond the robot's path on each side. Software OpenGL draws every triangle of a
height field: the evaluation stairs' 2,401 × 2,401 grid took 4.1 s a frame, a 24 m square of it
0.67 s (docs/evaluation.md). From the tracking camera, ground farther than this is a thin strip."""


def render_model(env, morphology: Morphology, base_xy_m: np.ndarray) -> mujoco.MjModel:
    """The scene of `env` (built for `morphology`) for drawing: its height field cut to the robot's
    path (`base_xy_m`, [T, 2]) plus RENDER_MARGIN_M, the same ground at the same place; a plane is
    drawn as it is."""
    terrain = env.terrain.heightfield
    if terrain.is_flat:
        return env.physics.model
    window = terrain.window(tuple(base_xy_m.min(axis=0) - RENDER_MARGIN_M), tuple(base_xy_m.max(axis=0) + RENDER_MARGIN_M))
    return build_task_model(morphology, dataclasses.replace(env.terrain, heightfield=window))


def render_frames(run_dir: str | Path, kind: str, duration_s: float = 10.0, seed: int = 0,
                  which: str = "latest", width: int = 640, height: int = 480,
                  progress: Callable[[str], None] | None = None) -> list[np.ndarray]:
    """Frames of one evaluation run (the protocol's run 0) seen by the tracking camera: the run is
    simulated first, then drawn on the terrain around its path (`render_model`)."""
    record = read_run_config(run_dir)
    policy, morphology = load_policy(run_dir, which), rundir.morphology(record)
    env, reset, step, _ = evaluation_env(morphology, f"eval:{kind}", seed, run_task(record))
    commands = evaluation_commands(seed, 1, env.config.commands)
    state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(seed), 1)), jnp.asarray(commands[:, 0]))
    steps = env.config.steps(duration_s)
    every = max(1, round(1.0 / (VIDEO_FPS * env.config.control_dt_s)))
    poses = []
    for t in range(steps):
        if t == steps // 2:
            state = env.set_command(state, jnp.asarray(commands[:, 1]))
        state = step(state, policy(state.obs))
        if t % every == 0:
            poses.append(np.asarray(state.pipeline_state.qpos[0]))
    model = render_model(env, morphology, np.stack(poses)[:, :2])
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    frames = []
    try:
        for i, qpos in enumerate(poses):
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=names.TRACKING_CAMERA)
            frames.append(renderer.render().copy())
            if progress is not None and ((i + 1) % 50 == 0 or i + 1 == len(poses)):
                progress(f"rendered {i + 1} of {len(poses)} frames")
    finally:
        renderer.close()
    return frames


def write_video(frames: list[np.ndarray], path: str | Path) -> None:
    import imageio.v2 as imageio

    def write(tmp: Path) -> None:
        # imageio starts ffmpeg with subprocess, whose fork is followed at once by exec: JAX's
        # warning about forking a multithreaded process does not apply to it.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
            with imageio.get_writer(tmp, fps=VIDEO_FPS, codec="libx264", quality=7, macro_block_size=8) as writer:
                for frame in frames:
                    writer.append_data(frame)

    write_atomically(path, write)


def write_snapshots(frames: list[np.ndarray], path: str | Path, count: int = 6) -> None:
    """A strip of `count` evenly spaced frames, left to right (like the paper's Figs. 1 and 7)."""
    from PIL import Image

    if not frames:
        raise MorphbenchError("No frames to draw.")
    picks = np.linspace(0, len(frames) - 1, min(count, len(frames))).round().astype(int)
    strip = np.concatenate([frames[i] for i in picks], axis=1)
    write_atomically(path, lambda tmp: Image.fromarray(strip).save(tmp))
