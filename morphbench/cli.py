"""The `morphbench` command line."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import inspect
import os
import sys
import textwrap
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from morphbench.errors import EXIT_BAD_INPUT, MorphbenchError
from morphbench.evaluate.settings import (
    MAX_VIDEO_S,
    MAX_WALK_ROBOTS,
    WALK_ROBOTS,
    WALK_SEED,
    Protocol,
)
from morphbench.files import probe_writable, save_npz_atomically, write_atomically
from morphbench import rundir, validate
from morphbench.morphology import AXES, MAX_STROKE_M, PLAIN_SPOT, Morphology
from morphbench.terrain.generators import ALL_KINDS
from morphbench.train.config import PRESETS  # light: dataclasses only, no JAX

EXIT_RUNS_FAILED = 1
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad input in one line (no usage dump) with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {_one_line(message)} (see '{self.prog} --help')\n")
        sys.exit(EXIT_BAD_INPUT)


def _one_line(message: object) -> str:
    """A message with the line breaks of a user's names shown, not obeyed: one error, one line."""
    return str(message).replace("\r", "\\r").replace("\n", "\\n")


def _path_text(text: str) -> str:
    """A path argument as typed; blank text would quietly mean the working folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"a path is needed, got {text!r}")
    return text


def _command_model(args: argparse.Namespace) -> None:
    from morphbench.model import write_model  # mujoco and xacro load only when needed

    urdf_path, xml_path, summary = write_model(_morphology(args), args.out)
    print(summary.format())
    print(f"wrote                  {urdf_path}")
    print(f"wrote                  {xml_path}")


def _morphology(args: argparse.Namespace) -> Morphology:
    """The body of --stroke and the other body flags (one per `morphology.AXES`), validated."""
    return Morphology(**{axis.field: validate.number(getattr(args, axis.field), axis.words) for axis in AXES.values()})


_BODY_HELP = {
    "foot_radius_m": "sphere foot radius in metres (default {default:g}, Menagerie's Spot)",
    "actuator_mass_kg": "mass of each added linear actuator's stator in kg, used when stroke > 0 (default {default:g})",
    "slide_force_n": "force limit of each added linear actuator in newtons, used when stroke > 0 (default {default:g})",
    "slider_mass_kg": "moving mass of each slide (rod and foot) in kg, used when stroke > 0 (default {default:g})",
    "slide_armature_kg": "reflected inertia of each slide's drive (MuJoCo armature) in kg, used when stroke > 0 "
                         "(default {default:g})",
}


def _checked_output_path(text: str | None, suffixes: tuple[str, ...], what: str) -> Path | None:
    """Refuse an output path before any work is done: wrong suffix, missing or unwritable folder."""
    if text is None:
        return None
    path = Path(text)
    if path.suffix.lower() not in suffixes:
        raise MorphbenchError(f"The {what} file must end in {' or '.join(suffixes)}, got {text!r}.")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MorphbenchError(f"Cannot write {text!r}: the folder {str(folder)!r} does not exist.")
    if path.is_dir() or path.is_symlink():
        raise MorphbenchError(f"Cannot write {text!r}: it is a folder or a link.")
    probe_writable(path)
    return path


def _command_terrain(args: argparse.Namespace) -> None:
    from morphbench.terrain import generators

    generators.check_kind(args.kind)
    level = None if args.level is None else validate.count(args.level, "terrain level", 1, 12)
    seed = validate.seed(args.seed)
    if args.resolution is None:  # the grid that training (a level) or evaluation (no level) uses
        grid = generators.evaluation_geometry(args.kind) if level is None else generators.TileGeometry()
        resolution_m = grid.resolution_m
    else:
        resolution_m = validate.number(args.resolution, "resolution")
    if not 0.01 <= resolution_m <= 0.5:
        raise MorphbenchError(f"The resolution must be between 0.01 and 0.5 m, got {resolution_m:g}.")
    save_path = _checked_output_path(args.save, (".npz",), "--save")
    image_path = _checked_output_path(args.image, (".png", ".pdf", ".svg"), "--image")

    params = generators.eval_params(args.kind) if level is None else generators.level_params(args.kind, level)
    geometry = generators.TileGeometry(resolution_m=resolution_m)
    heights = generators.generate_tile(params, seed, geometry).astype(np.float32)
    label = f"{args.kind}, " + ("evaluation parameters" if level is None else f"level {level}")
    print(f"terrain      {label}, seed {seed}")
    print(f"parameters   {params}")
    print(f"grid         {heights.shape[0]} × {heights.shape[1]} vertices at {resolution_m:g} m "
          f"({geometry.size_m:g} m tile, {heights.nbytes / 1e3:.1f} kB as float32)")
    platform = heights[geometry.cells // 2, geometry.cells // 2]
    # (+ 0.0 turns the pits' -0.0 into 0.0 for printing)
    print(f"heights      {heights.min() + 0.0:+.3f} to {heights.max() + 0.0:+.3f} m, "
          f"platform at {platform + 0.0:+.3f} m")
    if save_path is not None:
        save_npz_atomically(save_path, {"heights": heights, "horizontal_scale": np.float32(resolution_m)})
        print(f"wrote        {save_path}")
    if image_path is not None:
        from morphbench.terrain.render import save_surface_image

        write_atomically(image_path, lambda tmp: save_surface_image(heights, resolution_m, tmp, label))
        print(f"wrote        {image_path}")


def _command_train(args: argparse.Namespace) -> None:
    from morphbench.env.config import BACKENDS
    from morphbench.train.config import parse_settings, resolve_config

    morphology = _morphology(args)  # validates before anything heavy starts
    if args.backend not in BACKENDS:
        raise MorphbenchError(f"Unknown backend {args.backend!r}; choose one of {', '.join(BACKENDS)}.")
    seed = validate.seed(args.seed)
    config = resolve_config(args.preset, dict(parse_settings(args.set)))
    out = Path(args.out)
    from morphbench import rundir

    rundir.check_output_folder(out)
    from morphbench.train.runner import train

    init_from = None if args.init_from is None else _checked_run(args.init_from, "best").directory
    train(morphology, config, out, seed=seed, backend=args.backend, resume=args.resume, init_from=init_from)
    print(f"done: {out}")


def _checked_run(text: str, which: str) -> rundir.RunRecord:
    """The run in a directory, with a trained policy; `shipped:STUDY/RUN` names a shipped one (its working copy)."""
    from morphbench import rundir, shipped

    if shipped.is_shipped(text):
        study, run = shipped.parse(text)
        if run is None:
            runs = shipped.study_record(study)["runs"]
            raise MorphbenchError(f"{text!r} is a shipped study; name one of its runs: "
                                  f"{', '.join(f'{text}/{name}' for name in runs)}.")
        text = str(shipped.materialize(text))
    run = rundir.read_run(text)
    if not run.checkpoint(which).is_file():
        raise MorphbenchError(f"{text!r} has no trained policy (no checkpoints/{which}.npz).")
    return run


def _command_evaluate(args: argparse.Namespace) -> None:
    from morphbench.evaluate.protocol import evaluate
    from morphbench.terrain.generators import parse_terrains

    run = _checked_run(args.run_dir, args.checkpoint)
    protocol = (validate.count(args.runs, "number of runs"), validate.number(args.duration, "duration"),
                validate.seed(args.seed), args.checkpoint)
    if args.levels is not None:
        from morphbench.evaluate.ladder import evaluate_ladder
        from morphbench.evaluate.settings import parse_levels
        from morphbench.terrain.generators import TRAINING_KINDS

        levels = parse_levels(args.levels)
        kinds = TRAINING_KINDS if args.terrains == "all" else parse_terrains(args.terrains)
        with rundir.hold(run.directory):  # not while the run trains, nor beside another evaluation of it
            evaluate_ladder(run, kinds, levels, *protocol, action=args.policy_action)
        return
    terrains = parse_terrains(args.terrains)
    # evaluate() checks the protocol's ranges (Protocol.checked) before it loads the policy.
    with rundir.hold(run.directory):
        evaluate(run, terrains, *protocol, action=args.policy_action)


def _command_play(args: argparse.Namespace) -> None:
    # MuJoCo picks its OpenGL platform when first imported: headless rendering needs EGL.
    os.environ.setdefault("MUJOCO_GL", "egl")
    run = _checked_run(args.run_dir, args.checkpoint)
    compare = None if args.compare is None else _checked_run(args.compare, args.checkpoint)
    if args.out is None and args.snapshots is None:
        raise MorphbenchError("Nothing to write: give --out video.mp4 and/or --snapshots frames.png.")
    video = _checked_output_path(args.out, (".mp4",), "--out")
    snapshots = _checked_output_path(args.snapshots, (".png",), "--snapshots")
    from morphbench.terrain.generators import parse_terrains

    kinds = parse_terrains(args.terrain)
    if len(kinds) != 1:
        raise MorphbenchError("--terrain takes one terrain kind.")
    level = None
    if args.level is not None:
        from morphbench.terrain.generators import MAX_LEVEL, MIN_LEVEL, TRAINING_KINDS

        if kinds[0] not in TRAINING_KINDS:
            raise MorphbenchError(f"--level is a level of a training family ({', '.join(TRAINING_KINDS)}), "
                                  f"not of {kinds[0]}.")
        level = validate.count(args.level, "--level", MIN_LEVEL, MAX_LEVEL)
    from morphbench.evaluate.play import render_frames, write_snapshots, write_video

    duration_s = validate.number(args.duration, "duration", 0.0, MAX_VIDEO_S, low_open=True)
    frames = render_frames(run, kinds[0], duration_s, validate.seed(args.seed), args.checkpoint, progress=print,
                           compare=compare, level=level)
    if video is not None:
        write_video(frames, video)
        print(f"wrote {video} ({len(frames)} frames)")
    if snapshots is not None:
        write_snapshots(frames, snapshots, rows=1 if compare is None else 2)
        print(f"wrote {snapshots}")


def _command_walk(args: argparse.Namespace) -> int:
    run = _checked_run(args.run_dir, args.checkpoint)
    robots = validate.count(args.robots, "number of robots", 1, MAX_WALK_ROBOTS)
    seed = validate.seed(args.seed)
    from morphbench.evaluate.walk import format_results, walk_benchmark, write_results

    with rundir.hold(run.directory):
        summary = walk_benchmark(run, args.checkpoint, robots=robots, seed=seed, action=args.policy_action)
        print(format_results(summary))
        print(f"wrote {write_results(run, summary)}")
    return 0 if summary["met"] else 1


def _command_export(args: argparse.Namespace) -> None:
    run = _checked_run(args.run_dir, args.checkpoint)
    suffix = {"onnx": ".onnx", "numpy": ".npz"}[args.format]
    out = _checked_output_path(args.out, (suffix,), f"--format {args.format} --out")
    from morphbench.evaluate.export import export_policy

    with rundir.hold(run.directory):  # not while the run trains: its checkpoint may be mid-write
        policy, interface = export_policy(run, out, args.format, args.checkpoint, args.policy_action)
    print(f"wrote {policy} and {interface} (observation layout, joints, action scale, body)")


def _sweep_spec(args: argparse.Namespace):
    """The sweep asked for: a TOML file, --strokes/--seeds/--preset, or (neither) the one already in --out."""
    from morphbench.sweep import spec as sweep_spec
    from morphbench.sweep.runner import SWEEP_FILE
    from morphbench.train.config import parse_settings

    other_axes = {axis.sweep_key: (axis.sweep_flag, getattr(args, axis.sweep_key))
                  for axis in AXES.values() if axis.field != "stroke_m"}
    flags = {**dict(other_axes.values()), "--seeds": args.seeds,
             "--preset": args.preset, "--set": args.set or None, "--terrains": args.terrains,
             "--eval-runs": args.eval_runs, "--eval-duration": args.eval_duration, "--backend": args.backend}
    given = [flag for flag, value in flags.items() if value is not None]
    if args.sweep_file is not None:
        if args.strokes is not None or given:
            raise MorphbenchError(f"Give either a sweep file or --strokes and options, not both ({', '.join(given or ['--strokes'])}).")
        return sweep_spec.load(args.sweep_file)
    if args.strokes is None:
        existing = Path(args.out) / SWEEP_FILE
        if existing.exists() and not given:
            return sweep_spec.load(existing)
        raise MorphbenchError("Give a sweep file (sweeps/*.toml) or --strokes, e.g. --strokes 0,0.15.")
    defaults = sweep_spec.EvaluationSpec()
    protocol = sweep_spec.EvaluationSpec(
        terrains=args.terrains if args.terrains is not None else defaults.terrains,
        runs=validate.count(args.eval_runs, "number of evaluation runs") if args.eval_runs is not None else defaults.runs,
        duration_s=(validate.number(args.eval_duration, "evaluation duration")
                    if args.eval_duration is not None else defaults.duration_s)).checked()
    settings = tuple(sorted(parse_settings(args.set)))
    others = {key: sweep_spec.parse_list(text, flag.removeprefix("--"), float)
              for key, (flag, text) in other_axes.items() if text is not None}
    return sweep_spec.SweepSpec(
        strokes_m=sweep_spec.parse_list(args.strokes, "strokes", float), **others,
        seeds=sweep_spec.parse_list(args.seeds if args.seeds is not None else "0", "seeds", int),
        preset=args.preset or "quick", settings=settings, backend=args.backend or "auto", evaluation=protocol)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt  # so SIGTERM, like Ctrl-C, stops the runs' processes on the way out


def _command_sweep(args: argparse.Namespace) -> int:
    import signal

    from morphbench.sweep.runner import run_sweep

    signal.signal(signal.SIGTERM, _interrupt)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise MorphbenchError(f"The sweep directory {args.out!r} exists and is not a folder.")
    jobs = validate.count(args.jobs, "number of jobs", 1, 1024) if args.jobs is not None else None
    rows = run_sweep(_sweep_spec(args), out, jobs=jobs, executor=args.executor)
    failed = [row["run"] for row in rows if row["state"] != "done"]
    if failed:
        print(f"{len(failed)} run(s) did not finish ({', '.join(failed)}); see {out / 'status.csv'} and each "
              f"run's log.txt. Rerun the same command to retry them.")
        return EXIT_RUNS_FAILED
    print(f"done: {out}  (next: morphbench report {out})")
    return 0


def _command_report(args: argparse.Namespace) -> None:
    from morphbench import shipped
    from morphbench.report import write_report

    sweep_dir = Path(args.sweep_dir)
    if shipped.is_shipped(args.sweep_dir):
        study, run = shipped.parse(args.sweep_dir)
        if run is not None:
            raise MorphbenchError(f"report takes a study, not a run: shipped:{study}.")
        sweep_dir = shipped.materialize(args.sweep_dir)
        shipped.reproduce(sweep_dir)
    index = write_report(sweep_dir, allow_mixed_recipes=args.allow_mixed_recipes)
    print(f"wrote {index}")


# --- the commands' arguments, each declared once ---------------------------------------------

@dataclasses.dataclass(frozen=True)
class Arg:
    """One argument: argparse's flags and options; `exclusive` names a required either-or group."""
    flags: tuple[str, ...]
    options: Mapping[str, Any]
    exclusive: str | None = None


def arg(*flags: str, exclusive: str | None = None, **options: Any) -> Arg:
    return Arg(flags, options, exclusive)


def path(*flags: str, **options: Any) -> Arg:
    """A file or folder argument (never blank)."""
    return arg(*flags, type=_path_text, **options)


@dataclasses.dataclass(frozen=True)
class Command:
    name: str
    help: str
    description: str
    handler: Callable[[argparse.Namespace], int | None]
    args: tuple[Arg, ...]
    starts_jax: bool = False
    """JAX_PLATFORMS is tried before it runs (a sweep starts JAX in its workers)."""


@functools.lru_cache(maxsize=None)
def field_docs(config: type) -> dict[str, str]:
    """A config dataclass's attribute docstrings (the string under each field), for help texts."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(config)))
    body = tree.body[0].body
    docs = {}
    for field, after in zip(body, body[1:]):
        if (isinstance(field, ast.AnnAssign) and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
            docs[field.target.id] = " ".join(after.value.value.split())
    return docs


def _protocol_help(field: str, default: object) -> str:
    text = field_docs(Protocol)[field].rstrip(".")
    return f"{text[0].lower()}{text[1:]} (default {default})"


RUN_DIR_HELP = ("a directory written by morphbench train, or a shipped policy: shipped:quick/0-s0, "
                "shipped:quick/0.15-s0, shipped:terrain/0-s2 or shipped:terrain/0.15-s2 (the README's, copied to "
                "results/shipped/STUDY/ on first use)")
RUN_DIR = path("run_dir", metavar="RUN_DIR", help=RUN_DIR_HELP)
POLICY_ACTION = arg("--policy-action", default=Protocol.action, choices=rundir.POLICY_ACTIONS,
                    help=f"the deterministic policy's action: the tanh-normal's mean, or tanh of the mean before the "
                         f"squash, Brax's mode (default {Protocol.action})")
BACKEND_HELP = "auto (MJX on a GPU, else MuJoCo C), mjx, mujoco or warp (MuJoCo Warp)"
SET_EXAMPLES = "iterations=20, ppo.num_envs=256, task.noise.enabled=false"


def checkpoint(default: str = "latest", note: str = "") -> Arg:
    return arg("--checkpoint", default=default, choices=rundir.CHECKPOINT_NAMES,
               help=f"which policy (default {default}{note})")


def seed(default: object, what: str, metavar: str = "N") -> Arg:
    return arg("--seed", default=str(default), metavar=metavar, help=f"{what} (default {default})")


def body(stroke_help: str) -> tuple[Arg, ...]:
    """--stroke and one flag per other body parameter (`morphology.AXES`)."""
    others = tuple(arg(axis.flag, dest=axis.field, default=f"{getattr(PLAIN_SPOT, axis.field):g}",
                       metavar=axis.unit.upper(), help=_BODY_HELP[axis.field].format(
                           default=getattr(PLAIN_SPOT, axis.field)))
                   for axis in AXES.values() if axis.field != "stroke_m")
    return (arg("--stroke", dest="stroke_m", required=True, metavar="M", help=stroke_help), *others)


def _sweep_axes() -> tuple[Arg, ...]:
    flags = [arg(AXES["stroke_m"].sweep_flag, metavar="M1,M2", help="prismatic strokes in metres, e.g. 0,0.15")]
    for axis in AXES.values():
        if axis.field != "stroke_m":
            unit = axis.unit.upper()
            flags.append(arg(axis.sweep_flag, dest=axis.sweep_key, metavar=f"{unit}1,{unit}2",
                             help=f"{axis.words} values in {axis.unit} (default {getattr(PLAIN_SPOT, axis.field):g}); "
                                  f"a sweep varies the stroke or one other body parameter"))
    return tuple(flags)


PROTOCOL = Protocol()

COMMANDS = (
    Command("model", "write the URDF and MJCF of one Spot variant and print its summary",
            "Generate one Spot variant from the xacro templates: writes <name>.urdf and <name>.xml (a complete "
            "MuJoCo scene with a 'home' keyframe) into --out, then prints the actuated joints, total mass, standing "
            "base height, leg reach and prismatic range.",
            _command_model,
            (*body(f"prismatic stroke in metres, 0 to {MAX_STROKE_M:g}; 0 means plain Spot (12 joints)"),
             path("--out", required=True, metavar="DIR", help="folder to write the two files into"))),
    Command("terrain", "generate one terrain tile, print its statistics, save it or draw it",
            "Generate one 8 m × 8 m terrain tile of KIND, at a difficulty level (1-12, the paper's training ranges) "
            "or at the paper's evaluation parameters.",
            _command_terrain,
            (arg("kind", metavar="KIND", help="one of: " + ", ".join(ALL_KINDS)),
             arg("--level", exclusive="which", metavar="L", help="difficulty level, 1 (easiest) to 12 (hardest)"),
             arg("--eval", exclusive="which", action="store_true", help="use the paper's evaluation parameters"),
             seed(0, "random seed", metavar="S"),
             arg("--resolution", default=None, metavar="M",
                 help="grid spacing in metres (default: 0.1, and for the evaluation stairs 0.025)"),
             path("--save", metavar="F.npz", help="write `heights` (float32, m) and `horizontal_scale` (m)"),
             path("--image", metavar="F.png", help="draw the tile as a shaded 3-D surface (.png, .pdf, .svg)"))),
    Command("train", "train one Spot variant with the PPO recipe; resumable",
            "Train one Spot variant with Brax PPO. Presets: paper (Table I, for a GPU), quick (flat ground, sized for a "
            "2-core CPU), terrain (flat ground, then the curriculum map, on a CPU), smoke (a few iterations, for tests). Writes config.json, model/, metrics.csv, tensorboard/ and "
            "checkpoints/ into --out.",
            _command_train,
            (*body(f"prismatic stroke in metres, 0 to {MAX_STROKE_M:g}"),
             arg("--preset", default="quick", choices=PRESETS, help="the recipe's size (default quick)"),
             seed(0, "seed of networks, envs and randomisation"),
             path("--out", required=True, metavar="RUN_DIR", help="the run directory"),
             arg("--backend", default="auto", metavar="B", help=BACKEND_HELP),
             arg("--resume", action="store_true", help="continue from RUN_DIR/checkpoints/latest.npz"),
             path("--init-from", metavar="RUN_DIR", help="start from another run's best weights and observation "
                 "statistics (same body and networks), e.g. slopes after flat ground"),
             arg("--set", action="append", default=[], metavar="KEY=VALUE",
                 help=f"change a setting: {SET_EXAMPLES} (repeatable)")),
            starts_jax=True),
    Command("evaluate", "run the paper's Cost of Transport protocol on a trained run",
            "The paper's evaluation: on a 5 × 5 tiling of each terrain, the robot starts at the centre, follows one "
            "random command for the first half and another for the second, with no noise or pushes and the "
            "deterministic policy. Writes RUN_DIR/eval/cot.csv and eval/tracking.parquet.",
            _command_evaluate,
            (RUN_DIR,
             arg("--terrains", default=PROTOCOL.terrains, metavar="K1,K2",
                 help=_protocol_help("terrains", PROTOCOL.terrains)),
             arg("--runs", default=str(PROTOCOL.runs), metavar="N", help=_protocol_help("runs", PROTOCOL.runs)),
             arg("--duration", default=f"{PROTOCOL.duration_s:g}", metavar="S",
                 help=_protocol_help("duration_s", f"{PROTOCOL.duration_s:g}")),
             seed(PROTOCOL.seed, "seed of commands, headings and terrains"),
             checkpoint(PROTOCOL.checkpoint),
             arg("--levels", default=None, metavar="L1,L2",
                 help="the difficulty ladder instead: the training families (or --terrains among them) at these "
                      "levels 1-12, e.g. 2,4,6,8,10,12; writes RUN_DIR/eval/ladder.csv"),
             POLICY_ACTION),
            starts_jax=True),
    Command("play", "render a trained policy to a video and/or a strip of snapshots",
            "Render run 0 of the evaluation protocol on one terrain with MuJoCo's offscreen renderer.",
            _command_play,
            (RUN_DIR,
             arg("--terrain", required=True, metavar="KIND", help="one evaluation terrain"),
             arg("--level", default=None, metavar="L", help="the difficulty ladder's tiling of this level 1-12 "
                 "(a training family's) instead of the paper's evaluation difficulty"),
             path("--out", metavar="VIDEO.mp4", help="write an MP4 video"),
             path("--snapshots", metavar="F.png", help="write a strip of six frames (one row per body)"),
             path("--compare", metavar="RUN_DIR2", help="a second policy on the same terrain and commands, drawn to "
                 "the right of the first (" + RUN_DIR_HELP.split(", or ")[1] + " also)"),
             arg("--duration", default=f"{PROTOCOL.duration_s:g}", metavar="S",
                 help=f"seconds of the protocol's run 0 to render, its command changing where the run's "
                      f"evaluation changed it ({PROTOCOL.duration_s / 2:g} s of the protocol's "
                      f"{PROTOCOL.duration_s:g}; default {PROTOCOL.duration_s:g})"),
             seed(0, "seed of the commands"),
             checkpoint()),
            starts_jax=True),
    Command("walk", "the walking benchmark: forward, sideways and turning on flat ground",
            "Does the policy walk? 32 robots on flat ground, the deterministic policy, commanded forward 0.5 m/s, "
            "sideways 0.3 m/s and yaw 0.5 rad/s in turn for 10 s each: distance along each command, RMS velocity "
            "error after the first second, falls. Writes RUN_DIR/walk.json; exits 1 when the quick preset's targets "
            "are not met.",
            _command_walk,
            (RUN_DIR,
             arg("--robots", default=str(WALK_ROBOTS), metavar="N", help=f"robots per command (default {WALK_ROBOTS})"),
             seed(WALK_SEED, "seed of spawn points and headings"),
             checkpoint(),
             POLICY_ACTION),
            starts_jax=True),
    Command("export", "write a trained policy as ONNX (or NumPy) with a JSON that says how to drive the robot with it",
            "Export the deterministic policy, observation normaliser folded in: --format onnx writes a graph from "
            "observation [batch, size] to action [batch, joints] in [-1, 1] and joint_target (the position "
            "actuators' targets); --format numpy writes the weights for morphbench's NumpyPolicy. Beside it, OUT "
            "with .json: the observation's parts and scales, the height scan's points, the joints in order, home "
            "pose, action scale, target limits, control period and body. ONNX needs pip install "
            "'morphbench[export]'.",
            _command_export,
            (RUN_DIR,
             arg("--format", default="onnx", choices=("onnx", "numpy"), help="onnx (default) or numpy"),
             path("--out", required=True, metavar="FILE", help="policy.onnx, or policy.npz for numpy"),
             checkpoint(note=", as evaluate"),
             POLICY_ACTION),
            starts_jax=True),
    Command("sweep", "train and evaluate every (stroke, seed) of a sweep; rerun to resume",
            "Train every stroke × seed with one recipe, then evaluate each with one protocol. Each run lives in "
            "DIR/runs/<stroke>-s<seed>/; DIR/sweep.toml records what was asked and DIR/status.csv where every run "
            "stands. Rerunning the same command skips finished runs, resumes interrupted ones from their checkpoint "
            "and retries failed ones; `morphbench sweep --out DIR` alone resumes the sweep in DIR.",
            _command_sweep,
            (path("sweep_file", nargs="?", metavar="SWEEP.toml", help="a sweep definition, e.g. sweeps/paper.toml"),
             *_sweep_axes(),
             arg("--seeds", metavar="S1,S2", help="training seeds (default 0)"),
             arg("--preset", choices=PRESETS, help="the recipe's size (default quick)"),
             arg("--set", action="append", metavar="KEY=VALUE", help="change the recipe of every run (repeatable)"),
             arg("--terrains", metavar="K1,K2", help="evaluation terrains (default all)"),
             arg("--eval-runs", metavar="N", help=f"evaluation runs per terrain (default {PROTOCOL.runs})"),
             arg("--eval-duration", metavar="S", help=f"seconds per evaluation run (default {PROTOCOL.duration_s:g})"),
             arg("--backend", metavar="B", help=BACKEND_HELP.replace("auto (", "auto (default: ")),
             path("--out", required=True, metavar="DIR", help="the sweep directory"),
             arg("--jobs", metavar="N", help="runs at a time (default: one per GPU, or 1 on a CPU)"),
             arg("--executor", default="local", choices=("local", "ray"),
                 help="local child processes (default) or Ray tasks (RAY_ADDRESS or a local Ray)")),
            starts_jax=True),
    Command("report", "figures, the CoT table and an index.html page from a sweep directory",
            "Read every run of a sweep (finished or not) and write DIR/report/: the paper's figures as PNG and PDF, "
            "the CoT table as CSV, Markdown and LaTeX, paired comparisons against stroke 0, the CoT-vs-stroke curves "
            "and index.html. Runs trained with different recipes are refused.",
            _command_report,
            (path("sweep_dir", metavar="DIR", help="a directory written by morphbench sweep, or shipped:quick or "
                 "shipped:terrain: the README's policies, copied to results/shipped/STUDY/, evaluated and walked there first"),
             arg("--allow-mixed-recipes", action="store_true",
                 help="compare runs even if their recipe hashes differ (the page says so)"))),
)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="morphbench",
                     description="Morphology-comparison studies for legged locomotion (Spot with extensible feet).")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for command in COMMANDS:
        sub = subparsers.add_parser(command.name, help=command.help, description=command.description)
        groups: dict[str, argparse._MutuallyExclusiveGroup] = {}
        for argument in command.args:
            target = sub
            if argument.exclusive is not None:
                if argument.exclusive not in groups:
                    groups[argument.exclusive] = sub.add_mutually_exclusive_group(required=True)
                target = groups[argument.exclusive]
            target.add_argument(*argument.flags, **argument.options)
        sub.set_defaults(handler=command.handler, starts_jax=command.starts_jax)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    for stream in (sys.stdout, sys.stderr):  # PYTHONIOENCODING=ascii must not turn a '×' into a traceback
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):  # replaced, closed or unusable: left as it is
            pass
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        from morphbench import environment

        environment.check_environment()
        if args.starts_jax:
            environment.check_jax_environment()
        return args.handler(args) or 0
    except MorphbenchError as error:
        sys.stderr.write(f"morphbench {args.command}: error: {_one_line(error)}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write(f"morphbench {args.command}: interrupted; what was written is kept (rerun to resume)\n")
        return EXIT_INTERRUPTED
    except OSError as error:  # the file system refused: an unwritable or vanished path, a full disk
        where = f" {error.filename!r}" if error.filename else ""
        sys.stderr.write(f"morphbench {args.command}: error: {_one_line(f'cannot use{where}: {error.strerror or error}')}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
