"""Environment variables that choose back ends: a bad value is one sentence and exit 2, never a
traceback or XLA's abort."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from morphbench.environment import check_environment
from morphbench.errors import MorphbenchError


@pytest.mark.parametrize("name, value, message", [
    ("MUJOCO_GL", "bogus", "MUJOCO_GL='bogus' is not one of MuJoCo's OpenGL platforms (egl, osmesa, glfw)"),
    ("JAX_PLATFORMS", "bogus", "JAX_PLATFORMS='bogus' names no JAX back end in 'bogus'"),
    ("JAX_PLATFORMS", "cpu,quantum", "in 'quantum'"),
    ("MPLBACKEND", "bogus", "MPLBACKEND='bogus' is not a Matplotlib back end"),
])
def test_a_bad_back_end_variable_is_one_sentence(name, value, message):
    with pytest.raises(MorphbenchError, match=message.replace("(", r"\(").replace(")", r"\)")):
        check_environment({name: value})


def test_good_values_pass():
    check_environment({"MUJOCO_GL": "EGL", "JAX_PLATFORMS": "cpu", "MPLBACKEND": "Agg"})
    check_environment({})


def _morphbench(args, **env):
    return subprocess.run([sys.executable, "-m", "morphbench", *args], capture_output=True, text=True, timeout=600,
                          env={**os.environ, **env})


def test_a_back_end_this_machine_lacks_or_a_flag_xla_lacks_is_one_sentence_before_any_work(smoke_run, tmp_path):
    # No GPU here (nor on CI): JAX 0.10 answers cuda with a bare AssertionError from deep inside.
    walk = smoke_run / "walk.json"
    before = walk.stat().st_mtime_ns if walk.exists() else None
    result = _morphbench(["walk", str(smoke_run), "--robots", "2"], JAX_PLATFORMS="cuda")
    if result.returncode == 0:
        pytest.skip("this machine has a CUDA GPU")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "JAX_PLATFORMS='cuda': JAX cannot start that back end on this machine" in result.stderr
    assert (walk.stat().st_mtime_ns if walk.exists() else None) == before
    # A flag XLA does not know: XLA would abort the process from C++; tried in a child first.
    result = _morphbench(["walk", str(smoke_run), "--robots", "2"], XLA_FLAGS="--xla_no_such_flag=1")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "XLA refuses XLA_FLAGS='--xla_no_such_flag=1' (Unknown flag in XLA_FLAGS: --xla_no_such_flag=1)" in result.stderr
    assert (walk.stat().st_mtime_ns if walk.exists() else None) == before
    # An OpenGL platform this machine cannot open: one sentence from the renderer, nothing written.
    result = _morphbench(["play", str(smoke_run), "--terrain", "flat", "--duration", "0.1",
                          "--snapshots", str(tmp_path / "s.png")], MUJOCO_GL="osmesa")
    if result.returncode == 0:
        pytest.skip("this machine has OSMesa")
    assert result.returncode == 2 and "MuJoCo cannot render with MUJOCO_GL=osmesa on this machine" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "s.png").exists()
    # glfw without a display: the same one sentence, without glfw's warnings before it.
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run([sys.executable, "-m", "morphbench", "play", str(smoke_run), "--terrain", "flat",
                             "--duration", "0.1", "--snapshots", str(tmp_path / "s.png")], capture_output=True,
                            text=True, timeout=600, env={**env, "MUJOCO_GL": "glfw"})
    if result.returncode == 0:
        pytest.skip("this machine has a display")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "MuJoCo cannot render with MUJOCO_GL=glfw on this machine" in result.stderr


def test_an_ascii_terminal_gets_the_output_escaped_not_a_traceback():
    result = _morphbench(["terrain", "flat", "--eval"], PYTHONIOENCODING="ascii")
    assert result.returncode == 0, result.stderr
    assert "80 \\xd7 80 vertices" in result.stdout  # the grid's '×', escaped
