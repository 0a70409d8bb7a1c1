"""The scripts in benchmarks/ and docs/experiments/scripts/ refuse bad input as the CLI does: one sentence, exit 2.

Each case runs the script as a user would (`python benchmarks/NAME.py ...`, in a subprocess) and
needs no trained run: every refusal comes before a policy is loaded.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
FOLDERS = (REPO / "benchmarks", REPO / "docs" / "experiments" / "scripts")
"""Maintained benchmarks, and the scripts of past studies kept beside their write-ups."""


def script_path(name: str) -> Path:
    return next(folder / name for folder in FOLDERS if (folder / name).is_file())

CASES = [
    ("action_saturation.py", ["{missing}"], "is not a training run"),
    ("solver_accuracy.py", ["{missing}"], "is not a training run"),
    ("learning_curves.py", ["{tmp}/curves.png", "no-label"], "LABEL=RUN_DIR"),
    ("blind_scan.py", ["{missing}", "{tmp}/out"], "is not a training run"),
    ("cot_by_joint.py", ["{missing}"], "is not a training run"),
    ("policy_action.py", ["{missing}"], "is not a training run"),
    ("policy_action.py", ["{missing}", "--terrain", "flat,wavy"], "one terrain kind"),
    ("env_throughput.py", ["--training-preset", "nope"], "Unknown preset"),
    ("env_throughput.py", ["--repeats", "0"], "at least 1"),
    ("scene_sensors.py", ["--iterations", "0"], "at least 1"),
    ("task_step_profile.py", ["--rounds", "0"], "from 1 to 100, got 0"),
    ("box_stairs.py", ["{missing}"], "is not a training run"),
    ("box_stairs.py", ["{missing}", "--cases", "wavy:1"], "KIND one of stairs_up, stairs_down and LEVEL 1-12"),
    ("box_stairs.py", ["{missing}", "--cases", "stairs_up:1,stairs_down:1", "--boxes"], "one case"),
    ("stairs_speed_torque.py", ["{missing}"], "is not a training run"),
    ("falls_last_second.py", ["{missing}"], "is not a training run"),
    ("falls_last_second.py", ["{missing}", "--terrain", "lava"], "Unknown terrain kind"),
    ("falls_last_second.py", ["{missing}", "--level", "13"], "from 1 to 12"),
    ("stairs_speed_torque.py", ["{missing}", "--cases", "stairs_up:13"], "KIND:0 (the paper's difficulty)"),
    ("stairs_speed_torque.py", ["{missing}", "--hip-scale", "0"], "must be positive"),
]


@pytest.mark.parametrize("script, argv, expect", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_a_bad_input_is_one_sentence_and_exit_2(script, argv, expect, tmp_path):
    argv = [a.format(missing=tmp_path / "no-such-run", tmp=tmp_path) for a in argv]
    result = subprocess.run([sys.executable, str(script_path(script)), *argv], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expect in lines[0], result.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "curves.png").exists()
