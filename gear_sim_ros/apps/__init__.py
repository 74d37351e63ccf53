"""Applications on top of the physics, analysis and recording layers (no rclpy).

* :mod:`.analyze`  ``gear-sim analyze``: a recording into indicators, spectra, gaps;
* :mod:`.study`    the paper's study (Figures 1, 2, 4, 5, 6): ``gear-sim study``;
* :mod:`.sweeps`   ``gear-sim study --sweeps``: the claim map;
* :mod:`.claims`   the sweeps' claims, checked against their records;
* :mod:`.score`    ``gear-sim score``: detectors against a dataset's ground truth
  (:mod:`.score_report` computes its report's records);
* :mod:`.bench`    ``gear-sim bench``: the benchmarks (those of the ROS side start
  ``gear-sim`` processes, they import no rclpy here; :mod:`.bench_dataset` the
  dataset's);
* :mod:`.engine`   the map interface over Dask distributed that runs batches;
* :mod:`.reports`  the figures and reports of the above, from the records they return.

Labelled datasets (``gear-sim dataset``) are :mod:`gear_sim_ros.dataset`.

Modules are imported on demand (``from gear_sim_ros.apps import study``), so
that ``gear-sim analyze`` does not load the integrator.
"""

__all__ = ["analyze", "bench", "bench_dataset", "claims", "engine", "reports", "score",
           "score_report", "study", "sweeps"]
