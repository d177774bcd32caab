"""Linearisation hook of the force controller FMU: its exact step map, through its Python code.

The controller is a discrete-time system of some 150 states (load observer,
balance model, disturbance observer, drive models, previous samples); the
identification from pulses fits it only over its horizon. Importing this
module registers :func:`components.common.core_linearization.step_map_model`
for the FMU's model name, so that ``cosim linearize`` and ``cosim margins``
take the controller's step map from its core (entry point
``cosim.linear_hooks``).
"""

from __future__ import annotations

from components.common.core_linearization import register_core_hook
from components.controller.controller_fmu import MssForceController

__all__ = ["MODEL_NAME"]

MODEL_NAME = MssForceController.__name__
"""modelName of the force controller FMU (pythonfmu names the model after its class)."""

register_core_hook(MODEL_NAME, MssForceController)
