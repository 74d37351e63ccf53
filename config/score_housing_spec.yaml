# The shipped score spec (config/score_example_spec.yaml) with the sensor chain's
# channels: the bodies' channels and the exact angles as there, and the housing channels
# and the tacho of the shipped parameters file's chain (docs: the model, the sensor
# chain). Score the baselines on a housing channel with the angle from the tacho, as a
# test rig would, against the body channel with the exact angle:
#   gear-sim dataset config/score_housing_spec.yaml --out housing_ds
#   gear-sim score housing_ds --channel housing_output_y --angle tacho --out housing_score
#   gear-sim score housing_ds --channel pinion_y --out body_score
# (docs/sensor_chain_scores.py runs both and prints the table of the docs.)
seed: 12
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle,
           housing_input_y, housing_output_y, housing_output_z, tacho]
grid: {severity: [0.0, 0.1, 0.3, 1.0], friction_model: [none, ehl]}
random:
  cases: 5
  params:
    sensor_noise_ms2: {uniform: [0.0, 1.0]}
    breakage_shape: {choice: [entering, tip, uniform]}
scenario: {kind: onset, onset_s: [5, 15]}
