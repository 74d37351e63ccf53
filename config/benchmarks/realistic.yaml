# Real gears measured as a test rig measures them (docs: benchmark suites): ISO 1328
# grade 6 pairs (an individual per case), the housing accelerometers of the shipped
# sensor chain (its noise floor, electrical tones, DAQ) with the tacho, EHL friction,
# a random load; a broken tooth of graded severity and shape, a root crack of 0.5 to
# 1.5 mm, a spall of 1 or 2 mm, 10 or 20 % pitting on one or two teeth and the flanks'
# wear of 2 to 10 um, each drawn on its own (so some cases have several), appearing at a
# random time. Scored on housing_output_y with the angle from the tacho. 150 cases of 20 s.
# The broken, cracked, spalled and pitted teeth are drawn from four disjoint ranges (a
# spall or pits on the broken or cracked tooth are refused: their losses would overlap).
# Version 5 draws the crack (the load-sharing mesh takes it on real gears).
# A healthy supplement of 640 cases of 20 s drawn the same way without the faults,
# scored as they are simulated and never stored, for the false alarms (with the stored
# evaluation split, 3.7 healthy h: no false alarm seen then
# bounds the rate below 1 per hour, the calibration's target).
# Version 6 adds it (the stored cases are version 5's).
#   gear-sim score --suite realistic
suite:
  name: realistic
  version: 6
  description: "grade 6 gears (an individual per case), housing accelerometers and tacho, EHL friction, random load; a broken tooth of 10 to 100 % in three shapes, a root crack of 0.5 to 1.5 mm, a spall of 1 or 2 mm, 10 or 20 % pitting and wear of 2 to 10 um, each drawn on its own"
  protocol: {channel: housing_output_y, angle: tacho}
  smoke: {duration_s: 6.0, random: {cases: 8}, scenario: {onset_s: [2, 4]}}
  healthy: {seed: 1262, cases: 640, smoke_cases: 2}
seed: 262
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle,
           housing_input_y, housing_output_y, housing_output_z, tacho]
base: {accuracy_grade: "6", friction_model: ehl, load_noise_nm: 0.5, load_noise_bandwidth_hz: 5.0}
# a breakage in 1 case of 3 (10, 30, 60, 100 %), wear in 1 of 4 (2, 5, 10 um), a crack
# (0.5, 1, 1.5 mm, over the whole face at 45 degrees) in 1 of 8, a spall (1, 2 mm) and
# pitting (10, 20 % of one or two teeth's flanks) each in 1 of 6: about 3 cases in 10
# healthy (version 5's first design, version 4's shares with a crack in 1 of 6, drew 23
# healthy cases of 150, fewer than the fifth the suites keep)
random:
  cases: 150
  params:
    severity: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.3, 0.6, 1.0]}
    wear_depth_um: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 5.0, 10.0]}
    spall_length_mm: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0]}
    pitting_level: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.2]}
    crack_depth_mm: {choice: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                              0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.5]}
    gear_seed: {integers: [0, 9999]}
    broken_tooth: {integers: [0, 20]}
    crack_tooth: {integers: [21, 28]}
    spall_tooth: {integers: [29, 43]}
    pitting_tooth: {integers: [44, 56]}
    pitting_teeth: {choice: [1, 2]}
    pitting_seed: {integers: [0, 9999]}
    breakage_shape: {choice: [entering, tip, uniform]}
    speed_rpm: {uniform: [1200, 1800]}
    load_torque_nm: {uniform: [15, 40]}
scenario: {kind: onset, onset_s: [5, 15]}
