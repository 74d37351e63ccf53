"""Helical gear pair geometry (paper, Table 1) and the quantities derived from it.

All lengths in metres and angles in radians inside; the constructor
:meth:`GearGeometry.from_table` takes the engineering units of Table 1
(mm, degrees) and converts them once.

The plane of action is laid flat as a rectangle: ``x`` runs along the line of
action (transverse plane) from the start of the path of contact A, over the
length ``path_length = eps_alpha * p_bt``; ``y`` runs across the face width
``b``. A contact line is a straight segment inclined at the base helix angle
``beta_b`` to the axial direction, so it spans ``b * tan(beta_b)`` in ``x``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError
from ..parameters import GEOMETRY


@dataclass(frozen=True)
class GearGeometry:
    """Geometry of a helical pair; the pinion (1) drives the gear (2).

    Parameters are SI. ``eps_alpha`` is taken as given (Table 1 gives 1.652;
    standard full-depth addenda would give about 1.49), and the path of
    contact is placed about the pitch point in the proportion that standard
    addenda give to approach and recess.
    """

    teeth_pinion: int
    teeth_gear: int
    normal_module: float          # m
    normal_pressure_angle: float  # rad
    helix_angle: float            # rad, at the pitch circle
    face_width: float             # m
    eps_alpha: float              # transverse contact ratio
    mass_pinion: float            # kg
    mass_gear: float              # kg
    # derived, filled in __post_init__
    transverse_pressure_angle: float = field(init=False)
    base_helix_angle: float = field(init=False)
    pitch_radius_pinion: float = field(init=False)
    pitch_radius_gear: float = field(init=False)
    base_radius_pinion: float = field(init=False)
    base_radius_gear: float = field(init=False)
    base_pitch: float = field(init=False)           # transverse, p_bt
    eps_beta: float = field(init=False)
    path_length: float = field(init=False)          # eps_alpha * p_bt
    line_span: float = field(init=False)            # b tan(beta_b), x-extent of a line
    rho1_start: float = field(init=False)           # T1 -> A along the line of action
    line_of_action_length: float = field(init=False)  # T1T2

    def __post_init__(self) -> None:
        s = object.__setattr__

        for spec in GEOMETRY:       # ranges and messages from the one parameter table
            s(self, spec.field, spec.check_si(getattr(self, spec.field)))

        z1, z2, mn = self.teeth_pinion, self.teeth_gear, self.normal_module
        beta = self.helix_angle
        at = math.atan(math.tan(self.normal_pressure_angle) / math.cos(beta))
        bb = math.atan(math.tan(beta) * math.cos(at))
        r1 = mn * z1 / (2 * math.cos(beta))
        r2 = mn * z2 / (2 * math.cos(beta))
        rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
        pbt = 2 * math.pi * rb1 / z1
        s(self, "transverse_pressure_angle", at)
        s(self, "base_helix_angle", bb)
        s(self, "pitch_radius_pinion", r1)
        s(self, "pitch_radius_gear", r2)
        s(self, "base_radius_pinion", rb1)
        s(self, "base_radius_gear", rb2)
        s(self, "base_pitch", pbt)
        s(self, "eps_beta", self.face_width * math.sin(beta) / (math.pi * mn))
        s(self, "path_length", self.eps_alpha * pbt)
        s(self, "line_span", self.face_width * math.tan(bb))
        t1t2 = (rb1 + rb2) * math.tan(at)
        s(self, "line_of_action_length", t1t2)
        # Standard addenda (h_a = m_n): the gear tip starts contact (approach),
        # the pinion tip ends it (recess). Scale both to the given eps_alpha.
        g_app = math.sqrt((r2 + mn) ** 2 - rb2 ** 2) - rb2 * math.tan(at)
        g_rec = math.sqrt((r1 + mn) ** 2 - rb1 ** 2) - rb1 * math.tan(at)
        scale = self.path_length / (g_app + g_rec)
        rho1_a = rb1 * math.tan(at) - g_app * scale
        s(self, "rho1_start", rho1_a)
        if rho1_a <= 0 or rho1_a + self.path_length >= t1t2:
            raise ParameterError(
                "eps_alpha", self.eps_alpha,
                "the path of contact would leave the line of action T1T2 "
                f"({t1t2 * 1e3:.3f} mm); choose a smaller contact ratio")

    @classmethod
    def from_table(cls, *, teeth_pinion: int, teeth_gear: int, normal_module_mm: float,
                   normal_pressure_angle_deg: float, helix_angle_deg: float,
                   face_width_mm: float, eps_alpha: float, mass_pinion_kg: float,
                   mass_gear_kg: float) -> GearGeometry:
        """Build from Table 1 units (mm, degrees, kg): the ``geometry.*`` parameters."""
        given = dict(teeth_pinion=teeth_pinion, teeth_gear=teeth_gear,
                     normal_module_mm=normal_module_mm,
                     normal_pressure_angle_deg=normal_pressure_angle_deg,
                     helix_angle_deg=helix_angle_deg, face_width_mm=face_width_mm,
                     eps_alpha=eps_alpha, mass_pinion_kg=mass_pinion_kg,
                     mass_gear_kg=mass_gear_kg)
        kw: dict[str, Any] = {}
        for spec in GEOMETRY:
            v = spec.check(given[spec.short])      # the message names the file's unit
            kw[spec.field] = v * spec.si if spec.type is float else v
        return cls(**kw)

    # --- quantities used by the model -------------------------------------------
    @property
    def ratio(self) -> float:
        """Gear speed over pinion speed, z1/z2 (> 1 here: the box speeds up)."""
        return self.teeth_pinion / self.teeth_gear

    @property
    def mean_contact_length(self) -> float:
        """Mean total contact-line length, b * eps_alpha / cos(beta_b)."""
        return self.face_width * self.eps_alpha / math.cos(self.base_helix_angle)

    @property
    def pitch_point_x(self) -> float:
        """Position of the pitch point on the path of contact, from A."""
        return self.base_radius_pinion * math.tan(self.transverse_pressure_angle) - self.rho1_start

    def inertia_pinion(self) -> float:
        """Solid-disc polar inertia on the pitch radius, kg m^2."""
        return 0.5 * self.mass_pinion * self.pitch_radius_pinion ** 2

    def inertia_gear(self) -> float:
        """Solid-disc polar inertia on the pitch radius, kg m^2."""
        return 0.5 * self.mass_gear * self.pitch_radius_gear ** 2

    def summary(self) -> dict:
        """Derived quantities in engineering units, for reports and the study table."""
        return {
            "transverse_pressure_angle_deg": math.degrees(self.transverse_pressure_angle),
            "base_helix_angle_deg": math.degrees(self.base_helix_angle),
            "base_radius_pinion_mm": self.base_radius_pinion * 1e3,
            "base_radius_gear_mm": self.base_radius_gear * 1e3,
            "base_pitch_mm": self.base_pitch * 1e3,
            "eps_alpha": self.eps_alpha,
            "eps_beta": self.eps_beta,
            "mean_contact_length_mm": self.mean_contact_length * 1e3,
            "pitch_point_from_start_mm": self.pitch_point_x * 1e3,
        }
