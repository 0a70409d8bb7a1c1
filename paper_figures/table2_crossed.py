"""Table II at the highest difficulty-ladder level every body crosses, beside the paper's numbers.

Usage: python paper_figures/table2_crossed.py SWEEP_DIR   (writes SWEEP_DIR/report/table2_crossed.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("table2_crossed", sys.argv[1:]))
