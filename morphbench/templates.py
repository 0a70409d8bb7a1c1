"""Where the xacro templates are: the repository's `xacro/` folder, shipped in the wheel."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

SPOT_TEMPLATE = "spot.urdf.xacro"


def template_dir() -> Path:
    """The folder holding the Spot templates, in a source checkout or an installed wheel."""
    # A checkout (or an editable install) keeps them at the top of the repository; a wheel ships
    # the same files as the package data `morphbench/xacro/` (see pyproject.toml).
    checkout = Path(__file__).resolve().parent.parent / "xacro"
    if (checkout / SPOT_TEMPLATE).is_file():
        return checkout
    installed = importlib.resources.files("morphbench") / "xacro"
    return Path(str(installed))


def spot_template() -> Path:
    return template_dir() / SPOT_TEMPLATE
