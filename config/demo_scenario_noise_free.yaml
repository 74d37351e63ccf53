# The demo scenario (config/demo_scenario.yaml) without sensor noise and random load:
# a tooth breaks in two stages, then a 0.5 mm outer-race defect on bearing pinion_a, at a
# constant operating point (times in simulated seconds).
scenario:
  - {time: 0.0,  severity: 0.0, sensor_noise_ms2: 0.0, load_noise_nm: 0.0}
  - {time: 10.0, severity: 0.5}
  - {time: 20.0, severity: 1.0}
  - {time: 25.0, outer_race_width_mm: 0.5}
