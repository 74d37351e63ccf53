# Demo scenario: a tooth breaks in two stages (times in simulated seconds).
# Used by the README's quick start: gear-sim pipeline ... -p scenario_file:=config/demo_scenario.yaml
scenario:
  - {time: 0.0,  severity: 0.0}
  - {time: 10.0, severity: 0.5}
  - {time: 20.0, severity: 1.0}
