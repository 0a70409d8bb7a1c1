"""What a sweep asks for: bodies × seeds, one training recipe, one evaluation protocol.

A sweep is written down as TOML (`sweeps/*.toml`, and `DIR/sweep.toml` once it has started):

    strokes_m = [0.0, 0.15]
    foot_radii_m = [0.036]      # the other co-design axes (`morphology.AXES`); plain Spot's value
    actuator_masses_kg = [0.5]  # when left out. A sweep varies the stroke or one other axis.
    slide_forces_n = [500.0]
    slider_masses_kg = [0.1]
    slide_armatures_kg = [1.0]
    seeds = [0, 1, 2]
    preset = "quick"            # the training recipe; [train.set] changes it for every run
    backend = "auto"

    [train.set]
    iterations = 200

    [evaluation]                # the protocol of `morphbench evaluate`, identical for every run
    terrains = "all"
    runs = 5
    duration_s = 20.0
    seed = 0                    # one command seed for every run, so strokes are compared on the same commands
    levels = "auto"             # the difficulty ladder after it: "auto" (curriculum runs), "none", "2,4,6"
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import tomllib
from pathlib import Path
from typing import Any

from morphbench.errors import MorphbenchError
from morphbench.files import check_regular_file
from morphbench.evaluate.settings import Protocol
from morphbench.morphology import AXES, PLAIN_SPOT, Axis, Morphology


EvaluationSpec = Protocol
"""A sweep's `[evaluation]` table is the evaluation protocol's settings."""


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    strokes_m: tuple[float, ...]
    seeds: tuple[int, ...] = (0,)
    foot_radii_m: tuple[float, ...] = (PLAIN_SPOT.foot_radius_m,)
    actuator_masses_kg: tuple[float, ...] = (PLAIN_SPOT.actuator_mass_kg,)
    slide_forces_n: tuple[float, ...] = (PLAIN_SPOT.slide_force_n,)
    slider_masses_kg: tuple[float, ...] = (PLAIN_SPOT.slider_mass_kg,)
    slide_armatures_kg: tuple[float, ...] = (PLAIN_SPOT.slide_armature_kg,)
    preset: str = "quick"
    settings: tuple[tuple[str, Any], ...] = ()
    """`--set` changes to the preset, applied to every run."""
    backend: str = "auto"
    evaluation: EvaluationSpec = EvaluationSpec()

    def __post_init__(self) -> None:
        # One spelling per sweep, so that the same sweep compares equal however it was written.
        object.__setattr__(self, "settings", tuple(sorted(self.settings)))
        if not self.strokes_m or not self.seeds:
            raise MorphbenchError("A sweep needs at least one stroke and one seed.")
        for axis in AXES.values():
            values = self.values(axis)
            if not values:
                raise MorphbenchError(f"The sweep's {axis.sweep_key} is empty.")
            for value in values:
                Morphology(**{axis.field: value})  # range check with the model's own message
            if len({_name_part(axis, v) for v in values}) != len(values):
                raise MorphbenchError(f"The sweep lists the same {axis.words} twice ({axis.sweep_key}; run names "
                                      f"give a stroke to the millimetre, the others to a tenth of a millimetre or gram).")
        varied = [axis.sweep_key for axis in AXES.values() if len(self.values(axis)) > 1]
        if len(varied) > 1:
            raise MorphbenchError(f"A sweep varies one body parameter (besides seeds), this one varies "
                                  f"{' and '.join(varied)}: run one sweep per parameter.")
        for axis in AXES.values():
            if axis.counts_only_with_a_slide and len(self.values(axis)) > 1 and self.strokes_m == (0.0,):
                raise MorphbenchError(f"The {axis.words} counts only with a prismatic joint: give a stroke above 0.")
        if len(set(self.seeds)) != len(self.seeds) or any(s < 0 for s in self.seeds):
            raise MorphbenchError("Seeds must be distinct whole numbers, 0 or more.")

    def values(self, axis: Axis) -> tuple[float, ...]:
        return getattr(self, axis.sweep_key)

    @property
    def axis(self) -> Axis:
        """The body parameter this sweep compares along: the one it varies, else the stroke."""
        return next((a for a in AXES.values() if len(self.values(a)) > 1), AXES["stroke_m"])

    def bodies(self) -> list[Morphology]:
        # Every combination of the axes' values, stroke outermost (AXES order); only one axis varies.
        return [Morphology(**dict(zip(AXES, values))) for values in itertools.product(*map(self.values, AXES.values()))]

    def runs(self) -> list[tuple[Morphology, int]]:
        """(body, seed) pairs, seed-major: every body of seed 0 finishes before seed 1 starts,
        so an interrupted sweep already holds a complete comparison."""
        return [(body, seed) for seed in self.seeds for body in self.bodies()]

    def train_config(self):
        from morphbench.train.config import resolve_config

        return resolve_config(self.preset, dict(self.settings))


def run_name(body: Morphology | float, seed: int) -> str:
    """`runs/<stroke>-s<seed>`, e.g. 0.15-s0, the stroke to the millimetre; any other parameter away
    from plain Spot's comes after it: 0.15-foot0.05-s0."""
    body = body if isinstance(body, Morphology) else Morphology(body)
    parts = [_name_part(axis, getattr(body, axis.field)) for axis in [AXES["stroke_m"], *body.other_changes()]]
    return "-".join(parts) + f"-s{seed}"


def _name_part(axis: Axis, value: float) -> str:
    if axis.field == "stroke_m":
        return f"{value:.3f}".rstrip("0").rstrip(".")  # 0.0 → "0.000" → "0"
    return axis.short + f"{value:.4f}".rstrip("0").rstrip(".")


def parse_list(text: str, what: str, kind: type) -> tuple:
    """A comma list from the CLI: numbers (strokes) or whole numbers 0 or more (seeds)."""
    from morphbench import validate

    parts = validate.comma_items(text, f"--{what}")
    if kind is int:
        values = tuple(validate.seed(v, f"--{what} entry") for v in parts)
    else:
        values = tuple(validate.number(v, f"--{what} entry") for v in parts)
    if len(set(values)) != len(values):  # 0 and 0.0, or 1 and 01: one value written twice
        raise MorphbenchError(f"--{what} names one value twice: {text!r}.")
    return values


_KIND_NAMES = {int: "whole number", float: "number", str: "string"}


def _typed(table: dict, key: str, kind: type, default: Any, where: str) -> Any:
    value = table.get(key, default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise MorphbenchError(f"{where}: '{key}' must be a {_KIND_NAMES[kind]}, got {value!r}.")
    return value


def from_dict(data: dict, where: str) -> SweepSpec:
    known = {*(axis.sweep_key for axis in AXES.values()), "seeds", "preset", "backend", "train", "evaluation"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise MorphbenchError(f"{where}: unknown key {', '.join(unknown)}; known: {', '.join(sorted(known))}.")
    if "strokes_m" not in data:
        raise MorphbenchError(f"{where}: 'strokes_m' is required.")
    strokes = data["strokes_m"]
    seeds = data.get("seeds", [0])
    for axis in AXES.values():
        values = data.get(axis.sweep_key, [])
        if not isinstance(values, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                   for v in values):
            raise MorphbenchError(f"{where}: '{axis.sweep_key}' must be a list of numbers in {axis.unit}.")
    if not isinstance(seeds, list) or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise MorphbenchError(f"{where}: 'seeds' must be a list of whole numbers.")
    train = data.get("train", {})
    settings = train.get("set", {}) if isinstance(train, dict) else None
    if not isinstance(settings, dict) or set(train) - {"set"}:
        raise MorphbenchError(f"{where}: [train] may only hold a [train.set] table of settings.")
    evaluation = data.get("evaluation", {})
    if not isinstance(evaluation, dict) or set(evaluation) - {f.name for f in dataclasses.fields(EvaluationSpec)}:
        raise MorphbenchError(f"{where}: [evaluation] takes terrains, runs, duration_s, seed, checkpoint, action "
                              f"and levels.")
    defaults = EvaluationSpec()
    protocol = EvaluationSpec(
        terrains=_typed(evaluation, "terrains", str, defaults.terrains, where),
        runs=_typed(evaluation, "runs", int, defaults.runs, where),
        duration_s=_typed(evaluation, "duration_s", float, defaults.duration_s, where),
        seed=_typed(evaluation, "seed", int, defaults.seed, where),
        checkpoint=_typed(evaluation, "checkpoint", str, defaults.checkpoint, where),
        action=_typed(evaluation, "action", str, defaults.action, where),
        levels=_typed(evaluation, "levels", str, defaults.levels, where),
    )
    from morphbench import validate

    others = {axis.sweep_key: tuple(validate.number(v, f"{axis.sweep_key} entry in {where}")
                                    for v in data[axis.sweep_key])
              for axis in AXES.values() if axis.field != "stroke_m" and axis.sweep_key in data}
    return SweepSpec(
        strokes_m=tuple(validate.number(s, f"strokes_m entry in {where}") for s in strokes),
        **others,
        seeds=tuple(validate.seed(s, f"seeds entry in {where}") for s in seeds),
        preset=_typed(data, "preset", str, "quick", where),
        settings=tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in _flat(settings).items())),
        backend=_typed(data, "backend", str, "auto", where),
        evaluation=protocol,
    )


def _flat(table: dict, prefix: str = "") -> dict:
    """[train.set.ppo] num_envs = 256 is the setting ppo.num_envs = 256."""
    flat = {}
    for key, value in table.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def load(path: str | Path) -> SweepSpec:
    path = Path(path)
    check_regular_file(path)  # a FIFO would block the read forever
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise MorphbenchError(f"No sweep file {str(path)!r}.") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise MorphbenchError(f"{path} is not valid TOML: {error}.") from None
    except OSError as error:
        raise MorphbenchError(f"Cannot read the sweep file {str(path)!r}: {error.strerror or error}.") from None
    return from_dict(data, str(path))


def check(spec: SweepSpec) -> None:
    """Validate everything a run will need before the first run starts."""
    from morphbench.env.config import BACKENDS

    if spec.backend not in BACKENDS:
        raise MorphbenchError(f"Unknown backend {spec.backend!r}; choose one of {', '.join(BACKENDS)}.")
    spec.train_config()
    spec.evaluation.checked()


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if value is None:
        raise MorphbenchError("TOML has no null: a sweep setting cannot be None.")
    raise MorphbenchError(f"Cannot write {value!r} to TOML.")


def to_toml(spec: SweepSpec, header: str = "") -> str:
    """The spec with every default spelled out, so DIR/sweep.toml says exactly what ran."""
    lines = [f"# {line}" for line in header.splitlines()]
    lines += [f"{axis.sweep_key} = {_toml_value(list(spec.values(axis)))}" for axis in AXES.values()]
    lines += [f"seeds = {_toml_value(list(spec.seeds))}",
              f"preset = {_toml_value(spec.preset)}", f"backend = {_toml_value(spec.backend)}", "", "[train.set]"]
    lines += [f"{json.dumps(key)} = {_toml_value(value)}" for key, value in spec.settings]
    lines += ["", "[evaluation]"]
    lines += [f"{f.name} = {_toml_value(getattr(spec.evaluation, f.name))}" for f in dataclasses.fields(EvaluationSpec)]
    return "\n".join(lines) + "\n"


def differences(old: SweepSpec, new: SweepSpec) -> list[str]:
    """What differs between two specs, as 'field: old → new' lines."""
    def fields(spec: SweepSpec) -> dict[str, Any]:
        flat = {f.name: getattr(spec, f.name) for f in dataclasses.fields(SweepSpec) if f.name != "evaluation"}
        flat.update({f"evaluation.{k}": v for k, v in dataclasses.asdict(spec.evaluation).items()})
        return flat

    a, b = fields(old), fields(new)
    return [f"{key}: {a[key]} → {b[key]}" for key in a if a[key] != b[key]]


GROWABLE = ("seeds", *(axis.sweep_key for axis in AXES.values()))
"""What a sweep may gain on a rerun: seeds, and values of a body parameter. Its recipe and protocol
stay, so the runs it has are the runs it would train again, and one report compares them all."""


def grows(old: SweepSpec, new: SweepSpec) -> bool:
    """`new` is `old` with more seeds or more body values, and nothing else changed."""
    same = {f.name for f in dataclasses.fields(SweepSpec)} - set(GROWABLE)
    return (all(getattr(old, name) == getattr(new, name) for name in same)
            and all(set(getattr(old, name)) <= set(getattr(new, name)) for name in GROWABLE))
