#!/usr/bin/env python
"""A battery of NEW bad-use cases for morphbench (cases that tests/test_bad_inputs.py and the other
tests do not contain), each run as a subprocess on a fresh copy of a smoke run and a small finished
sweep, and judged by the project's promise: a correct result (exit 0, outputs right) or one sentence
on stderr with exit 2, no traceback, nothing half-written, no temporaries left, nothing outside the
command's outputs changed.

    nice -n 19 python docs/experiments/scripts/new_case_battery.py             # every case, then report.md
    nice -n 19 python docs/experiments/scripts/new_case_battery.py NAME ...    # only these (prefix match);
                                                                               # the other results are kept
It works in $BATTERY_DIR (default /tmp/morphbench-battery): fixtures, each case's folder, results.json
and report.md. The python running it must have morphbench installed (its `morphbench` script beside it).
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(os.environ.get("BATTERY_DIR", "/tmp/morphbench-battery"))
BASE = ROOT / "base"
WORK = ROOT / "work"
MB = str(Path(sys.executable).with_name("morphbench"))
PY = sys.executable
REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "tests"))
from tree_state import tree_state as tree  # noqa: E402  (the battery judges a folder as the tests do)
NICE = ["nice", "-n", "19"]
TIMEOUT = 300
LOCKS = {".lock", ".sweep.lock", ".report.lock"}
VICTIM = "a file of the user's that nothing may change\n"
RUN, SWEEP_RUN = "run", "sweep/runs/0-s0"
EVAL_BASE = BASE / "sweep/runs/0-s0/eval"  # the smoke policy (stroke 0, seed 0) on flat, 1 run of 1 s
EXPECT = BASE / "expect"


# --- fixtures ----------------------------------------------------------------------------------

def sh(argv, **kw):
    return subprocess.run(NICE + argv, capture_output=True, text=True, **kw)


def build_fixtures() -> None:
    if not (BASE / "run/checkpoints/latest.npz").is_file():
        r = sh([MB, "train", "--stroke", "0", "--preset", "smoke", "--out", str(BASE / "run")])
        assert r.returncode == 0, r.stderr
    if not (BASE / "sweep/runs/0-s0/DONE").is_file():
        r = sh([MB, "sweep", "--strokes", "0", "--seeds", "0", "--preset", "smoke", "--terrains", "flat",
                "--eval-runs", "1", "--eval-duration", "1", "--out", str(BASE / "sweep")])
        assert r.returncode == 0, r.stderr
    EXPECT.mkdir(exist_ok=True)
    if not (EXPECT / "walk.json").is_file():  # the walking benchmark of the smoke run, one robot
        tmp = EXPECT / "walkrun"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(BASE / "run", tmp, symlinks=True)
        r = sh([MB, "walk", str(tmp), "--robots", "1"])
        assert r.returncode in (0, 1), r.stderr
        shutil.copy(tmp / "walk.json", EXPECT / "walk.json")
        shutil.rmtree(tmp)
    if not (EXPECT / "report_files.json").is_file():  # which files a report of the sweep writes
        tmp = EXPECT / "reportsweep"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(BASE / "sweep", tmp, symlinks=True)
        r = sh([MB, "report", str(tmp)])
        assert r.returncode == 0, r.stderr
        (EXPECT / "report_files.json").write_text(json.dumps(sorted(p.name for p in (tmp / "report").iterdir())))
        shutil.rmtree(tmp)


# --- the world of a case ------------------------------------------------------------------------

def diff(before: dict, after: dict) -> dict:
    return {"added": sorted(set(after) - set(before)), "removed": sorted(set(before) - set(after)),
            "changed": sorted(k for k in set(before) & set(after) if before[k] != after[k])}


def is_temporary(key: str) -> bool:
    name = key.rsplit("/", 1)[-1]
    return name.startswith(".") and name not in LOCKS


class World:
    def __init__(self, name: str, needs=()):
        self.w = WORK / name
        self.tmp = WORK / f"{name}.tmp"
        for p in (self.w, self.tmp):
            if p.exists() or p.is_symlink():
                subprocess.run(["chmod", "-R", "u+rwx", str(p)], capture_output=True)
                shutil.rmtree(p)
        self.w.mkdir(parents=True)
        self.tmp.mkdir()
        (self.w / "victim.txt").write_text(VICTIM)
        (self.w / "elsewhere").mkdir()
        for need in needs:
            shutil.copytree(BASE / need, self.w / need, symlinks=True)

    def env(self, changes=None) -> dict:
        env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
        env["TMPDIR"] = str(self.tmp)
        for key, value in (changes or {}).items():
            if value is None:
                env.pop(key, None)
            else:
                env[key] = value.replace("{w}", str(self.w))
        return env

    def argv(self, args) -> list[str]:
        return [MB] + [a.replace("{w}", str(self.w)) for a in args]

    def leftover_tmp(self) -> list[str]:
        return sorted(str(p.relative_to(self.tmp)) for p in self.tmp.rglob("*"))


def run(world: World, args, env=None, cwd=None, mode="plain", timeout=TIMEOUT) -> dict:
    """One command as a user runs it; mode: plain, devfull (stdout is /dev/full), closed (no fd 1),
    head (stdout piped into `head -1`)."""
    argv = NICE + world.argv(args)
    cwd = str(world.w if cwd is None else cwd).replace("{w}", str(world.w))
    start = time.monotonic()
    out_text = ""
    try:
        if mode == "devfull":
            with open("/dev/full", "w") as full:
                p = subprocess.run(argv, stdout=full, stderr=subprocess.PIPE, text=True, cwd=cwd,
                                   env=world.env(env), timeout=timeout)
            rc, err = p.returncode, p.stderr
        elif mode == "closed":
            p = subprocess.run(["bash", "-c", 'exec "$@" >&-', "_", *argv], stderr=subprocess.PIPE, text=True,
                               cwd=cwd, env=world.env(env), timeout=timeout)
            rc, err = p.returncode, p.stderr
        elif mode == "head":
            p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                                 env=world.env(env))
            out_text = p.stdout.readline()
            p.stdout.close()  # head -1 exits after its line
            try:
                err = p.stderr.read()
                rc = p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                raise
        else:
            p = subprocess.run(argv, capture_output=True, text=True, cwd=cwd, env=world.env(env), timeout=timeout)
            rc, err, out_text = p.returncode, p.stderr, p.stdout
    except subprocess.TimeoutExpired:
        return {"rc": "timeout", "err": "", "out": "", "wall_s": round(time.monotonic() - start, 1)}
    return {"rc": rc, "err": err, "out": out_text[-2000:], "wall_s": round(time.monotonic() - start, 1)}


def start(world: World, args, env=None, cwd=None) -> subprocess.Popen:
    cwd = str(world.w if cwd is None else cwd).replace("{w}", str(world.w))
    # A terminal's Ctrl-C reaches a command whose SIGINT is not ignored (a background shell ignores it).
    return subprocess.Popen(NICE + world.argv(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, env=world.env(env), start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def finish(p: subprocess.Popen, began: float, timeout=TIMEOUT) -> dict:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        return {"rc": "timeout", "err": "", "out": "", "wall_s": round(time.monotonic() - began, 1)}
    return {"rc": p.returncode, "err": err, "out": out[-2000:], "wall_s": round(time.monotonic() - began, 1)}


def one_sentence(err: str) -> bool:
    return err.count("\n") == 1 and err.endswith("\n") and "Traceback" not in err and err.strip() != ""


# --- what the outputs must be ----------------------------------------------------------------------

def exists(*paths):
    def check(w):
        missing = [p for p in paths if not (w / p).is_file()]
        return f"missing {missing}" if missing else None
    return check


def npz(path, keys=()):
    def check(w):
        import numpy as np
        try:
            with np.load(w / path) as data:
                absent = [k for k in keys if k not in data.files]
                return f"{path} lacks {absent}" if absent else None
        except Exception as e:  # noqa: BLE001
            return f"{path} unreadable: {e!r}"
    return check


def json_file(path, test=None):
    def check(w):
        try:
            record = json.loads((w / path).read_text())
        except Exception as e:  # noqa: BLE001
            return f"{path} unreadable: {e!r}"
        if test is not None and not test(record):
            return f"{path} content unexpected: {str(record)[:200]}"
        return None
    return check


def same_bytes(path, reference):
    def check(w):
        if not (w / path).is_file():
            return f"missing {path}"
        return None if (w / path).read_bytes() == Path(reference).read_bytes() else f"{path} differs from {reference}"
    return check


def eval_as_baseline(run_rel):
    """cot.csv and tracking.parquet byte for byte those of the same policy and protocol, protocol.json there."""
    def check(w):
        for name in ("cot.csv", "tracking.parquet"):
            problem = same_bytes(f"{run_rel}/eval/{name}", EVAL_BASE / name)(w)
            if problem:
                return problem
        return json_file(f"{run_rel}/eval/protocol.json", lambda r: r["runs"] == 1 and r["terrains"] == ["flat"])(w)
    return check


def report_whole(sweep_rel="sweep"):
    def check(w):
        folder = w / sweep_rel / "report"
        if not folder.is_dir():
            return "no report/"
        names = sorted(p.name for p in folder.iterdir())
        expected = json.loads((EXPECT / "report_files.json").read_text())
        if names != expected:
            return f"report/ holds {len(names)} files, a whole report {len(expected)}: {sorted(set(expected) ^ set(names))[:6]}"
        staging = [p.name for p in (w / sweep_rel).iterdir() if p.name.startswith(".report-")]
        return f"staging left: {staging}" if staging else None
    return check


def metrics_rows(path, n):
    def check(w):
        import csv
        with open(w / path, newline="") as handle:
            rows = list(csv.DictReader(handle))
        its = [int(r["iteration"]) for r in rows]
        return None if its == list(range(1, n + 1)) else f"{path} iterations {its}"
    return check


def text_in(path, words):
    def check(w):
        text = (w / path).read_text(errors="replace")
        absent = [x for x in words if x not in text]
        return f"{path} lacks {absent}" if absent else None
    return check


def all_of(*checks):
    def check(w):
        for c in checks:
            problem = c(w)
            if problem:
                return problem
        return None
    return check


def model_files(folder, name="spot_stroke_0mm"):
    return exists(f"{folder}/{name}.urdf", f"{folder}/{name}.xml")


WALK_OK = all_of(exists("run/walk.json"), json_file("run/walk.json", lambda r: r["results"][0]["robots"] == 1))


# --- damage -------------------------------------------------------------------------------------------

def crlf(p):
    p.write_bytes(p.read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r\n"))


def lf(p):
    p.write_bytes(p.read_bytes().replace(b"\r\n", b"\n"))


def bom(p):
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())


def zero(p):
    p.write_bytes(b"")


def link(p, target):
    if p.is_symlink() or p.is_file():
        p.unlink()
    elif p.is_dir():
        shutil.rmtree(p)
    p.symlink_to(os.path.relpath(target, p.parent))


def extra_column(p):
    lines = p.read_text().splitlines()
    p.write_text("\n".join([lines[0] + ",note"] + [line + ",hello" for line in lines[1:]]) + "\n")


def stray(w, rel, folder=False):
    p = w / rel
    if folder:
        p.mkdir(parents=True)
        (p / "notes.txt").write_text("mine\n")
    else:
        p.write_text("mine\n")


# --- the cases -----------------------------------------------------------------------------------------

CASES: list[dict] = []


def case(name, args, expect, needs=(), setup=None, check=None, rc_ok=(0,), allowed=(), env=None, cwd=None,
         mode="plain", why="", timeout=TIMEOUT):
    """expect: 'refuse' (exit 2, one sentence, nothing changed), 'ok' (rc in rc_ok, check passes, changes
    only under `allowed` globs) or 'either' (one of the two). `why` states the expectation."""
    CASES.append(dict(name=name, args=args, expect=expect, needs=needs, setup=setup, check=check, rc_ok=rc_ok,
                      allowed=allowed, env=env, cwd=cwd, mode=mode, why=why, timeout=timeout, custom=None))


def custom(name, command, expect, fn, needs=(), why=""):
    CASES.append(dict(name=name, args=command, expect=expect, needs=needs, custom=fn, why=why, mode="custom",
                      env=None, cwd=None, setup=None, check=None, rc_ok=(0,), allowed=(), timeout=TIMEOUT))


EV = ["--terrains", "flat", "--runs", "1", "--duration", "1"]  # the sweep fixture's protocol: its eval is the baseline
EVAL_OUT = ("run/eval", "run/eval/*")

# model ---------------------------------------------------------------------------------------------------
case("model-out-trailing-slash", ["model", "--stroke", "0", "--out", "{w}/m/"], "ok", check=model_files("m"),
     allowed=("m", "m/*"), why="a trailing slash names the same folder")
case("model-out-spaces", ["model", "--stroke", "0", "--out", "{w}/my models"], "ok",
     check=model_files("my models"), allowed=("my models", "my models/*"))
case("model-out-newline", ["model", "--stroke", "0", "--out", "{w}/a\nb"], "ok", check=model_files("a\nb"),
     allowed=("a\nb", "a\nb/*"), why="a legal (if odd) folder name")
case("model-out-relative-nested", ["model", "--stroke", "0", "--out", "a/b/c"], "ok", check=model_files("a/b/c"),
     allowed=("a", "a/*"), why="relative to the working folder, parents made")
case("model-out-under-a-file", ["model", "--stroke", "0", "--out", "{w}/victim.txt/m"], "refuse")
case("model-out-name-too-long", ["model", "--stroke", "0", "--out", "{w}/" + "x" * 300], "refuse",
     why="a 300-byte name cannot exist")
case("model-out-link-to-folder", ["model", "--stroke", "0", "--out", "{w}/linkdir"], "either",
     setup=lambda w: (w / "linkdir").symlink_to("elsewhere"), check=model_files("elsewhere"),
     allowed=("elsewhere/*",), why="writing into the folder a link names, or refusing the link, are both fine")
case("model-out-empty", ["model", "--stroke", "0", "--out", ""], "refuse",
     why="'' names no folder (the OS refuses it: mkdir '' fails); it must not mean the working folder")
case("model-stroke-unicode-minus", ["model", "--stroke", "\u22120.1", "--out", "{w}/m"], "refuse")
case("model-slide-inertia-too-small", ["model", "--stroke", "0.15", "--slider-mass", "0.05", "--slide-armature",
                                       "0.1", "--out", "{w}/m"], "refuse")
case("model-stroke-given-twice", ["model", "--stroke", "0", "--stroke", "0.15", "--out", "{w}/m"], "either",
     check=model_files("m", "spot_stroke_150mm"), allowed=("m", "m/*"), why="argparse's last-one-wins, or a refusal")
case("model-rerun-same-folder", ["model", "--stroke", "0", "--out", "{w}/m"], "ok",
     setup=lambda w: shutil.copytree(BASE / "run/model", w / "m"), check=all_of(
         same_bytes("m/spot_stroke_0mm.xml", BASE / "run/model/spot_stroke_0mm.xml"),
         same_bytes("m/spot_stroke_0mm.urdf", BASE / "run/model/spot_stroke_0mm.urdf")),
     why="the same body gives the same files, nothing else")
case("model-stdout-dev-full", ["model", "--stroke", "0", "--out", "{w}/m"], "stdout", mode="devfull",
     check=model_files("m"), allowed=("m", "m/*"), why="stdout cannot be written: one sentence, or done")
case("model-stdout-closed", ["model", "--stroke", "0", "--out", "{w}/m"], "ok", mode="closed",
     check=model_files("m"), allowed=("m", "m/*"), why="no stdout: the files are the result")
case("model-LC_ALL-C-unicode-out", ["model", "--stroke", "0", "--out", "{w}/modèle"], "ok",
     env={"LC_ALL": "C", "LANG": "C"}, check=model_files("modèle"), allowed=("modèle", "modèle/*"))
case("model-MUJOCO_GL-empty", ["model", "--stroke", "0", "--out", "{w}/m"], "either", env={"MUJOCO_GL": ""},
     check=model_files("m"), allowed=("m", "m/*"))
case("model-extra-argument-with-newline", ["model", "--stroke", "0", "--out", "{w}/m", "stray\nword"], "refuse",
     why="an unknown argument is one sentence, whatever it holds")

# terrain ---------------------------------------------------------------------------------------------------
case("terrain-save-path-with-newline", ["terrain", "flat", "--eval", "--save", "{w}/a\nb.npz"], "ok",
     check=npz("a\nb.npz", ["heights", "horizontal_scale"]), allowed=("a\nb.npz",))
case("terrain-save-uppercase-suffix", ["terrain", "wavy", "--eval", "--save", "{w}/T.NPZ"], "ok",
     check=npz("T.NPZ", ["heights"]), allowed=("T.NPZ",), why="exactly the name given, no .npz appended")
case("terrain-save-into-linked-folder", ["terrain", "flat", "--eval", "--save", "{w}/linkdir/t.npz"], "either",
     setup=lambda w: (w / "linkdir").symlink_to("elsewhere"), check=npz("elsewhere/t.npz", ["heights"]),
     allowed=("elsewhere/t.npz",))
case("terrain-image-unicode-svg", ["terrain", "flat", "--eval", "--image", "{w}/Gelände.svg"], "ok",
     check=exists("Gelände.svg"), allowed=("Gelände.svg",))
case("terrain-kind-uppercase", ["terrain", "FLAT", "--eval"], "refuse")
case("terrain-save-under-a-file", ["terrain", "flat", "--eval", "--save", "{w}/victim.txt/t.npz"], "refuse")
case("terrain-PYTHONIOENCODING-ascii", ["terrain", "flat", "--eval"], "either", env={"PYTHONIOENCODING": "ascii"},
     why="a terminal that takes ASCII only: the statistics, or one sentence")
case("terrain-stdout-head", ["terrain", "flat", "--eval", "--save", "{w}/t.npz"], "stdout", mode="head",
     check=npz("t.npz"), allowed=("t.npz",))

# train -----------------------------------------------------------------------------------------------------
case("train-relative-out-trailing-slash", ["train", "--stroke", "0", "--preset", "smoke", "--out", "new/",
                                           "--set", "iterations=2"], "ok",
     check=all_of(exists("new/config.json", "new/checkpoints/latest.npz", "new/checkpoints/best.npz"),
                  metrics_rows("new/metrics.csv", 2)), allowed=("new", "new/*"))


def _finished_with_stale(w):
    (w / "run/checkpoints/.latest.k3j5h2x8.npz").write_bytes(b"half a checkpoint")


case("train-resume-finished-run-with-stale-temporary", ["train", "--stroke", "0", "--preset", "smoke", "--out",
                                                        "{w}/run", "--resume"], "ok", needs=("run",),
     setup=_finished_with_stale,
     check=all_of(same_bytes("run/metrics.csv", BASE / "run/metrics.csv"),
                  same_bytes("run/checkpoints/latest.npz", BASE / "run/checkpoints/latest.npz"),
                  same_bytes("run/checkpoints/best.npz", BASE / "run/checkpoints/best.npz")),
     allowed=("run/checkpoints/.latest.k3j5h2x8.npz", "run/tensorboard/*", "run/config.json"),
     why="nothing left to train: the run as it was, the killed save's temporary removed")
case("train-resume-via-symlinked-run", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/runlink",
                                        "--resume"], "either", needs=("run",),
     setup=lambda w: (w / "runlink").symlink_to("run"),
     check=same_bytes("run/metrics.csv", BASE / "run/metrics.csv"), allowed=("run/tensorboard/*", "run/config.json"),
     why="resuming through a link to the run, or one sentence (links are refused as run folders)")
case("train-resume-metrics-lf-endings", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/run",
                                         "--resume"], "ok", needs=("run",),
     setup=lambda w: lf(w / "run/metrics.csv"), check=metrics_rows("run/metrics.csv", 6),
     allowed=("run/metrics.csv", "run/tensorboard/*", "run/config.json"),
     why="metrics.csv saved by an editor with LF endings is the same table")
case("train-resume-config-bom", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/run", "--resume"],
     "either", needs=("run",), setup=lambda w: bom(w / "run/config.json"),
     check=same_bytes("run/metrics.csv", BASE / "run/metrics.csv"), allowed=("run/tensorboard/*", "run/config.json"))
case("train-out-name-too-long", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/" + "r" * 256],
     "refuse", why="a 256-byte folder name cannot be made: one sentence, nothing written")
case("train-out-under-a-file", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/victim.txt/run"],
     "refuse")
case("train-init-from-symlinked-run-into-spaced-folder",
     ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/new run", "--init-from", "{w}/runlink",
      "--set", "iterations=2"], "ok", needs=("run",), setup=lambda w: (w / "runlink").symlink_to("run"),
     check=all_of(exists("new run/checkpoints/latest.npz"), metrics_rows("new run/metrics.csv", 2)),
     allowed=("new run", "new run/*"))

# evaluate ------------------------------------------------------------------------------------------------------
case("evaluate-relative-run", ["evaluate", "run", *EV], "ok", needs=("run",), check=eval_as_baseline("run"),
     allowed=EVAL_OUT)
case("evaluate-symlinked-run", ["evaluate", "{w}/runlink", *EV], "ok", needs=("run",),
     setup=lambda w: (w / "runlink").symlink_to("run"), check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-run-trailing-slash-spaces", ["evaluate", "{w}/my run é/", *EV], "ok", needs=("run",),
     setup=lambda w: (w / "run").rename(w / "my run é"), check=eval_as_baseline("my run é"),
     allowed=("my run é/eval", "my run é/eval/*"))
case("evaluate-terrains-newline-inside", ["evaluate", "{w}/run", "--terrains", "fl\nat"], "refuse", needs=("run",))
case("evaluate-terrains-spaces-around", ["evaluate", "{w}/run", "--terrains", " flat ", "--runs", " 1",
                                         "--duration", "1 "], "ok", needs=("run",), check=eval_as_baseline("run"),
     allowed=EVAL_OUT)
case("evaluate-levels-arabic-digit", ["evaluate", "{w}/run", "--terrains", "stairs_up", "--levels", "٣"], "refuse",
     needs=("run",), why="validate.py: counts are ASCII digits only (terrain --level ٣ and --runs ٣ are refused)")
case("evaluate-levels-twice", ["evaluate", "{w}/run", "--levels", "2,2"], "refuse", needs=("run",))
case("evaluate-levels-on-flat", ["evaluate", "{w}/run", "--levels", "2", "--terrains", "flat"], "refuse",
     needs=("run",), why="flat is not a training family")
case("evaluate-levels-unsorted", ["evaluate", "{w}/run", "--levels", "4,2", "--terrains", "stairs_up", "--runs",
                                  "1", "--duration", "1"], "ok", needs=("run",),
     check=all_of(json_file("run/eval/ladder.json", lambda r: r["levels"] == [2, 4]), exists("run/eval/ladder.csv")),
     allowed=EVAL_OUT)
case("evaluate-eval-folder-is-a-link", ["evaluate", "{w}/run", *EV], "refuse", needs=("run",),
     setup=lambda w: (w / "run/eval").symlink_to("../elsewhere"),
     why="files.py: morphbench never writes through links in run folders; elsewhere/ must stay empty")
case("evaluate-eval-folder-is-a-file", ["evaluate", "{w}/run", *EV], "refuse", needs=("run",),
     setup=lambda w: (w / "run/eval").write_text("x"))
case("evaluate-stale-temporaries-in-eval", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     setup=lambda w: ((w / "run/eval").mkdir(), (w / "run/eval/.cot.a1b2c3d4.csv").write_text("half"),
                      (w / "run/eval/.tracking.zz9y8x7w.parquet").write_text("half")),
     check=eval_as_baseline("run"), allowed=EVAL_OUT, why="a killed evaluation's temporaries are removed")
case("evaluate-config-crlf", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     setup=lambda w: crlf(w / "run/config.json"), check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-config-bom", ["evaluate", "{w}/run", *EV], "either", needs=("run",),
     setup=lambda w: bom(w / "run/config.json"), check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-config-zero-bytes", ["evaluate", "{w}/run", *EV], "refuse", needs=("run",),
     setup=lambda w: zero(w / "run/config.json"))
case("evaluate-checkpoint-zero-bytes", ["evaluate", "{w}/run", *EV], "refuse", needs=("run",),
     setup=lambda w: zero(w / "run/checkpoints/latest.npz"))
case("evaluate-lock-is-a-link", ["evaluate", "{w}/run", *EV], "refuse", needs=("run",),
     setup=lambda w: link(w / "run/.lock", w / "victim.txt"))
case("evaluate-stray-files-in-run", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     setup=lambda w: (stray(w, "run/notes.txt"), stray(w, "run/old", folder=True)),
     check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-model-folder-missing", ["evaluate", "{w}/run", *EV], "either", needs=("run",),
     setup=lambda w: shutil.rmtree(w / "run/model"), check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-sweep-run-missing-eval-folder", ["evaluate", "{w}/" + SWEEP_RUN, *EV], "ok", needs=("sweep",),
     setup=lambda w: shutil.rmtree(w / SWEEP_RUN / "eval"), check=eval_as_baseline(SWEEP_RUN),
     allowed=(SWEEP_RUN + "/eval", SWEEP_RUN + "/eval/*"))
case("evaluate-JAX_PLATFORMS-cpu", ["evaluate", "{w}/run", *EV], "ok", needs=("run",), env={"JAX_PLATFORMS": "cpu"},
     check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-XLA_FLAGS-valid", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     env={"XLA_FLAGS": "--xla_cpu_enable_fast_math=false"}, check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-TMPDIR-missing", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     env={"TMPDIR": "{w}/no/such/tmp"}, check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-TMPDIR-unwritable", ["evaluate", "{w}/run", *EV], "ok", needs=("run",), env={"TMPDIR": "/proc"},
     check=eval_as_baseline("run"), allowed=EVAL_OUT, why="/proc takes no file even from root")
case("evaluate-HOME-unset", ["evaluate", "{w}/run", *EV], "ok", needs=("run",), env={"HOME": None},
     check=eval_as_baseline("run"), allowed=EVAL_OUT)
case("evaluate-MUJOCO_GL-osmesa-no-render", ["evaluate", "{w}/run", *EV], "ok", needs=("run",),
     env={"MUJOCO_GL": "osmesa"}, check=eval_as_baseline("run"), allowed=EVAL_OUT,
     why="evaluate draws nothing: a valid platform name is no reason to refuse")
case("evaluate-stdout-head", ["evaluate", "{w}/run", "--terrains", "flat,wavy", "--runs", "1", "--duration", "1"],
     "stdout", needs=("run",), mode="head", check=exists("run/eval/protocol.json"), allowed=EVAL_OUT)
case("evaluate-shipped-policy", ["evaluate", "shipped:quick/0-s0", *EV], "ok",
     check=all_of(exists("results/shipped/quick/runs/0-s0/eval/cot.csv", "results/shipped/quick/study.json"),
                  json_file("results/shipped/quick/runs/0-s0/eval/protocol.json", lambda r: r["runs"] == 1)),
     allowed=("results", "results/*"), why="copied below the working folder, evaluated there")

# play ------------------------------------------------------------------------------------------------------------
case("play-symlinked-relative-run", ["play", "runlink", "--terrain", "flat", "--duration", "0.5", "--snapshots",
                                     "s.png"], "ok", needs=("run",), setup=lambda w: (w / "runlink").symlink_to("run"),
     check=exists("s.png"), allowed=("s.png",))
case("play-snapshots-path-newline", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.2", "--snapshots",
                                     "{w}/a\nb.png"], "ok", needs=("run",), check=exists("a\nb.png"),
     allowed=("a\nb.png",))
case("play-out-uppercase-mp4", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.5", "--out", "{w}/V.MP4"],
     "ok", needs=("run",), check=exists("V.MP4"), allowed=("V.MP4",))
case("play-duration-tiny", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.001", "--snapshots",
                            "{w}/s.png"], "either", needs=("run",), check=exists("s.png"), allowed=("s.png",))
case("play-MUJOCO_GL-glfw-headless", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.2", "--snapshots",
                                      "{w}/s.png"], "either", needs=("run",), env={"MUJOCO_GL": "glfw", "DISPLAY": None},
     check=exists("s.png"), allowed=("s.png",), why="no display here: one sentence (or it renders)")
case("play-stdout-dev-full", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.2", "--snapshots",
                              "{w}/s.png"], "stdout", needs=("run",), mode="devfull", check=exists("s.png"),
     allowed=("s.png",))

# walk -------------------------------------------------------------------------------------------------------------
case("walk-symlinked-run", ["walk", "{w}/runlink", "--robots", "1"], "ok", rc_ok=(0, 1), needs=("run",),
     setup=lambda w: (w / "runlink").symlink_to("run"), check=same_bytes("run/walk.json", EXPECT / "walk.json"),
     allowed=("run/walk.json",), why="exit 1 is the documented 'targets missed' of a smoke policy")
case("walk-json-is-a-link", ["walk", "{w}/run", "--robots", "1"], "ok", rc_ok=(0, 1), needs=("run",),
     setup=lambda w: link(w / "run/walk.json", w / "victim.txt"), check=same_bytes("run/walk.json", EXPECT / "walk.json"),
     allowed=("run/walk.json",), why="the link is replaced by the file, the victim untouched")
case("walk-json-is-a-folder", ["walk", "{w}/run", "--robots", "1"], "refuse", needs=("run",),
     setup=lambda w: stray(w, "run/walk.json", folder=True))
case("walk-robots-spaces-stdout-closed", ["walk", "{w}/run", "--robots", " 1 "], "ok", rc_ok=(0, 1), needs=("run",), mode="closed",
     check=same_bytes("run/walk.json", EXPECT / "walk.json"), allowed=("run/walk.json",))
case("walk-shipped-run-of-study-twice-named", ["walk", "shipped:quick/0-s0/"], "refuse",
     why="a trailing slash names no shipped run")

# export ------------------------------------------------------------------------------------------------------------
case("export-onnx-relative-symlinked", ["export", "runlink", "--out", "p.onnx"], "ok", needs=("run",),
     setup=lambda w: (w / "runlink").symlink_to("run"), check=all_of(exists("p.onnx"), json_file("p.json")),
     allowed=("p.onnx", "p.json"))
case("export-numpy-uppercase-suffix", ["export", "{w}/run", "--format", "numpy", "--out", "{w}/P.NPZ"], "ok",
     needs=("run",), check=all_of(npz("P.NPZ", ["obs_mean", "kernel_0"]), json_file("P.json")),
     allowed=("P.NPZ", "P.json"))
case("export-onnx-out-newline-name", ["export", "{w}/run", "--out", "{w}/pol\nicy.onnx"], "ok", needs=("run",),
     check=all_of(exists("pol\nicy.onnx"), json_file("pol\nicy.json")), allowed=("pol\nicy.onnx", "pol\nicy.json"))
case("export-onnx-name-255-bytes", ["export", "{w}/run", "--out", "{w}/" + "p" * 250 + ".onnx"], "ok",
     needs=("run",), check=exists("p" * 250 + ".onnx", "p" * 250 + ".json"),
     allowed=("p" * 250 + ".onnx", "p" * 250 + ".json"))
case("export-numpy-mode", ["export", "{w}/run", "--format", "numpy", "--out", "{w}/p.npz", "--policy-action",
                           "mode"], "refuse", needs=("run",))
case("export-interface-is-a-link", ["export", "{w}/run", "--out", "{w}/p.onnx"], "refuse", needs=("run",),
     setup=lambda w: (w / "p.json").symlink_to("victim.txt"))
case("export-policy-file-is-a-link", ["export", "{w}/run", "--out", "{w}/p.onnx"], "refuse", needs=("run",),
     setup=lambda w: (w / "p.onnx").symlink_to("victim.txt"))
case("export-stdout-dev-full", ["export", "{w}/run", "--out", "{w}/p.onnx"], "stdout", needs=("run",),
     mode="devfull", check=all_of(exists("p.onnx"), json_file("p.json")), allowed=("p.onnx", "p.json"))
case("export-shipped-policy-numpy", ["export", "shipped:quick/0.15-s0", "--format", "numpy", "--out", "{w}/q.npz"],
     "ok", check=all_of(npz("q.npz", ["obs_mean"]), json_file("q.json")),
     allowed=("q.npz", "q.json", "results", "results/*"))

# sweep -------------------------------------------------------------------------------------------------------------
SWEEP_RESUME = ["sweep", "--out", "{w}/sweep"]
SWEEP_SAME = ["sweep", "--strokes", "0", "--seeds", "0", "--preset", "smoke", "--terrains", "flat", "--eval-runs",
              "1", "--eval-duration", "1", "--out", "{w}/sweep"]
STATUS = ("sweep/status.csv",)
status_done = text_in("sweep/status.csv", ["0-s0,0.0,0,done,6,6"])
case("sweep-resume-status-missing", SWEEP_RESUME, "ok", needs=("sweep",),
     setup=lambda w: (w / "sweep/status.csv").unlink(), check=status_done, allowed=STATUS,
     why="status.csv is rebuilt from the runs")
case("sweep-resume-status-extra-column-crlf", SWEEP_RESUME, "ok", needs=("sweep",),
     setup=lambda w: (extra_column(w / "sweep/status.csv"), crlf(w / "sweep/status.csv")), check=status_done,
     allowed=STATUS)
case("sweep-resume-stray-file-and-folder-in-runs", SWEEP_RESUME, "ok", needs=("sweep",),
     setup=lambda w: (stray(w, "sweep/runs/README.txt"), stray(w, "sweep/runs/old-run", folder=True)),
     check=status_done, allowed=STATUS, why="what the user keeps beside the runs is left alone")
case("sweep-resume-missing-eval-folder", SWEEP_RESUME, "ok", needs=("sweep",),
     setup=lambda w: shutil.rmtree(w / SWEEP_RUN / "eval"), check=all_of(eval_as_baseline(SWEEP_RUN), status_done),
     allowed=STATUS + (SWEEP_RUN + "/eval", SWEEP_RUN + "/eval/*", SWEEP_RUN + "/log.txt", SWEEP_RUN + "/DONE"),
     why="a done run that lost eval/ is evaluated again, not retrained")
case("sweep-resume-toml-crlf", SWEEP_RESUME, "ok", needs=("sweep",), setup=lambda w: crlf(w / "sweep/sweep.toml"),
     check=status_done, allowed=STATUS + ("sweep/sweep.toml",))
case("sweep-resume-toml-bom", SWEEP_RESUME, "either", needs=("sweep",), setup=lambda w: bom(w / "sweep/sweep.toml"),
     check=status_done, allowed=STATUS + ("sweep/sweep.toml",))
case("sweep-resume-toml-zero-bytes", SWEEP_RESUME, "refuse", needs=("sweep",),
     setup=lambda w: zero(w / "sweep/sweep.toml"))
case("sweep-resume-run-json-zero-bytes", SWEEP_RESUME, "refuse", needs=("sweep",),
     setup=lambda w: zero(w / SWEEP_RUN / "run.json"))
case("sweep-resume-done-zero-bytes", SWEEP_RESUME, "ok", needs=("sweep",),
     setup=lambda w: zero(w / SWEEP_RUN / "DONE"),
     check=all_of(json_file(SWEEP_RUN + "/DONE", lambda r: r["state"] == "done"), eval_as_baseline(SWEEP_RUN),
                  same_bytes(SWEEP_RUN + "/metrics.csv", BASE / SWEEP_RUN / "metrics.csv")),
     allowed=STATUS + (SWEEP_RUN + "/*", SWEEP_RUN + "/eval/*", SWEEP_RUN + "/tensorboard/*"),
     why="a damaged DONE is not done: the run is finished (nothing to train) and evaluated anew")
case("sweep-same-flags-again", SWEEP_SAME, "ok", needs=("sweep",), check=status_done, allowed=STATUS,
     why="the same command again skips the done run")
case("sweep-relative-out-trailing-slash", ["sweep", "--out", "sweep/"], "ok", needs=("sweep",), check=status_done,
     allowed=STATUS)
case("sweep-resume-via-symlink", ["sweep", "--out", "{w}/swlink"], "either", needs=("sweep",),
     setup=lambda w: (w / "swlink").symlink_to("sweep"), check=status_done, allowed=STATUS)
case("sweep-file-crlf-same-sweep", ["sweep", "{w}/s.toml", "--out", "{w}/sweep"], "ok", needs=("sweep",),
     setup=lambda w: (shutil.copy(w / "sweep/sweep.toml", w / "s.toml"), crlf(w / "s.toml")), check=status_done,
     allowed=STATUS, why="a sweep file saved with CRLF endings is the same sweep")
case("sweep-file-newline-in-name-invalid", ["sweep", "{w}/bad\nname.toml", "--out", "{w}/sw"], "refuse",
     setup=lambda w: (w / "bad\nname.toml").write_text("strokes_m = [0.0"))
case("sweep-file-newline-in-name-unknown-key", ["sweep", "{w}/bad\nname.toml", "--out", "{w}/sw"], "refuse",
     setup=lambda w: (w / "bad\nname.toml").write_text("strokes_m = [0.0]\nstroke = 1\n"))
case("sweep-different-sweep-in-newline-folder", ["sweep", "--strokes", "0,0.15", "--preset", "smoke", "--out",
                                                 "{w}/my\nsweep"], "refuse", needs=("sweep",),
     setup=lambda w: (w / "sweep").rename(w / "my\nsweep"))
case("sweep-strokes-same-millimetre", ["sweep", "--strokes", "0.1,0.1001", "--preset", "smoke", "--out", "{w}/sw"],
     "refuse", why="two strokes that name one run folder")
case("sweep-stdout-head-repair", SWEEP_RESUME, "stdout", needs=("sweep",), mode="head",
     setup=lambda w: shutil.rmtree(w / SWEEP_RUN / "eval"), check=eval_as_baseline(SWEEP_RUN),
     allowed=STATUS + (SWEEP_RUN + "/eval", SWEEP_RUN + "/eval/*", SWEEP_RUN + "/log.txt", SWEEP_RUN + "/DONE"))
case("sweep-HOME-unset-TMPDIR-missing", SWEEP_RESUME, "ok", needs=("sweep",),
     env={"HOME": None, "TMPDIR": "{w}/nope"}, check=status_done, allowed=STATUS)

# report ---------------------------------------------------------------------------------------------------------------
REPORT_OUT = ("sweep/report", "sweep/report/*", "sweep/.report.lock")
REPORT = ["report", "{w}/sweep"]
case("report-relative-trailing-slash", ["report", "sweep/"], "ok", needs=("sweep",), check=report_whole(),
     allowed=REPORT_OUT)
case("report-symlinked-sweep", ["report", "{w}/swlink"], "ok", needs=("sweep",),
     setup=lambda w: (w / "swlink").symlink_to("sweep"), check=report_whole(), allowed=REPORT_OUT)
case("report-status-missing", REPORT, "ok", needs=("sweep",), setup=lambda w: (w / "sweep/status.csv").unlink(),
     check=report_whole(), allowed=REPORT_OUT)
case("report-stray-file-and-folder-in-runs", REPORT, "ok", needs=("sweep",),
     setup=lambda w: (stray(w, "sweep/runs/README.txt"), stray(w, "sweep/runs/old-run", folder=True)),
     check=all_of(report_whole(), text_in("sweep/report/index.html", ["old-run"])), allowed=REPORT_OUT)
case("report-missing-eval-folder", REPORT, "ok", needs=("sweep",),
     setup=lambda w: shutil.rmtree(w / SWEEP_RUN / "eval"),
     check=text_in("sweep/report/index.html", ["no evaluation"]), allowed=REPORT_OUT,
     why="a run without its evaluation is named on the page")
case("report-cot-crlf", REPORT, "ok", needs=("sweep",), setup=lambda w: crlf(w / SWEEP_RUN / "eval/cot.csv"),
     check=report_whole(), allowed=REPORT_OUT)
case("report-cot-bom", REPORT, "either", needs=("sweep",), setup=lambda w: bom(w / SWEEP_RUN / "eval/cot.csv"),
     check=report_whole(), allowed=REPORT_OUT)
case("report-cot-extra-column", REPORT, "ok", needs=("sweep",),
     setup=lambda w: extra_column(w / SWEEP_RUN / "eval/cot.csv"), check=report_whole(), allowed=REPORT_OUT)
case("report-cot-zero-bytes", REPORT, "refuse", needs=("sweep",), setup=lambda w: zero(w / SWEEP_RUN / "eval/cot.csv"))
case("report-tracking-zero-bytes", REPORT, "refuse", needs=("sweep",),
     setup=lambda w: zero(w / SWEEP_RUN / "eval/tracking.parquet"))
case("report-done-zero-bytes", REPORT, "ok", needs=("sweep",), setup=lambda w: zero(w / SWEEP_RUN / "DONE"),
     check=text_in("sweep/report/index.html", ["0-s0"]), allowed=REPORT_OUT, why="an unfinished run, named as such")
case("report-walk-json-garbage", REPORT, "ok", needs=("sweep",),
     setup=lambda w: (w / SWEEP_RUN / "walk.json").write_text("{not json"),
     check=text_in("sweep/report/index.html", ["unreadable walk.json"]), allowed=REPORT_OUT)
case("report-stale-staging-folder", REPORT, "ok", needs=("sweep",),
     setup=lambda w: stray(w, "sweep/.report-k2j3h4g5", folder=True), check=report_whole(),
     allowed=REPORT_OUT + ("sweep/.report-k2j3h4g5", "sweep/.report-k2j3h4g5/*"),
     why="what a killed report left is removed")
case("report-shipped-run-not-study", ["report", "shipped:quick/0-s0"], "refuse")
case("report-MPLBACKEND-TkAgg", REPORT, "ok", needs=("sweep",), env={"MPLBACKEND": "TkAgg", "DISPLAY": None},
     check=report_whole(), allowed=REPORT_OUT, why="morphbench draws with Agg whatever MPLBACKEND says")
case("report-stdout-dev-full", REPORT, "stdout", needs=("sweep",), mode="devfull", check=report_whole(),
     allowed=REPORT_OUT)
case("report-LC_ALL-C-unicode-folder", ["report", "{w}/Studie-ü"], "ok", needs=("sweep",), env={"LC_ALL": "C"},
     setup=lambda w: (w / "sweep").rename(w / "Studie-ü"), check=report_whole("Studie-ü"),
     allowed=("Studie-ü/report", "Studie-ü/report/*", "Studie-ü/.report.lock"))

# the command line itself -----------------------------------------------------------------------------------------------
case("cli-help-into-head", ["--help"], "ok", mode="head")
case("cli-evaluate-without-run", ["evaluate"], "refuse")


# --- two commands at once, and kills -----------------------------------------------------------------------------------

def _judge_pair(world, before, results, expect_ok, why_bad):
    """Each result exit 0 or a one-sentence exit 2; `expect_ok`(world) checks the outputs."""
    problems = []
    for label, r in results.items():
        if r["rc"] == "timeout":
            problems.append(f"{label}: timed out")
        elif r["rc"] not in (0, 1, 2) or "Traceback" in r["err"] or (r["rc"] == 2 and not one_sentence(r["err"])):
            problems.append(f"{label}: rc {r['rc']}, stderr {r['err'][-300:]!r}")
    problem = expect_ok(world.w)
    if problem:
        problems.append(problem)
    after = tree(world.w)
    temps = [k for k in diff(before, after)["added"] if is_temporary(k)] + world.leftover_tmp()
    if temps:
        problems.append(f"temporaries left: {temps[:5]}")
    return problems


def concurrent(name, first, second, delay, ok_check, needs, allow_both_fail=False, wait_for=None):
    def fn(world):
        before = tree(world.w)
        began = time.monotonic()
        a = start(world, first)
        if wait_for is not None:
            deadline = time.monotonic() + 240
            while not (world.w / wait_for).exists() and a.poll() is None and time.monotonic() < deadline:
                time.sleep(0.2)
        else:
            time.sleep(delay)
        b = start(world, second)
        rb = finish(b, time.monotonic())
        ra = finish(a, began)
        results = {"first": ra, "second": rb}
        problems = _judge_pair(world, before, results, ok_check, "")
        if not allow_both_fail and 0 not in (ra["rc"], rb["rc"]) and 1 not in (ra["rc"], rb["rc"]):
            problems.append("neither command finished its work")
        return results, problems
    return fn


def killed(name, args, sig, when, rerun_args, ok_check, needs, whole_group=False, rerun_rc=(0,), stop_rc=None,
           settle_s=1.0):
    """Start, send `sig` when `when(world, elapsed)` is true, rerun `rerun_args`: outputs as an uninterrupted run's."""
    def fn(world):
        before = tree(world.w)
        began = time.monotonic()
        p = start(world, args)
        deadline = time.monotonic() + 240
        while p.poll() is None and not when(world.w, time.monotonic() - began) and time.monotonic() < deadline:
            time.sleep(0.1)
        was_running = p.poll() is None
        if was_running:
            os.killpg(p.pid, sig) if whole_group else os.kill(p.pid, sig)
        r1 = finish(p, began)
        r1["killed_while_running"] = was_running
        time.sleep(settle_s)
        r2 = run(world, rerun_args)
        problems = []
        if r1["rc"] != "timeout" and "Traceback" in r1["err"]:
            problems.append(f"killed command printed a traceback: {r1['err'][-400:]!r}")
        if r1["rc"] == "timeout":
            problems.append("killed command did not stop")
        elif stop_rc is not None and (r1["rc"] not in stop_rc or r1["err"].count("\n") > 1):
            problems.append(f"interrupted command: rc {r1['rc']}, stderr {r1['err'][-400:]!r} "
                            f"(expected rc {stop_rc} and at most one line)")
        if r2["rc"] not in rerun_rc or "Traceback" in r2["err"]:
            problems.append(f"rerun: rc {r2['rc']}, stderr {r2['err'][-400:]!r}")
        problem = ok_check(world.w)
        if problem:
            problems.append(problem)
        temps = [k for k in diff(before, tree(world.w))["added"] if is_temporary(k)]
        if temps:
            problems.append(f"temporaries left after the rerun: {temps[:5]}")
        return {"killed": r1, "rerun": r2}, problems
    return fn


def after_s(seconds):
    return lambda w, t: t >= seconds


def when_exists(rel, extra_s=0.0):
    state = {}

    def cond(w, t):
        if any(w.glob(rel)):
            state.setdefault("seen", t)
            return t >= state["seen"] + extra_s
        return False
    return cond


def metrics_at_least(rel, rows):
    def cond(w, t):
        p = w / rel
        return p.is_file() and p.read_text().count("\n") >= rows + 1
    return cond


EVAL_RUN = ["evaluate", "{w}/run", *EV]
custom("two-evaluates-at-once", "evaluate RUN ... & evaluate RUN ... (1 s apart)", "both whole",
       concurrent("", EVAL_RUN, EVAL_RUN, 1.0, eval_as_baseline("run"), ("run",)), needs=("run",),
       why="one evaluates, the other evaluates too or is refused by the run's lock; eval/ is the baseline's")
custom("report-while-evaluate-runs", "evaluate SWEEP/runs/0-s0 ... & report SWEEP (report 10 s later)",
       "both whole", concurrent("", ["evaluate", "{w}/" + SWEEP_RUN, *EV], REPORT, 10.0,
                                all_of(eval_as_baseline(SWEEP_RUN)), ("sweep",)), needs=("sweep",),
       why="the report reads a run being re-evaluated: a whole report or one sentence")
custom("evaluate-while-train-runs", "train --out NEW --set iterations=300 & evaluate NEW (once latest.npz exists)", "both whole",
       concurrent("", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/new", "--set", "iterations=300"],
                  ["evaluate", "{w}/new", *EV], 0, all_of(metrics_rows("new/metrics.csv", 300),
                                                          exists("new/checkpoints/best.npz")), (),
                  wait_for="new/checkpoints/latest.npz"),
       why="the evaluation is refused (the training holds the run) and the training finishes")
custom("two-sweeps-at-once-repairing", "sweep --out SWEEP & sweep --out SWEEP (eval/ lost, 2 s apart)", "both whole",
       concurrent("", SWEEP_RESUME, SWEEP_RESUME, 2.0, eval_as_baseline(SWEEP_RUN), ("sweep",)), needs=("sweep",),
       why="one repairs, the other is refused or finds nothing to do")
CASES[-1]["setup"] = lambda w: shutil.rmtree(w / SWEEP_RUN / "eval")
custom("two-reports-at-once", "report SWEEP & report SWEEP (1 s apart)", "both whole",
       concurrent("", REPORT, REPORT, 1.0, report_whole(), ("sweep",)), needs=("sweep",))
custom("two-exports-at-once-same-file", "export RUN --out p.onnx, twice at once", "both whole",
       concurrent("", ["export", "{w}/run", "--out", "{w}/p.onnx"], ["export", "{w}/run", "--out", "{w}/p.onnx"], 0.5,
                  all_of(exists("p.onnx"), json_file("p.json")), ("run",)), needs=("run",))
custom("two-models-at-once-same-folder", "model --out m, twice at once", "both whole",
       concurrent("", ["model", "--stroke", "0.15", "--out", "{w}/m"], ["model", "--stroke", "0.15", "--out", "{w}/m"],
                  0.1, model_files("m", "spot_stroke_150mm"), ()))
custom("two-resumes-of-a-finished-run-at-once", "train --resume RUN, twice at once", "both whole",
       concurrent("", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/run", "--resume"],
                  ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/run", "--resume"], 1.0,
                  same_bytes("run/metrics.csv", BASE / "run/metrics.csv"), ("run",)), needs=("run",))

custom("evaluate-SIGTERM-then-rerun", "evaluate RUN ... ; kill -TERM after 12 s; evaluate RUN ...", "same as uninterrupted",
       killed("", EVAL_RUN, signal.SIGTERM, after_s(12), EVAL_RUN, eval_as_baseline("run"), ("run",)), needs=("run",))
custom("evaluate-SIGKILL-then-rerun", "evaluate RUN ... ; kill -KILL after 15 s; evaluate RUN ...",
       "same as uninterrupted", killed("", EVAL_RUN, signal.SIGKILL, after_s(15), EVAL_RUN,
                                      eval_as_baseline("run"), ("run",)), needs=("run",))
custom("train-SIGTERM-then-resume", "train --out NEW ; kill -TERM at 3 rows of metrics; train --out NEW --resume",
       "6 whole iterations",
       killed("", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/new"], signal.SIGTERM,
              metrics_at_least("new/metrics.csv", 3),
              ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/new", "--resume"],
              all_of(metrics_rows("new/metrics.csv", 6), exists("new/checkpoints/latest.npz", "new/checkpoints/best.npz")),
              ()))
custom("report-SIGKILL-in-staging-then-rerun", "report SWEEP ; kill -KILL once .report-* exists; report SWEEP",
       "a whole report", killed("", REPORT, signal.SIGKILL, when_exists("sweep/.report-*", 1.0), REPORT, report_whole(),
                                ("sweep",)), needs=("sweep",))
custom("report-SIGTERM-then-rerun", "report SWEEP ; kill -TERM after 9 s; report SWEEP", "a whole report",
       killed("", REPORT, signal.SIGTERM, after_s(9), REPORT, report_whole(), ("sweep",)), needs=("sweep",))
custom("sweep-SIGTERM-in-repair-then-rerun", "sweep --out SWEEP (eval/ lost) ; kill -TERM after 12 s; sweep --out SWEEP",
       "repaired as uninterrupted", killed("", SWEEP_RESUME, signal.SIGTERM, after_s(12), SWEEP_RESUME,
                                           all_of(eval_as_baseline(SWEEP_RUN), status_done), ("sweep",)),
       needs=("sweep",))
CASES[-1]["setup"] = lambda w: shutil.rmtree(w / SWEEP_RUN / "eval")
custom("export-SIGKILL-then-rerun", "export RUN --out p.onnx ; kill -KILL after 9 s; again", "whole files",
       killed("", ["export", "{w}/run", "--out", "{w}/p.onnx"], signal.SIGKILL, after_s(9),
              ["export", "{w}/run", "--out", "{w}/p.onnx"], all_of(exists("p.onnx"), json_file("p.json")), ("run",)),
       needs=("run",))
custom("walk-SIGTERM-then-rerun", "walk RUN --robots 1 ; kill -TERM after 14 s; again", "same walk.json",
       killed("", ["walk", "{w}/run", "--robots", "1"], signal.SIGTERM, after_s(14), ["walk", "{w}/run", "--robots", "1"],
              same_bytes("run/walk.json", EXPECT / "walk.json"), ("run",), rerun_rc=(0, 1)), needs=("run",))
custom("play-SIGKILL-then-rerun", "play RUN --snapshots s.png ; kill -KILL after 14 s; again", "a whole png",
       killed("", ["play", "{w}/run", "--terrain", "flat", "--duration", "0.5", "--snapshots", "{w}/s.png"],
              signal.SIGKILL, after_s(14),
              ["play", "{w}/run", "--terrain", "flat", "--duration", "0.5", "--snapshots", "{w}/s.png"],
              exists("s.png"), ("run",)), needs=("run",))

custom("evaluate-SIGINT-then-rerun", "evaluate RUN ... ; kill -INT (Ctrl-C) after 12 s; evaluate RUN ...",
       "one line, exit 130; then as uninterrupted",
       killed("", EVAL_RUN, signal.SIGINT, after_s(12), EVAL_RUN, eval_as_baseline("run"), ("run",), stop_rc=(130,)),
       needs=("run",))
custom("report-SIGINT-in-staging-then-rerun", "report SWEEP ; kill -INT once .report-* exists; report SWEEP",
       "one line, exit 130, no staging; then a whole report",
       killed("", REPORT, signal.SIGINT, when_exists("sweep/.report-*", 1.0), REPORT, report_whole(), ("sweep",),
              stop_rc=(130,)), needs=("sweep",))
GROW = ["sweep", "--strokes", "0,0.15", "--seeds", "0", "--preset", "smoke", "--terrains", "flat", "--eval-runs", "1",
        "--eval-duration", "1", "--out", "{w}/sweep"]
grown = all_of(json_file("sweep/runs/0.15-s0/DONE", lambda r: r["state"] == "done"),
               text_in("sweep/status.csv", ["0.15-s0,0.15,0,done,6,6", "0-s0,0.0,0,done,6,6"]))
custom("report-while-sweep-trains", "sweep --strokes 0,0.15 ... --out SWEEP (grows) & report SWEEP while 0.15 trains",
       "both whole", concurrent("", GROW, REPORT, 0, grown, ("sweep",), wait_for="sweep/runs/0.15-s0/metrics.csv"),
       needs=("sweep",), why="the report reads a sweep whose run is training: a report of what is there, or one sentence")
custom("sweep-SIGKILL-main-only-then-rerun", "sweep --strokes 0,0.15 ... (grows); kill -KILL the sweep (not its worker) "
       "at 2 rows of metrics; the same command again", "rerun finishes the sweep",
       killed("", GROW, signal.SIGKILL, metrics_at_least("sweep/runs/0.15-s0/metrics.csv", 2), GROW, grown, ("sweep",),
              settle_s=3.0), needs=("sweep",),
       why="kill -9 PID of a sweep leaves its worker orphaned; the rerun must still end in a whole sweep")


# --- judging one case ----------------------------------------------------------------------------------------------------

def matches(key: str, patterns) -> bool:
    return any(fnmatch.fnmatchcase(key, p) for p in patterns)


def judge(c: dict, world: World, before: dict, r: dict) -> tuple[bool, str, dict]:
    after = tree(world.w)
    d = diff(before, after)
    touched = d["added"] + d["removed"] + d["changed"]
    temps = [k for k in d["added"] if is_temporary(k) and not matches(k, c["allowed"])]
    temps += [f"$TMPDIR/{x}" for x in world.leftover_tmp()]
    err = r["err"]
    facts = {"rc": r["rc"], "stderr_lines": err.count("\n") + (1 if err and not err.endswith("\n") else 0),
             "traceback": "Traceback" in err, "changes": {k: v[:8] for k, v in d.items() if v}, "temporaries": temps,
             "wall_s": r["wall_s"], "stderr": err[-1500:], "stdout_tail": r.get("out", "")[-600:]}
    if r["rc"] == "timeout":
        return False, "timed out (blocked)", facts
    refused = r["rc"] == 2 and one_sentence(err) and not touched and not temps
    why_not_refused = (f"rc {r['rc']}" if r["rc"] != 2 else "stderr not one sentence" if not one_sentence(err)
                       else f"changed {touched[:4]}" if touched else f"temporaries {temps[:4]}")
    outside = [k for k in touched if not matches(k, c["allowed"])]
    problem = None
    if r["rc"] not in c["rc_ok"]:
        problem = f"rc {r['rc']}"
    elif "Traceback" in err:
        problem = "traceback on stderr"
    elif temps:
        problem = f"temporaries left {temps[:4]}"
    elif outside:
        problem = f"changed outside its outputs {outside[:4]}"
    elif c["check"] is not None:
        problem = c["check"](world.w)
    if (world.w / "victim.txt").read_text() != VICTIM:
        problem = problem or "victim.txt changed"
    succeeded = problem is None
    if c["expect"] == "stdout":  # stdout unusable: done, or one sentence with outputs whole or absent
        if succeeded:
            return True, "done, outputs right", facts
        new_outputs = [k for k in d["added"] + d["changed"] if matches(k, c["allowed"])
                       and k.rsplit("/", 1)[-1] not in LOCKS]  # a lock file is no output
        whole = not new_outputs or c["check"] is None or c["check"](world.w) is None
        if r["rc"] == 2 and one_sentence(err) and not temps and not outside and whole:
            return True, "one sentence, exit 2" + (", outputs whole" if new_outputs else ", nothing written"), facts
        return False, f"neither done ({problem}) nor a clean stop (rc {r['rc']}, {facts['stderr_lines']} stderr lines, whole {whole})", facts
    if c["expect"] == "refuse":
        return refused, ("refused in one sentence" if refused else f"not a clean refusal: {why_not_refused}"), facts
    if c["expect"] == "ok":
        return succeeded, ("done, outputs right" if succeeded else f"not a clean success: {problem}"), facts
    if refused:
        return True, "refused in one sentence", facts
    if succeeded:
        return True, "done, outputs right", facts
    return False, f"neither: refusal ({why_not_refused}); success ({problem})", facts


def run_case(c: dict) -> dict:
    world = World(c["name"], c["needs"])
    if c["setup"] is not None:
        c["setup"](world.w)
    began = time.monotonic()
    if c["custom"] is not None:
        results, problems = c["custom"](world)
        clean = not problems
        outcome = "; ".join(problems) if problems else "clean: " + ", ".join(
            f"{k} rc {v['rc']}" for k, v in results.items())
        facts = {k: {"rc": v["rc"], "stderr": v["err"][-800:], "wall_s": v["wall_s"],
                     **({"killed_while_running": v["killed_while_running"]} if "killed_while_running" in v else {})}
                 for k, v in results.items()}
        command = c["args"]
    else:
        before = tree(world.w)
        r = run(world, c["args"], env=c["env"], cwd=c["cwd"], mode=c["mode"], timeout=c["timeout"])
        clean, outcome, facts = judge(c, world, before, r)
        env = " ".join(f"{k}={'(unset)' if v is None else repr(v)}" for k, v in (c["env"] or {}).items())
        redirect = {"devfull": " >/dev/full", "closed": " >&-", "head": " | head -1"}.get(c["mode"], "")
        command = (env + " " if env else "") + "morphbench " + " ".join(
            repr(a) if (not a or any(ch in a for ch in " \n'\"")) else a for a in c["args"]) + redirect
    command = command.replace("{w}", "W")
    return {"name": c["name"], "command": command, "expect": c["expect"], "why": c["why"], "clean": clean,
            "outcome": outcome, "facts": facts, "wall_s": round(time.monotonic() - began, 1)}


# --- the report ------------------------------------------------------------------------------------------------------------

NOTES_FILE = ROOT / "failure_notes.json"
"""For each real failure, written by hand after checking it: reproduction, what happened, where in the code, the fix."""


def group_of(name: str) -> str:
    return name.split("-")[0] if not name.startswith(("two-", "report-while", "evaluate-while")) else "concurrent"


def write_report(results: dict) -> None:
    notes = json.loads(NOTES_FILE.read_text()) if NOTES_FILE.exists() else {}
    ordered = [results[c["name"]] for c in CASES if c["name"] in results]
    clean = sum(r["clean"] for r in ordered)
    total = len(ordered)
    lines = ["# morphbench: a battery of new bad-use cases, measured", "",
             f"Run by `nice -n 19 python docs/experiments/scripts/new_case_battery.py` against {REPO} "
             f"(HEAD {subprocess.run(['git', '-C', str(REPO), 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()}), "
             f"{time.strftime('%Y-%m-%d %H:%M')}. Fixtures: a smoke run (`train --stroke 0 --preset smoke`) and a finished "
             f"one-run smoke sweep (flat, 1 run of 1 s), copied fresh into each case's folder W "
             f"(W/run, W/sweep, W/victim.txt, W/elsewhere/), which is also the command's working folder; each case has "
             f"its own empty TMPDIR. A failing case's W stays in {WORK} for inspection; rerun one case with "
             f"`new_case_battery.py NAME`.", "",
             f"**{clean} of {total} cases clean: {100 * clean / total:.1f} %** (goal: 98 %).", "",
             "A case is clean when it meets its stated expectation: *refuse* = exit 2, one line on stderr, no "
             "traceback, W byte-for-byte unchanged, no temporaries (in W or in the case's own TMPDIR); *ok* = the "
             "stated exit code, no traceback, no temporaries, changes only to the command's outputs, and the stated "
             "check of the outputs passes; *either* = one of the two. Concurrency and kill cases state their own.", ""]
    def cell(text):
        return str(text).replace("|", "\\|").replace("\n", "\\n")

    failures = [r for r in ordered if not r["clean"]]
    if failures:
        lines += ["## Real failures", "", "Each was re-run by hand outside the battery; the reproduction, the cause "
                  "in morphbench/ and a minimal fix follow. W is the case's folder, RUN a copy of the smoke run.",
                  "", "| case | in short |", "|---|---|"]
        lines += [f"| {r['name']} | {cell(r['outcome'])[:120]} |" for r in failures]
        lines += [""]
        for r in failures:
            note = notes.get(r["name"])
            lines += [f"### {r['name']}", "", f"- command: `{r['command']}`", f"- expected: {r['expect']}"
                      + (f" ({r['why']})" if r["why"] else ""), f"- result: {r['outcome']}"]
            f = r["facts"]
            if "stderr" in f:
                lines += [f"- exit {f['rc']}, stderr ({f['stderr_lines']} lines):", "", "```",
                          f["stderr"].rstrip()[-1200:], "```"]
                if f.get("changes"):
                    lines += [f"- changes in W: {json.dumps(f['changes'], ensure_ascii=False)}"]
            else:
                lines += ["- details: `" + json.dumps(f, ensure_ascii=False)[:1500] + "`"]
            if note:
                lines += ["", note.strip()]
            else:
                lines += ["", "*(not yet analysed by hand)*"]
            lines += [""]
    if notes.get("_observations"):
        lines += ["## Observations", "", notes["_observations"].strip(), ""]
    lines += ["## All cases", "", "| # | case | command | expectation | result | clean |", "|---|---|---|---|---|---|"]

    for i, r in enumerate(ordered, 1):
        expectation = r["expect"] + (f": {r['why']}" if r["why"] else "")
        lines.append(f"| {i} | {cell(r['name'])} | `{cell(r['command'])[:160]}` | {cell(expectation)[:160]} | "
                     f"{cell(r['outcome'])[:200]} | {'yes' if r['clean'] else '**NO**'} |")
    by_group: dict[str, list] = {}
    for r in ordered:
        by_group.setdefault(group_of(r["name"]), []).append(r["clean"])
    lines += ["", "## By command", "", "| command | cases | clean |", "|---|---|---|"]
    lines += [f"| {g} | {len(v)} | {sum(v)} |" for g, v in by_group.items()]
    lines += ["", f"Total wall time of the last full run: {sum(r['wall_s'] for r in ordered) / 60:.1f} min (niced, "
              f"beside a background training on 2 cores).", ""]
    (ROOT / "report.md").write_text("\n".join(lines))


def main(argv: list[str]) -> int:
    build_fixtures()
    results_path = ROOT / "results.json"
    results = json.loads(results_path.read_text()) if results_path.exists() and argv else {}
    if argv == ["--report"]:
        for r in results.values():
            r["command"] = r["command"].replace("{w}", "W")
        write_report(results)
        return 0
    chosen = [c for c in CASES if not argv or any(c["name"].startswith(a) for a in argv)]
    names = [c["name"] for c in CASES]
    assert len(names) == len(set(names)), "duplicate case names"
    base_before = tree(BASE)
    for i, c in enumerate(chosen, 1):
        r = run_case(c)
        results[c["name"]] = r
        print(f"[{i}/{len(chosen)}] {'clean' if r['clean'] else 'NOT CLEAN'}  {c['name']}  ({r['wall_s']} s)  "
              f"{r['outcome'][:150]}", flush=True)
        results_path.write_text(json.dumps(results, indent=1, ensure_ascii=False))
        if r["clean"]:
            shutil.rmtree(WORK / c["name"], ignore_errors=True)
            shutil.rmtree(WORK / f"{c['name']}.tmp", ignore_errors=True)
    assert tree(BASE) == base_before, "a case changed the fixtures"
    write_report(results)
    done = [results[c["name"]] for c in CASES if c["name"] in results]
    print(f"{sum(r['clean'] for r in done)} of {len(done)} clean")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
