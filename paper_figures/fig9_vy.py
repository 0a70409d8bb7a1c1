"""Fig. 9: measured and commanded base velocity in y, per evaluation terrain.

Usage: python paper_figures/fig9_vy.py SWEEP_DIR   (writes SWEEP_DIR/report/fig9_vy.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig9_vy", sys.argv[1:]))
