"""The table of docs/model/real-gears.md: healthy ideal and real gears side by side.

Run from the project root: ``python docs/real_gears_table.py`` (about 2 minutes on a
2-core VM). Each row is two hunting periods (94 pinion revolutions) after 0.5 s of the
shipped condition (1500 rpm, 20 N m, EHL, healthy), on channel pinion_y.
"""

from __future__ import annotations

import numpy as np

from gear_sim_ros.analysis.indicators import tsa, tsa_metrics
from gear_sim_ros.analysis.spectrum import line_amplitudes
from gear_sim_ros.config.files import load_config
from gear_sim_ros.physics.deviations import hunting_turns
from gear_sim_ros.physics.simulator import GearboxSimulator

CASES = [("ideal", 0), ("6", 0), ("6", 1), ("6", 2), ("6", 3), ("9", 0)]


def main() -> None:
    cfg = load_config()
    p, fs = cfg.params, cfg.params.sample_rate
    g = p.geometry
    print("| gears | mesh line [m/s²] | f_m ± f_pinion / mesh | f_m ± f_gear / mesh | FM4 | "
          "RMS [m/s²] | contact_loss (mean) | samples separated |")
    print("|---|---|---|---|---|---|---|---|")
    for grade, seed in CASES:
        sim = GearboxSimulator(p.with_(accuracy_grade=grade, gear_seed=seed),
                               cfg.condition.with_(severity=0.0))
        sim.advance(int(0.5 * fs))
        per_rev = int(round(fs / sim.shaft_frequency))
        n = 2 * hunting_turns(g) * per_rev
        b = sim.advance(n)
        fp = sim.shaft_frequency
        fg, fm = fp * g.ratio, g.teeth_pinion * fp
        y = b.column("pinion_y")
        a = line_amplitudes(y[None, -n // 2:], fs, np.array([fm, fm - fp, fm + fp, fm - fg,
                                                             fm + fg]))[0]
        m = tsa_metrics(tsa(y, b.column("pinion_angle"))[0], g.teeth_pinion)
        name = "ideal" if grade == "ideal" else f"grade {grade}, seed {seed}"
        print(f"| {name} | {a[0]:.3f} | {a[1] / a[0]:.2g}, {a[2] / a[0]:.2g} | "
              f"{a[3] / a[0]:.2g}, {a[4] / a[0]:.2g} | {float(m['fm4']):.2f} | {y.std():.2f} | "
              f"{b.column('contact_loss').mean():.2f} | {sim.separation_samples} |")


if __name__ == "__main__":
    main()
