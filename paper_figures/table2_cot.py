"""Table II: Cost of Transport per terrain and stroke (CSV, Markdown, LaTeX).

Usage: python paper_figures/table2_cot.py SWEEP_DIR   (writes SWEEP_DIR/report/table2_cot.*)
"""

import sys

from morphbench.report import artefact_script

if __name__ == "__main__":
    sys.exit(artefact_script("table2_cot", sys.argv[1:]))
