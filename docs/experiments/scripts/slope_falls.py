"""Where policies fall on the evaluation's SmoothSlope pyramids, judged by their feet.

Runs the evaluation protocol's rollout (its commands, spawn and seed) and, for every run that
fell, looks at the four feet one step before the fall, measured from the centre of the pyramid
under the base: all four on the flat summit platform, straddling the crease (some on the platform,
some on a 0.4 rad face), all on a face (walking downhill or uphill), or in a valley between two
pyramids (the base within 0.4 m of a tile border). Non-fallen runs give the reference: their mean
commanded speed against the fallen runs'.

    python docs/experiments/scripts/slope_falls.py RUN_DIR [RUN_DIR ...] [--runs 20] [--terrain smooth_slope]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, run  # noqa: E402
from morphbench import rundir
from morphbench.evaluate import protocol
from morphbench.train.policy import load_policy

VALLEY_HALF_WIDTH_M = 0.4
ZONES = ("platform", "crease", "face, downhill", "face, uphill", "valley")


def falls(run_dir: str, record: rundir.RunRecord, kind: str, runs: int, duration_s: float = 20.0, seed: int = 0) -> list[dict]:
    policy, body = load_policy(run_dir, "latest"), record.body
    data = protocol.rollout(policy, body, kind, runs, duration_s, seed, protocol.run_task(record))
    terrain = data["env"].terrain
    centres = terrain.spawn_origins_m.reshape(-1, 3)[:, :2]
    half_tile = terrain.geometry.size_m / 2
    platform_half = terrain.geometry.platform_m / 2
    rows = []
    for run in range(runs):
        fell_at = np.flatnonzero(data["fell"][:, run])
        end = int(fell_at[0]) if fell_at.size else data["fell"].shape[0] - 1
        before = max(end - 1, 0)  # the step before the fall: the feet still where it lost its footing
        xy = data["qpos"][before, run, :2]
        centre = centres[np.argmin(np.max(np.abs(centres - xy), axis=1))]
        offset = xy - centre
        distance = float(np.max(np.abs(offset)))
        # Pyramids: the distance that sets the height is the larger of |dx| and |dy|.
        feet = np.max(np.abs(data["foot_pos"][before, run, :, :2] - centre), axis=1)
        on_platform = int(np.sum(feet <= platform_half))
        # Outward from the summit is downhill on these pyramids (the platform is the top).
        outward = np.where(np.abs(offset) == distance, np.sign(offset), 0.0)
        downhill = float(data["qvel"][before, run, :2] @ outward) > 0
        if distance >= half_tile - VALLEY_HALF_WIDTH_M:
            zone = "valley"
        elif on_platform == 4:
            zone = "platform"
        elif on_platform > 0:
            zone = "crease"
        else:
            zone = "face, downhill" if downhill else "face, uphill"
        command = data["command"][before, run]
        rows.append({"run": run, "fell": bool(fell_at.size), "time_s": (end + 1) * data["dt"], "zone": zone,
                     "distance_m": distance, "feet_on_platform": on_platform,
                     "command_speed_mps": float(np.hypot(command[0], command[1])),
                     "command_yaw_radps": float(command[2])})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--terrain", default="smooth_slope")
    args = parser.parse_args()
    records, checked = checked_runs(args.runs_dirs, args.terrain, args.runs)
    runs = checked.runs
    print(f"| run | fell | {' | '.join(ZONES)} | mean time of the falls | base's distance from the summit's centre at the falls | commanded speed: fell / stood |")
    print("| --- | --- | " + " | ".join("---" for _ in ZONES) + " | --- | --- | --- |")
    for run_dir, record in records.items():
        rows = falls(run_dir, record, args.terrain, runs)
        fell = [r for r in rows if r["fell"]]
        stood = [r for r in rows if not r["fell"]]
        counts = " | ".join(str(sum(r["zone"] == z for r in fell)) for z in ZONES)
        distances = " ".join(f"{r['distance_m']:.1f}" for r in fell) or "–"
        mean = lambda rs, key: f"{np.mean([r[key] for r in rs]):.2f}" if rs else "–"  # noqa: E731
        print(f"| {run_dir} | {len(fell)} of {len(rows)} | {counts} | {mean(fell, 'time_s')} s | "
              f"{distances} m | "
              f"{mean(fell, 'command_speed_mps')} / {mean(stood, 'command_speed_mps')} m/s |")


if __name__ == "__main__":
    run(main)
