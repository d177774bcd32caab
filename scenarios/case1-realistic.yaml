# Thesis Case 1 (Table 5.1): free fall of the 5 kg basic finner, tunnel not
# blowing, from X = 0, Y = 1.5 m (mechanism origin), Z = 2 m, level, for 0.5 s.
#
# Z = 2 m needs a slide of 2.30 m with the base on the floor, beyond the
# 1.54 m stroke (Eq. 3.5; docs/thesis-errata.md, Chapter V): the mechanism
# origin is raised to base_z = 0.8 m, so that the slide runs from 1.50 m down
# to 0.27 m while the store falls 1.23 m.
#
# Wind off: the aerodynamic module takes the incidence from the attitude and
# the free-stream dynamic pressure (zero), so no aerodynamic load acts, as in
# the thesis (the drag of the store's own fall, up to 4.9 m/s, is left out in
# the plant and in the free-flight reference alike).
#
# Realistic: controller and balance sampled at 1 kHz (the base step); balance
# dynamics, noise, cross-talk and ADC (balance defaults); actuator effort lags
# (defaults, 20-100 Hz); joint friction; the controller believes a store 10 %
# heavier than it is and 80 % of the true joint friction, and models the
# default actuator lags and balance dynamics (docs/controller.md).
#
# Components are listed so that the master steps them controller -> act1..act6
# -> plant -> aero -> balance -> freeflight (see `cosim validate`): the
# controller acts on the measurements of t within the macro step from t, and
# the row recorded at t + h pairs plant.w_bal over that step with the
# controller.w_des it was meant to meet (force error: plant.w_bal minus
# controller.w_des).
name: case1-realistic
description: Thesis Case 1, realistic conditions, virtual free-flight law
experiment: {start: 0.0, stop: 0.5, step: 1.0e-3}
components:
  freeflight:
    fmu: freeflight
    parameters:
      pose0: [2.2, 1.5, 2.0, 0.0, 0.0, 0.0]
      mass: 5.0
      inertia_from_geometry: false
      inertia_axial: 0.005958059211
      inertia_transverse: 0.289954602
      gravity: 9.81
      mach: 0.0
      enable_aero: false
      interpolation: pchip
      substep: 1.0e-3
  aero:
    fmu: aero
    parameters: {mach: 0.0, enable_links: false, use_store_velocity: false, interpolation: pchip}
  balance:
    fmu: balance
    parameters: {seed: 3}
  plant:
    fmu: mss_plant
    parameters:
      x0: 2.2
      y0: 1.5
      z0: 2.0
      yaw0: 0.0
      pitch0: 0.0
      roll0: 0.0
      store_mass: 5.0
      friction: true
      substep: 1.0e-3
      base_z: 0.8
  act6:
    fmu: actuator
    parameters: {joint: 6}
  act5:
    fmu: actuator
    parameters: {joint: 5}
  act4:
    fmu: actuator
    parameters: {joint: 4}
  act3:
    fmu: actuator_prismatic
  act2:
    fmu: actuator
    parameters: {joint: 2}
  act1:
    fmu: actuator
    parameters: {joint: 1}
  controller:
    fmu: force_controller
    parameters:
      law: 1
      store_mass_model: 5.5
      base_z: 0.8
      aero_filter_hz: 0.5
      disturbance_filter_hz: 100.0
      friction_model: 0.8
      actuator_lag: true
      balance_model: true
connections:
  - plant.q[1:6] -> controller.q[1:6]
  - plant.qd[1:6] -> controller.qd[1:6]
  - balance.w_meas[1:6] -> controller.w_meas[1:6]
  - controller.tau[1] -> act1.demand
  - plant.q[1] -> act1.q
  - plant.qd[1] -> act1.qd
  - act1.effort -> plant.tau[1]
  - controller.tau[2] -> act2.demand
  - plant.q[2] -> act2.q
  - plant.qd[2] -> act2.qd
  - act2.effort -> plant.tau[2]
  - controller.tau[3] -> act3.demand
  - plant.q[3] -> act3.q
  - plant.qd[3] -> act3.qd
  - act3.effort -> plant.tau[3]
  - controller.tau[4] -> act4.demand
  - plant.q[4] -> act4.q
  - plant.qd[4] -> act4.qd
  - act4.effort -> plant.tau[4]
  - controller.tau[5] -> act5.demand
  - plant.q[5] -> act5.q
  - plant.qd[5] -> act5.qd
  - act5.effort -> plant.tau[5]
  - controller.tau[6] -> act6.demand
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
