# Run-up with torque ripple (times in simulated seconds; docs: non-stationary operation):
#   gear-sim pipeline --ros-args -p duration_s:=20.0 -p scenario_file:=config/runup_scenario.yaml \
#       -p output:=runup.mcap -p overwrite:=true && gear-sim analyze runup.mcap --out runup_report
# A piecewise-linear profile: from the configured 1500 rpm down to 1000 rpm in 1 s, a
# dwell, then up to 3000 rpm over 16 s (125 rpm/s, a gentle drive-limited run-up;
# the drive's feed-forward carries its 0.1 N m of acceleration torque), a dwell.
# 1000 rpm: a 1 s analysis window holds 10 turns of the slower shaft from 600 rpm up.
# Load ripple 4 N m at twice per output revolution: 20 % of the 20 N m brake torque,
# a misaligned brake coupling. Sensor noise as in the demo (30 dB below pinion_y at
# 1500 rpm).
scenario:
  - {time: 0.0, speed_rpm: 1000.0, speed_ramp_s: 1.0, load_ripple_nm: 4.0, load_ripple_order: 2.0, sensor_noise_ms2: 0.07}
  - {time: 2.0, speed_rpm: 3000.0, speed_ramp_s: 16.0}
