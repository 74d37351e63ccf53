# Speed and load that do not hold still (docs: benchmark suites): ideal gears, a run-up
# in every case, a slow speed fluctuation and a random load, EHL friction, white noise;
# a broken tooth of graded severity appearing at a random time. 150 cases of 20 s.
# A healthy supplement of 640 cases of 20 s drawn the same way without the faults,
# scored as they are simulated and never stored, for the false alarms (with the stored
# evaluation split, 3.7 healthy h: no false alarm seen then
# bounds the rate below 1 per hour, the calibration's target).
# Version 4 adds it (the stored cases are version 3's).
#   gear-sim score --suite nonstationary
suite:
  name: nonstationary
  version: 4
  description: "ideal gears, a run-up in every case, speed fluctuation and random load, EHL friction, a broken tooth of 10 to 100 %, white noise 0 to 1 m/s^2"
  protocol: {channel: pinion_y, angle: exact}
  smoke: {duration_s: 6.0, random: {cases: 1}, scenario: {onset_s: [2, 4]},
          profile: {start_s: [0.5, 1.0], ramp_s: 2.0}}
  healthy: {seed: 1263, cases: 640, smoke_cases: 2}
seed: 263
duration_s: 20.0
settle_s: 0.5
channels: [pinion_x, pinion_y, pinion_z, gear_x, gear_y, gear_z, pinion_angle, gear_angle]
base: {friction_model: ehl, speed_rpm: 1200.0, speed_fluctuation_period_s: 4.0, load_noise_bandwidth_hz: 5.0}
grid: {severity: [0.0, 0.1, 0.3, 0.6, 1.0]}
random:
  cases: 30
  params:
    sensor_noise_ms2: {uniform: [0.0, 1.0]}
    broken_tooth: {integers: [0, 57]}
    speed_fluctuation_rpm: {uniform: [0.0, 100.0]}
    load_noise_nm: {uniform: [0.0, 2.0]}
scenario: {kind: onset, onset_s: [5, 15]}
profile: {start_s: [1, 3], to_rpm: [1800, 2400], ramp_s: 6.0}
