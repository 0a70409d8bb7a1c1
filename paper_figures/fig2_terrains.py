"""Fig. 2: the characteristic terrains. Usage: python paper_figures/fig2_terrains.py OUT_DIR"""

import sys
from pathlib import Path

import matplotlib.pyplot as plt

from morphbench.terrain.render import characteristic_terrains_figure


def main(out_dir: str) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figure = characteristic_terrains_figure(seed=0)
    for suffix in ("png", "pdf"):
        figure.savefig(out / f"fig2_terrains.{suffix}", dpi=150)
        print(f"wrote {out / f'fig2_terrains.{suffix}'}")
    plt.close(figure)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python paper_figures/fig2_terrains.py OUT_DIR")
    main(sys.argv[1])
