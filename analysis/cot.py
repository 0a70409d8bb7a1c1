"""Cost of Transport tables: the paper's Table II with intervals, and paired differences.

Input: the tidy CoT table of a sweep, one row per evaluation run, with at least the columns
terrain, stroke_m (or the body parameter `by` names), seed (training seed), eval_seed, run
(evaluation run), cot, fell.

Runs that fell are left out of the means (their CoT covers only the time before the fall) and
counted in `fell`; runs that never moved have no CoT and are left out too.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from morphbench.analysis.stats import CONFIDENCE, mean_ci
from morphbench.analysis.style import baseline_value, body_label, ordered_terrains, terrain_label

STAT_COLUMNS = ["cot_mean", "ci_low", "ci_high", "n", "fell", "runs", "seeds"]
TABLE_COLUMNS = ["terrain", "stroke_m", *STAT_COLUMNS]
"""cot_table's columns when comparing strokes; along another axis its name replaces stroke_m."""
PAIRED_COLUMNS = ["terrain", "stroke_m", "baseline_stroke_m", "diff_mean", "ci_low", "ci_high", "n_pairs", "p_value"]
PAIR_KEYS = ["terrain", "seed", "eval_seed", "run"]
PAPER_TABLE2 = {"stairs_up": (5.06, 1.84), "stairs_down": (3.33, 1.60), "smooth_slope": (0.86, 1.04),
                "rough_slope": (2.74, 1.90), "random_obstacles": (2.88, 1.59), "wavy": (1.17, 1.40),
                "flat": (0.52, 0.72)}
"""The paper's Table II: CoT without and with the 0.15 m prismatic joint, per terrain."""


def cot_table(cot: pd.DataFrame, confidence: float = CONFIDENCE, by: str = "stroke_m") -> pd.DataFrame:
    """One row per (terrain, body): mean CoT and its interval over seeds and runs that stood."""
    rows = []
    for (terrain, value), group in cot.groupby(["terrain", by]):
        stood = group.loc[~group["fell"].astype(bool), "cot"]
        mean, low, high, n = mean_ci(stood, confidence)
        rows.append({"terrain": terrain, by: float(value), "cot_mean": mean, "ci_low": low,
                     "ci_high": high, "n": n, "fell": int(group["fell"].astype(bool).sum()),
                     "runs": len(group), "seeds": group["seed"].nunique()})
    table = pd.DataFrame(rows, columns=["terrain", by, *STAT_COLUMNS])
    order = {kind: i for i, kind in enumerate(ordered_terrains(table["terrain"]))}
    return table.sort_values(["terrain", by], key=lambda c: c.map(order) if c.name == "terrain" else c,
                             ignore_index=True)


def paired_differences(cot: pd.DataFrame, baseline: float | None = None,
                       confidence: float = CONFIDENCE, by: str = "stroke_m") -> pd.DataFrame:
    """CoT(body) − CoT(baseline body) on the same training seed, commands and evaluation run, per
    terrain; the baseline is plain Spot's value of `by` (stroke 0) unless given.

    Pairing removes what both bodies share (the commands drawn, the terrain under them), so the
    interval of the difference is tighter than comparing two means. A pair counts only if both runs
    stood and moved.
    """
    baseline = baseline_value(by, cot[by].unique()) if baseline is None else baseline
    usable = cot[~cot["fell"].astype(bool) & np.isfinite(cot["cot"])]
    base = usable[usable[by] == baseline]
    rows = []
    for value in sorted(v for v in usable[by].unique() if v != baseline):
        other = usable[usable[by] == value]
        pairs = other.merge(base, on=PAIR_KEYS, suffixes=("", "_base"))
        for terrain in ordered_terrains(cot["terrain"]):
            diffs = (pairs.loc[pairs["terrain"] == terrain, "cot"]
                     - pairs.loc[pairs["terrain"] == terrain, "cot_base"]).to_numpy()
            mean, low, high, n = mean_ci(diffs, confidence)
            p_value = float(stats.ttest_1samp(diffs, 0.0).pvalue) if n >= 2 and np.ptp(diffs) > 0 else math.nan
            rows.append({"terrain": terrain, by: float(value), f"baseline_{by}": float(baseline),
                         "diff_mean": mean, "ci_low": low, "ci_high": high, "n_pairs": n, "p_value": p_value})
    return pd.DataFrame(rows, columns=["terrain", by, f"baseline_{by}", *PAIRED_COLUMNS[3:]])


def format_cell(row) -> str:
    """'1.84 ± 0.12' (half-width of the interval), the fallen runs after it; '—' with no data."""
    if row["n"] == 0:
        text = "—"
    elif math.isfinite(row["ci_low"]):
        text = f"{row['cot_mean']:.2f} ± {(row['ci_high'] - row['ci_low']) / 2:.2f}"
    else:
        text = f"{row['cot_mean']:.2f}"
    if row["fell"]:
        text += f" ({row['fell']}/{row['runs']} fell)"
    return text


def wide_table(table: pd.DataFrame, by: str = "stroke_m") -> pd.DataFrame:
    """Table II's layout: one row per terrain, one column per body, formatted cells."""
    values = sorted(table[by].unique())
    terrains = ordered_terrains(table["terrain"])
    cells = {(r["terrain"], r[by]): format_cell(r) for _, r in table.iterrows()}
    return pd.DataFrame(
        [[cells.get((t, v), "—") for v in values] for t in terrains],
        index=pd.Index([terrain_label(t) for t in terrains], name="Terrain"),
        columns=[body_label(by, v) for v in values],
    )


def to_markdown(table: pd.DataFrame, confidence: float = CONFIDENCE, by: str = "stroke_m") -> str:
    wide = wide_table(table, by)
    lines = ["| Terrain | " + " | ".join(wide.columns) + " |", "|---|" + "---|" * len(wide.columns)]
    lines += [f"| {terrain} | " + " | ".join(row) + " |" for terrain, row in zip(wide.index, wide.to_numpy())]
    lines.append("")
    lines.append(f"Cost of Transport, mean ± half-width of the {confidence:.0%} interval over every training seed "
                 f"and evaluation run that stood; runs that fell are counted, not averaged.")
    return "\n".join(lines) + "\n"


def _latex_escape(text: str) -> str:
    return text.replace("%", r"\%").replace("±", r"$\pm$").replace("—", "--").replace("_", r"\_")


def to_latex(table: pd.DataFrame, caption: str, by: str = "stroke_m") -> str:
    """Laid out like the paper's Table II (needs \\usepackage{multirow})."""
    wide = wide_table(table, by)
    k = len(wide.columns)
    header = " & ".join(rf"\multicolumn{{1}}{{c|}}{{{_latex_escape(c)}}}" for c in wide.columns)
    lines = [
        r"\begin{table}[b]", r"\centering", rf"\caption{{{_latex_escape(caption)}}}", r"\label{tab:cot_terrain}",
        rf"\begin{{tabular}}{{|c|{'c' * k}|}}", r"\hline",
        rf"\multirow{{2}}{{*}}{{\textit{{\textbf{{Terrain}}}}}} & \multicolumn{{{k}}}{{c|}}"
        r"{\textit{\textbf{Cost of Transport}}} \\ \cline{2-" + str(k + 1) + "}",
        rf" & {header} \\ \hline",
    ]
    for terrain, row in zip(wide.index, wide.to_numpy()):
        lines.append(rf"\textit{{{terrain}}} & " + " & ".join(_latex_escape(c) for c in row) + r" \\ \hline")
    lines += [r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"
