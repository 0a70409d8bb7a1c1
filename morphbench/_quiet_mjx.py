"""Import MuJoCo XLA without its start-up noise; import this before anything that imports brax or mjx.

mujoco.mjx prints "Failed to import warp" (and mujoco_warp) to stdout on every start when the
optional NVIDIA Warp is absent (installed only with the `warp` or `test` extra): MJX's own JAX
engine and MuJoCo C need no Warp, so the two lines only confuse. Everything else mjx prints is
kept. Where Warp is installed (the "warp" backend), its start-up banner and a line per compiled
kernel module are turned off too.
"""

from __future__ import annotations

import contextlib
import io
import sys

_WARP_NOISE = ("Failed to import warp:", "Failed to import mujoco_warp:")

_captured = io.StringIO()
with contextlib.redirect_stdout(_captured):
    from mujoco import mjx  # noqa: F401
for _line in _captured.getvalue().splitlines():
    if not _line.startswith(_WARP_NOISE):
        sys.stdout.write(_line + "\n")
try:
    import warp
except ImportError:
    pass
else:
    warp.config.quiet = True
    warp.config.log_level = warp.LOG_WARNING
