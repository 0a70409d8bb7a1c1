"""The `morphbench` command line."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from morphbench.errors import MorphbenchError
from morphbench.morphology import MAX_STROKE_M, Morphology, parse_number

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad input in one line (no usage dump) with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        sys.exit(EXIT_BAD_INPUT)


def _command_model(args: argparse.Namespace) -> None:
    from morphbench.model import write_model  # mujoco and xacro load only when needed

    morphology = Morphology(
        stroke_m=parse_number(args.stroke, "stroke"),
        foot_radius_m=parse_number(args.foot_radius, "foot radius"),
        actuator_mass_kg=parse_number(args.actuator_mass, "actuator mass"),
    )
    urdf_path, xml_path, summary = write_model(morphology, args.out)
    print(summary.format())
    print(f"wrote                  {urdf_path}")
    print(f"wrote                  {xml_path}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="morphbench",
        description="Morphology-comparison studies for legged locomotion (Spot with extensible feet).",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    model = commands.add_parser(
        "model",
        help="write the URDF and MJCF of one Spot variant and print its summary",
        description=(
            "Generate one Spot variant from the xacro templates: writes <name>.urdf and <name>.xml "
            "(a complete MuJoCo scene with a 'home' keyframe) into --out, then prints the actuated "
            "joints, total mass, standing base height, leg reach and prismatic range."
        ),
    )
    model.add_argument(
        "--stroke",
        required=True,
        metavar="M",
        help=f"prismatic stroke in metres, 0 to {MAX_STROKE_M:g}; 0 means plain Spot (12 joints)",
    )
    model.add_argument("--out", required=True, metavar="DIR", help="folder to write the two files into")
    model.add_argument(
        "--foot-radius", default="0.036", metavar="M", help="sphere foot radius in metres (default 0.036)"
    )
    model.add_argument(
        "--actuator-mass",
        default="0.5",
        metavar="KG",
        help="mass of each added linear actuator in kg, used when stroke > 0 (default 0.5)",
    )
    model.set_defaults(handler=_command_model)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.handler(args)
    except MorphbenchError as error:
        sys.stderr.write(f"morphbench {args.command}: error: {error}\n")
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
