"""The 10-DOF helical gear model (no rclpy).

* :mod:`.geometry`   Table 1 and what follows from it;
* :mod:`.friction`   contact kinematics and the friction models (Xu et al. EHL);
* :mod:`.mesh`       contact-line length, mesh stiffness and friction tables;
* :mod:`.model`      parameters, operating condition, the parameter vector;
* :mod:`.kernel`     the compiled RK4 integrator and anti-alias filter;
* :mod:`.simulator`  :class:`GearboxSimulator`, blocks of samples;
* :mod:`.stream`     :class:`VibrationStream`, blocks with scheduled condition changes;
* :mod:`.fastpath`   the fast path: replaying the periodic steady state;
* :mod:`.load`       the random load fluctuation (seeded, band-limited).
"""

__all__ = ["errors", "friction", "geometry", "kernel", "load", "mesh", "model", "fastpath",
           "simulator", "stream"]
