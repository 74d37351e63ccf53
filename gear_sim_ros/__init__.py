"""gear_sim_ros: a physics-based virtual helical gearbox that speaks ROS 2.

Layers, lowest first (imports run downwards only; ``test/test_layers.py``):

* base: :mod:`.errors`, :mod:`.parameters` (the one parameter table),
  :mod:`.topics` (the one topic registry), :mod:`.table` (the stream's table
  convention), :mod:`.flow_window` (flow control's bookkeeping), :mod:`.stopping`,
  :mod:`.cli_parser`;
* :mod:`.physics` (model, integrator, fast path, stream of blocks),
  :mod:`.recording` (MCAP), :mod:`.analysis` (spectra, indicators, windowed monitor);
* :mod:`.config` (parameters and scenario files); :mod:`.apps` (analyze, study,
  sweeps, score, benchmarks, the engine) and :mod:`.dataset`;
* :mod:`.ros` (the nodes, thin shells), then :mod:`.cli` (``gear-sim``).

Only :mod:`.ros` imports rclpy.
"""

__version__ = "0.4.0"

__all__ = ["__version__", "analysis", "apps", "cli_parser", "config", "dataset", "errors",
           "flow_window", "parameters", "physics", "recording", "ros", "stopping", "table",
           "topics"]
