# Thesis Case 2 (Table 5.1): the 1 kg basic finner released at X = 0,
# Y = 1.75 m (mechanism origin), Z = 2 m, pitch -5 deg, in a Mach 0.1 flow.
#
# Z = 2 m at pitch -5 deg needs a slide of 2.37 m with the base on the floor
# (stroke 1.54 m; docs/thesis-errata.md, Chapter V): the mechanism origin is
# raised to base_z = 0.85 m (slide 1.52 m at the start). The free flight
# pitches below -5 deg, the joint-5 limit (Eq. 3.11), at 0.296 s: the run
# stops at 0.29 s (the thesis ran 0.5 s).
#
# Realistic: controller sampled at 1 kHz; balance dynamics, noise, cross-talk
# and ADC (balance defaults); actuator effort lags (defaults, 20-100 Hz);
# joint friction; the controller believes a store 10 % heavier than it is and
# 80 % of the true joint friction, and models the default actuator lags and
# balance dynamics (docs/controller.md).
#
# Set-point interpolation: the actuators, plant, aerodynamics and balance step
# at 0.5 ms (the base step), the controller and the free flight at 1 ms. The
# controller hands each drive a demand ramp (tau, tau_rate; drive_substeps 2)
# instead of an effort held for 1 ms, whose saw-tooth on the store would be
# several newtons here; the recorded rows (every 0.5 ms) show the wrench
# inside each controller sample too.
#
# w_tare: the wind-off tare at the release pose (the store's weight alone),
# which weighs the store: the controller takes its mass from it (the
# rotational inertia stays the believed, 10 % high one).
#
# Actuator limits: the default sizing (1.5 x Table 5.2) cannot follow this
# free flight (rods 1 and 2 need up to 4.4 and 3.2 times their limits over
# the first 0.1 s, joint 3 up to 7 times its power), so effort, rate and
# power limits are lifted; the recorded act*.effort and act*.power show what
# the drives deliver.
#
# Rod 5 starts at its stroke end (pitch -5 deg is the joint-5 limit), where
# the drive cuts any effort that pushes further and the plant has no stop to
# carry the load: its stroke is extended to 0.85 m here.
#
# w_aero0 / tau_dist0 / w_tare: what the captive hold before release tells
# the controller (balance reading minus the believed weight; link-drag joint
# efforts; wind-off reading), from `python -m components.controller.captive`.
#
# Aerodynamic tables: PCHIP (`interpolation: pchip`, aero and free flight
# alike), whose slopes stay continuous across the table nodes; `linear`
# reproduces the thesis's module. The release pose is a table node, so the
# captive figures are the same under both.
#
# Components are listed so that the master steps them controller -> act1..act6
# -> plant -> aero -> balance -> freeflight (see `cosim validate`): the
# controller acts on the measurements of t within the macro step from t, and
# the row recorded at t + h pairs plant.w_bal over that step with the
# controller.w_des it was meant to meet (force error: plant.w_bal minus
# controller.w_des).
name: case2-realistic
description: Thesis Case 2, realistic conditions, virtual free-flight law
experiment: {start: 0.0, stop: 0.29, step: 5.0e-4}
components:
  freeflight:
    fmu: freeflight
    step: 1.0e-3
    parameters:
      pose0: [2.2, 1.75, 2.0, 0.0, -0.0872664626, 0.0]
      mass: 1.0
      inertia_from_geometry: false
      inertia_axial: 0.001191611842
      inertia_transverse: 0.05799092039
      gravity: 9.81
      mach: 0.1
      enable_aero: true
      interpolation: pchip
      substep: 1.0e-3
  aero:
    fmu: aero
    parameters: {mach: 0.1, interpolation: pchip}
  balance:
    fmu: balance
    parameters: {seed: 3}
  plant:
    fmu: mss_plant
    parameters:
      x0: 2.2
      y0: 1.75
      z0: 2.0
      yaw0: 0.0
      pitch0: -0.0872664626
      roll0: 0.0
      store_mass: 1.0
      friction: true
      substep: 1.0e-3
      base_z: 0.85
  act6:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 6, torque_max: 1.0e+7, torque_rate_max: 1.0e+12, power_max: 1.0e+9}
  act5:
    fmu: actuator
    parameters: {demand_period: 1.0e-3, joint: 5, rod_force_max: 1.0e+7, rod_force_rate_max: 1.0e+12, power_max: 1.0e+9, rod_length_min: 0.6618912297, rod_length_max: 0.85}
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
      store_mass_model: 1.1
      base_z: 0.85
      aero_filter_hz: 20.0
      disturbance_filter_hz: 100.0
      friction_model: 0.8
      actuator_lag: true
      balance_model: true
      drive_substeps: 2
      acceleration_extrapolation: true
      w_aero0: [-6.491742867, 1.979982245e-14, 5.896910362, -6.803125591e-18, 1.302974137, -3.802947206e-15]
      w_tare: [-0.8549978364, -6.530427732e-16, -9.772669988, 0.0, 0.0, 0.0]
      tau_dist0: [-839.873014, -578.6363534, 0.0, -7.888609052e-31, 11.46615174, 0.0]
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
  - plant.pose[1:6] -> aero.pose[1:6]
  - plant.vel[1:6] -> aero.vel[1:6]
  - plant.l_link3 -> aero.q[3]
  - aero.f_store[1:6] -> plant.f_store[1:6]
  - aero.f_link3[1:3] -> plant.f_link3[1:3]
  - aero.f_link4[1:3] -> plant.f_link4[1:3]
  - plant.w_bal[1:6] -> balance.w_true[1:6]
results: {report: "components.mss.report:report"}
