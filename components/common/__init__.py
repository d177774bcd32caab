"""Helpers shared by the blocks: rotations, Euler angles, tunnel-frame conventions, FMU wrapper mixins.

``components.common.rotations``
    Elementary rotations, skew matrices, z-y'-x'' Euler angles and the
    direction cosine matrix of thesis Eq. 3.1 (with its misprints corrected).
``components.common.exchange``
    Planned get/set of pythonfmu variables, array signals read and written
    through their numpy arrays (a mixin for the FMU wrappers).
``components.common.fmu_state``
    FMU state save/restore that includes a physics core's state (a mixin).
``components.common.tunnel``
    The tunnel axes, the mechanism origin and workspace, the store attitude
    angles (yaw, pitch, roll) used by scenarios, and the flow angles of the
    store.
``components/common/fmi_c/``
    C headers: the FMI 2.0 and 3.0 boilerplate of the compiled FMUs (the
    supplier actuator and the test FMUs of ``tests/cfmus``), written once.

Only numpy is needed (and pythonfmu for the mixins); importing this package imports nothing.
"""
