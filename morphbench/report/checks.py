"""Checks on the gaits behind a report's numbers: who barely moves, who falls, who misses the
walking benchmark, whose knee asks for torque the real one does not have. Each returns a piece of
the page; a loud warning comes first wherever a comparison would be of policies that fall or stand."""

from __future__ import annotations

import html
import json

import pandas as pd

from morphbench import rundir
from morphbench.results import SweepResults


def table_html(frame: pd.DataFrame, index: bool = False) -> str:
    return frame.to_html(index=index, border=0, classes="data", na_rep="—", float_format=lambda v: f"{v:.3g}")


def speed_check(tracking: pd.DataFrame, by: str = "stroke_m", cot: pd.DataFrame | None = None) -> str:
    """Say loudly when a policy stands rather than walks: a CoT table of standing robots looks like data.

    Checked per trained policy (stroke and seed), so one seed that stands is named even when the
    others walk; then a table of every policy's speed on every terrain."""
    from morphbench.analysis.style import terrain_label
    from morphbench.analysis.tracking import BARELY_MOVING_RATIO, speed_summary

    def policy(row) -> str:
        return f"{_policy_body(by, getattr(row, by))} seed {row.seed}"

    speeds = speed_summary(tracking, per_seed=True, by=by)
    lines = "; ".join(f"{policy(r)}: {r.measured_speed_mps:.2f} m/s of {r.commanded_speed_mps:.2f} m/s commanded"
                      for r in speeds.itertuples())
    by_terrain = speed_summary(tracking, per_terrain=True, per_seed=True, by=by)
    parts = []
    if (speeds["ratio"] < BARELY_MOVING_RATIO).any():
        parts.append(f'<div class="warn"><b>Some policies barely move</b> (under {BARELY_MOVING_RATIO:.0%} of the '
                     f"commanded speed over all terrains): {html.escape(lines)}. Their CoT is the cost of standing, "
                     f"not of a gait; do not read the comparison as one of walking bodies.</div>")
    else:
        parts.append(f"<p>Mean planar speed during evaluation, per policy: {html.escape(lines)}.</p>")
        slow = by_terrain[by_terrain["ratio"] < BARELY_MOVING_RATIO]
        if not slow.empty:
            where = "; ".join(f"{terrain_label(terrain)}: " + ", ".join(f"{policy(r)} at {r.ratio:.0%}"
                                                                         for r in part.itertuples())
                              for terrain, part in slow.groupby("terrain", sort=False))
            parts.append(f'<div class="warn"><b>On some terrains the policies barely move</b> (under '
                         f"{BARELY_MOVING_RATIO:.0%} of the commanded speed): {html.escape(where)}. There the CoT is "
                         f"the cost of standing or stumbling, not of a gait; read the comparison only where every "
                         f"body walks.</div>")
    return "".join(parts) + _speed_table(by_terrain, by, cot)


FALL_WARNING_FRACTION = 0.5
"""A policy that falls in at least this share of a terrain's evaluation runs has no gait there to compare."""


def fall_check(cot: pd.DataFrame, by: str = "stroke_m") -> str:
    """Say loudly where policies fall: Table II averages only the runs that stood, which can be one of five."""
    from morphbench.analysis.style import ordered_terrains, terrain_label

    fell = _fall_counts(cot, by)
    often = fell[fell["sum"] >= FALL_WARNING_FRACTION * fell["size"]].reset_index()
    if often.empty:
        return ""
    sentences = []
    for terrain in ordered_terrains(often["terrain"]):
        rows = often[often["terrain"] == terrain].itertuples()
        sentences.append(f"{terrain_label(terrain)}: " + ", ".join(
            f"{_policy_body(by, getattr(r, by))} seed {r.seed} fell in {r.sum} of {r.size}" for r in rows))
    where = "; ".join(sentences)
    return (f'<div class="warn"><b>On some terrains the policies fall</b> (in at least '
            f"{FALL_WARNING_FRACTION:.0%} of the evaluation runs): {html.escape(where)}. Table II averages the runs "
            f"that stood, so there its CoT is of the few that did, not of a gait that works.</div>")


def _fall_counts(cot: pd.DataFrame, by: str) -> pd.DataFrame:
    """Fallen ('sum') and all ('size') evaluation runs per terrain, body and training seed."""
    return cot.assign(fell=cot["fell"].astype(bool)).groupby(["terrain", by, "seed"])["fell"].agg(["sum", "size"])


def _policy_body(by: str, value: float) -> str:
    from morphbench.analysis.style import body_label

    return f"{value:g} m" if by == "stroke_m" else body_label(by, value)


def _speed_table(speeds: pd.DataFrame, by: str = "stroke_m", cot: pd.DataFrame | None = None) -> str:
    """Measured over commanded planar speed (`speed_summary` per terrain and seed), one row per
    terrain, one column per policy; with the evaluation's falls where there were any, since a run's
    speed counts only until it fell."""
    from morphbench.analysis.style import ordered_terrains, terrain_label

    table = speeds.pivot_table(index="terrain", columns=[by, "seed"], values="ratio")
    table = table.reindex(ordered_terrains(table.index))
    cells = table.map(lambda v: "—" if pd.isna(v) else f"{v:.0%}")
    if cot is not None and not cot.empty:
        for (terrain, value, seed), row in _fall_counts(cot, by).iterrows():
            if row["sum"] and terrain in cells.index and (value, seed) in cells.columns:
                cells.loc[terrain, (value, seed)] += f" ({row['sum']} of {row['size']} fell)"
    cells.index = [terrain_label(t) for t in cells.index]
    cells.columns = [f"{_policy_body(by, value)}, seed {seed}" for value, seed in cells.columns]
    return ("<h2>Speed: measured over commanded</h2>" + cells.to_html(border=0, classes="data")
            + "<p>Mean planar speed over mean commanded planar speed, every evaluation run and step until "
              "it fell; under 25% the policy is standing, 70% or more it walks, if it does not fall.</p>")


def walk_section(results: SweepResults) -> str:
    """The walking benchmark of every run that has a walk.json (`morphbench walk`): whether each
    policy walks on flat ground at all, before any of its costs is read."""
    rows = []
    for name in results.runs["run_name"]:
        path = results.directory / "runs" / name / rundir.WALK
        try:
            summary = json.loads(path.read_text())
            by_command = {r["command"]: r for r in summary["results"]}
            rows.append({"run": name, **{f"{command} (share of target)": f"{r['fraction']:.1%}"
                                         for command, r in by_command.items()},
                         "fell": f"{sum(r['fell'] for r in by_command.values())} of "
                                 f"{sum(r['robots'] for r in by_command.values())}",
                         "targets": "met" if summary["met"] else "missed: " + "; ".join(summary["misses"])})
        except FileNotFoundError:
            continue
        except (OSError, ValueError, KeyError, TypeError):
            rows.append({"run": name, "targets": f"unreadable {rundir.WALK}"})
    if not rows:
        return ""
    return ("<h2>Walking benchmark (flat ground)</h2>" + table_html(pd.DataFrame(rows))
            + "<p>From each run's walk.json (<code>morphbench walk RUN_DIR</code>): distance along each command "
              "over its target (forward 0.5 m/s and sideways 0.3 m/s for 10 s, turning 0.5 rad/s), and falls.</p>")


def knee_table(cot: pd.DataFrame, by: str = "stroke_m") -> str:
    """Per terrain and body: the share of knee samples above the SDK's angle-dependent peak torque
    and the largest ratio to it (`morphbench.evaluate.knee`), over every seed and run."""
    from morphbench.analysis.style import ordered_terrains, terrain_label

    grouped = cot.groupby(["terrain", by])
    table = pd.DataFrame({"share": grouped["knee_over_limit_share"].mean(),
                          "peak": grouped["knee_peak_over_limit"].max()}).reset_index()
    cells = table.assign(cell=[("—" if pd.isna(r.share) else f"{r.share:.1%} (peak {r.peak:.2f}×)")
                               for r in table.itertuples()])
    wide = cells.pivot(index="terrain", columns=by, values="cell")
    wide = wide.reindex(ordered_terrains(wide.index))
    wide.index = [terrain_label(t) for t in wide.index]
    wide.columns = [_policy_body(by, value) for value in wide.columns]
    return ("<h2>Knee torque beyond the real knee's limit</h2>" + wide.to_html(border=0, classes="data")
            + "<p>The model limits each knee to a constant 115 N·m; Spot's knee gives less away from −1.5 rad "
              "(the SDK's angle-dependent table: 31 N·m near straight, 62 N·m in deep flexion). Share of control "
              "steps × knees above the table, mean over runs, and the largest torque over the table. A share of a few "
              "per cent or more means the gait uses torque the real knee does not have.</p>")


