"""Cost of Transport tables: the paper's Table II with intervals, and paired differences.

Input: the tidy CoT table of a sweep, one row per evaluation run, with at least the columns
terrain, stroke_m, seed (training seed), eval_seed, run (evaluation run), cot, fell.

Runs that fell are left out of the means (their CoT covers only the time before the fall) and
counted in `fell`; runs that never moved have no CoT and are left out too.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from morphbench.analysis.stats import CONFIDENCE, mean_ci
from morphbench.analysis.style import ordered_terrains, stroke_label, terrain_label

TABLE_COLUMNS = ["terrain", "stroke_m", "cot_mean", "ci_low", "ci_high", "n", "fell", "runs", "seeds"]
PAIRED_COLUMNS = ["terrain", "stroke_m", "baseline_stroke_m", "diff_mean", "ci_low", "ci_high", "n_pairs", "p_value"]
PAIR_KEYS = ["terrain", "seed", "eval_seed", "run"]


def cot_table(cot: pd.DataFrame, confidence: float = CONFIDENCE) -> pd.DataFrame:
    """One row per (terrain, stroke): mean CoT and its interval over seeds and runs that stood."""
    rows = []
    for (terrain, stroke), group in cot.groupby(["terrain", "stroke_m"]):
        stood = group.loc[~group["fell"].astype(bool), "cot"]
        mean, low, high, n = mean_ci(stood, confidence)
        rows.append({"terrain": terrain, "stroke_m": float(stroke), "cot_mean": mean, "ci_low": low,
                     "ci_high": high, "n": n, "fell": int(group["fell"].astype(bool).sum()),
                     "runs": len(group), "seeds": group["seed"].nunique()})
    table = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    order = {kind: i for i, kind in enumerate(ordered_terrains(table["terrain"]))}
    return table.sort_values(["terrain", "stroke_m"], key=lambda c: c.map(order) if c.name == "terrain" else c,
                             ignore_index=True)


def paired_differences(cot: pd.DataFrame, baseline_stroke_m: float = 0.0,
                       confidence: float = CONFIDENCE) -> pd.DataFrame:
    """CoT(stroke) − CoT(baseline) on the same training seed, commands and evaluation run, per terrain.

    Pairing removes what both bodies share (the commands drawn, the terrain under them), so the
    interval of the difference is tighter than comparing two means. A pair counts only if both runs
    stood and moved.
    """
    usable = cot[~cot["fell"].astype(bool) & np.isfinite(cot["cot"])]
    baseline = usable[usable["stroke_m"] == baseline_stroke_m]
    rows = []
    for stroke in sorted(s for s in usable["stroke_m"].unique() if s != baseline_stroke_m):
        other = usable[usable["stroke_m"] == stroke]
        pairs = other.merge(baseline, on=PAIR_KEYS, suffixes=("", "_base"))
        for terrain in ordered_terrains(cot["terrain"]):
            diffs = (pairs.loc[pairs["terrain"] == terrain, "cot"]
                     - pairs.loc[pairs["terrain"] == terrain, "cot_base"]).to_numpy()
            mean, low, high, n = mean_ci(diffs, confidence)
            p_value = float(stats.ttest_1samp(diffs, 0.0).pvalue) if n >= 2 and np.ptp(diffs) > 0 else math.nan
            rows.append({"terrain": terrain, "stroke_m": float(stroke), "baseline_stroke_m": baseline_stroke_m,
                         "diff_mean": mean, "ci_low": low, "ci_high": high, "n_pairs": n, "p_value": p_value})
    return pd.DataFrame(rows, columns=PAIRED_COLUMNS)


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


def wide_table(table: pd.DataFrame) -> pd.DataFrame:
    """Table II's layout: one row per terrain, one column per stroke, formatted cells."""
    strokes = sorted(table["stroke_m"].unique())
    terrains = ordered_terrains(table["terrain"])
    cells = {(r["terrain"], r["stroke_m"]): format_cell(r) for _, r in table.iterrows()}
    return pd.DataFrame(
        [[cells.get((t, s), "—") for s in strokes] for t in terrains],
        index=pd.Index([terrain_label(t) for t in terrains], name="Terrain"),
        columns=[stroke_label(s) for s in strokes],
    )


def to_markdown(table: pd.DataFrame, confidence: float = CONFIDENCE) -> str:
    wide = wide_table(table)
    lines = ["| Terrain | " + " | ".join(wide.columns) + " |", "|---|" + "---|" * len(wide.columns)]
    lines += [f"| {terrain} | " + " | ".join(row) + " |" for terrain, row in zip(wide.index, wide.to_numpy())]
    lines.append("")
    lines.append(f"Cost of Transport, mean ± half-width of the {confidence:.0%} interval over every training seed "
                 f"and evaluation run that stood; runs that fell are counted, not averaged.")
    return "\n".join(lines) + "\n"


def _latex_escape(text: str) -> str:
    return text.replace("%", r"\%").replace("±", r"$\pm$").replace("—", "--").replace("_", r"\_")


def to_latex(table: pd.DataFrame, caption: str) -> str:
    """Laid out like the paper's Table II (needs \\usepackage{multirow})."""
    wide = wide_table(table)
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
