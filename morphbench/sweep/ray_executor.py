"""`--executor ray`: each run is one Ray task, on the cluster at RAY_ADDRESS or on a local Ray.

A task asks for one GPU when the cluster has GPUs (else one CPU) and runs in a fresh worker process
(`max_calls=1`), so each run gets a clean JAX and its memory back when it ends. The sweep directory
must be on a file system every node sees; results land there exactly as with the local executor.
Install with `pip install "morphbench[ray]"`.
"""

from __future__ import annotations

import os
from typing import Callable

from morphbench.errors import MorphbenchError


def _execute(run_dir: str) -> dict:
    from morphbench.sweep.worker import execute

    return execute(run_dir)


def check_ray() -> None:
    """Ray is installed, or one sentence."""
    try:
        import ray  # noqa: F401
    except ImportError:
        raise MorphbenchError('The Ray executor needs Ray: pip install "morphbench[ray]".') from None


def run_all(runs, jobs: int | None, progress, print_fn: Callable[[str], None]) -> None:
    """Run each run's worker, at most `jobs` at a time; `progress` hears of every start and end."""
    check_ray()
    import ray
    started_here = not ray.is_initialized()
    if started_here:
        # With RAY_ADDRESS set this joins that cluster; without it, starts Ray on this machine.
        ray.init(address=os.environ.get("RAY_ADDRESS"), include_dashboard=False, log_to_driver=True)
    try:
        resources = ray.cluster_resources()
        gpus = resources.get("GPU", 0)
        print_fn(f"ray: {resources.get('CPU', 0):g} CPUs, {gpus:g} GPUs; one {'GPU' if gpus else 'CPU'} per run")
        task = ray.remote(num_gpus=1 if gpus else 0, num_cpus=0 if gpus else 1, max_calls=1)(_execute)
        queue = list(runs)
        pending: dict = {}
        limit = jobs or len(queue)  # Ray itself holds back tasks the cluster has no room for
        while queue or pending:
            while queue and len(pending) < limit:
                run = queue.pop(0)
                progress.on_start(run)
                pending[task.remote(str(run.directory.resolve()))] = run
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=5.0)
            progress.on_tick()
            for ref in ready:
                run = pending.pop(ref)
                try:
                    ray.get(ref)
                except Exception as error:  # noqa: BLE001 - the worker died; record it like a local crash
                    from morphbench.sweep.local import record_failure

                    record_failure(run, f"the Ray task failed: {type(error).__name__}: {error}")
                progress.on_finish(run)
    finally:
        if started_here:
            ray.shutdown()
