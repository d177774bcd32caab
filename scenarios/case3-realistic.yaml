# Thesis Case 3 (Table 5.1): the 5 kg basic finner released at X = 0,
# Y = 2 m (mechanism origin), Z = 0.75 m, yaw -20 deg, pitch 30 deg, in a
# Mach 0.2 flow. The free flight pitches below -5 deg, the joint-5 limit
# (Eq. 3.11), at 0.122 s: the run stops at 0.12 s (the thesis ran 0.5 s;
# docs/thesis-errata.md, Chapter V).
#
# Realistic: controller sampled at 1 kHz; balance dynamics, noise, cross-talk
# and ADC (balance defaults); actuator effort lags (defaults, 20-100 Hz);
# joint friction; the controller believes a store 10 % heavier than it is and
# 80 % of the true joint friction, and models the default actuator lags and
# balance dynamics (docs/controller.md). Two tares before the test measure
# the store: a wind-off weighing (w_tare) and an inertial tare
# (store_inertia_model).
#
# Set-point interpolation: the actuators, plant, aerodynamics and balance step
# at 0.5 ms (the base step), the controller and the free flight at 1 ms. The
# controller hands each drive a demand ramp (tau, tau_rate; drive_substeps 2)
# instead of an effort held for 1 ms, whose saw-tooth on the store would be
# several newtons here; the recorded rows (every 0.5 ms) show the wrench
# inside each controller sample too.
#
# w_tare: the wind-off tare at the release pose (the store's weight alone),
# which weighs the store: the controller takes its mass from it.
#
# store_inertia_model: the principal moments of inertia the inertial tare
# measured (`cosim run scenarios/case3-inertia-tare.yaml`, the last row of
# controller.store_inertia_est: -0.39 % and -0.44 % transverse, -10 %
# axial against the true store), which a weighing cannot give. Without
# it the believed moments are 10 % high, and the first sample after release
# (before any reading can tell) misses the captive moment by 9 %: Fz 1.0 N,
# My 2.5 N m, whatever the controller does next; `inertia_identification: 0.2`
# then identifies them within that sample and the rest of the run stays
# within 0.58 N (docs/controller.md).
#
# Actuator limits: the default sizing (1.5 x Table 5.2) cannot follow this
# free flight (rod 1 needs up to 161 kN against 7.35 kN, joint 3 6.7 kN
# against 1.09 kN, joint 1 99 kW against 9 kW), so effort, rate and power
# limits are lifted; the recorded act*.effort and act*.power show what the
# drives deliver.
#
# w_aero0 / tau_dist0 / w_tare: what the captive hold before release tells
# the controller (balance reading minus the believed weight; link-drag joint
# efforts; wind-off reading), from
# `python -m components.controller.captive --interpolation pchip`.
#
# Aerodynamic tables: PCHIP (`interpolation: pchip`, aero and free flight
# alike), whose slopes stay continuous across the table nodes; `linear`
# reproduces the thesis's module.
#
# Balance acquisition: the ADC converts every 0.25 ms and the balance
# reports the mean of the last 1 ms (4 conversions, each with its own noise
# and quantisation: half the single reading's noise); the controller's
# balance model and load observer know it (`balance_reading_period`,
# `balance_average_over`).
#
# Load estimate: a Kalman observer of the load, the balance's modes and the
# averaged reading (`load_observer: 2`, 60 Hz), which reads the balance's
# ringing as ringing, not as load; the drag on links 3 and 4 is compensated from the rig's own
# drag model (`link_drag_model`), since the observer alone lags its kink where
# the store's pitch and yaw pass through zero (late in the run).
#
# Aerodynamic prediction (`aero_model: 0.9`): the pre-test prediction of the
# store's aerodynamics, here the tables with every coefficient 10 % low, evaluated
# at the pose and velocity the controller computes from q, qd; the observer
# estimates only what the prediction misses, which changes slowly where the
# load's rate turns (beta through -10 deg near 80 ms).
#
# Components are listed so that the master steps them controller -> act1..act6
# -> plant -> aero -> balance -> freeflight (see `cosim validate`): the
# controller acts on the measurements of t within the macro step from t, and
# the row recorded at t + h pairs plant.w_bal over that step with the
# controller.w_des it was meant to meet (force error: plant.w_bal minus
# controller.w_des).
name: case3-realistic
description: Thesis Case 3, realistic conditions, virtual free-flight law
experiment: {start: 0.0, stop: 0.12, step: 5.0e-4}
components:
  freeflight:
    fmu: freeflight
    step: 1.0e-3
    parameters:
      pose0: [2.2, 2.0, 0.75, -0.3490658504, 0.5235987756, 0.0]
      mass: 5.0
      inertia_from_geometry: false
      inertia_axial: 0.005958059211
      inertia_transverse: 0.289954602
      gravity: 9.81
      mach: 0.2
      enable_aero: true
      interpolation: pchip
      substep: 1.0e-3
  aero:
    fmu: aero
    parameters: {mach: 0.2, interpolation: pchip}
  balance:
    fmu: balance
    parameters: {seed: 3, reading_period: 2.5e-4, average_over: 1.0e-3}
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
      balance_reading_period: 2.5e-4
      balance_average_over: 1.0e-3
      link_drag_model: 1.0
      mach: 0.2
      aero_model: 0.9
      aero_model_interpolation: pchip
      disturbance_filter_hz: 100.0
      friction_model: 0.8
      actuator_lag: true
      balance_model: true
      drive_substeps: 2
      acceleration_extrapolation: true
      w_aero0: [-23.29225476, 135.3429288, -185.5601876, -0.8737949115, -28.8156334, -22.07529911]
      w_tare: [24.525, -1.501723137e-15, -42.47854606, 0.0, 0.0, 0.0]
      store_inertia_model: [0.00535891739, 0.288834645, 0.288669172]
      tau_dist0: [-1672.097359, -1187.284454, 0.0, -14.19372835, 67.54469553, 0.0]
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
