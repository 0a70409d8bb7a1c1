"""Fig. 4: mean total reward during training, per stroke, band over seeds.

Usage: python paper_figures/fig4_reward.py SWEEP_DIR   (writes SWEEP_DIR/report/fig4_reward.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig4_reward", sys.argv[1:]))
