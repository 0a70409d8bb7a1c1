"""The default executor: each run in a child process on this machine, up to `jobs` at a time.

With GPUs, each child sees one GPU (CUDA_VISIBLE_DEVICES) and `jobs` defaults to their number;
on a CPU, `jobs` defaults to 1, since one run already uses every core through `mujoco.rollout`.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from typing import Callable

from morphbench.files import write_text_atomically


def visible_gpus() -> list[str]:
    """GPU ids on this machine, found without initialising JAX here (it would take their memory)."""
    visible = os.environ.get("CUDA_VISIBLE_DEVICES")
    if visible is not None:
        return [d.strip() for d in visible.split(",") if d.strip() and d.strip() != "-1"]
    if shutil.which("nvidia-smi") is None:
        return []
    try:
        listing = subprocess.run(["nvidia-smi", "-L"], capture_output=True, text=True, timeout=30, check=True).stdout
    except (subprocess.SubprocessError, OSError):
        return []
    return [str(i) for i, line in enumerate(l for l in listing.splitlines() if l.startswith("GPU "))]


def _relay(process: subprocess.Popen, name: str, print_fn: Callable[[str], None]) -> None:
    for line in process.stdout:
        print_fn(f"[{name}] {line.rstrip()}")


def run_all(runs, jobs: int | None, progress, print_fn: Callable[[str], None]) -> None:
    """Run each run's worker, at most `jobs` at a time; `progress` hears of every start and end."""
    gpus = visible_gpus()
    jobs = jobs or max(len(gpus), 1)
    if gpus and jobs > len(gpus):
        # Two JAX processes on one GPU would each try to take most of its memory.
        print_fn(f"--jobs {jobs} but {len(gpus)} GPU(s): running {len(gpus)} at a time, one per GPU")
        jobs = len(gpus)
    if gpus:
        print_fn(f"GPUs {', '.join(gpus)}: one run per GPU")
    queue = list(runs)
    active: dict[subprocess.Popen, tuple] = {}
    free_gpus = list(gpus)
    try:
        while queue or active:
            while queue and len(active) < jobs:
                run = queue.pop(0)
                env = dict(os.environ, PYTHONUNBUFFERED="1")
                gpu = free_gpus.pop(0) if free_gpus else None
                if gpu is not None:
                    env["CUDA_VISIBLE_DEVICES"] = gpu
                progress.on_start(run)
                process = subprocess.Popen([sys.executable, "-m", "morphbench.sweep.worker", str(run.directory)],
                                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
                relay = threading.Thread(target=_relay, args=(process, run.name, print_fn), daemon=True)
                relay.start()
                active[process] = (run, gpu, relay)
            time.sleep(0.2)
            progress.on_tick()
            for process in [p for p in active if p.poll() is not None]:
                run, gpu, relay = active.pop(process)
                relay.join(timeout=5)
                if gpu is not None:
                    free_gpus.append(gpu)
                if process.returncode < 0:
                    record_failure(run, f"the run's process was killed by {_signal_name(-process.returncode)}")
                progress.on_finish(run)
    finally:
        # Interrupted (Ctrl-C, SIGTERM): stop the children too; each resumes from its checkpoint.
        for process in active:
            process.terminate()
        for process in active:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()


def record_failure(run, message: str) -> None:
    """Record why a run's process died when it could not say so itself (a signal, a lost Ray worker)."""
    from morphbench.sweep.worker import DONE, FAILED, now

    if not (run.directory / DONE).exists():
        write_text_atomically(run.directory / FAILED, json.dumps(
            {"state": "failed", "finished": now(), "error": message}, indent=2))


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"
