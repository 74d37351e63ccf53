# Demo scenario: a tooth breaks in two stages, then the input shaft's drive-side bearing
# (pinion_a) gets a 0.5 mm outer-race defect (times in simulated seconds), measured as
# in the field: with sensor noise and a mild random load.
# Used by the quick start (README, docs: pip user): gear-sim pipeline ... -p scenario_file:=config/demo_scenario.yaml
# Noise-free, the same run is one parameter away:
#   -p scenario_file:=config/demo_scenario_noise_free.yaml
#
# sensor_noise_ms2 0.07: 30 dB below the RMS of pinion_y (2.1 m/s^2 for the healthy
#   pair at 1500 rpm, 20 N m, EHL; measured), the channel `gear-sim analyze` reports;
#   condition-monitoring accelerometers give 20 to 40 dB (physics notes). The other
#   channels: gear_y 33 dB, pinion_z 23 dB, the x channels (friction only) 17-18 dB.
# load_noise_nm 0.1 at 5 Hz: 0.5 % of the 20 N m brake torque, a well-regulated
#   brake's slow wander. This drive (2 Hz speed loop, 7.3e-3 kg m^2 referred to the
#   motor) is soft against load changes: 0.1 N m moves the speed by about 6 rpm RMS
#   (0.4 %) and the mesh force by 3 N RMS (0.4 %), which keeps every 1 s window below
#   the analysis' 2 % non-stationary mark; 1 N m would wander 63 rpm RMS (4 %).
scenario:
  - {time: 0.0,  severity: 0.0, sensor_noise_ms2: 0.07, load_noise_nm: 0.1, load_noise_bandwidth_hz: 5.0}
  - {time: 10.0, severity: 0.5}
  - {time: 20.0, severity: 1.0}
  - {time: 25.0, outer_race_width_mm: 0.5}
