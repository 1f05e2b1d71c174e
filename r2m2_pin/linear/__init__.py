"""Linear models about the flight: frozen-time Jacobians with named signals."""

from .linearize import LinearModel, linearize, linearize_state, save_models, signal_names

__all__ = ["LinearModel", "linearize", "linearize_state", "save_models", "signal_names"]
