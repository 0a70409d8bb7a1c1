"""The evaluation protocol's settings, in one place (light: no JAX), and how it changes the task.

The CLI's defaults, a sweep's `[evaluation]` table and `evaluate()` all start from `Protocol()`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from morphbench.errors import MorphbenchError
from morphbench.rundir import CHECKPOINT_NAMES, check_policy_action


@dataclasses.dataclass(frozen=True)
class Protocol:
    """The paper's evaluation (section IV-B); defaults are the paper's."""

    terrains: str = "all"
    """'all' or a comma list of evaluation terrains."""
    runs: int = 5
    """Runs per terrain."""
    duration_s: float = 20.0
    """Seconds per run: one command for the first half, another for the second."""
    seed: int = 0
    """Command seed, shared by every run of a sweep: paired comparisons need the same commands."""
    checkpoint: str = "latest"
    action: str = "mean"
    """How the deterministic policy acts (`rundir.POLICY_ACTIONS`, `morphbench.train.policy`): 'mean', the
    expected action of the tanh-normal it trained with, or 'mode', tanh of the mean before the
    squash (Brax's inference), which acts beyond anything the policy did on average in training
    (docs/learning.md, "How it is judged")."""
    levels: str = "auto"
    """The difficulty ladder a sweep runs after the protocol (`morphbench.evaluate.ladder`):
    'auto' (its default levels for runs trained on the curriculum map, none otherwise), 'none', or
    a comma list of levels 1-12."""

    def checked(self) -> "Protocol":
        """The same protocol, or one sentence on what is wrong with it (before any run starts)."""
        from morphbench import validate
        from morphbench.terrain.generators import parse_terrains

        if not isinstance(self.terrains, str):
            raise MorphbenchError(f"The evaluation terrains must be text ('all' or a comma list), got {self.terrains!r}.")
        parse_terrains(self.terrains)
        if self.checkpoint not in CHECKPOINT_NAMES:
            raise MorphbenchError(f"The evaluation checkpoint must be 'latest' or 'best', got {self.checkpoint!r}.")
        check_policy_action(self.action)
        ladder_levels(self.levels, "curriculum")
        return dataclasses.replace(
            self,
            runs=validate.count(self.runs, "number of evaluation runs", 1, MAX_RUNS),
            duration_s=validate.number(self.duration_s, "evaluation duration", 0.0, MAX_DURATION_S, low_open=True),
            seed=validate.seed(self.seed, "evaluation seed"),
        )


MAX_RUNS = 1000
"""Most evaluation runs per terrain."""
MAX_DURATION_S = 3600.0
"""Longest evaluation run: its trajectory is kept in memory."""
MAX_VIDEO_S = 600.0
"""Longest video of `morphbench play`."""
MAX_WALK_ROBOTS = 4096

WALK_ROBOTS = 32
"""Robots per command of the walking benchmark (`morphbench walk`)."""
WALK_SEED = 123
"""Seed of the walking benchmark's spawn points and headings."""

TASK_CHANGES: dict[str, Any] = {
    "noise.enabled": False,
    "randomization.enabled": False,  # no friction or mass draws, no pushes
    "commands.resample_s": None,  # the protocol sets the commands itself
    "commands.heading_share": 0.0,  # ... yaw rate included
    "auto_reset": False,
}
"""What every evaluation (the CoT protocol, `play`, the walking benchmark) changes in the task a
run trained on; everything else (action scale, observation, control period) is the run's own."""


def evaluation_task(trained_overrides: dict[str, Any]) -> dict[str, Any]:
    """The run's task overrides with the protocol's changes on top."""
    return {**trained_overrides, **TASK_CHANGES}


LADDER_LEVELS = (2, 4, 6, 8, 10, 12)
"""The levels a terrain study climbs by default: every other one, up to the paper's evaluation."""


def parse_levels(text: str) -> tuple[int, ...]:
    """'2,4,6' → (2, 4, 6): whole levels 1..12, each once, in increasing order; one sentence otherwise."""
    from morphbench.terrain.generators import MAX_LEVEL, MIN_LEVEL
    from morphbench.validate import comma_items, count as validate_count

    items = comma_items(text, "--levels")
    try:  # validate.count reads ASCII digits only, where int() takes "٣" and "1_0" too; it bounds the range
        levels = [validate_count(item, "ladder level", MIN_LEVEL, MAX_LEVEL) for item in items]
    except MorphbenchError:
        raise MorphbenchError(f"--levels takes whole levels {MIN_LEVEL} to {MAX_LEVEL}, got {text!r}.") from None
    if len(set(levels)) != len(levels):
        raise MorphbenchError(f"--levels names a level twice: {text!r}.")
    return tuple(sorted(levels))


def ladder_levels(levels: str, training_terrain: str) -> tuple[int, ...]:
    """A protocol's `levels` for a run trained on `training_terrain`: 'auto' is LADDER_LEVELS for
    the curriculum map and nothing otherwise (a flat-ground policy has no business on level 12)."""
    if levels == "auto":
        return LADDER_LEVELS if training_terrain == "curriculum" else ()
    if levels == "none":
        return ()
    if not isinstance(levels, str):
        raise MorphbenchError(f"The ladder's levels must be 'auto', 'none' or a comma list, got {levels!r}.")
    return parse_levels(levels)
