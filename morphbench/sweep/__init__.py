"""Sweeps: many runs of one recipe (strokes × seeds), resumable, on this machine or on Ray."""
