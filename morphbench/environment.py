"""The environment variables that choose the libraries' back ends, checked before any library
reads them: a bad value is one sentence, not a traceback or an abort from XLA's C++.

    MUJOCO_GL      MuJoCo's OpenGL platform (`morphbench play`): egl, osmesa or glfw
    JAX_PLATFORMS  JAX's back ends, a comma list: cpu, cuda, gpu, rocm, tpu
    XLA_FLAGS      XLA's flags (an unknown one aborts the process: tried in a child process first)
    MPLBACKEND     Matplotlib's back end (morphbench draws with Agg; a bad name fails its import)
"""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Mapping

from morphbench.errors import MorphbenchError

MUJOCO_GL_PLATFORMS = ("egl", "osmesa", "glfw")
JAX_PLATFORM_NAMES = ("cpu", "cuda", "gpu", "rocm", "tpu")


def check_environment(environ: Mapping[str, str] = os.environ) -> None:
    """Refuse a value that a library would turn into a traceback or an abort."""
    gl = environ.get("MUJOCO_GL")
    if gl is not None and gl.lower() not in MUJOCO_GL_PLATFORMS:
        raise MorphbenchError(f"MUJOCO_GL={gl!r} is not one of MuJoCo's OpenGL platforms "
                              f"({', '.join(MUJOCO_GL_PLATFORMS)}); unset it to render with EGL.")
    platforms = environ.get("JAX_PLATFORMS")
    if platforms:
        unknown = [p for p in platforms.split(",") if p.strip().lower() not in JAX_PLATFORM_NAMES]
        if unknown:
            raise MorphbenchError(f"JAX_PLATFORMS={platforms!r} names no JAX back end in {', '.join(unknown)!r} "
                                  f"(known: {', '.join(JAX_PLATFORM_NAMES)}); unset it to use the CPU.")
    backend = environ.get("MPLBACKEND")
    if backend:
        _check_matplotlib_backend(backend)


def _check_matplotlib_backend(backend: str) -> None:
    # Matplotlib reads MPLBACKEND when first imported and fails its import on a bad name: import it
    # without the variable, then check the name with its own validator. The variable is put back for
    # child processes; morphbench draws with Agg whatever it says.
    hidden = "matplotlib" not in sys.modules and os.environ.pop("MPLBACKEND", None)
    try:
        from matplotlib import rcsetup

        rcsetup.validate_backend(backend)
    except ValueError:
        raise MorphbenchError(f"MPLBACKEND={backend!r} is not a Matplotlib back end; unset it (morphbench "
                              f"draws with Agg).") from None
    finally:
        if hidden:
            os.environ["MPLBACKEND"] = hidden


def check_jax_environment(environ: Mapping[str, str] = os.environ) -> None:
    """For a command that starts JAX: with XLA_FLAGS set, that XLA takes them (it aborts the whole
    process on an unknown flag, so a child process tries them first, a few seconds); with
    JAX_PLATFORMS set, that JAX finds those back ends here (cuda on a machine without a GPU)."""
    flags = environ.get("XLA_FLAGS")
    if flags:
        child = subprocess.run([sys.executable, "-c", "import jax; jax.devices()"], capture_output=True, text=True,
                               timeout=300, env=dict(environ))
        if child.returncode != 0:
            lines = [line for line in child.stderr.splitlines() if line.strip()]
            said = next((line for line in lines if "XLA_FLAGS" in line), lines[-1] if lines else "no message")
            raise MorphbenchError(f"XLA refuses XLA_FLAGS={flags!r} ({said.split('] ', 1)[-1][:200]}); "
                                  f"it would abort the process on it.")
    platforms = environ.get("JAX_PLATFORMS")
    if not platforms:
        return
    import jax

    try:
        jax.devices()
    except Exception as error:  # a RuntimeError, or (JAX 0.10, cuda without a GPU) a bare AssertionError
        first = str(error).strip().splitlines()[0] if str(error).strip() else "no such device"
        raise MorphbenchError(f"JAX_PLATFORMS={platforms!r}: JAX cannot start that back end on this machine "
                              f"({first}); unset it to use the CPU.") from None
