"""morphbench: does a change to a legged robot's body pay for itself?

Generate Spot variants from xacro templates, train each with one PPO recipe on the same terrains,
evaluate by Cost of Transport, and turn the results into a paper's figures.
"""

from morphbench.errors import MorphbenchError
from morphbench.morphology import MAX_STROKE_M, Morphology

__version__ = "0.1.0"
__all__ = ["MAX_STROKE_M", "Morphology", "MorphbenchError", "__version__"]
