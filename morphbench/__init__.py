"""morphbench: does a change to a legged robot's body pay for itself?

Generate Spot variants from xacro templates, train each with one PPO recipe on the same terrains,
evaluate by Cost of Transport, and turn the results into a paper's figures.
"""

from morphbench.errors import MorphbenchError
from morphbench.morphology import MAX_STROKE_M, Morphology


def make_env(*args, **kwargs):
    """The locomotion task; see `morphbench.env.make_env` (imported lazily: it loads JAX)."""
    from morphbench.env import make_env as _make_env

    return _make_env(*args, **kwargs)


def cost_of_transport(force, velocity, total_mass_kg, speed_mps, g=9.81):
    """The paper's Cost of Transport; see `morphbench.evaluate.cot.cost_of_transport`."""
    from morphbench.evaluate.cot import cost_of_transport as _cost_of_transport

    return _cost_of_transport(force, velocity, total_mass_kg, speed_mps, g)


__version__ = "0.1.0"
__all__ = ["MAX_STROKE_M", "Morphology", "MorphbenchError", "__version__", "cost_of_transport", "make_env"]
