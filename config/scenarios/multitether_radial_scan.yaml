name: multitether_radial_scan
description: >
  The report's observing concept (seed 004, introduction): the system spins in one plane while
  the collectors move radially to scan the circle they sweep. Four 100 kg collectors on
  inextensible tethers of commanded tension around a free 1 t hub spinning at 0.05 rad/s; the
  prescribed_motion controller scans every tether length from 100 m out to 120 m and back,
  l(t) = 110 - 10 cos(2 pi t / 600 s), by the tensions the constraint solver finds plus a PD
  correction on the residual (the commands are held over each 1 s control period). The hub spin
  is not prescribed: it follows the angular momentum (0.050 -> 0.035 -> 0.050 rad/s); holding it
  as well would leave the collectors lagging on their tethers (docs/multitether.md).
model:
  name: multitether
  params:
    tether_law: known_tension
    unstretched_length_m: 100.0
controller:
  name: prescribed_motion
  params:
    prescription:
      - {coordinate: tether_1_length, profile: {kind: sinusoid, offset: 110.0, amplitude: 10.0, angular_frequency_rad_s: 0.010471975511965976, phase_rad: -1.5707963267948966}}
      - {coordinate: tether_2_length, profile: {kind: sinusoid, offset: 110.0, amplitude: 10.0, angular_frequency_rad_s: 0.010471975511965976, phase_rad: -1.5707963267948966}}
      - {coordinate: tether_3_length, profile: {kind: sinusoid, offset: 110.0, amplitude: 10.0, angular_frequency_rad_s: 0.010471975511965976, phase_rad: -1.5707963267948966}}
      - {coordinate: tether_4_length, profile: {kind: sinusoid, offset: 110.0, amplitude: 10.0, angular_frequency_rad_s: 0.010471975511965976, phase_rad: -1.5707963267948966}}
initial_state: {}
run:
  duration_s: 600.0
  control_period_s: 1.0
  integrator: {rtol: 1.0e-10, atol: 1.0e-10, max_step_s: 1.0}
expect:
  - metric: prescription_residual_max_m
    value: 0.0
    tolerance: 0.01
    comparison: max
    source: "measured 2.8 mm in process, equal over ROS 2 (docs/multitether.md, 'The prescribed_motion controller'); 1 cm is the bound the tests hold"
