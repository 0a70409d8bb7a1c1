"""`morphbench model`: files, summary, and bad input (one sentence, exit code 2, nothing written)."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import pytest

from morphbench.cli import main


def test_model_writes_exactly_one_urdf_and_one_mjcf(tmp_path, capsys):
    out = tmp_path / "models"
    assert main(["model", "--stroke", "0.15", "--out", str(out)]) == 0
    files = sorted(p.name for p in out.iterdir())
    assert files == ["spot_stroke_150mm.urdf", "spot_stroke_150mm.xml"]
    model = mujoco.MjModel.from_xml_path(str(out / "spot_stroke_150mm.xml"))
    assert model.nu == 16
    printed = capsys.readouterr().out
    for expected in ("actuated joints        16", "total mass             52.740 kg",
                     "standing base height   0.500 m", "[0.000, 0.150] m", "leg reach"):
        assert expected in printed


def test_plain_spot_summary(tmp_path, capsys):
    assert main(["model", "--stroke", "0", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "actuated joints        12" in printed
    assert "total mass             50.340 kg" in printed
    assert "none (no prismatic joint)" in printed


@pytest.mark.parametrize(
    "stroke, message",
    [
        ("-0.05", "between 0 and 0.3 m"),
        ("nan", "must be a finite number"),
        ("inf", "must be a finite number"),
        ("0.31", "between 0 and 0.3 m"),
        ("abc", "must be a finite number"),
    ],
)
def test_bad_stroke_is_one_clear_sentence_and_writes_nothing(tmp_path, capsys, stroke, message):
    out = tmp_path / "models"
    assert main(["model", "--stroke", stroke, "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert message in error
    assert error.count("\n") == 1 and "Traceback" not in error
    assert not out.exists()


def test_unwritable_output_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["model", "--stroke", "0", "--out", str(blocker)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_missing_option_exits_2_without_traceback():
    result = subprocess.run(
        [sys.executable, "-m", "morphbench", "model", "--out", "x"], capture_output=True, text=True
    )
    assert result.returncode == 2
    assert "--stroke" in result.stderr and "Traceback" not in result.stderr


def test_every_command_and_option_has_help():
    result = subprocess.run(
        [sys.executable, "-m", "morphbench", "model", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0
    for option in ("--stroke", "--out", "--foot-radius", "--actuator-mass"):
        assert option in result.stdout


def test_every_command_is_declared_once_and_its_help_names_each_argument(capsys):
    """The parser comes from cli.COMMANDS; a help text comes from the config's docstring where one exists."""
    from morphbench.cli import COMMANDS, build_parser, field_docs
    from morphbench.evaluate.settings import Protocol

    names = [command.name for command in COMMANDS]
    assert names == ["model", "terrain", "train", "evaluate", "play", "walk", "export", "sweep", "report"]
    parser = build_parser()
    for command in COMMANDS:
        with pytest.raises(SystemExit) as exit_:
            parser.parse_args([command.name, "--help"])
        assert exit_.value.code == 0
        shown = " ".join(capsys.readouterr().out.split())
        for argument in command.args:
            flag = argument.flags[0]
            assert (flag if flag.startswith("--") else argument.options["metavar"]) in shown
            assert " ".join(argument.options["help"].split()) in shown
    assert field_docs(Protocol)["runs"] == "Runs per terrain."
    evaluate = next(command for command in COMMANDS if command.name == "evaluate")
    duration = next(argument for argument in evaluate.args if argument.flags == ("--duration",))
    assert duration.options["help"].startswith("seconds per run: one command for the first half")
    # the commands that start JAX are the ones that try JAX_PLATFORMS first
    assert {command.name for command in COMMANDS if command.starts_jax} == {
        "train", "evaluate", "play", "walk", "export", "sweep"}
