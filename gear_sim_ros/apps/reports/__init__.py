"""Figures and written reports of the applications, drawn from the records they compute.

* :mod:`.analyze`  ``gear-sim analyze``'s spectrum, spectrogram and trends;
* :mod:`.study`    the paper's Figures 1, 2, 4, 5, 6;
* :mod:`.sweeps`   the sweeps' figures and the claim map's;
* :mod:`.score`    the scores' figures and their markdown table.

matplotlib is imported inside the drawing functions (headless, ``Agg``).
"""

__all__ = ["analyze", "score", "study", "sweeps"]
