"""The walking benchmark's verdict, on hand-made results (the rollouts are in test_evaluate and test_learning)."""

from __future__ import annotations

from morphbench.evaluate.walk import Targets, format_results, verdict


def _result(command: str, fraction: float, rms: float, fell: int = 0) -> dict:
    target = 1.0 if command != "yaw" else 5.0
    return {"command": command, "target": target, "unit": "rad" if command == "yaw" else "m",
            "mean_along": fraction * target, "min_along": fraction * target, "fraction": fraction,
            "rms_error": rms, "rms_unit": "m/s", "fell": fell, "robots": 32}


def test_a_policy_that_tracks_every_command_meets_the_targets():
    met, misses = verdict([_result("forward", 0.95, 0.1), _result("sideways", 0.8, 0.12), _result("yaw", 0.7, 0.4)])
    assert met and misses == []


def test_each_missed_target_is_named():
    results = [_result("forward", 0.5, 0.2), _result("sideways", 1.0, 0.3, fell=1), _result("yaw", 1.0, 0.1, fell=2)]
    met, misses = verdict(results)
    assert not met
    assert len(misses) == 4
    assert any("forward distance 50%" in m for m in misses)
    assert any("forward RMS error 0.200" in m for m in misses) and any("sideways RMS error 0.300" in m for m in misses)
    assert any("3 falls" in m for m in misses)


def test_a_near_miss_shows_the_digit_that_misses():
    assert verdict([_result("forward", 0.898, 0.1)])[1] == ["forward distance 89.8% of commanded < 90%"]
    assert verdict([_result("forward", 0.79, 0.1)])[1] == ["forward distance 79% of commanded < 90%"]


def test_targets_are_the_issue_numbers_and_the_summary_reads_them():
    assert Targets() == Targets(forward_fraction=0.9, rms_error_mps=0.15, falls=0)
    text = format_results({"stroke_m": 0.15, "checkpoint": "latest", "duration_s": 10.0, "met": True, "misses": [],
                           "results": [_result("forward", 1.02, 0.05)]})
    assert "forward" in text and "102%" in text and "targets met" in text


def test_walk_cli_refuses_bad_input_in_one_sentence(smoke_run, tmp_path, capsys):
    from morphbench.cli import main

    assert main(["walk", str(tmp_path)]) == 2
    assert "not a training run" in capsys.readouterr().err
    for flag, value in (("--robots", "2.5"), ("--robots", "0"), ("--seed", "-1"), ("--robots", "nan")):
        assert main(["walk", str(smoke_run), flag, value]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "whole number" in err
    assert not (smoke_run / "walk.json").exists()
