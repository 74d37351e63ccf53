"""Rolling-element bearings: their geometry, defect frequencies and localized defects.

**The bearings.** The model lumps each shaft's supports into one linear spring per
direction (paper, (9)-(14)). Behind them stand four physical bearings: ``pinion_a`` and
``pinion_b`` on the input shaft, ``gear_a`` and ``gear_b`` on the output shaft, bearing
``a`` at ``bearing_a_mm`` and ``b`` at ``bearing_b_mm`` from the gear's mid-plane, one
on each side. The model has no shaft tilt: a shaft translates as one, so both of its
bearings see the same displacement, and each is given the share of the lumped stiffness
that makes its static force the lever rule's (bearing ``a`` carries
F b / (a + b)). All four have one geometry (a deep-groove ball bearing, by default the
6205 of the Case Western Reserve University bearing data: 9 balls of 7.94 mm on a
39.04 mm pitch circle, contact angle 0, 25 mm bore).

**Defect frequencies** (inner race turning with the shaft at f_r, outer race fixed;
n elements of diameter d on the pitch diameter D, contact angle phi, g = d cos(phi) / D):
FTF = f_r (1 - g) / 2, BPFO = n FTF, BPFI = n (f_r - FTF), BSF = f_r D (1 - g^2) / (2 d).
A mean cage slip s slows the cage and the elements' spin by (1 - s): the events come at
BPFO (1 - s), n (f_r - FTF (1 - s)) and 2 BSF (1 - s) (an element defect meets the outer
and the inner race once each per spin).

**A localized defect** (after Sawalhi and Randall, "Simulating gear and bearing
interactions in the presence of faults", MSSP 22, 2008, part I: the defect as a loss of
an element's deflection as it passes): a groove of width w (in the rolling direction)
and depth on the outer race, the inner race or one rolling element of a chosen bearing.
Each rolling element in the load zone carries a linear spring k_e in its direction
e = (cos psi, sin psi) in the shaft's x-y plane; its deflection is the shaft's
displacement along e, u.e (compressed when positive). While an element rolls over the
defect, the mating surfaces' gap, x^2 / (2 R_x) with R_x the contact's relative radius
in the rolling direction (Hertz's parabolic approximation: 1/R_x = 2/d - 2/D_o at the
outer race, 2/d + 2/D_i at the inner), lets the element drop into it until it meets
the nearer edge: by h = min(depth, c^2 / (2 R_x)), c = w/2 - |a| the distance from
the element's contact to the nearer edge (a its position from the defect's centre).
The element's force falls from k_e u.e to k_e max(0, u.e - h): the defect adds the
force k_e min(u.e, h) e (u.e > 0) to the shaft, in the equations of motion
(:func:`~gear_sim_ros.physics.kernel.advance_ideal`), and takes it off the housing's.
Outside the load zone (u.e <= 0) it adds nothing: an inner-race or element defect is
modulated by the load zone as it turns. With a linear element spring and zero
clearance the lumped stiffness in the load direction is k_e n / 4 (the sum of
k_e cos^2 over the half of the elements in the zone, averaged over the cage's
position), so k_e = 4 k_share / n.

The events are jittered: the k-th event's position (in events) is T_k, with
T_{k+1} - T_k = 1 + sigma eps_k, eps_k standard normal (clipped at 4) from a generator
seeded by (bearing_seed, the defect's kind), so the intervals have zero mean error and
the standard deviation sigma (``bearing_jitter``, 1 % by default, Randall and Antoni
2011): the cyclostationarity that tells a bearing from a gear.

**Simplifications** (docs: the model, bearing faults): the element springs are linear
(no Hertzian exponent, no clearance: Q_max = 4 F_r / n against Stribeck's 4.37 for
point contact at zero clearance); the load zone is centred on the line of action (the
friction force, a few % of the mesh force along x, is left out of its direction); the
kinematics follow the nominal shaft rotation (the torsional vibration's deviation,
microradians, would move an event by far less than its jitter); the axial load is
carried by the lumped axial spring and does not change the contact angle (a
deep-groove bearing with clearance would take a contact angle of some degrees under
the helical thrust, moving the defect frequencies by under 1 %); the element's mass,
the cage and its defect, and the races' waviness are not modelled; one element at a
time meets a defect (its width is refused beyond half the element pitch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..faults import BEARING_FAULTS, FAULTS
from ..parameters import model_fields

#: the localized defects, in the order of their kernel slots (the catalogue's)
DEFECT_KINDS = BEARING_FAULTS
#: the centre of each shaft's load zone in its x-y plane [rad]: the mesh force pushes
#: the pinion to -y and the gear to +y (kernel._eom)
LOAD_DIRECTION = {"pinion": -math.pi / 2, "gear": math.pi / 2}
#: the jitter's normal draws are clipped here (in standard deviations), so that an
#: interval stays positive up to a jitter of 1 / (2 x 4)
JITTER_CLIP = 4.0
#: events drawn at a time (a fixed size: the draws do not depend on the block sizes)
CHUNK = 1024


@dataclass(frozen=True)
class BearingGeometry:
    """A rolling-element bearing's geometry (SI): n elements of diameter d on the pitch
    diameter D, the contact angle, the bore it sits on."""

    elements: int = 9
    element_diameter: float = 7.94e-3
    pitch_diameter: float = 39.04e-3
    contact_angle: float = 0.0
    bore: float = 25e-3

    def __post_init__(self) -> None:
        if not self.pitch_diameter > self.element_diameter > 0.0:
            raise ParameterError("model.bearing_element_diameter_mm",
                                 self.element_diameter * 1e3,
                                 f"must lie in (0, {self.pitch_diameter * 1e3:g}) (below the "
                                 "pitch diameter)")
        inner = self.pitch_diameter - self.element_diameter
        if not inner > self.bore:
            raise ParameterError("model.bearing_bore_mm", self.bore * 1e3,
                                 f"must be < {inner * 1e3:g} (the pitch diameter less an "
                                 "element's)")
        most = math.ceil(math.pi * self.pitch_diameter / self.element_diameter)
        if self.elements >= most:
            raise ParameterError("model.bearing_elements", self.elements,
                                 f"must be < {most} (the elements must fit on the pitch "
                                 "circle)")

    @classmethod
    def from_section(cls, model: dict) -> BearingGeometry:
        """From a parameters file's ``model`` section (its ``bearing_*`` keys, in their
        units, converted as the file's reader does; absent: the shipped 6205's)."""
        f = model_fields(model)
        d = cls()
        return cls(int(f.get("bearing_elements", d.elements)),
                   f.get("bearing_element_diameter", d.element_diameter),
                   f.get("bearing_pitch_diameter", d.pitch_diameter),
                   f.get("bearing_contact_angle", d.contact_angle),
                   f.get("bearing_bore", d.bore))

    def order_tuple(self) -> tuple[float, float, float, float]:
        """(FTF, BPFO, BPFI, BSF) per shaft revolution, without slip: the analysis's
        ``GearSpec.bearing_orders``."""
        o = self.orders()
        return o["ftf"], o["bpfo"], o["bpfi"], o["bsf"]

    @property
    def gamma(self) -> float:
        """d cos(phi) / D."""
        return self.element_diameter * math.cos(self.contact_angle) / self.pitch_diameter

    def orders(self, slip: float = 0.0) -> dict[str, float]:
        """FTF, BPFO, BPFI, BSF per shaft revolution, with a mean cage slip ``slip``."""
        g, n = self.gamma, self.elements
        ftf = 0.5 * (1.0 - g) * (1.0 - slip)
        return {"ftf": ftf, "bpfo": n * ftf, "bpfi": n * (1.0 - ftf),
                "bsf": self.pitch_diameter / (2 * self.element_diameter) * (1.0 - g * g)
                * (1.0 - slip)}

    def frequencies(self, shaft_hz: float, slip: float = 0.0) -> dict[str, float]:
        """FTF, BPFO, BPFI, BSF [Hz] at the shaft rate ``shaft_hz``."""
        return {k: v * shaft_hz for k, v in self.orders(slip).items()}

    @property
    def outer_radius(self) -> float:
        """Radius of the outer race's contact [m]."""
        return 0.5 * (self.pitch_diameter + self.element_diameter * math.cos(self.contact_angle))

    @property
    def inner_radius(self) -> float:
        """Radius of the inner race's contact [m]."""
        return 0.5 * (self.pitch_diameter - self.element_diameter * math.cos(self.contact_angle))

    def curvature(self, race: str) -> float:
        """1/R_x of an element's contact with the ``race`` ("outer", "inner") in the
        rolling direction [1/m]."""
        r = 0.5 * self.element_diameter
        return 1.0 / r - 1.0 / self.outer_radius if race == "outer" else \
            1.0 / r + 1.0 / self.inner_radius

    def event_arc(self, kind: str) -> float:
        """The rolling distance over the defect's surface between two events [m]: an
        element pitch on the race, half an element's circumference on an element."""
        if kind == "outer_race":
            return 2 * math.pi * self.outer_radius / self.elements
        if kind == "inner_race":
            return 2 * math.pi * self.inner_radius / self.elements
        return 0.5 * math.pi * self.element_diameter


def shaft_of(bearing: str) -> str:
    """The shaft a bearing sits on: "pinion" or "gear"."""
    return bearing.partition("_")[0]


def load_share(bearing: str, a: float, b: float) -> float:
    """The share of its shaft's lumped stiffness (and static load) the bearing takes: the
    lever rule for bearings at ``a`` and ``b`` from the gear's plane."""
    return b / (a + b) if bearing.endswith("_a") else a / (a + b)


#: each defect kind's prefix among the condition's fields (its width is FAULTS[kind]),
#: and its characteristic frequency among the bearing's orders
FIELD_PREFIX = {"outer_race": "outer_race", "inner_race": "inner_race",
                "rolling_element": "element_defect"}
ORDER_OF = {"outer_race": "bpfo", "inner_race": "bpfi", "rolling_element": "bsf"}


def check_defects(defects: list[BearingDefect], geom: BearingGeometry) -> None:
    """ParameterError for a defect its bearing cannot take (:meth:`BearingDefect.check_for`):
    the simulator's and a dataset spec's check."""
    for d in defects:
        d.check_for(geom)


def condition_defects(cond: Any) -> list[BearingDefect]:
    """The localized defects of a :class:`~.model.Condition` (width > 0), in
    :data:`DEFECT_KINDS`' order."""
    out = []
    for kind in DEFECT_KINDS:
        f = FIELD_PREFIX[kind]
        width = getattr(cond, f"{f}_width")
        if width > 0.0:
            out.append(BearingDefect(kind, getattr(cond, f"{f}_bearing"), width,
                                     getattr(cond, f"{f}_depth"),
                                     cond.outer_race_angle if kind == "outer_race" else 0.0))
    return out


@dataclass(frozen=True)
class BearingDefect:
    """One localized defect (SI): its kind, bearing, width, depth; ``angle`` the
    defect's position from the load zone's centre (an outer race's; an inner race's and
    an element's at the start)."""

    kind: str
    bearing: str
    width: float
    depth: float
    angle: float = 0.0

    def check_for(self, geom: BearingGeometry) -> None:
        """Refuse a width beyond half the element pitch (one element at a time)."""
        name = FAULTS[self.kind]
        limit = 0.5 * geom.event_arc(self.kind) if self.kind != "rolling_element" else \
            0.5 * math.pi * geom.pitch_diameter / geom.elements
        if self.width > limit:
            raise ParameterError(name, float(f"{self.width * 1e3:.12g}"),
                                 f"must be <= {math.floor(limit * 1e5) / 100:g} (half the "
                                 "element pitch: one element at a time meets the defect)")

    def events_per_turn(self, geom: BearingGeometry, slip: float) -> float:
        """Impacts per revolution of the bearing's shaft: BPFO, BPFI or 2 BSF per f_r."""
        f = geom.orders(slip)[ORDER_OF[self.kind]]
        return 2.0 * f if self.kind == "rolling_element" else f


#: the ground truth's column of each defect's frequency (:func:`defect_hz`)
DEFECT_HZ_COLUMNS = {k: f"{p}_hz" for k, p in FIELD_PREFIX.items()}


def defect_hz(defects: list[BearingDefect], geom: BearingGeometry, pinion_hz: float,
              ratio: float, slip: float) -> dict[str, float]:
    """Each defect kind's characteristic frequency [Hz] at the pinion's rate
    ``pinion_hz`` (the gear's: ``ratio`` times it) with the mean slip: BPFO, BPFI and BSF
    (an element defect's impacts come at twice it) of its bearing; NaN when absent."""
    out = dict.fromkeys(DEFECT_HZ_COLUMNS.values(), math.nan)
    for d in defects:
        fr = pinion_hz * (ratio if shaft_of(d.bearing) == "gear" else 1.0)
        out[DEFECT_HZ_COLUMNS[d.kind]] = geom.frequencies(fr, slip)[ORDER_OF[d.kind]]
    return out


class DefectTrack:
    """One defect's events: their jittered positions and where each row's element is.

    ``rows(turns)`` takes the nominal turns of the defect's shaft at each row (rising)
    and gives the element's direction (e_x, e_y) and the drop h [m] (0: no element on
    the defect). The event count is p = events per turn x turns + offset; a change of
    slip keeps p continuous (:meth:`retune`)."""

    def __init__(self, defect: BearingDefect, geom: BearingGeometry, jitter: float,
                 slip: float, seed: int, turns_now: float):
        self.defect, self.geom = defect, geom
        self.jitter, self.seed = float(jitter), int(seed)
        self._rng = np.random.default_rng([int(seed), DEFECT_KINDS.index(defect.kind)])
        self.per_turn = defect.events_per_turn(geom, slip)
        self.offset = -self.per_turn * turns_now
        self._slip = slip
        #: the cage's angle [turns] is ftf x turns + this (kept continuous over a change
        #: of slip); an element defect's orbit
        self._cage_offset = 0.0
        # events at -1.5, -0.5, then 0.5 + jittered intervals: the first one half an
        # interval after the defect appears
        self._T = np.array([-1.5, -0.5, 0.5])
        self._k0 = -2                     # the global index of _T[0]

    def retune(self, defect: BearingDefect, slip: float, turns_now: float) -> None:
        """A new width, depth or slip from ``turns_now`` on, the events continuous."""
        self.defect = defect
        per_turn = defect.events_per_turn(self.geom, slip)
        if per_turn != self.per_turn:
            p_now = self.per_turn * turns_now + self.offset
            self.per_turn = per_turn
            self.offset = p_now - per_turn * turns_now
        old, new = self.geom.orders(self._slip)["ftf"], self.geom.orders(slip)["ftf"]
        self._cage_offset += (old - new) * turns_now
        self._slip = slip

    def _extend(self, p_max: float) -> None:
        while self._T[-1] < p_max + 2.0:
            eps = np.clip(self._rng.standard_normal(CHUNK), -JITTER_CLIP, JITTER_CLIP)
            steps = 1.0 + self.jitter * eps
            self._T = np.concatenate([self._T, np.cumsum(np.concatenate(
                [self._T[-1:], steps]))[1:]])

    def _prune(self, p_min: float) -> None:
        cut = int(np.searchsorted(self._T, p_min - 2.0)) - 1
        if cut > 0:
            self._T = self._T[cut:]
            self._k0 += cut

    def event_positions(self) -> np.ndarray:
        """The events held now (their positions in events; for the tests)."""
        return self._T.copy()

    def rows(self, turns: np.ndarray) -> np.ndarray:
        """(len(turns), 3): e_x, e_y, h at each row."""
        d, g = self.defect, self.geom
        p = self.per_turn * turns + self.offset
        self._prune(float(p[0]))
        self._extend(float(p[-1]))
        T = self._T
        i = np.searchsorted(T, p, side="right")       # T[i-1] <= p < T[i]
        left, right = p - T[i - 1], T[i] - p
        near = left <= right
        a = np.where(near, left, -right) * g.event_arc(d.kind)
        k = np.where(near, i - 1, i) + self._k0      # the event's global index
        if d.kind == "outer_race":
            curv = np.full(p.shape, g.curvature("outer"))
        elif d.kind == "inner_race":
            curv = np.full(p.shape, g.curvature("inner"))
        else:       # an element's defect meets the outer race, then the inner
            curv = np.where(k % 2 == 0, g.curvature("outer"), g.curvature("inner"))
        c = np.maximum(0.5 * d.width - np.abs(a), 0.0)
        h = np.minimum(d.depth, 0.5 * c * c * curv)
        psi = LOAD_DIRECTION[shaft_of(d.bearing)] + d.angle
        if d.kind == "inner_race":
            psi = psi + 2 * math.pi * turns
        elif d.kind == "rolling_element":
            psi = psi + 2 * math.pi * (g.orders(self._slip)["ftf"] * turns + self._cage_offset)
        out = np.empty((p.size, 3))
        out[:, 0] = np.cos(psi)
        out[:, 1] = np.sin(psi)
        out[:, 2] = h
        return out


class BearingDefects:
    """The simulator's bearing defects: their tracks, their kernel slots (``P``) and the
    rows of the kernel's ``brg`` input for each call.

    The nominal turns of both shafts are carried from the moment a defect appears (then
    from the kernel's nominal angles within their turn) by the kernel's own increments,
    summed in order, so the rows do not depend on how the samples are split into calls.
    """

    def __init__(self, geom: BearingGeometry, ratio: float, a: float, b: float,
                 stiffness_y: dict[str, float]):
        self.geom, self.ratio, self.a, self.b = geom, float(ratio), float(a), float(b)
        self.stiffness_y = stiffness_y
        self.tracks: dict[str, DefectTrack] = {}
        self.turns = {"pinion": 0.0, "gear": 0.0}
        self._key: tuple = ()

    @property
    def active(self) -> bool:
        """A defect is present (the kernel gets rows)."""
        return bool(self.tracks)

    def element_stiffness(self, bearing: str) -> float:
        """k_e = 4 k_share / n [N/m] (see the module's text)."""
        k = self.stiffness_y[shaft_of(bearing)] * load_share(bearing, self.a, self.b)
        return 4.0 * k / self.geom.elements

    def configure(self, defects: list[BearingDefect], jitter: float, slip: float, seed: int,
                  angles: tuple[float, float]) -> None:
        """Take the condition's defects from now on. ``angles``: the kernel's nominal
        pinion and gear angles in turns now (the shafts' turns when a defect appears).
        A defect on the same bearing with the same jitter and seed keeps its events."""
        if not self.tracks:
            self.turns = {"pinion": float(angles[0]), "gear": float(angles[1])}
        old = self.tracks
        self.tracks = {}
        for d in defects:
            t = old.get(d.kind)
            now = self.turns[shaft_of(d.bearing)]
            if t is not None and t.defect.bearing == d.bearing and t.jitter == jitter and \
                    t.seed == seed:
                t.retune(d, slip, now)
            else:
                t = DefectTrack(d, self.geom, jitter, slip, seed, now)
            self.tracks[d.kind] = t

    def install(self, P: np.ndarray, defects: list[BearingDefect],
                slots: tuple[int, int]) -> None:
        """Write each defect's shaft (0 pinion, 1 gear) and k_e into ``P`` at
        ``slots`` (the kernel's P_BSH0 and P_BKE0), in the order :meth:`configure` takes
        them."""
        for j, d in enumerate(defects):
            P[slots[0] + j] = 0.0 if shaft_of(d.bearing) == "pinion" else 1.0
            P[slots[1] + j] = self.element_stiffness(d.bearing)

    def schedule(self, n: int, substeps: int, h: float, omega0: float,
                 alpha: float) -> np.ndarray:
        """The kernel's ``brg`` rows for ``n`` samples from now: (2 n substeps + 1,
        3 per defect), at every RK4 stage's time (substep starts and middles), and the
        shafts' turns carried to the end of the call."""
        m = n * substeps
        if m == 0 or not self.tracks:
            return np.zeros((1, 0))
        omega = np.cumsum(np.concatenate([[omega0], np.full(m - 1, alpha * h)]))
        inv = 1.0 / (2 * math.pi)
        dfrac = (omega * h + alpha * (0.5 * h * h)) * inv
        dhalf = (omega * (0.5 * h) + alpha * (0.125 * h * h)) * inv
        rows = {}
        for shaft, r in (("pinion", 1.0), ("gear", self.ratio)):
            t = np.cumsum(np.concatenate([[self.turns[shaft]], dfrac * r]))
            at = np.empty(2 * m + 1)
            at[0::2] = t
            at[1::2] = t[:-1] + dhalf * r
            rows[shaft] = at
            self.turns[shaft] = float(t[-1])
        out = np.empty((2 * m + 1, 3 * len(self.tracks)))
        for j, tr in enumerate(self.tracks.values()):
            out[:, 3 * j:3 * j + 3] = tr.rows(rows[shaft_of(tr.defect.bearing)])
        return out
