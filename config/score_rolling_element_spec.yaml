# A rolling-element defect for the built-in detectors (docs: the model, bearing faults): cases
# of 20 s with a defect of 0.1 to 0.5 mm (100 um deep) on bearing pinion_a appearing at a
# random time, beside healthy cases; ideal gears, EHL friction, white sensor noise drawn
# per case.
#   gear-sim dataset config/score_rolling_element_spec.yaml --out ds
seed: 33
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle]
grid: {element_defect_width_mm: [0.0, 0.1, 0.2, 0.5]}
random:
  cases: 6
  params:
    sensor_noise_ms2: {uniform: [0.0, 1.0]}
scenario: {kind: onset, onset_s: [5, 15]}
