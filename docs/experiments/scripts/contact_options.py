"""Run a morphbench command or a script with other MuJoCo contact options, for this process only.

    python docs/experiments/scripts/contact_options.py [--cone elliptic] [--impratio 10]
        [--timestep 0.0025] [--solimp 0.99,0.999,0.001] morphbench train --stroke 0 --preset quick ...
    python docs/experiments/scripts/contact_options.py --cone elliptic ... script PATH [ARGS]

Every robot model the process builds (`morphbench.model.build_spec`) gets the options on top of
`ModelConfig`'s: the friction cone, impratio (how much harder friction is than the normal force;
an elliptic cone's), the physics step (the task's substeps follow it, so a control step stays
20 ms), and one impedance for every contact (MuJoCo's override flag). A run directory does not
record them: whoever evaluates such a run gives the same options again
([the skating feet study](../2026-12-25-skating-feet.md)).
"""

from __future__ import annotations

import argparse
import os
import runpy
import sys

import mujoco


def patch(cone: str | None, impratio: float | None, timestep_s: float | None, solimp: list[float] | None) -> None:
    import morphbench.model as model

    set_options = model._set_options

    def with_options(spec, config):
        set_options(spec, config)
        if cone:
            spec.option.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
                                "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[cone]
        if impratio:
            spec.option.impratio = impratio
        if timestep_s:
            spec.option.timestep = timestep_s
        if solimp:
            spec.option.o_solimp = solimp + [0.5, 2.0]
            spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_OVERRIDE

    model._set_options = with_options


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cone", choices=("pyramidal", "elliptic"))
    parser.add_argument("--impratio", type=float)
    parser.add_argument("--timestep", type=float, help="physics step [s]")
    parser.add_argument("--solimp", help="d0,dwidth,width of every contact")
    parser.add_argument("what", choices=("morphbench", "script"))
    parser.add_argument("rest", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    patch(args.cone, args.impratio, args.timestep, [float(x) for x in args.solimp.split(",")] if args.solimp else None)
    print(f"[contact options: cone {args.cone or 'pyramidal'}, impratio {args.impratio or 1}, "
          f"timestep {args.timestep or 'ModelConfig'}, solimp {args.solimp or 'the geoms'}]", flush=True)
    if args.what == "morphbench":
        from morphbench.cli import main as morphbench_main

        return morphbench_main(args.rest)
    sys.argv = args.rest
    sys.path.insert(0, os.path.dirname(os.path.abspath(args.rest[0])))  # as `python PATH` would
    runpy.run_path(args.rest[0], run_name="__main__")
    return 0


if __name__ == "__main__":
    sys.exit(main())
