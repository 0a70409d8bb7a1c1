"""`morphbench report`: a sweep's figures, tables and page.

    artefacts.py  one function per figure or table, and their registry (also behind paper_figures/)
    checks.py     the warnings about gaits that fall or stand, the walking and knee tables
    page.py       index.html
    write.py      the report folder, written whole or not at all
"""

from morphbench.report.artefacts import ARTEFACTS, REPORT_DIR, artefact_script, write_artefact
from morphbench.report.write import write_report

__all__ = ["ARTEFACTS", "REPORT_DIR", "artefact_script", "write_artefact", "write_report"]
