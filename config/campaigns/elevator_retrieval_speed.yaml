# Modi, Bachmann & Misra 1993, sec. 5.2.1: the uncontrolled retrieval of the elevator along the
# 10 km rigid tether at 1 m/s (Fig. 10b: 3.1 orbits, a gentle motion) and at 5 m/s (Fig. 10a:
# 0.62 orbit, the station pitch reaching about 18 deg and the elevator swinging +/-100 deg after
# the manoeuvre, tension peaks of 2.8 kN). This campaign fills in the speeds between and beyond.
# Run: tethersim sweep config/campaigns/elevator_retrieval_speed.yaml (results: docs/campaigns.md)
name: elevator_retrieval_speed
description: >
  Uncontrolled elevator retrieval (elevator_retrieval_uncontrolled_5ms.yaml: Fig. 9 crawl
  profile, rigid tether, offset locked) at maximum crawl speeds 0.5 to 10 m/s, each run lasting
  until one orbit after the slowest manoeuvre ends (6.2 orbits at 0.5 m/s, 2 s control period).
base_scenario: ../scenarios/elevator_retrieval_uncontrolled_5ms.yaml
overrides:
  run.duration_orbits: 7.5
parameters:
  - path: model.params.length_profile.crawl.max_speed_m_s
    kind: list
    values: [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5, 10.0]
metrics: [manoeuvre_end_orbits, max_abs_psi_deg, max_abs_alpha_deg, max_abs_gamma_deg,
          max_tension_N, min_tension_N, final_max_abs_angle_deg]
analysis:
  kind: curves
  x: model.params.length_profile.crawl.max_speed_m_s
  y: [manoeuvre_end_orbits, max_abs_psi_deg, max_abs_alpha_deg, max_tension_N, min_tension_N]
output: ../../runs/campaigns/elevator_retrieval_speed
executor: {kind: local}
