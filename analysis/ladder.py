"""The difficulty ladder: CoT, falls and speed against each training family's difficulty.

Input: the tidy ladder table of a sweep (`morphbench.results`), one row per evaluation run, with at
least terrain, level, difficulty, the body column `by`, seed (training), eval_seed, run, cot,
mean_speed_mps, commanded_speed_mps, fell.

A body *crosses* a level when at most CROSSED_MAX_FALL_SHARE of its runs there fell and it kept
at least CROSSED_MIN_SPEED_RATIO of the commanded speed (the terrain study's targets): below that
its CoT is not the cost of a gait, and it is drawn hollow and kept out of the crossed-level table.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from morphbench.analysis import cot as cot_analysis
from morphbench.analysis.stats import CONFIDENCE, mean_ci
from morphbench.analysis.style import (baseline_value, body_colours, body_label, ordered_terrains, panel_grid,
                                       terrain_label)

CROSSED_MAX_FALL_SHARE = 0.2
"""At most 1 of 5 runs fallen."""
CROSSED_MIN_SPEED_RATIO = 0.6
"""At least 60% of the commanded planar speed, over every run until it fell."""
DIFFICULTY_LABELS = {"smooth_slope": "slope [rad]", "rough_slope": "slope [rad]", "stairs_up": "step height [m]",
                     "stairs_down": "step height [m]", "random_obstacles": "obstacle height [m]"}
SUMMARY_COLUMNS = ["terrain", "level", "difficulty", "cot_mean", "ci_low", "ci_high", "n", "fell", "runs",
                   "fall_share", "speed_ratio", "crossed"]


def ladder_summary(ladder: pd.DataFrame, by: str = "stroke_m", confidence: float = CONFIDENCE) -> pd.DataFrame:
    """One row per (family, level, body): CoT over the runs that stood, falls, speed ratio, crossed."""
    rows = []
    for (terrain, level, value), group in ladder.groupby(["terrain", "level", by]):
        fell = group["fell"].astype(bool)
        mean, low, high, n = mean_ci(group.loc[~fell, "cot"], confidence)
        commanded = float(group["commanded_speed_mps"].sum())
        ratio = float(group["mean_speed_mps"].sum()) / commanded if commanded > 0 else math.nan
        share = float(fell.mean())
        rows.append({"terrain": terrain, "level": int(level), by: float(value),
                     "difficulty": float(group["difficulty"].iloc[0]), "cot_mean": mean, "ci_low": low,
                     "ci_high": high, "n": n, "fell": int(fell.sum()), "runs": len(group), "fall_share": share,
                     "speed_ratio": ratio,
                     "crossed": bool(share <= CROSSED_MAX_FALL_SHARE and ratio >= CROSSED_MIN_SPEED_RATIO)})
    columns = ["terrain", "level", by, *SUMMARY_COLUMNS[2:]]
    return _ordered(pd.DataFrame(rows, columns=columns), by)


def paired_ladder(ladder: pd.DataFrame, by: str = "stroke_m", confidence: float = CONFIDENCE) -> pd.DataFrame:
    """CoT(body) − CoT(baseline body) on the same seed, commands and run, per family and level
    (`cot.paired_differences` at each level)."""
    baseline = baseline_value(by, ladder[by].unique())
    frames = [cot_analysis.paired_differences(part, baseline, confidence, by=by).assign(level=int(level))
              for level, part in ladder.groupby("level")]
    if not frames:
        return pd.DataFrame(columns=["terrain", "level", *cot_analysis.PAIRED_COLUMNS[1:]])
    paired = pd.concat(frames, ignore_index=True)
    return _ordered(paired[["terrain", "level", *paired.columns[1:-1]]], by)


def pays_from(summary: pd.DataFrame, paired: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """Per family and non-baseline body: the lowest level from which on, wherever both bodies
    cross, the paired interval lies wholly below zero (the body is cheaper); NaN where it never does."""
    baseline = baseline_value(by, summary[by].unique())
    crossed = summary.set_index(["terrain", "level", by])["crossed"]
    rows = []
    for (terrain, value), part in paired.groupby(["terrain", by]):
        part = part.sort_values("level")
        both = [bool(crossed.get((terrain, lv, value), False) and crossed.get((terrain, lv, baseline), False))
                for lv in part["level"]]
        cheaper = [b and h < 0 for b, h in zip(both, part["ci_high"])]
        start = math.nan
        for level, both_cross, is_cheaper in reversed(list(zip(part["level"], both, cheaper))):
            if not both_cross:
                continue  # a level not both cross says nothing either way
            if not is_cheaper:
                break
            start = int(level)
        rows.append({"terrain": terrain, by: float(value), "pays_from_level": start})
    return pd.DataFrame(rows, columns=["terrain", by, "pays_from_level"])


def highest_crossed(summary: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """Per family: the highest level each body crosses, and the highest that every body crosses
    (NaN where none); its difficulty beside it."""
    rows = []
    bodies = sorted(summary[by].unique())
    for terrain in ordered_terrains(summary["terrain"]):
        part = summary[summary["terrain"] == terrain]
        row = {"terrain": terrain}
        for value in bodies:
            levels = part.loc[(part[by] == value) & part["crossed"], "level"]
            row[f"highest_{body_label(by, value)}"] = int(levels.max()) if len(levels) else math.nan
        every = part.groupby("level")["crossed"].agg(lambda c: bool(c.all()) and len(c) == len(bodies))
        common = every[every].index
        row["highest_all_bodies"] = int(common.max()) if len(common) else math.nan
        row["difficulty"] = (float(part.loc[part["level"] == row["highest_all_bodies"], "difficulty"].iloc[0])
                             if len(common) else math.nan)
        rows.append(row)
    return pd.DataFrame(rows)


def crossed_level_table(ladder: pd.DataFrame, summary: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """Table II at the highest level every body crosses, per family (`cot.cot_table` there), with
    the level and its difficulty; families no body pair crosses have no rows."""
    highest = highest_crossed(summary, by)
    frames = []
    for row in highest.itertuples():
        if math.isnan(row.highest_all_bodies):
            continue
        part = ladder[(ladder["terrain"] == row.terrain) & (ladder["level"] == row.highest_all_bodies)]
        frames.append(cot_analysis.cot_table(part, by=by).assign(level=int(row.highest_all_bodies),
                                                                  difficulty=row.difficulty))
    columns = ["terrain", "level", "difficulty", by, *cot_analysis.STAT_COLUMNS]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)


def crossed_level_display(table: pd.DataFrame, highest: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """The crossed-level Table II as text cells, one row per terrain, the paper's numbers (at its own
    difficulty) beside it: what the Markdown file and the report's page both show."""
    values = sorted(set(table[by])) if not table.empty else []
    header = ["Terrain", "level (difficulty)", *[body_label(by, v) for v in values]]
    paper = by == "stroke_m"
    if paper:
        header += ["paper w/o", "paper w/"]
    rows = []
    for row in highest.itertuples():
        cells = [terrain_label(row.terrain)]
        if math.isnan(row.highest_all_bodies):
            cells += ["not crossed by every body at any level run", *["—"] * len(values)]
        else:
            part = table[table["terrain"] == row.terrain]
            unit = DIFFICULTY_LABELS.get(row.terrain, "").split(" [")[-1].rstrip("]")
            cells.append(f"{int(row.highest_all_bodies)} ({row.difficulty:.3g} {unit})")
            cells += [cot_analysis.format_cell(part[part[by] == v].iloc[0]) if (part[by] == v).any() else "—"
                      for v in values]
        if paper:
            cells += [f"{number:.2f}" for number in cot_analysis.PAPER_TABLE2.get(row.terrain, (math.nan,) * 2)]
        rows.append(cells)
    return pd.DataFrame(rows, columns=header)


CROSSED_LEVEL_NOTE = (
    "Cost of Transport at the highest ladder level that every body crosses (at most "
    f"{CROSSED_MAX_FALL_SHARE:.0%} of runs fallen, at least {CROSSED_MIN_SPEED_RATIO:.0%} of the commanded "
    "speed), mean ± half-width of the 95% interval over the runs that stood. The paper's numbers are at "
    "its own, hardest difficulty: they are beside these for direction, not for value.")


def crossed_level_markdown(table: pd.DataFrame, highest: pd.DataFrame, by: str = "stroke_m") -> str:
    display = crossed_level_display(table, highest, by)
    lines = ["| " + " | ".join(display.columns) + " |", "|---" * len(display.columns) + "|"]
    lines += ["| " + " | ".join(cells) + " |" for cells in display.itertuples(index=False)]
    return "\n".join([*lines, "", CROSSED_LEVEL_NOTE]) + "\n"


def plot_ladder(summary: pd.DataFrame, paired: pd.DataFrame, by: str = "stroke_m"):
    """Per family, CoT (top) and the share of runs that fell (bottom) against its difficulty, one
    line per body with 95% intervals; hollow markers where a body does not cross, and a dotted
    line where the first non-baseline body starts to pay (`pays_from`)."""
    terrains = ordered_terrains(summary["terrain"])
    figure, axes = panel_grid(2 * len(terrains), columns=len(terrains), size=(3.0, 2.4))
    colours = body_colours(by, summary[by].unique())
    starts = pays_from(summary, paired, by)
    for column, terrain in enumerate(terrains):
        top, bottom = axes[column], axes[len(terrains) + column]
        part = summary[summary["terrain"] == terrain]
        for value, body in part.groupby(by):
            body = body.sort_values("difficulty")
            colour = colours[float(value)]
            x = body["difficulty"].to_numpy()
            error = np.vstack([body["cot_mean"] - body["ci_low"], body["ci_high"] - body["cot_mean"]])
            top.errorbar(x, body["cot_mean"], yerr=np.nan_to_num(error), color=colour, lw=1.2, capsize=2,
                         label=body_label(by, value))
            crossed = body["crossed"].to_numpy()
            top.scatter(x[crossed], body["cot_mean"].to_numpy()[crossed], color=colour, s=18, zorder=3)
            top.scatter(x[~crossed], body["cot_mean"].to_numpy()[~crossed], facecolors="white", edgecolors=colour,
                        s=18, zorder=3)
            bottom.plot(x, body["fall_share"], color=colour, marker="o", ms=3, lw=1.2)
        for start in starts.loc[starts["terrain"] == terrain, "pays_from_level"].dropna():
            x0 = float(part.loc[part["level"] == start, "difficulty"].iloc[0])
            for ax in (top, bottom):
                ax.axvline(x0, color="0.4", ls=":", lw=1)
            top.annotate("pays from here", (x0, 1), xycoords=("data", "axes fraction"), fontsize=7,
                         ha="left", va="top", color="0.3")
        bottom.axhline(CROSSED_MAX_FALL_SHARE, color="0.6", lw=0.8, ls="--")
        top.set_title(terrain_label(terrain), fontsize=9)
        bottom.set_xlabel(DIFFICULTY_LABELS.get(terrain, "difficulty"), fontsize=8)
        bottom.set_ylim(-0.05, 1.05)
        if column == 0:
            top.set_ylabel("Cost of Transport")
            bottom.set_ylabel("share of runs fallen")
    axes[0].legend(fontsize=7)
    figure.suptitle("CoT and falls against terrain difficulty (hollow: not crossed — over "
                    f"{CROSSED_MAX_FALL_SHARE:.0%} fell or under {CROSSED_MIN_SPEED_RATIO:.0%} of commanded speed)",
                    fontsize=9)
    return figure


def _ordered(frame: pd.DataFrame, by: str) -> pd.DataFrame:
    order = {kind: i for i, kind in enumerate(ordered_terrains(frame["terrain"]))}
    return frame.sort_values(["terrain", "level", by], key=lambda c: c.map(order) if c.name == "terrain" else c,
                             ignore_index=True)
