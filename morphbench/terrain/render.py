"""Pictures of terrain as people expect to see it: a shaded 3-D surface."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # headless: files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

MAX_SURFACE_POINTS = 160  # per side; matplotlib's 3-D surfaces get slow beyond this


def draw_surface(ax, heights_m: np.ndarray, resolution_m: float, title: str = "") -> None:
    """Draw heights [nrow (y), ncol (x)] on a 3-D axis as a hill-shaded surface in metres."""
    stride = max(1, int(np.ceil(max(heights_m.shape) / MAX_SURFACE_POINTS)))
    z = heights_m[::stride, ::stride].astype(np.float64)
    y, x = np.mgrid[0 : z.shape[0], 0 : z.shape[1]] * resolution_m * stride
    span = max(float(np.ptp(z)), 1e-3)
    shaded = LightSource(azdeg=315, altdeg=45).shade(
        z, cmap=plt.get_cmap("terrain"), vert_exag=1.0 / (resolution_m * stride), blend_mode="soft",
        vmin=z.min() - 0.3 * span, vmax=z.max() + 0.3 * span,
    )
    surface = ax.plot_surface(x, y, z, facecolors=shaded, rstride=1, cstride=1, linewidth=0, antialiased=False,
                              shade=False)
    surface.set_rasterized(True)  # tens of thousands of facets: as vectors a PDF takes seconds and megabytes
    ax.set_box_aspect((np.ptp(x), np.ptp(y), max(span, 0.05 * np.ptp(x))))  # true scale
    ax.zaxis.set_major_locator(MaxNLocator(3))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("height [m]")
    ax.view_init(elev=40, azim=-60)
    if title:
        ax.set_title(title)


def save_surface_image(heights_m: np.ndarray, resolution_m: float, path, title: str = "") -> None:
    figure = plt.figure(figsize=(7, 6))
    ax = figure.add_subplot(projection="3d")
    draw_surface(ax, heights_m, resolution_m, title)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


# The paper's Fig. 2: the six characteristic terrains, (a)–(e) for training and (f) wavy.
FIG2_PANELS = (
    ("smooth_slope", "(a) SmoothSlope"),
    ("rough_slope", "(b) RoughSlope"),
    ("stairs_up", "(c) StairsUp"),
    ("stairs_down", "(d) StairsDown"),
    ("random_obstacles", "(e) RandomObstacles"),
    ("wavy", "(f) Wavy"),
)


def characteristic_terrains_figure(seed: int = 0):
    """Fig. 2 of the paper: one tile of each kind at its evaluation parameters."""
    from morphbench.terrain.generators import eval_params, evaluation_geometry, generate_tile

    figure = plt.figure(figsize=(15, 9))
    for index, (kind, label) in enumerate(FIG2_PANELS):
        ax = figure.add_subplot(2, 3, index + 1, projection="3d")
        geometry = evaluation_geometry(kind)  # each panel on its evaluation grid
        draw_surface(ax, generate_tile(eval_params(kind), seed + index, geometry), geometry.resolution_m, label)
    figure.tight_layout()
    return figure
