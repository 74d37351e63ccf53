# The paper's conditions (docs: benchmark suites): ideal gears, 1500 rpm, 20 N m, the
# three friction models, a broken tooth of graded severity that appears at a random time,
# white sensor noise drawn per case. 150 cases of 20 s: 30 healthy, 120 faulty; and a
# healthy supplement of 642 cases of 20 s drawn the same way without the fault, scored as
# they are simulated and never stored, for the false alarms (with the stored evaluation
# split, 3.7 healthy h: no false alarm seen then bounds the rate below 1 per hour, the
# calibration's target).
# Version 4 adds the supplement (the stored cases are version 3's).
#   gear-sim score --suite paper
suite:
  name: paper
  version: 4
  description: "ideal gears at the paper's operating point, friction none/coulomb/ehl, a broken tooth (entering) of 10 to 50 %, white noise 0 to 1 m/s^2"
  protocol: {channel: pinion_y, angle: exact}
  smoke: {duration_s: 6.0, random: {cases: 1}, scenario: {onset_s: [2, 4]}}
  healthy: {seed: 1261, cases: 642, smoke_cases: 3}
seed: 261
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle]
grid: {friction_model: [none, coulomb, ehl], severity: [0.0, 0.1, 0.2, 0.3, 0.5]}
random:
  cases: 10
  params:
    sensor_noise_ms2: {uniform: [0.0, 1.0]}
    broken_tooth: {integers: [0, 57]}
scenario: {kind: onset, onset_s: [5, 15]}
