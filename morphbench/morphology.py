"""A robot variant: the parameters a co-design study varies, validated once."""

from __future__ import annotations

import dataclasses
import math

from morphbench.errors import MorphbenchError

# The slide retracts into the lower leg, whose foot sits 0.3365 m below the knee; leaving room for
# the actuator's stator, 0.30 m is the longest stroke the geometry allows.
MAX_STROKE_M = 0.30
PAPER_STROKE_M = 0.15
MIN_FOOT_RADIUS_M = 0.01
MAX_FOOT_RADIUS_M = 0.08
MAX_ACTUATOR_MASS_KG = 5.0


@dataclasses.dataclass(frozen=True)
class Morphology:
    """One Spot variant. Defaults are plain Spot; the paper's variant is `Morphology(0.15)`."""

    stroke_m: float = 0.0
    """Prismatic stroke between knee and foot [m]; 0 means no prismatic joint (12 actuators)."""
    foot_radius_m: float = 0.036
    """Radius of the sphere feet [m] (Menagerie's Spot)."""
    actuator_mass_kg: float = 0.5
    """Mass of each added linear actuator's stator [kg]; only counts when stroke_m > 0."""

    def __post_init__(self) -> None:
        _check_range("stroke", self.stroke_m, 0.0, MAX_STROKE_M, "m")
        _check_range("foot radius", self.foot_radius_m, MIN_FOOT_RADIUS_M, MAX_FOOT_RADIUS_M, "m")
        _check_range("actuator mass", self.actuator_mass_kg, 0.0, MAX_ACTUATOR_MASS_KG, "kg")

    @property
    def has_slide(self) -> bool:
        return self.stroke_m > 0.0

    @property
    def name(self) -> str:
        """A file-name-safe label, e.g. `spot_stroke_150mm`."""
        return f"spot_stroke_{self.stroke_m * 1000:g}mm"

    def xacro_mappings(self) -> dict[str, str]:
        """The xacro arguments that generate this variant."""
        return {
            "stroke": repr(float(self.stroke_m)),
            "foot_radius": repr(float(self.foot_radius_m)),
            "actuator_mass": repr(float(self.actuator_mass_kg)),
        }


def _check_range(what: str, value: object, low: float, high: float, unit: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MorphbenchError(f"The {what} must be a number in {unit}, got {value!r}.")
    if not math.isfinite(value) or not low <= value <= high:
        raise MorphbenchError(
            f"The {what} must be between {low:g} and {high:g} {unit}, got {value:g}."
        )
