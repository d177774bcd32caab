"""FMI 2.0 co-simulation wrapper of an MSS actuator on a revolute joint (1, 2, 4, 5, 6).

Inputs ``demand`` (N·m), ``q`` (rad), ``qd`` (rad/s); outputs ``effort``
(N·m), ``saturated``, ``power`` (W), and for the linear actuators of joints
1, 2, 5 ``rod_force`` (N) and ``rod_length`` (m). The ``joint`` parameter
selects the default sizing and mounting geometry. The physics is
:class:`components.actuator.core.ActuatorCore`; timing, defaults and state
handling are described in :mod:`components.actuator.slave`. The prismatic
joint 3 has its own wrapper, ``actuator_prismatic_fmu``, because its signals
are in N and m.
"""

from pythonfmu import Fmi2Slave

from components.actuator.slave import ActuatorSlave
from components.common.exchange import FastExchangeMixin


class MssActuator(FastExchangeMixin, ActuatorSlave, Fmi2Slave):
    """Actuator of a revolute MSS joint: rotary drive or linear actuator."""

    prismatic = False
    default_joint = 1
    dependencies = {"effort": [], "saturated": [], "power": [], "rod_force": [], "rod_length": []}
    units = {
        "demand": "N.m", "demand_rate": "N.m/s", "demand_period": "s", "q": "rad", "qd": "rad/s",
        "effort": "N.m", "power": "W", "rod_force": "N", "rod_length": "m",
        "zeta": "1", "bandwidth_hz": "Hz", "power_max": "W",
        "torque_max": "N.m", "torque_rate_max": "N.m/s",
        "rod_force_max": "N", "rod_force_rate_max": "N/s",
        "rod_length_min": "m", "rod_length_max": "m", "q_min": "rad", "q_max": "rad",
    }
    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": False}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "MSS joint actuator (revolute joint): effort loop, saturations, stroke, rod geometry"
