# Bearing defects beside healthy and faulty gears (docs: benchmark suites, the model:
# bearing faults): grade 6 pairs (an individual per case), the housing accelerometers of
# the shipped sensor chain with the tacho, EHL friction, a random load, a 1 % cage slip;
# outer-race and inner-race defects of 0.1 to 0.5 mm, rolling-element defects and broken
# teeth, each drawn on its own (so some cases have several), on bearings drawn at random,
# all appearing at a random time. Scored on housing_input_y (the input shaft's bearing
# housing) with the angle from the tacho. 150 cases of 20 s.
# A healthy supplement of 640 cases of 20 s drawn the same way without the faults,
# scored as they are simulated and never stored, for the false alarms (with the stored
# evaluation split, 3.7 healthy h: no false alarm seen then
# bounds the rate below 1 per hour, the calibration's target).
# Version 4 adds it (the stored cases are version 3's).
#   gear-sim score --suite bearing
suite:
  name: bearing
  version: 4
  description: "grade 6 gears, housing accelerometers and tacho, EHL friction, random load; outer- and inner-race defects of 0.1 to 0.5 mm, rolling-element defects and broken teeth drawn each on its own, on random bearings"
  protocol: {channel: housing_input_y, angle: tacho}
  smoke: {duration_s: 6.0, random: {cases: 8}, scenario: {onset_s: [2, 4]}}
  healthy: {seed: 1264, cases: 640, smoke_cases: 2}
seed: 264
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle,
           housing_input_y, housing_output_y, housing_output_z, tacho]
base: {accuracy_grade: "6", friction_model: ehl, load_noise_nm: 0.5, load_noise_bandwidth_hz: 5.0,
       bearing_slip: 0.01}
# each fault drawn on its own: an outer- and an inner-race defect in 3 cases of 10 each
# (0.1, 0.2, 0.5 mm), a rolling-element defect in 1 of 10, a broken tooth (30 or 100 %) in 1 of 3
random:
  cases: 150
  params:
    outer_race_width_mm: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.2, 0.5]}
    inner_race_width_mm: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.2, 0.5]}
    element_defect_width_mm: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3]}
    severity: {choice: [0.0, 0.0, 0.0, 0.0, 0.3, 1.0]}
    outer_race_bearing: {choice: [pinion_a, pinion_b, gear_a, gear_b]}
    inner_race_bearing: {choice: [pinion_a, pinion_b, gear_a, gear_b]}
    element_defect_bearing: {choice: [pinion_a, pinion_b, gear_a, gear_b]}
    gear_seed: {integers: [0, 9999]}
    bearing_seed: {integers: [0, 9999]}
    broken_tooth: {integers: [0, 57]}
    speed_rpm: {uniform: [1200, 1800]}
    load_torque_nm: {uniform: [15, 40]}
scenario: {kind: onset, onset_s: [5, 15]}
