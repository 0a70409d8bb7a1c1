"""Fig. 5: mean velocity-tracking rewards during training.

Usage: python paper_figures/fig5_tracking_reward.py SWEEP_DIR   (writes SWEEP_DIR/report/fig5_tracking_reward.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("fig5_tracking_reward", sys.argv[1:]))
