"""The policies behind the README's tables, shipped inside the package, so that a reader checks
its numbers in minutes rather than training for hours (training is not reproduced bit for bit
across hosts).

    morphbench/policies/<study>/study.json    how the runs were trained, and the walking numbers
                                              the README gives for each (`documented`)
    morphbench/policies/<study>/sweep.toml    the study as a sweep: its recipe and evaluation protocol
    morphbench/policies/<study>/runs/<run>/   each run's records (config.json, run.json, DONE), its
                                              model, metrics.csv.gz and a policy checkpoint
                                              (checkpoints/latest.npz, `checkpoint.save_policy`)

Commands take `shipped:<study>` (the sweep) or `shipped:<study>/<run>` (one run). The first use
copies the study into results/shipped/<study>/ below the working directory: a sweep folder like
any other, metrics.csv unpacked, where evaluations and walk.json are then written. Later uses
reuse that copy. A maintainer packs a study with
`python -m morphbench.shipped SWEEP_DIR STUDY RUN1,RUN2 --trained-by "COMMAND" --host "MACHINE"`,
and adds runs of the same recipe trained later (more seeds) with `--add` and the same arguments.
"""

from __future__ import annotations

import argparse
import datetime
import gzip
import importlib.resources
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Callable

from morphbench import rundir
from morphbench.errors import EXIT_BAD_INPUT, MorphbenchError

PREFIX = "shipped:"
WORK_ROOT = Path("results") / "shipped"
"""Where a shipped study is copied to be used, below the working directory."""
STUDY_FILE, SWEEP_FILE, RUNS = "study.json", "sweep.toml", "runs"
METRICS_PACKED = rundir.METRICS + ".gz"
RUN_RECORDS = ("config.json", "run.json", "DONE")


def is_shipped(text: str) -> bool:
    return str(text).startswith(PREFIX)


def shipped_root() -> Path:
    return Path(str(importlib.resources.files("morphbench") / "policies"))


def studies() -> list[str]:
    root = shipped_root()
    return sorted(p.name for p in root.iterdir() if (p / STUDY_FILE).is_file()) if root.is_dir() else []


def study_record(study: str) -> dict:
    """study.json of a shipped study: `runs`, `trained_by`, `code`, `host`, `packed`, `documented`, and
    `added` (runs packed later, each entry with its own provenance) where there are such."""
    check_study(study)
    return json.loads((shipped_root() / study / STUDY_FILE).read_text())


def check_study(study: str) -> None:
    if study not in studies():
        raise MorphbenchError(f"No shipped study {study!r}; shipped: "
                              f"{', '.join(PREFIX + s for s in studies()) or 'none'}.")


def parse(text: str) -> tuple[str, str | None]:
    """'shipped:quick/0-s0' → ('quick', '0-s0'); 'shipped:quick' → ('quick', None)."""
    study, _, run = str(text).removeprefix(PREFIX).partition("/")
    runs = study_record(study)["runs"]  # checks the study
    if run and run not in runs:
        raise MorphbenchError(f"The shipped study {study!r} has no run {run!r}; it has {', '.join(runs)}.")
    return study, run or None


def materialize(text: str, root: str | Path = WORK_ROOT, print_fn: Callable[[str], None] = print) -> Path:
    """The working copy of a shipped study (or of one of its runs, with `shipped:STUDY/RUN`),
    made on first use: built beside its place and renamed into it, so it is whole or absent."""
    study, run = parse(text)
    target = Path(root) / study
    source = shipped_root() / study
    if target.exists() or target.is_symlink():
        copied = target / STUDY_FILE
        if target.is_symlink() or not copied.is_file() or copied.is_symlink():
            raise MorphbenchError(f"{str(target)!r} is not a copy of the shipped study {study!r}; move it away to "
                                  f"copy the study there.")
        if copied.read_bytes() != (source / STUDY_FILE).read_bytes():
            raise MorphbenchError(f"{str(target)!r} holds another version of the shipped study {study!r} (from "
                                  f"another morphbench); move it away to copy this one.")
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{study}-", dir=target.parent))
        try:
            copy = staging / study
            shutil.copytree(source, copy)
            for packed in copy.glob(f"{RUNS}/*/{METRICS_PACKED}"):
                with gzip.open(packed, "rb") as handle:
                    (packed.parent / rundir.METRICS).write_bytes(handle.read())
                packed.unlink()
            copy.rename(target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        print_fn(f"copied the shipped study {study!r} to {target}")
    return target / RUNS / run if run else target


def reproduce(sweep_dir: Path, print_fn: Callable[[str], None] = print) -> None:
    """Evaluate a shipped study's copy by its protocol and run the walking benchmark on each run,
    where not done yet: what the README's tables were made from."""
    from morphbench.evaluate.walk import walk_benchmark, write_results
    from morphbench.sweep import spec as sweep_spec
    from morphbench.sweep.runner import run_sweep

    run_sweep(sweep_spec.load(sweep_dir / SWEEP_FILE), sweep_dir, print_fn=print_fn)  # evaluates, never trains
    for run_dir in sorted((sweep_dir / RUNS).iterdir()):
        if not (run_dir / rundir.WALK).is_file():
            print_fn(f"walking benchmark of {run_dir.name}")
            with rundir.hold(run_dir):
                write_results(run_dir, walk_benchmark(run_dir, "latest"))


def documented_walk(summary: dict) -> dict:
    """What the README quotes of a walk.json: per command the share of the target and the falls."""
    return {"met": summary["met"], "robots": summary["results"][0]["robots"],
            "commands": {r["command"]: {"fraction": round(r["fraction"], 4), "fell": r["fell"]}
                         for r in summary["results"]}}


# --- packing (maintainers) ---------------------------------------------------------------------

def pack(sweep_dir: str | Path, study: str, runs: list[str], trained_by: str, host: str,
         out_root: str | Path | None = None) -> Path:
    """Ship runs of a finished sweep as study `study`: records, model, metrics, a policy
    checkpoint of `latest`, and the documented walking numbers from each run's walk.json. The
    shipped sweep.toml is the source sweep's with only these runs' seeds and the default
    evaluation protocol (the README's)."""
    import dataclasses

    from morphbench.sweep import spec as sweep_spec

    sweep_dir = Path(sweep_dir)
    spec = sweep_spec.load(sweep_dir / SWEEP_FILE)
    records = {name: _run_record(sweep_dir, name) for name in runs}
    seeds = tuple(sorted({record["seed"] for record in records.values()}))
    spec = dataclasses.replace(spec, seeds=seeds, evaluation=sweep_spec.EvaluationSpec())
    out = Path(out_root or shipped_root()) / study
    if out.exists():
        shutil.rmtree(out)
    (out / RUNS).mkdir(parents=True)
    (out / SWEEP_FILE).write_text(sweep_spec.to_toml(spec, f"morphbench shipped study {study}: {trained_by}"))
    documented = {name: _ship_run(sweep_dir / RUNS / name, out / RUNS / name, spec.evaluation) for name in runs}
    first = records[runs[0]]
    study_json = {"study": study, "runs": runs, "trained_by": trained_by, "code": first["code"],
                  "host": {**first["device"], "described": host}, "libraries": first["libraries"],
                  "packed": datetime.date.today().isoformat(), "documented": documented}
    (out / STUDY_FILE).write_text(json.dumps(study_json, indent=2) + "\n")
    return out


def add(sweep_dir: str | Path, study: str, runs: list[str], trained_by: str, host: str,
        out_root: str | Path | None = None) -> Path:
    """Add runs of another finished sweep to the shipped study `study`: more seeds of its bodies,
    trained by its recipe (the same recipe hash) at another time, commit or host. study.json keeps
    the first packing's provenance and lists each addition under `added` with its own; sweep.toml
    gains the added seeds."""
    import dataclasses

    from morphbench.sweep import spec as sweep_spec

    sweep_dir, out = Path(sweep_dir), Path(out_root or shipped_root()) / study
    if not (out / STUDY_FILE).is_file():
        raise MorphbenchError(f"No shipped study {study!r} in {str(out.parent)!r} to add runs to; pack it first.")
    study_json = json.loads((out / STUDY_FILE).read_text())
    spec = sweep_spec.load(out / SWEEP_FILE)
    shipped_hashes = {_run_record(out, name, walked=False)["recipe_hash"] for name in study_json["runs"]}
    records = {name: _run_record(sweep_dir, name) for name in runs}
    for name, record in records.items():
        if name in study_json["runs"]:
            raise MorphbenchError(f"The shipped study {study!r} already has a run {name!r}.")
        if record["recipe_hash"] not in shipped_hashes:
            raise MorphbenchError(f"{name!r} was trained by recipe {record['recipe_hash']}, the shipped study "
                                  f"{study!r} by {', '.join(sorted(shipped_hashes))}: an addition keeps the recipe.")
    seeds = tuple(sorted(set(spec.seeds) | {record["seed"] for record in records.values()}))
    spec = dataclasses.replace(spec, seeds=seeds)
    for name in runs:
        study_json["documented"][name] = _ship_run(sweep_dir / RUNS / name, out / RUNS / name, spec.evaluation)
    first = records[runs[0]]
    study_json["runs"] = [*study_json["runs"], *runs]
    study_json["added"] = [*study_json.get("added", []),
                           {"runs": runs, "trained_by": trained_by, "code": first["code"],
                            "host": {**first["device"], "described": host}, "libraries": first["libraries"],
                            "packed": datetime.date.today().isoformat()}]
    header = "; ".join([study_json["trained_by"], *(entry["trained_by"] for entry in study_json["added"])])
    (out / SWEEP_FILE).write_text(sweep_spec.to_toml(spec, f"morphbench shipped study {study}: {header}"))
    (out / STUDY_FILE).write_text(json.dumps(study_json, indent=2) + "\n")
    return out


def _run_record(sweep_dir: Path, name: str, walked: bool = True) -> dict:
    """A run's config.json, checked before anything is copied: the run exists and, where it is to
    be shipped, has its walking benchmark (the numbers the study documents)."""
    run_dir = sweep_dir / RUNS / name
    if not (run_dir / "config.json").is_file():
        raise MorphbenchError(f"{str(run_dir)!r} is not a run of the sweep {str(sweep_dir)!r}.")
    if walked and not (run_dir / rundir.WALK).is_file():
        raise MorphbenchError(f"{str(run_dir)!r} has no {rundir.WALK}: run `morphbench walk` on it before shipping it.")
    return json.loads((run_dir / "config.json").read_text())


def _ship_run(source: Path, target: Path, evaluation) -> dict:
    """Copy one finished run's records, model, packed metrics and a policy checkpoint of `latest`
    into `target`; its documented walking numbers (from its walk.json)."""
    import dataclasses

    from morphbench.sweep.worker import RUN_FILE, read_run
    from morphbench.train import checkpoint
    from morphbench.train.policy import load_run

    (target / rundir.CHECKPOINTS).mkdir(parents=True)
    for record in RUN_RECORDS:
        shutil.copy2(source / record, target / record)
    run = read_run(source)
    run["evaluation"] = dataclasses.asdict(evaluation)  # the shipped protocol
    (target / RUN_FILE).write_text(json.dumps(run, indent=2))
    shutil.copytree(source / rundir.MODEL, target / rundir.MODEL)
    with gzip.GzipFile(target / METRICS_PACKED, "wb", mtime=0) as handle:
        handle.write((source / rundir.METRICS).read_bytes())
    state, *_ = load_run(source, "latest")
    checkpoint.save_policy(rundir.checkpoint_path(target, "latest"), state)
    return documented_walk(json.loads((source / rundir.WALK).read_text()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m morphbench.shipped", description=pack.__doc__)
    parser.add_argument("--add", action="store_true", help=add.__doc__.split(":")[0] + ".")
    parser.add_argument("sweep_dir")
    parser.add_argument("study")
    parser.add_argument("runs", help="run names, comma-separated, e.g. 0-s0,0.15-s0")
    parser.add_argument("--trained-by", required=True, help="the command that trained them")
    parser.add_argument("--host", required=True, help="the machine they trained on, in words")
    args = parser.parse_args(argv)
    try:
        print((add if args.add else pack)(args.sweep_dir, args.study, args.runs.split(","), args.trained_by, args.host))
    except MorphbenchError as error:  # a bad folder or run: one sentence, nothing copied
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
