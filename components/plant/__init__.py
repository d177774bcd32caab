"""The MSS plant: the R-R-P-R-R-R arm of the thesis with the store rigidly on the balance.

Modules
-------
``parameters``
    Denavit-Hartenberg parameters, masses, centres of mass, inertias and joint
    limits of the arm (thesis Appendix B, Chapter III).
``store``
    The store on the balance: the basic finner of thesis Appendix C.
``friction``
    Joint friction (static, Coulomb, viscous) and the stick-slip solver.
``model``
    :class:`~components.plant.model.ArmModel`: the Pinocchio model and the
    dynamics API a controller uses (gravity torques, RNEA, Jacobian).
``kinematics``
    Forward and inverse kinematics in tunnel axes, joint-limit and
    workspace margins.
``core``
    :class:`~components.plant.core.PlantCore`: forward dynamics with friction
    and external wrenches, its own integrator, the balance wrench.
``plant_fmu``
    The FMI 2.0 co-simulation wrapper ``MssPlant``.
``linearization``
    The continuous-time linear model of a core at its state (Pinocchio's
    analytical derivatives) and the linearisation hook of the plant FMU.

This file imports nothing so that listing the package stays cheap.
"""
