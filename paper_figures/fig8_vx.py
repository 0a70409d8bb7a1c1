"""Fig. 8: measured and commanded base velocity in x, per evaluation terrain.

Usage: python paper_figures/fig8_vx.py SWEEP_DIR   (writes SWEEP_DIR/report/fig8_vx.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig8_vx", sys.argv[1:]))
