"""`morphbench report DIR`: every figure and table of a sweep, and a page that shows them.

    DIR/report/index.html            the page: what ran (config, training budget), what is missing, all results
    DIR/report/<artefact>.png|.pdf   each figure
    DIR/report/table2_cot.csv|.md|.tex, paired_cot.csv, tracking_errors.csv, runs.csv
    DIR/report/ladder_cot.png|.pdf, ladder_summary.csv, ladder_paired.csv, table2_crossed.csv|.md
                                     the difficulty ladder, where runs climbed it

Each artefact has one function here; `paper_figures/<artefact>.py DIR` calls the same one, so the
report and the paper's figures can never disagree.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import html
import json
from pathlib import Path
from typing import Callable

import pandas as pd

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.files import current_umask, lock_exclusively, refuse_unsafe_entries_inside, write_atomically, write_text_atomically
from morphbench.results import SweepResults, check_recipes, load_sweep

REPORT_DIR = "report"
REPORT_LOCK = ".report.lock"
STAGING_PREFIX = ".report-"
"""DIR/.report-*/: a report being written (or the one it replaces); a killed report leaves one,
which the next report removes."""


@dataclasses.dataclass(frozen=True)
class Artefact:
    title: str
    make: Callable[[SweepResults | None, Path], list[Path]]
    """Writes its files into the folder and returns them; raises Unavailable when the data is missing."""
    needs_sweep: bool = True


class Unavailable(Exception):
    """The sweep does not (yet) hold what this artefact needs."""


def save_figure(figure, stem: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    paths = []
    for suffix in (".png", ".pdf"):
        path = stem.with_suffix(suffix)
        write_atomically(path, lambda tmp: figure.savefig(tmp, dpi=150))
        paths.append(path)
    plt.close(figure)
    return paths


def _need(frame: pd.DataFrame, what: str) -> pd.DataFrame:
    if frame.empty:
        raise Unavailable(f"no run has {what} yet")
    return frame


@functools.lru_cache(maxsize=1)
def _fig2_files() -> dict[str, bytes]:
    """Fig. 2 depends on no results, and drawing six 3-D surfaces takes seconds: draw it once per process."""
    import io

    import matplotlib.pyplot as plt

    from morphbench.terrain.render import characteristic_terrains_figure

    figure = characteristic_terrains_figure(seed=0)
    files = {}
    for suffix in (".png", ".pdf"):
        buffer = io.BytesIO()
        figure.savefig(buffer, format=suffix[1:], dpi=150)
        files[suffix] = buffer.getvalue()
    plt.close(figure)
    return files


def _fig2(results: SweepResults | None, out: Path) -> list[Path]:
    paths = []
    for suffix, data in _fig2_files().items():
        path = (out / "fig2_terrains").with_suffix(suffix)
        write_atomically(path, lambda tmp: tmp.write_bytes(data))
        paths.append(path)
    return paths


def _fig4(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis.curves import plot_training_curves

    metrics = _need(results.metrics, "training metrics")
    figure = plot_training_curves(metrics, {"episode_reward": "Mean total reward during training"}, "episode reward",
                                  by=_by(results))
    return save_figure(figure, out / "fig4_reward")


def _fig5(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis.curves import plot_training_curves

    metrics = _need(results.metrics, "training metrics")
    figure = plot_training_curves(
        metrics, {"tracking_lin_vel": "Linear velocity tracking (x, y)", "tracking_ang_vel": "Yaw rate tracking"},
        "tracking reward (1 = perfect)", by=_by(results))
    return save_figure(figure, out / "fig5_tracking_reward")


def _tracking_figure(quantity: str, stem: str) -> Callable[[SweepResults, Path], list[Path]]:
    def make(results: SweepResults, out: Path) -> list[Path]:
        from morphbench.analysis.tracking import plot_tracking

        return save_figure(plot_tracking(_need(results.tracking, "an evaluation"), quantity, by=_by(results)),
                           out / stem)

    return make


def _table2(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis import cot

    by = _by(results)
    table = cot.cot_table(_need(results.cot, "an evaluation"), by=by)
    protocol = results.spec.evaluation
    caption = (f"Average Cost of Transport from {protocol.runs} {protocol.duration_s:g} s runs per training seed "
               f"({len(results.spec.seeds)} seed{'s' * (len(results.spec.seeds) > 1)}), mean ± 95% interval")
    paths = [out / "table2_cot.csv", out / "table2_cot.md", out / "table2_cot.tex"]
    write_atomically(paths[0], lambda tmp: table.to_csv(tmp, index=False))
    write_text_atomically(paths[1], cot.to_markdown(table, by=by))
    write_text_atomically(paths[2], cot.to_latex(table, caption, by=by))
    return paths


def _paired(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis import cot
    from morphbench.analysis.codesign import plot_paired_differences
    from morphbench.analysis.style import baseline_value

    by = _by(results)
    frame = _need(results.cot, "an evaluation")
    if (by == "stroke_m" and not (frame["stroke_m"] == 0).any()) or frame[by].nunique() < 2:
        raise Unavailable("paired comparisons need evaluated runs of stroke 0 and of another stroke" if by == "stroke_m"
                          else f"paired comparisons need evaluated runs of two values of {results.spec.axis.words}")
    paired = cot.paired_differences(frame, baseline_value(by, results.spec.values(results.spec.axis)), by=by)
    path = out / "paired_cot.csv"
    write_atomically(path, lambda tmp: paired.to_csv(tmp, index=False))
    return [path, *save_figure(plot_paired_differences(paired, by=by), out / "paired_cot")]


def _codesign(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis import cot
    from morphbench.analysis.codesign import plot_cot_vs_stroke

    by = _by(results)
    return save_figure(plot_cot_vs_stroke(cot.cot_table(_need(results.cot, "an evaluation"), by=by), by=by),
                       out / "codesign_cot_vs_stroke")


def _tracking_errors(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis.tracking import tracking_errors

    errors = tracking_errors(_need(results.tracking, "an evaluation"), by=_by(results))
    path = out / "tracking_errors.csv"
    write_atomically(path, lambda tmp: errors.to_csv(tmp, index=False))
    return [path]


def _ladder(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis.ladder import ladder_summary, paired_ladder, plot_ladder

    by = _by(results)
    ladder = _need(results.ladder, "a difficulty ladder (`morphbench evaluate RUN --levels ...`)")
    summary, paired = ladder_summary(ladder, by), paired_ladder(ladder, by)
    paths = [out / "ladder_summary.csv", out / "ladder_paired.csv"]
    write_atomically(paths[0], lambda tmp: summary.to_csv(tmp, index=False))
    write_atomically(paths[1], lambda tmp: paired.to_csv(tmp, index=False))
    return [*paths, *save_figure(plot_ladder(summary, paired, by), out / "ladder_cot")]


def _table2_crossed(results: SweepResults, out: Path) -> list[Path]:
    from morphbench.analysis.ladder import crossed_level_markdown, crossed_level_table, highest_crossed, ladder_summary

    by = _by(results)
    ladder = _need(results.ladder, "a difficulty ladder (`morphbench evaluate RUN --levels ...`)")
    summary = ladder_summary(ladder, by)
    table, highest = crossed_level_table(ladder, summary, by), highest_crossed(summary, by)
    paths = [out / "table2_crossed.csv", out / "table2_crossed.md", out / "ladder_highest.csv"]
    write_atomically(paths[0], lambda tmp: table.to_csv(tmp, index=False))
    write_text_atomically(paths[1], crossed_level_markdown(table, highest, by))
    write_atomically(paths[2], lambda tmp: highest.to_csv(tmp, index=False))
    return paths


def _by(results: SweepResults) -> str:
    """The body parameter the sweep compares along (its results' column): the stroke, or the one other it varies."""
    return results.spec.axis.field


ARTEFACTS: dict[str, Artefact] = {
    "fig2_terrains": Artefact("Fig. 2: the characteristic terrains", _fig2, needs_sweep=False),
    "fig4_reward": Artefact("Fig. 4: mean total reward during training", _fig4),
    "fig5_tracking_reward": Artefact("Fig. 5: mean velocity-tracking rewards during training", _fig5),
    "fig8_vx": Artefact("Fig. 8: measured and commanded base velocity in x", _tracking_figure("vx", "fig8_vx")),
    "fig9_vy": Artefact("Fig. 9: measured and commanded base velocity in y", _tracking_figure("vy", "fig9_vy")),
    "fig10_height": Artefact("Fig. 10: measured and desired base height",
                             _tracking_figure("base_height", "fig10_height")),
    "table2_cot": Artefact("Table II: Cost of Transport per terrain", _table2),
    "paired_cot": Artefact("Paired CoT difference against plain Spot, or the baseline body (same seeds and commands)",
                           _paired),
    "codesign_cot_vs_stroke": Artefact("Cost of Transport against the prismatic stroke (or the body parameter swept)",
                                       _codesign),
    "tracking_errors": Artefact("RMS tracking errors during evaluation", _tracking_errors),
    "ladder_cot": Artefact("CoT and falls against terrain difficulty (the difficulty ladder)", _ladder),
    "table2_crossed": Artefact("Table II at the highest level every body crosses", _table2_crossed),
}


def write_artefact(name: str, sweep_dir: str | Path, allow_mixed_recipes: bool = False) -> list[Path]:
    """One artefact into DIR/report/ (what `paper_figures/<name>.py DIR` runs)."""
    artefact = ARTEFACTS[name]
    results = None
    if artefact.needs_sweep:
        results = load_sweep(sweep_dir)
        check_recipes(results, allow_mixed_recipes)
    elif not Path(sweep_dir).is_dir():
        raise MorphbenchError(f"{str(sweep_dir)!r} is not a folder.")
    out = Path(sweep_dir) / REPORT_DIR
    out.mkdir(exist_ok=True)
    try:
        return artefact.make(results, out)
    except Unavailable as reason:
        raise MorphbenchError(f"Cannot make {name}: {reason}.") from None


def artefact_script(name: str, argv: list[str]) -> int:
    """The body of every `paper_figures/<name>.py DIR [--allow-mixed-recipes]`."""
    import sys

    options = [a for a in argv if a.startswith("--")]
    positional = [a for a in argv if not a.startswith("--")]
    if len(positional) != 1 or set(options) - {"--allow-mixed-recipes"}:
        sys.stderr.write(f"usage: python paper_figures/{name}.py SWEEP_DIR [--allow-mixed-recipes]\n"
                         f"  {ARTEFACTS[name].title}, written into SWEEP_DIR/{REPORT_DIR}/\n")
        return 2
    try:
        paths = write_artefact(name, positional[0], allow_mixed_recipes="--allow-mixed-recipes" in options)
    except MorphbenchError as error:
        sys.stderr.write(f"{name}: error: {error}\n")
        return 2
    for path in paths:
        print(f"wrote {path}")
    return 0


def write_report(sweep_dir: str | Path, allow_mixed_recipes: bool = False,
                 print_fn: Callable[[str], None] = print) -> Path:
    """Write DIR/report/ whole or not at all: it is built in DIR/.report-*/ and renamed into
    place, so a killed report leaves the previous report (or none), never half of a new one."""
    import shutil
    import tempfile

    sweep_dir = Path(sweep_dir)
    out = sweep_dir / REPORT_DIR
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise MorphbenchError(f"{str(out)!r} exists and is not a folder; move it away to write the report.")
    if out.exists():
        refuse_unsafe_entries_inside(out, "report")
    results = load_sweep(sweep_dir)
    hashes = check_recipes(results, allow_mixed_recipes)
    with lock_exclusively(sweep_dir / REPORT_LOCK, f"Another morphbench report is being written in "
                                                   f"{str(sweep_dir)!r}; wait until it ends."):
        for stale in sweep_dir.glob(f"{STAGING_PREFIX}*"):  # what a killed report left
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)
        staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=sweep_dir))
        try:
            staging.chmod(out.stat().st_mode & 0o777 if out.exists() else 0o777 & ~current_umask())
            made, skipped = {}, {}
            for name, artefact in ARTEFACTS.items():
                try:
                    made[name] = artefact.make(results, staging)
                    print_fn(f"{name:<24} {', '.join(p.name for p in made[name])}")
                except Unavailable as reason:
                    skipped[name] = str(reason)
                    print_fn(f"{name:<24} skipped: {reason}")
            write_atomically(staging / "runs.csv", lambda tmp: results.runs.to_csv(tmp, index=False))
            for line in results.missing:
                print_fn(f"missing: {line}")
            write_text_atomically(staging / "index.html", _page(results, made, skipped, hashes))
            if out.exists():  # two renames: between them there is no report, never a mixed one
                old = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=sweep_dir))
                out.rename(old / REPORT_DIR)
                staging.rename(out)
                shutil.rmtree(old, ignore_errors=True)
            else:
                staging.rename(out)
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)
    return out / "index.html"


# --- the page ---------------------------------------------------------------------------------

def _budget(results: SweepResults) -> str:
    from morphbench.train.config import PRESETS

    config = results.spec.train_config()
    paper = PRESETS["paper"]
    text = (f"preset <b>{html.escape(config.preset)}</b>: {config.iterations:,} iterations × "
            f"{config.ppo.env_steps_per_iteration:,} env steps = <b>{config.num_timesteps / 1e6:.1f} M env steps "
            f"per run</b>, {config.ppo.num_envs:,} robots, terrain {html.escape(config.terrain)}")
    if config.num_timesteps < paper.num_timesteps or config.terrain != paper.terrain:
        text = (f'<div class="warn">This is <b>not</b> the paper\'s training budget. {text}; the paper\'s recipe is '
                f"{paper.iterations:,} iterations × {paper.ppo.env_steps_per_iteration:,} = "
                f"{paper.num_timesteps / 1e6:.1f} M env steps on the {paper.terrain} terrains.</div>")
    return text


def _table_html(frame: pd.DataFrame, index: bool = False) -> str:
    return frame.to_html(index=index, border=0, classes="data", na_rep="—", float_format=lambda v: f"{v:.3g}")


def _page(results: SweepResults, made: dict[str, list[Path]], skipped: dict[str, str], hashes: list[str]) -> str:
    from morphbench.analysis.cot import cot_table, wide_table

    spec, by = results.spec, _by(results)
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
        parts.append(_speed_check(results.tracking, by, results.cot))
    if not results.cot.empty:
        parts.append(_fall_check(results.cot, by))
    parts.append(_walk_section(results))
    parts.append("<h2>Runs</h2>" + _table_html(results.runs))
    if not results.cot.empty:
        parts.append("<h2>Table II: Cost of Transport</h2>" + _table_html(_beside_paper(
                         wide_table(cot_table(results.cot, by=by), by), by), index=True)
                     + "<p>Mean ± half-width of the 95% Student-t interval over every training seed and evaluation "
                       "run that stood; fallen runs are counted, not averaged. Files: "
                       '<a href="table2_cot.csv">CSV</a>, <a href="table2_cot.md">Markdown</a>, '
                       '<a href="table2_cot.tex">LaTeX</a>.</p>')
    if not results.cot.empty and results.cot["knee_peak_over_limit"].notna().any():
        parts.append(_knee_table(results.cot, by))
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
                     + _table_html(pd.read_csv(paired_path)) + f"<p>{html.escape(text)}</p>")
    if "table2_crossed" in made:
        parts.append(_ladder_section(made["table2_crossed"][0].parent))  # the folder being written
    if "tracking_errors" in made:
        parts.append("<h2>Tracking errors (RMS)</h2>" + _table_html(pd.read_csv(made["tracking_errors"][0])))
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


def _ladder_section(out: Path) -> str:
    """Where each body stops on each family, and Table II at the highest level both cross."""
    highest = pd.read_csv(out / "ladder_highest.csv")
    lines = (out / "table2_crossed.md").read_text().splitlines()
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines if line.startswith("|")]
    note = " ".join(line for line in lines if line and not line.startswith("|"))
    crossed = pd.DataFrame(rows[2:], columns=rows[0])
    return ("<h2>The difficulty ladder: where each body stops</h2>" + _table_html(highest)
            + "<p>The highest ladder level each body crosses (at most 20% of its runs fallen and at least 60% of the "
              "commanded speed), and the highest every body crosses; empty where none does. Levels 1-12 run from "
              "0.05 to the paper's evaluation difficulty (0.4 rad, 0.35 m).</p>"
            + "<h2>Table II at the highest level every body crosses</h2>" + _table_html(crossed)
            + f"<p>{html.escape(note)} Files: <a href='table2_crossed.csv'>CSV</a>, "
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


def _speed_check(tracking: pd.DataFrame, by: str = "stroke_m", cot: pd.DataFrame | None = None) -> str:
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


def _fall_check(cot: pd.DataFrame, by: str = "stroke_m") -> str:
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


def _walk_section(results: SweepResults) -> str:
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
    return ("<h2>Walking benchmark (flat ground)</h2>" + _table_html(pd.DataFrame(rows))
            + "<p>From each run's walk.json (<code>morphbench walk RUN_DIR</code>): distance along each command "
              "over its target (forward 0.5 m/s and sideways 0.3 m/s for 10 s, turning 0.5 rad/s), and falls.</p>")


def _knee_table(cot: pd.DataFrame, by: str = "stroke_m") -> str:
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


def _provenance(results: SweepResults) -> str:
    for name in results.runs["run_name"]:
        path = rundir.config_path(results.directory / "runs" / name)
        if path.exists():
            record = json.loads(path.read_text())
            return json.dumps({k: record.get(k) for k in ("code", "libraries", "device", "backend")}, indent=2)
    return ""
