# Inertial tare of the Case 3 store (wind off): the rotational inertia the
# controller cannot weigh, measured on the rig before the test.
#
# The store sits at the Case 3 release pose on the Case 3 hardware (balance
# dynamics, noise and averaging, actuator lags, joint friction; the same
# seed). The free-flight law holds it against its weight (w_des_ext: the
# wind-off tare reading) and rocks it about its centre of mass with
# sinusoidal desired moments, about 1 deg about each axis at 4-6 Hz
# (excitation_moment, excitation_hz), while its load observer identifies the
# principal moments of inertia (inertia_identification: prior 20 %). The
# controller starts from the believed 5.5 kg store (10 % high) and weighs the
# mass from the tare; controller.store_inertia_est at the end of the run is
# the measured inertia that scenarios/case3-realistic.yaml takes as
# store_inertia_model (summary.json: metrics.store_inertia.end_kg_m2).
# Measured: -0.39 % and -0.44 % transverse, -10 % axial. The axial moment
# (0.006 kg m2, 50 times smaller) is rocked through the roll joint's
# stick-slip friction, whose sticking within a sample the sampled
# kinematics miss (noise off: -5.9 %; +0.5 % without friction), and its
# inertial moments are closer to the balance noise; in Case 3 its error
# shows as 0.02 N m on Mx. The force errors of
# this run are not a test figure: the hold is fixed in balance axes, so the
# rocking store drifts a few centimetres.
name: inertia-tare-case3
description: Inertial tare of the Case 3 store, wind off, before the test
experiment: {start: 0.0, stop: 0.5, step: 5.0e-4}
components:
  balance:
    fmu: balance
    parameters: {seed: 7, reading_period: 2.5e-4, average_over: 1.0e-3}
  plant:
    fmu: mss_plant
    parameters:
      x0: 2.2
      y0: 2.0
      z0: 0.75
      yaw0: -0.3490658504
      pitch0: 0.5235987756
      roll0: 0.0
      store_mass: 5.0
      friction: true
      substep: 1.0e-3
      base_z: 0.0
  act6:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 6, torque_max: 1.0e+7, torque_rate_max: 1.0e+12, power_max: 1.0e+9}
  act5:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 5, rod_force_max: 1.0e+7, rod_force_rate_max: 1.0e+12, power_max: 1.0e+9}
  act4:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 4, torque_max: 1.0e+7, torque_rate_max: 1.0e+12, power_max: 1.0e+9}
  act3:
    fmu: actuator_prismatic
    parameters: {demand_period: 1.0e-3, force_max: 1.0e+7, force_rate_max: 1.0e+12, power_max: 1.0e+9}
  act2:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 2, rod_force_max: 1.0e+7, rod_force_rate_max: 1.0e+12, power_max: 1.0e+9}
  act1:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 1, rod_force_max: 1.0e+7, rod_force_rate_max: 1.0e+12, power_max: 1.0e+9}
  controller:
    fmu: force_controller
    step: 1.0e-3
    parameters:
      law: 1
      store_mass_model: 5.5
      base_z: 0.0
      aero_filter_hz: 60.0
      load_observer: 2
      inertia_identification: 0.2
      balance_reading_period: 2.5e-4
      balance_average_over: 1.0e-3
      disturbance_filter_hz: 100.0
      friction_model: 0.8
      actuator_lag: true
      balance_model: true
      drive_substeps: 2
      acceleration_extrapolation: true
      w_aero0: [2.4525, 0.0, -4.247854606, 0.0, 0.0, 0.0]
      w_tare: [24.525, -1.501723137e-15, -42.47854606, 0.0, 0.0, 0.0]
      w_des_ext: [24.525, -1.501723137e-15, -42.47854606, 0.0, 0.0, 0.0]
      excitation_moment: [0.2, 3.0, 3.0]
      excitation_hz: [6.0, 4.0, 5.0]
connections:
  - plant.q[1:6] -> controller.q[1:6]
  - plant.qd[1:6] -> controller.qd[1:6]
  - balance.w_meas[1:6] -> controller.w_meas[1:6]
  - controller.tau[1] -> act1.demand
  - controller.tau_rate[1] -> act1.demand_rate
  - plant.q[1] -> act1.q
  - plant.qd[1] -> act1.qd
  - act1.effort -> plant.tau[1]
  - controller.tau[2] -> act2.demand
  - controller.tau_rate[2] -> act2.demand_rate
  - plant.q[2] -> act2.q
  - plant.qd[2] -> act2.qd
  - act2.effort -> plant.tau[2]
  - controller.tau[3] -> act3.demand
  - controller.tau_rate[3] -> act3.demand_rate
  - plant.q[3] -> act3.q
  - plant.qd[3] -> act3.qd
  - act3.effort -> plant.tau[3]
  - controller.tau[4] -> act4.demand
  - controller.tau_rate[4] -> act4.demand_rate
  - plant.q[4] -> act4.q
  - plant.qd[4] -> act4.qd
  - act4.effort -> plant.tau[4]
  - controller.tau[5] -> act5.demand
  - controller.tau_rate[5] -> act5.demand_rate
  - plant.q[5] -> act5.q
  - plant.qd[5] -> act5.qd
  - act5.effort -> plant.tau[5]
  - controller.tau[6] -> act6.demand
  - controller.tau_rate[6] -> act6.demand_rate
  - plant.q[6] -> act6.q
  - plant.qd[6] -> act6.qd
  - act6.effort -> plant.tau[6]
  - plant.w_bal[1:6] -> balance.w_true[1:6]
results: {report: "components.mss.report:report"}
