"""`morphbench play`: render a trained policy with MuJoCo's offscreen renderer.

Headless machines render through EGL: MuJoCo chooses its OpenGL platform when first imported,
so `MUJOCO_GL=egl` must be set before that (the CLI does; in Python, set it before importing
mujoco or morphbench.env).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from morphbench import robot_names as names
from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.evaluate.protocol import evaluation_commands, evaluation_env, run_task
from morphbench.files import write_atomically
from morphbench.train.policy import load_policy, read_run_config

VIDEO_FPS = 25  # every second control step at 50 Hz


def render_frames(run_dir: str | Path, kind: str, duration_s: float = 10.0, seed: int = 0,
                  which: str = "latest", width: int = 640, height: int = 480) -> list[np.ndarray]:
    """Frames of one evaluation run (the protocol's run 0) seen by the tracking camera."""
    import mujoco

    record = read_run_config(run_dir)
    policy = load_policy(run_dir, which)
    env, reset, step, _ = evaluation_env(rundir.morphology(record), f"eval:{kind}", seed, run_task(record))
    commands = evaluation_commands(seed, 1, env.config.commands)
    state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(seed), 1)), jnp.asarray(commands[:, 0]))
    model = env.physics._model
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    frames = []
    try:
        steps = env.config.steps(duration_s)
        every = max(1, round(1.0 / (VIDEO_FPS * env.config.control_dt_s)))
        for t in range(steps):
            if t == steps // 2:
                state = env.set_command(state, jnp.asarray(commands[:, 1]))
            state = step(state, policy(state.obs))
            if t % every == 0:
                data.qpos[:] = np.asarray(state.pipeline_state.qpos[0])
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=names.TRACKING_CAMERA)
                frames.append(renderer.render().copy())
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
