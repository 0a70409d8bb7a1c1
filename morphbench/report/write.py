"""`morphbench report DIR`: every artefact of a sweep and the page that shows them, written whole.

    DIR/report/index.html            the page: what ran (config, training budget), what is missing, all results
    DIR/report/<artefact>.png|.pdf   each figure
    DIR/report/table2_cot.csv|.md|.tex, paired_cot.csv, tracking_errors.csv, runs.csv
    DIR/report/ladder_cot.png|.pdf, ladder_summary.csv, ladder_paired.csv, table2_crossed.csv|.md
                                     the difficulty ladder, where runs climbed it
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from morphbench.errors import MorphbenchError
from morphbench.files import current_umask, lock_exclusively, refuse_unsafe_entries_inside, write_atomically, write_text_atomically
from morphbench.report.artefacts import ARTEFACTS, REPORT_DIR, Unavailable
from morphbench.report.page import render_page
from morphbench.results import check_recipes, load_sweep

REPORT_LOCK = ".report.lock"
STAGING_PREFIX = ".report-"
"""DIR/.report-*/: a report being written (or the one it replaces); a killed report leaves one,
which the next report removes."""


def write_report(sweep_dir: str | Path, allow_mixed_recipes: bool = False,
                 print_fn: Callable[[str], None] = print) -> Path:
    """Write DIR/report/ whole or not at all: it is built in DIR/.report-*/ and renamed into
    place, so a killed report leaves the previous report (or none), never half of a new one."""
    import shutil
    import tempfile

    sweep_dir = Path(sweep_dir)
    out = sweep_dir / REPORT_DIR
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise MorphbenchError(f"{str(out)!r} exists and is not a folder; move it away to write the report.")
    if out.exists():
        refuse_unsafe_entries_inside(out, "report")
    results = load_sweep(sweep_dir)
    hashes = check_recipes(results, allow_mixed_recipes)
    with lock_exclusively(sweep_dir / REPORT_LOCK, f"Another morphbench report is being written in "
                                                   f"{str(sweep_dir)!r}; wait until it ends."):
        for stale in sweep_dir.glob(f"{STAGING_PREFIX}*"):  # what a killed report left
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)
        staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=sweep_dir))
        try:
            staging.chmod(out.stat().st_mode & 0o777 if out.exists() else 0o777 & ~current_umask())
            made, skipped = {}, {}
            for name, artefact in ARTEFACTS.items():
                try:
                    made[name] = artefact.make(results, staging)
                    print_fn(f"{name:<24} {', '.join(p.name for p in made[name])}")
                except Unavailable as reason:
                    skipped[name] = str(reason)
                    print_fn(f"{name:<24} skipped: {reason}")
            write_atomically(staging / "runs.csv", lambda tmp: results.runs.to_csv(tmp, index=False))
            for line in results.missing:
                print_fn(f"missing: {line}")
            write_text_atomically(staging / "index.html", render_page(results, made, skipped, hashes))
            if out.exists():  # two renames: between them there is no report, never a mixed one
                old = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=sweep_dir))
                out.rename(old / REPORT_DIR)
                staging.rename(out)
                shutil.rmtree(old, ignore_errors=True)
            else:
                staging.rename(out)
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)
    return out / "index.html"

