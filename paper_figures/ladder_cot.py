"""CoT and falls against terrain difficulty, per training family and body (the difficulty ladder;
not in the paper).

Usage: python paper_figures/ladder_cot.py SWEEP_DIR   (writes SWEEP_DIR/report/ladder_cot.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("ladder_cot", sys.argv[1:]))
