"""The report's artefacts: one function per figure or table, and the registry that names them.

`morphbench report` makes every artefact; `paper_figures/<artefact>.py DIR` makes one, with the same
function, so the report and the paper's figures can never disagree.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Callable

import pandas as pd

from morphbench.errors import EXIT_BAD_INPUT, MorphbenchError
from morphbench.files import write_atomically, write_text_atomically
from morphbench.results import SweepResults, check_recipes, load_sweep

REPORT_DIR = "report"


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
        return EXIT_BAD_INPUT
    try:
        paths = write_artefact(name, positional[0], allow_mixed_recipes="--allow-mixed-recipes" in options)
    except MorphbenchError as error:
        sys.stderr.write(f"{name}: error: {error}\n")
        return EXIT_BAD_INPUT
    for path in paths:
        print(f"wrote {path}")
    return 0

