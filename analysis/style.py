"""What every figure shares: the paper's terrain names and order, stroke labels and colours."""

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
    others = [s for s in strokes if s > 0]
    cmap = plt.get_cmap("viridis")
    colours = {0.0: (0.0, 0.0, 0.0, 1.0)}
    if len(others) == 1:
        colours[others[0]] = (0.80, 0.10, 0.10, 1.0)  # the paper's red prismatic link
    else:
        for i, stroke in enumerate(others):
            colours[stroke] = cmap(0.1 + 0.8 * i / (len(others) - 1))
    return {s: colours[s] for s in strokes}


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
