"""Commanded against measured base motion during evaluation (Figs. 8-10), and tracking errors.

Input: the tidy tracking table of a sweep, one row per (run, terrain, evaluation run, time step),
with the columns stroke_m (or the body parameter `by` names), seed, terrain, run, t, cmd_vx,
cmd_vy, cmd_wz, vx, vy, wz, base_height and desired_height.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from morphbench.analysis.style import body_colours, body_label, ordered_terrains, panel_grid, terrain_label

QUANTITIES = {
    # measured column: (target column, axis label, name of the target)
    "vx": ("cmd_vx", "base vx [m/s]", "commanded"),
    "vy": ("cmd_vy", "base vy [m/s]", "commanded"),
    "wz": ("cmd_wz", "yaw rate [rad/s]", "commanded"),
    "base_height": ("desired_height", "base height [m]", "desired"),
}
ERROR_COLUMNS = ["terrain", "stroke_m", "rms_vx", "rms_vy", "rms_wz", "rms_height", "samples"]
SPEED_COLUMNS = ["commanded_speed_mps", "measured_speed_mps", "ratio"]
BARELY_MOVING_RATIO = 0.25
"""Below this fraction of the commanded speed a policy is standing, not walking: its CoT is not a gait's."""


def plot_tracking(tracking: pd.DataFrame, quantity: str, seed: int | None = None, run: int = 0,
                  by: str = "stroke_m"):
    """One panel per terrain: the target (dashed) and each body's measured value over time, for one
    training seed (the lowest by default) and one evaluation run; every body got the same commands."""
    target, label, target_name = QUANTITIES[quantity]
    seed = int(tracking["seed"].min()) if seed is None else seed
    chosen = tracking[(tracking["seed"] == seed) & (tracking["run"] == run)]
    values = sorted(tracking[by].unique())
    colours = body_colours(by, values)
    terrains = ordered_terrains(chosen["terrain"].unique())
    figure, axes = panel_grid(len(terrains))
    for ax, terrain in zip(axes, terrains):
        part = chosen[chosen["terrain"] == terrain]
        longest = part.loc[part.groupby(by)["t"].transform("size").idxmax()][by]
        reference = part[part[by] == longest]  # the run that lasted longest carries the whole command
        ax.plot(reference["t"], reference[target], color="0.4", linestyle="--", linewidth=1.2, label=target_name)
        for value in values:
            series = part[part[by] == value]
            if not series.empty:
                ax.plot(series["t"], series[quantity], color=colours[value], linewidth=1.0, label=body_label(by, value))
        ax.set_title(terrain_label(terrain))
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if terrains:
        axes[0].legend(fontsize=7)
    figure.suptitle(f"training seed {seed}, evaluation run {run}", fontsize=9)
    return figure


def tracking_errors(tracking: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """Root-mean-square tracking error per terrain and body, over every seed, run and step."""
    rows = []
    order = {kind: i for i, kind in enumerate(ordered_terrains(tracking["terrain"].unique()))}
    groups = sorted(tracking.groupby(["terrain", by]), key=lambda item: (order[item[0][0]], item[0][1]))
    for (terrain, value), part in groups:
        def rms(measured: str) -> float:
            return float(np.sqrt(np.mean((part[measured] - part[QUANTITIES[measured][0]]) ** 2)))

        rows.append({"terrain": terrain, by: float(value), "rms_vx": rms("vx"), "rms_vy": rms("vy"),
                     "rms_wz": rms("wz"), "rms_height": rms("base_height"), "samples": len(part)})
    return pd.DataFrame(rows, columns=["terrain", by, *ERROR_COLUMNS[2:]])


def speed_summary(tracking: pd.DataFrame, per_terrain: bool = False, per_seed: bool = False,
                  by: str = "stroke_m") -> pd.DataFrame:
    """Per body (and terrain, and training seed): mean commanded and measured planar speed over
    every evaluation run and step. Per seed, one policy that stands is not hidden by another that walks."""
    keys = (["terrain"] if per_terrain else []) + [by] + (["seed"] if per_seed else [])
    rows = []
    for key, part in tracking.groupby(keys):
        commanded = float(np.hypot(part["cmd_vx"], part["cmd_vy"]).mean())
        measured = float(np.hypot(part["vx"], part["vy"]).mean())
        rows.append({**dict(zip(keys, key)), "commanded_speed_mps": commanded, "measured_speed_mps": measured,
                     "ratio": measured / commanded if commanded > 0 else np.nan})
    frame = pd.DataFrame(rows, columns=keys + SPEED_COLUMNS)
    return frame.astype({by: float, **({"seed": int} if per_seed else {})})
