"""Fig. 2: the characteristic terrains (needs no sweep: DIR may be any folder).

Usage: python paper_figures/fig2_terrains.py SWEEP_DIR   (writes SWEEP_DIR/report/fig2_terrains.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig2_terrains", sys.argv[1:]))
