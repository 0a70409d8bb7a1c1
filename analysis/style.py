"""What every figure shares: the paper's terrain names and order, body labels and colours.

Figures compare bodies along one parameter, `by`: the stroke (the paper's question) or another
co-design axis of `morphbench.morphology.AXES` (a column of every results table)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only, no screen
import matplotlib.pyplot as plt  # noqa: E402

# Table II's rows, in its order.
TERRAIN_ORDER = ("stairs_up", "stairs_down", "smooth_slope", "rough_slope", "random_obstacles", "wavy", "flat")
TERRAIN_LABELS = {
    "stairs_up": "StairsUp", "stairs_down": "StairsDown", "smooth_slope": "SmoothSlope",
    "rough_slope": "RoughSlope", "random_obstacles": "RandomObstacles", "wavy": "Wavy", "flat": "Flat",
}


def terrain_label(kind: str) -> str:
    return TERRAIN_LABELS.get(kind, kind)


def ordered_terrains(kinds) -> list[str]:
    kinds = set(kinds)
    return [k for k in TERRAIN_ORDER if k in kinds] + sorted(kinds - set(TERRAIN_ORDER))


def stroke_label(stroke_m: float) -> str:
    """The paper's words for its two bodies; other strokes by their length."""
    return "w/o prismatic" if stroke_m == 0 else f"{stroke_m:g} m stroke"


def stroke_colours(strokes) -> dict[float, tuple]:
    """Plain Spot in black; one other stroke in red, several from short (purple) to long (yellow)."""
    strokes = sorted(set(float(s) for s in strokes))
    colours = {0.0: (0.0, 0.0, 0.0, 1.0), **_spread_colours([s for s in strokes if s > 0])}
    return {s: colours[s] for s in strokes}


def _spread_colours(values: list[float]) -> dict[float, tuple]:
    """One value in the paper's red (its prismatic link); several from purple (small) to yellow (large)."""
    if len(values) == 1:
        return {values[0]: (0.80, 0.10, 0.10, 1.0)}
    cmap = plt.get_cmap("viridis")
    return {v: cmap(0.1 + 0.8 * i / (len(values) - 1)) for i, v in enumerate(values)}


def axis_label(by: str) -> str:
    """'prismatic stroke [m]', 'foot radius [m]'."""
    from morphbench.morphology import AXES

    return AXES[by].label


def body_label(by: str, value: float) -> str:
    """The paper's words for its two bodies; another axis's value with its name and unit."""
    from morphbench.morphology import AXES

    return stroke_label(value) if by == "stroke_m" else AXES[by].value_label(value)


def body_colours(by: str, values) -> dict[float, tuple]:
    """Stroke colours for strokes; for another axis one red value, or several from small to large."""
    if by == "stroke_m":
        return stroke_colours(values)
    return _spread_colours(sorted(set(float(v) for v in values)))


def baseline_value(by: str, values) -> float:
    """What other bodies are compared with: plain Spot's value when the sweep has it, else the smallest."""
    from morphbench.morphology import PLAIN_SPOT

    plain = float(getattr(PLAIN_SPOT, by))
    values = [float(v) for v in values]
    return plain if plain in values else min(values)


def panel_grid(count: int, columns: int = 4, size=(3.2, 2.6)):
    """A figure with `count` panels (the spare ones hidden), returns (figure, flat list of axes)."""
    columns = min(columns, count)
    rows = -(-count // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(size[0] * columns, size[1] * rows), squeeze=False,
                                constrained_layout=True)
    axes = list(axes.flat)
    for ax in axes[count:]:
        ax.set_visible(False)
    return figure, axes[:count]
