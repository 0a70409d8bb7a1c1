"""The report's page (index.html): what ran, the checks on the gaits, and every artefact made."""

from __future__ import annotations

import datetime
import html
import json
from pathlib import Path

import pandas as pd

from morphbench import rundir
from morphbench.report.artefacts import ARTEFACTS
from morphbench.report.checks import fall_check, knee_table, speed_check, table_html, walk_section
from morphbench.results import SweepResults


def _budget(results: SweepResults) -> str:
    from morphbench.train.config import PRESETS

    config = results.spec.train_config()
    paper = PRESETS["paper"]
    warmup, warmup_ppo = config.warmup.iterations, config.stage_ppo(warming_up=True)
    if warmup and warmup_ppo.num_envs != config.ppo.num_envs:  # the stages' robots differ
        product = (f"{warmup:,} iterations × {warmup_ppo.env_steps_per_iteration:,} env steps on "
                   f"{html.escape(config.warmup.terrain)}, then {config.iterations - warmup:,} × "
                   f"{config.ppo.env_steps_per_iteration:,}")
        robots = f"{warmup_ppo.num_envs:,}, then {config.ppo.num_envs:,} robots"
    else:
        product = f"{config.iterations:,} iterations × {config.ppo.env_steps_per_iteration:,} env steps"
        robots = f"{config.ppo.num_envs:,} robots"
    text = (f"preset <b>{html.escape(config.preset)}</b>: {product} = <b>{config.num_timesteps / 1e6:.1f} M env "
            f"steps per run</b>, {robots}, terrain {html.escape(config.terrain)}")
    if config.num_timesteps < paper.num_timesteps or config.terrain != paper.terrain:
        text = (f'<div class="warn">This is <b>not</b> the paper\'s training budget. {text}; the paper\'s recipe is '
                f"{paper.iterations:,} iterations × {paper.ppo.env_steps_per_iteration:,} = "
                f"{paper.num_timesteps / 1e6:.1f} M env steps on the {paper.terrain} terrains.</div>")
    return text


def render_page(results: SweepResults, made: dict[str, list[Path]], skipped: dict[str, str], hashes: list[str]) -> str:
    from morphbench.analysis.cot import cot_table, wide_table

    spec, by = results.spec, results.spec.axis.field
    title = f"morphbench report: {results.directory.resolve().name}"
    parts = [f"<h1>{html.escape(title)}</h1>",
             f"<p>Generated {datetime.datetime.now().isoformat(timespec='seconds')} from "
             f"<code>{html.escape(str(results.directory.resolve()))}</code>.</p>",
             f"<p>{_budget(results)}</p>",
             f"<p>{html.escape(_bodies(spec))}; training seeds "
             f"{', '.join(map(str, spec.seeds))}; evaluation: {html.escape(spec.evaluation.terrains)} terrains, "
             f"{spec.evaluation.runs} runs of {spec.evaluation.duration_s:g} s, command seed {spec.evaluation.seed}. "
             f"Recipe hash{'es' if len(hashes) > 1 else ''}: {html.escape(', '.join(hashes) or 'none yet')}.</p>"]
    if len(hashes) > 1:
        parts.append('<div class="warn">The runs were trained with <b>different recipes</b> (reported because '
                     '--allow-mixed-recipes was given): differences may come from the recipe, not the body.</div>')
    actions = sorted(results.cot["policy_action"].unique()) if not results.cot.empty else []
    if actions:
        parts.append(f"<p>The deterministic policy acted by its {' and its '.join(actions)}.</p>")
    if len(actions) > 1:
        parts.append('<div class="warn">The runs were evaluated with <b>different policy actions</b> (mean and '
                     'mode): rerun <code>morphbench evaluate</code> on the older ones, so that every body acts alike.</div>')
    if results.missing:
        parts.append('<div class="warn"><b>Partial sweep.</b><ul>' +
                     "".join(f"<li>{html.escape(m)}</li>" for m in results.missing) + "</ul></div>")
    if not results.tracking.empty:
        parts.append(speed_check(results.tracking, by, results.cot))
    if not results.cot.empty:
        parts.append(fall_check(results.cot, by))
    parts.append(walk_section(results))
    parts.append("<h2>Runs</h2>" + table_html(results.runs))
    if not results.cot.empty:
        parts.append("<h2>Table II: Cost of Transport</h2>" + table_html(_beside_paper(
                         wide_table(cot_table(results.cot, by=by), by), by), index=True)
                     + "<p>Mean ± half-width of the 95% Student-t interval over every training seed and evaluation "
                       "run that stood; fallen runs are counted, not averaged. Files: "
                       '<a href="table2_cot.csv">CSV</a>, <a href="table2_cot.md">Markdown</a>, '
                       '<a href="table2_cot.tex">LaTeX</a>.</p>')
    if not results.cot.empty and results.cot["knee_peak_over_limit"].notna().any():
        parts.append(knee_table(results.cot, by))
    if "paired_cot" in made:
        paired_path = next(path for path in made["paired_cot"] if path.suffix == ".csv")
        if by == "stroke_m":
            heading, text = "plain Spot", "CoT(stroke) − CoT(0) on the same training seed, commands and run; " \
                                          "negative favours the prismatic joint."
        else:
            axis = results.spec.axis
            heading, text = f"the baseline {axis.words}", (
                f"CoT({axis.words}) − CoT(baseline {axis.words}, column baseline_{axis.field}) on the same training "
                f"seed, commands and run; negative favours the other {axis.words}.")
        parts.append(f"<h2>Paired differences against {html.escape(heading)}</h2>"
                     + table_html(pd.read_csv(paired_path)) + f"<p>{html.escape(text)}</p>")
    if "table2_crossed" in made:
        parts.append(_ladder_section(results))
    if "tracking_errors" in made:
        parts.append("<h2>Tracking errors (RMS)</h2>" + table_html(pd.read_csv(made["tracking_errors"][0])))
    for name, paths in made.items():
        pngs = [p for p in paths if p.suffix == ".png"]
        if pngs:
            parts.append(f"<h2>{html.escape(ARTEFACTS[name].title)}</h2>"
                         f'<a href="{pngs[0].name[:-4]}.pdf"><img src="{pngs[0].name}" alt="{name}"></a>')
    if skipped:
        parts.append("<h2>Not made</h2><ul>" + "".join(
            f"<li>{html.escape(ARTEFACTS[n].title)}: {html.escape(r)}</li>" for n, r in skipped.items()) + "</ul>")
    parts.append(f"<h2>sweep.toml</h2><pre>{html.escape((results.directory / 'sweep.toml').read_text())}</pre>")
    provenance = _provenance(results)
    if provenance:
        parts.append(f"<h2>Provenance (first run)</h2><pre>{html.escape(provenance)}</pre>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
             "img{max-width:100%}table.data{border-collapse:collapse;font-size:90%}"
             "table.data td,table.data th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
             ".warn{background:#fff3cd;border:1px solid #e0c060;padding:.6em;margin:1em 0}pre{background:#f6f6f6;padding:.6em}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>{''.join(parts)}</body></html>\n")


def _beside_paper(wide: pd.DataFrame, by: str) -> pd.DataFrame:
    """Table II's cells with the paper's two columns after them, when the sweep compares strokes."""
    from morphbench.analysis.cot import PAPER_TABLE2
    from morphbench.analysis.style import TERRAIN_LABELS

    if by != "stroke_m":
        return wide
    kinds = {label: kind for kind, label in TERRAIN_LABELS.items()}
    paper = [PAPER_TABLE2.get(kinds.get(label, ""), ("—", "—")) for label in wide.index]
    return wide.assign(**{"paper: w/o prismatic": [f"{p[0]}" for p in paper],
                          "paper: 0.15 m stroke": [f"{p[1]}" for p in paper]})


def _ladder_section(results: SweepResults) -> str:
    """Where each body stops on each family, and Table II at the highest level both cross."""
    from morphbench.analysis.ladder import (CROSSED_LEVEL_NOTE, CROSSED_MAX_FALL_SHARE, CROSSED_MIN_SPEED_RATIO,
                                            crossed_level_display, crossed_level_table, highest_crossed,
                                            ladder_summary)

    by = results.spec.axis.field
    summary = ladder_summary(results.ladder, by)
    highest = highest_crossed(summary, by)
    crossed = crossed_level_display(crossed_level_table(results.ladder, summary, by), highest, by)
    return ("<h2>The difficulty ladder: where each body stops</h2>" + table_html(highest)
            + f"<p>The highest ladder level each body crosses (at most {CROSSED_MAX_FALL_SHARE:.0%} of its runs fallen "
              f"and at least {CROSSED_MIN_SPEED_RATIO:.0%} of the commanded speed), and the highest every body crosses; empty where none does. Levels 1-12 run from "
              "0.05 to the paper's evaluation difficulty (0.4 rad, 0.35 m).</p>"
            + "<h2>Table II at the highest level every body crosses</h2>" + table_html(crossed)
            + f"<p>{html.escape(CROSSED_LEVEL_NOTE)} Files: <a href='table2_crossed.csv'>CSV</a>, "
              "<a href='table2_crossed.md'>Markdown</a>, <a href='ladder_summary.csv'>every level</a>, "
              "<a href='ladder_paired.csv'>paired differences per level</a>.</p>")


def _bodies(spec) -> str:
    """'Strokes 0 m, 0.15 m', or, along another axis, 'Stroke 0.15 m; foot radius 0.036 m, 0.05 m'."""
    from morphbench.morphology import AXES, PLAIN_SPOT

    strokes = ", ".join(f"{s:g} m" for s in spec.strokes_m)
    text = f"Stroke{'s' * (len(spec.strokes_m) > 1)} {strokes}"
    for axis in AXES.values():
        if axis.field != "stroke_m" and spec.values(axis) != (getattr(PLAIN_SPOT, axis.field),):
            text += f"; {axis.words} " + ", ".join(f"{v:g} {axis.unit}" for v in spec.values(axis))
    return text



def _provenance(results: SweepResults) -> str:
    for name in results.runs["run_name"]:
        path = rundir.config_path(results.directory / "runs" / name)
        if path.exists():
            record = json.loads(path.read_text())
            return json.dumps({k: record.get(k) for k in ("code", "libraries", "device", "backend")}, indent=2)
    return ""
