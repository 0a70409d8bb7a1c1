"""Past the paper: Cost of Transport against the prismatic stroke, per terrain.

Usage: python paper_figures/codesign_cot_vs_stroke.py SWEEP_DIR   (writes SWEEP_DIR/report/codesign_cot_vs_stroke.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("codesign_cot_vs_stroke", sys.argv[1:]))
