"""Evaluation: the Cost of Transport protocol, tracking logs, videos and snapshots."""

from morphbench.evaluate.cot import cost_of_transport

__all__ = ["cost_of_transport"]
