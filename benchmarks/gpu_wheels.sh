#!/usr/bin/env bash
# The GPU check offline: gather every wheel it needs on a machine with a package index, carry the
# folder to a GPU machine without one, and run the check there from it.
#
#   bash benchmarks/gpu_wheels.sh download WHEELS [PYTHON_VERSION] [EXTRAS]   # here, with an index
#   bash benchmarks/gpu_wheels.sh run WHEELS [gpu.py options ...]             # there, offline
#
# PYTHON_VERSION is the GPU machine's (default 3.12); EXTRAS default to "cuda,warp" (the CUDA 12
# build of the pinned jax, and MuJoCo Warp). `run` installs morphbench and its wheels into a fresh
# virtual environment with --no-index, then runs benchmarks/gpu.py with the options given.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
    echo "usage: gpu_wheels.sh download WHEELS [PYTHON_VERSION] [EXTRAS] | run WHEELS [gpu.py options]" >&2
    exit 2
}

[ $# -ge 2 ] || usage
mode=$1
wheels=$2

case "$mode" in
download)
    python_version=${3:-3.12}
    extras=${4:-cuda,warp}
    mkdir -p "$wheels"
    python3 -m pip wheel --quiet --no-deps --wheel-dir "$wheels" .
    project_wheel=$(ls "$wheels"/morphbench-*.whl | tail -1)
    # Binary wheels for the target interpreter and Linux x86_64, whatever this machine runs.
    python3 -m pip download --quiet --only-binary=:all: --dest "$wheels" \
        --python-version "$python_version" --implementation cp \
        --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 \
        --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
        --platform manylinux1_x86_64 --platform any \
        "$project_wheel[$extras]"
    echo "$(ls "$wheels" | wc -l) wheels, $(du -sh "$wheels" | cut -f1), in $wheels (Python $python_version, extras $extras)"
    ;;
run)
    shift 2
    extras=${GPU_WHEELS_EXTRAS:-cuda,warp}
    venv=${GPU_WHEELS_VENV:-/tmp/morphbench-gpu-venv}
    if ! ls "$wheels"/morphbench-*.whl > /dev/null 2>&1; then  # before the venv: nothing half-made
        echo "error: $wheels holds no morphbench wheel; gather one with: gpu_wheels.sh download $wheels" >&2
        exit 2
    fi
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --no-index --find-links "$wheels" "morphbench[$extras]"
    "$venv/bin/python" benchmarks/gpu.py "$@"
    ;;
*)
    usage
    ;;
esac
