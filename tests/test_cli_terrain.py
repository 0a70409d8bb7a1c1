"""`morphbench terrain`: saved arrays, pictures, and clear errors that write nothing."""

from __future__ import annotations

import numpy as np
import pytest

from morphbench.cli import main
from morphbench.terrain.generators import eval_params, generate_tile, level_params


def test_save_writes_heights_and_scale(tmp_path, capsys):
    path = tmp_path / "stairs.npz"
    assert main(["terrain", "stairs_up", "--level", "12", "--seed", "3", "--save", str(path)]) == 0
    saved = np.load(path)
    assert saved["heights"].dtype == np.float32 and saved["heights"].ndim == 2
    assert float(saved["horizontal_scale"]) == pytest.approx(0.1)
    np.testing.assert_array_equal(saved["heights"], generate_tile(level_params("stairs_up", 12), 3).astype(np.float32))
    assert "-2.450 to +0.000 m" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stairs.npz"]  # no temporary left behind


def test_eval_parameters_and_resolution(tmp_path):
    path = tmp_path / "wavy.npz"
    assert main(["terrain", "wavy", "--eval", "--resolution", "0.05", "--save", str(path)]) == 0
    saved = np.load(path)
    assert saved["heights"].shape == (160, 160)
    assert float(saved["horizontal_scale"]) == pytest.approx(0.05)
    assert (saved["heights"].max() - saved["heights"].min()) / 2 == pytest.approx(
        eval_params("wavy").amplitude_m, rel=0.01)


def test_the_evaluation_stairs_default_to_their_fine_grid(tmp_path, capsys):
    path = tmp_path / "stairs.npz"
    assert main(["terrain", "stairs_down", "--eval", "--save", str(path)]) == 0
    saved = np.load(path)
    assert saved["heights"].shape == (320, 320) and float(saved["horizontal_scale"]) == pytest.approx(0.025)
    assert "320 × 320 vertices at 0.025 m" in capsys.readouterr().out
    assert main(["terrain", "stairs_down", "--level", "12", "--save", str(path)]) == 0  # training: 0.1 m
    assert float(np.load(path)["horizontal_scale"]) == pytest.approx(0.1)


def test_image_is_a_real_png_of_the_tile(tmp_path):
    path = tmp_path / "obstacles.png"
    assert main(["terrain", "random_obstacles", "--eval", "--image", str(path)]) == 0
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 20_000  # a shaded surface, not an empty canvas


def _exit_code(argv: list[str]) -> int:
    """main() returns 2 for package errors; argparse's own errors exit 2 through SystemExit."""
    try:
        return main(argv)
    except SystemExit as stop:
        return int(stop.code)


@pytest.mark.parametrize(
    "args, message",
    [
        (["lava", "--eval"], "Unknown terrain kind 'lava'"),
        (["stairs_up", "--level", "0"], "from 1 to 12"),
        (["stairs_up", "--level", "13"], "from 1 to 12"),
        (["stairs_up", "--level", "two"], "from 1 to 12"),
        (["flat", "--eval", "--save", "{tmp}/missing/t.npz"], "does not exist"),
        (["flat", "--eval", "--save", "{tmp}/t.txt"], "must end in .npz"),
        (["flat", "--eval", "--image", "{tmp}"], "must end in"),
        (["flat", "--eval", "--resolution", "0"], "between 0.01 and 0.5"),
        (["flat", "--eval", "--level", "3"], "not allowed with"),
        (["flat"], "--level --eval is required"),
    ],
)
def test_bad_input_is_one_sentence_exit_2_and_no_files(tmp_path, capsys, args, message):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    before = sorted(tmp_path.rglob("*"))
    assert _exit_code(["terrain", *args]) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1 and "Traceback" not in error
    assert sorted(tmp_path.rglob("*")) == before
