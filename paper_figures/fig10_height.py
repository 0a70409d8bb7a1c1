"""Fig. 10: measured and desired base height, per evaluation terrain.

Usage: python paper_figures/fig10_height.py SWEEP_DIR   (writes SWEEP_DIR/report/fig10_height.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig10_height", sys.argv[1:]))
