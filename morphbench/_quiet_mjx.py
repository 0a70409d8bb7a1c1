"""Import MuJoCo XLA without its start-up noise; import this before anything that imports brax or mjx.

mujoco.mjx prints "Failed to import warp" (and mujoco_warp) to stdout on every start when the
optional MuJoCo Warp is absent, as it is on a CPU install: MJX's own JAX engine needs no Warp, so
the two lines only confuse. Everything else mjx prints is kept.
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
