# Thesis Case 3, realistic, with the supplier's actuator (C, FMI 2.0 model
# exchange, integrated by CVode inside the run) in place of our joint-3 ball
# screw: scenarios/case3-realistic.yaml with the act3 component and its
# connections changed, nothing else (docs/supplier-fmus.md walks through it).
#
# The supplier works in kN and mm, counts force positive in tension and rod
# position from mid-stroke; the scenario maps:
#   controller.tau[3] [N]  --(N->kN, x -1)-->     act3.F_cmd [kN]
#   plant.q[3] [m]         --(m->mm, -770 mm)-->  act3.s [mm]  (stroke 0..1.54 m)
#   plant.qd[3] [m/s]      --(m/s->mm/s)-->       act3.v [mm/s]
#   act3.F_rod [kN]        --(kN->N, x -1)-->     plant.tau[3] [N]
# and its parameters are those of our act3 in case3-realistic: 40 Hz, the
# limits lifted (1e7 N, 1e12 N/s, 1e9 W), stroke 0..1.54 m.  The supplier's
# drive has no demand-rate input: its demand is held over each controller
# sample, where our drives receive a ramp (controller.tau_rate).
#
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
# which weighs the store: the controller takes its mass from it;
# store_inertia_model: the moments of inertia the inertial tare measured
# (scenarios/case3-inertia-tare.yaml).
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
# Aerodynamic tables, load observer and link drag model as in
# case3-realistic.yaml.
#
# Components are listed so that the master steps them controller -> act1..act6
# -> plant -> aero -> balance -> freeflight (see `cosim validate`): the
# controller acts on the measurements of t within the macro step from t, and
# the row recorded at t + h pairs plant.w_bal over that step with the
# controller.w_des it was meant to meet (force error: plant.w_bal minus
# controller.w_des).
name: case3-supplier-actuator
description: Thesis Case 3, realistic, the supplier's joint-3 actuator (C, FMI 2.0 ME) swapped in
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
    fmu: supplier_actuator_me2
    tolerance: 1.0e-8
    parameters: {F_max: 1.0e+4, dFdt_max: 1.0e+9, P_max: 1.0e+6, f_c: 40.0, s_min: -770.0, s_max: 770.0}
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
  - {from: "controller.tau[3]", to: act3.F_cmd, gain: -1.0}
  - {from: "plant.q[3]", to: act3.s, offset: -770.0}
  - plant.qd[3] -> act3.v
  - {from: act3.F_rod, to: "plant.tau[3]", gain: -1.0}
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
