"""`morphbench play`: render a trained policy with MuJoCo's offscreen renderer.

Headless machines render through EGL: MuJoCo chooses its OpenGL platform when first imported,
so `MUJOCO_GL=egl` must be set before that (the CLI does; in Python, set it before importing
mujoco or morphbench.env).
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from pathlib import Path
from typing import Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from morphbench import robot_names as names
from morphbench import rundir
from morphbench.env.scene import task_spec
from morphbench.model import add_textures
from morphbench.errors import MorphbenchError
from morphbench.evaluate.protocol import (evaluation_commands, evaluation_env, run_task, second_command_step,
                                          yaw_frame_velocities)
from morphbench.evaluate.settings import Protocol
from morphbench.files import read_json_object, write_atomically
from morphbench.morphology import Morphology
from morphbench.train.policy import load_policy

VIDEO_FPS = 25  # every second control step at 50 Hz
RENDER_MARGIN_M = 10.0
"""Terrain drawn beyond the robot's path on each side. Software OpenGL draws every triangle of a
height field: the evaluation stairs' 2,401 × 2,401 grid took 4.1 s a frame, a 24 m square of it
0.67 s (docs/evaluation.md). From the tracking camera, ground farther than this is a thin strip."""


@dataclasses.dataclass(frozen=True)
class Rollout:
    """One evaluation run of a policy, kept at the video's frame rate."""

    morphology: Morphology
    env: object
    qpos: np.ndarray  # [frames, nq]
    qvel: np.ndarray  # [frames, nv]
    commands: np.ndarray  # [frames, 3]: vx, vy [m/s], ωz [rad/s] asked of the robot
    times_s: np.ndarray  # [frames]
    fallen: np.ndarray  # [frames]: the base touched the ground at or before this frame


def evaluated_duration_s(run: rundir.RunRecord, level: int | None = None) -> float:
    """How long the run's evaluation ran (eval/protocol.json, or eval/ladder.json for a ladder
    level), so that play switches command when it did; the protocol's default before any evaluation."""
    path = run.directory / rundir.EVAL / (rundir.PROTOCOL if level is None else rundir.LADDER_PROTOCOL)
    if not path.exists():
        return Protocol.duration_s
    duration_s = read_json_object(path, "evaluate the run again").get("duration_s")
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)):
        raise MorphbenchError(f"{str(path)!r} is damaged (duration_s is {duration_s!r}); evaluate the run again.")
    return float(duration_s)


def simulate(run: rundir.RunLike, kind: str, duration_s: float = Protocol.duration_s, seed: int = 0,
             which: str = "latest", level: int | None = None) -> Rollout:
    """The protocol's run 0 of `kind` at command seed `seed`, its first `duration_s`: the same
    terrain, spawn and commands for every run directory, so two bodies can be shown side by side.
    The command changes where the run's evaluation changed it, half-way through the duration it was
    evaluated at (`evaluated_duration_s`), whatever `duration_s` is, so a picture shows the run
    that `morphbench evaluate` measured. level: the ladder's tiling of that training level instead
    of the paper's evaluation difficulty."""
    run = rundir.read_run(run)
    policy, morphology = load_policy(run, which), run.body
    terrain = f"eval:{kind}" if level is None else f"eval:{kind}:{level}"
    env, reset, step, _ = evaluation_env(morphology, terrain, seed, run_task(run))
    commands = evaluation_commands(seed, 1, env.config.commands)
    state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(seed), 1)), jnp.asarray(commands[:, 0]))
    steps = env.config.steps(duration_s)
    switch = second_command_step(env.config, evaluated_duration_s(run, level))  # not this picture's
    every = max(1, round(1.0 / (VIDEO_FPS * env.config.control_dt_s)))
    qpos, qvel, asked, times, fallen, fell = [], [], [], [], [], False
    for t in range(steps):
        if t == switch:
            state = env.set_command(state, jnp.asarray(commands[:, 1]))
        command = commands[0, 1] if t >= switch else commands[0, 0]
        state = step(state, policy(state.obs))
        fell = fell or (bool(state.done[0]) and not bool(state.info["truncation"][0]))
        if t % every == 0:
            qpos.append(np.asarray(state.pipeline_state.qpos[0]))
            qvel.append(np.asarray(state.pipeline_state.qvel[0]))
            asked.append(np.asarray(command))
            times.append((t + 1) * env.config.control_dt_s)
            fallen.append(fell)
    return Rollout(morphology, env, np.stack(qpos), np.stack(qvel), np.stack(asked), np.asarray(times),
                   np.asarray(fallen))


def render_model(env, morphology: Morphology, base_xy_m: np.ndarray) -> mujoco.MjModel:
    """The scene of `env` (built for `morphology`) for drawing: its height field cut to the robot's
    path (`base_xy_m`, [T, 2]) plus RENDER_MARGIN_M, the same ground at the same place; a plane is
    drawn as it is. Styled for a reader (`style_for_video`); the physics is not touched."""
    terrain = env.terrain
    if not terrain.heightfield.is_flat:
        window = terrain.heightfield.window(tuple(base_xy_m.min(axis=0) - RENDER_MARGIN_M),
                                            tuple(base_xy_m.max(axis=0) + RENDER_MARGIN_M))
        terrain = dataclasses.replace(terrain, heightfield=window)
    spec = task_spec(morphology, terrain)
    add_textures(spec)
    model = spec.compile()
    style_for_video(model)
    return model


BODY_RGBA = (0.95, 0.75, 0.1, 1.0)  # Spot's yellow
LEG_RGBA = (0.2, 0.2, 0.22, 1.0)
SLIDE_RGBA = (0.9, 0.25, 0.2, 1.0)  # the prismatic joint's rod: the part the study is about
FOOT_RGBA = (0.12, 0.12, 0.12, 1.0)
TERRAIN_SQUARE_M = 0.5
"""Side of the terrain's checker squares: steps and slopes read against them."""
SUN_DIRECTION = (-0.45, 0.35, -0.82)
"""A low sun from the side: treads and risers, and the two sides of a slope, get different shades."""


def style_for_video(model: mujoco.MjModel) -> None:
    """Colour the robot (body, legs, the slides' rods, feet), put a fine checker on the terrain and
    light it from the side; visual fields only."""
    for geom_id in range(model.ngeom):
        name = model.geom(geom_id).name
        if model.geom_bodyid[geom_id] == 0:
            continue
        rgba = (FOOT_RGBA if name.endswith("_foot") else SLIDE_RGBA if name.endswith("_rod")
                else BODY_RGBA if name == names.BASE_GEOM else LEG_RGBA)
        model.geom_rgba[geom_id] = rgba
        model.geom_matid[geom_id] = -1
    terrain = model.geom(names.TERRAIN_GEOM)
    material = int(terrain.matid[0])
    if material >= 0:
        if terrain.type[0] == mujoco.mjtGeom.mjGEOM_HFIELD:
            # A height field's texture spans it once per repeat; the builtin checker holds 2 × 2 squares,
            # and the field is 2 × size wide.
            size = model.hfield_size[terrain.dataid[0]]
            model.mat_texrepeat[material] = [size[0] / TERRAIN_SQUARE_M, size[1] / TERRAIN_SQUARE_M]
            model.mat_texuniform[material] = 0
        else:
            # texuniform: repeats per metre.
            model.mat_texrepeat[material] = [0.5 / TERRAIN_SQUARE_M, 0.5 / TERRAIN_SQUARE_M]
    direction = np.asarray(SUN_DIRECTION) / np.linalg.norm(SUN_DIRECTION)
    model.light_dir[:] = direction
    model.light_diffuse[:] = 0.75
    model.light_ambient[:] = 0.25
    model.vis.headlight.ambient[:] = 0.15
    model.vis.headlight.diffuse[:] = 0.3
    model.vis.headlight.specular[:] = 0.0


def follow_camera(model: mujoco.MjModel) -> mujoco.MjvCamera:
    """A camera that follows the base from behind and above (its position, not its turns)."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(names.BASE_BODY).id
    # Steep enough to stay above 45° stairs, which a low camera would look out from under.
    camera.distance, camera.elevation, camera.azimuth = 3.0, -50.0, 135.0
    return camera


def caption(rollout: Rollout, frame: int) -> list[str]:
    """Time, command and measured speed in the base's yaw frame, for one frame."""
    vx, vy, wz, _ = yaw_frame_velocities(rollout.qpos[frame], rollout.qvel[frame])
    cx, cy, cw = rollout.commands[frame]
    return [f"{rollout.morphology.describe()}   t = {rollout.times_s[frame]:4.1f} s"
            + ("   FELL" if rollout.fallen[frame] else ""),
            f"command  vx {cx:+.2f}  vy {cy:+.2f} m/s  yaw {cw:+.2f} rad/s",
            f"measured vx {vx:+.2f}  vy {vy:+.2f} m/s  yaw {wz:+.2f} rad/s"]


def draw_text(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """`lines` written on a dark band at the top of the frame."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    line_px = max(12, image.height // 28)
    font = ImageFont.load_default(size=line_px - 2)
    draw.rectangle([0, 0, image.width, 8 + line_px * len(lines)], fill=(0, 0, 0, 150))
    for i, line in enumerate(lines):
        draw.text((8, 4 + line_px * i), line, fill=(255, 255, 255, 255), font=font)
    return np.asarray(image)


def open_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """MuJoCo's offscreen renderer, or one sentence when this machine has no such OpenGL platform
    (MUJOCO_GL=glfw without a display, osmesa without its library)."""
    try:
        with warnings.catch_warnings():  # glfw warns (two lines each) before it fails without a display
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, height, width)
    except Exception as error:  # mujoco.FatalError, PyOpenGL's errors, a missing display: all mean the same
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise MorphbenchError(f"MuJoCo cannot render with MUJOCO_GL={os.environ.get('MUJOCO_GL', '(unset)')} on "
                              f"this machine ({first[:200]}); headless machines render with MUJOCO_GL=egl, "
                              f"morphbench play's default.") from None


def draw(rollout: Rollout, width: int = 640, height: int = 480,
         progress: Callable[[str], None] | None = None) -> list[np.ndarray]:
    """The rollout's frames, drawn on the terrain around its path, captioned."""
    model = render_model(rollout.env, rollout.morphology, rollout.qpos[:, :2])
    data = mujoco.MjData(model)
    camera = follow_camera(model)
    renderer = open_renderer(model, height, width)
    frames = []
    try:
        for i, qpos in enumerate(rollout.qpos):
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            frames.append(draw_text(renderer.render().copy(), caption(rollout, i)))
            if progress is not None and ((i + 1) % 50 == 0 or i + 1 == len(rollout.qpos)):
                progress(f"rendered {i + 1} of {len(rollout.qpos)} frames")
    finally:
        renderer.close()
    return frames


def render_frames(run: rundir.RunLike, kind: str, duration_s: float = Protocol.duration_s, seed: int = 0,
                  which: str = "latest", width: int = 640, height: int = 480,
                  progress: Callable[[str], None] | None = None, compare: rundir.RunLike | None = None,
                  level: int | None = None) -> list[np.ndarray]:
    """Frames of one evaluation run (the protocol's run 0), simulated first and then drawn; with
    `compare`, a second run directory on the same terrain and commands, drawn to the right; with
    `level`, on the ladder's tiling of that level."""
    runs = [rundir.read_run(run)] if compare is None else [rundir.read_run(run), rundir.read_run(compare)]
    sides = []
    for each in runs:
        rollout = simulate(each, kind, duration_s, seed, which, level)
        say = None if progress is None else (lambda line, each=each: progress(f"{each.directory.name}: {line}"
                                                                             if compare else line))
        sides.append(draw(rollout, width, height, say))
    return [np.concatenate(pair, axis=1) for pair in zip(*sides)] if compare else sides[0]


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


def write_snapshots(frames: list[np.ndarray], path: str | Path, count: int = 6, rows: int = 1) -> None:
    """A strip of `count` evenly spaced frames, left to right (like the paper's Figs. 1 and 7);
    with `rows` > 1 each frame is split into that many side-by-side views (`--compare`), one row each."""
    from PIL import Image

    if not frames:
        raise MorphbenchError("No frames to draw.")
    picks = np.linspace(0, len(frames) - 1, min(count, len(frames))).round().astype(int)
    views = [np.split(frames[i], rows, axis=1) for i in picks]
    strip = np.concatenate([np.concatenate([view[row] for view in views], axis=1) for row in range(rows)], axis=0)
    write_atomically(path, lambda tmp: Image.fromarray(strip).save(tmp))
