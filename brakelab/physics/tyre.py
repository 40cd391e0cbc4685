"""Tyre-road friction: slip (seed eq. 2.12), friction-vs-slip curves (Fig. 2.1), relaxation.

Surfaces are named parameter sets of the Burckhardt model (``tyre-friction.md``)::

    mu(s, V) = (c1 (1 - exp(-c2 s)) - c3 s) exp(-c4 V)

The road sets come from Burckhardt (1993) as tabulated in Kiencke & Nielsen, *Automotive
Control Systems*. The two Formula Student track sets for racing slicks are brakelab's own fits
(assumptions, stated in each entry): dry peaks at mu 1.8 (FENICE's ``mu_tr``) near 17 % slip and
keeps 85 % of the peak when locked; wet peaks at about 1.1.

Transient slip: the slip state ``kappa`` relaxes towards (V - omega r)/V with the relaxation
length ``sigma``; as the force saturates the carcass deflection u = F/k_x stops growing, so the
effective relaxation length is ``sigma`` times the secant-to-initial slope ratio. At standstill
the state integrates slip velocity (a carcass spring), so a held car neither creeps nor rolls
back by more than the tyre's deflection; a low-speed damper (below Vlow) settles it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.physics import plain
from brakelab.physics.plain import burckhardt_peak  # noqa: F401  (numba-free, for the analysis)


class Surface(NamedTuple):
    name: str
    c1: float
    c2: float
    c3: float
    c4_spm: float  # speed decay [s/m]
    description: str
    source: str


SURFACES: dict[str, Surface] = {
    s.name: s
    for s in (
        Surface("fs_dry", 1.872, 30.0, 0.35, 0.0, "Formula Student track, dry, racing slicks (peak 1.80)",
                "assumption: fitted to FENICE mu_tr = 1.8 (vehicle_data.m), locked 1.52"),
        Surface("fs_wet", 1.16, 30.0, 0.40, 0.0, "Formula Student track, wet, racing slicks (peak 1.09)",
                "assumption: wet track about 60 % of dry"),
        Surface("asphalt_dry", 1.2801, 23.99, 0.52, 0.0, "asphalt, dry (road tyre)", "Burckhardt 1993"),
        Surface("asphalt_wet", 0.857, 33.822, 0.347, 0.0, "asphalt, wet (road tyre)", "Burckhardt 1993 (check)"),
        Surface("concrete_dry", 1.1973, 25.168, 0.5373, 0.0, "concrete, dry (road tyre)", "Burckhardt 1993 (check)"),
        Surface("cobblestone_dry", 1.3713, 6.4565, 0.6691, 0.0, "cobblestones, dry", "Burckhardt 1993 (check)"),
        Surface("cobblestone_wet", 0.4004, 33.708, 0.1204, 0.0, "cobblestones, wet", "Burckhardt 1993 (check)"),
        Surface("snow", 0.1946, 94.129, 0.0646, 0.0, "snow", "Burckhardt 1993 (check)"),
        Surface("ice", 0.05, 306.39, 0.0, 0.0, "ice", "Burckhardt 1993 (check)"),
    )
}

SURFACE_ALIASES = {"dry": "fs_dry", "wet": "fs_wet"}


def resolve_surface(name: str) -> Surface:
    """Surface by name or alias (``dry``, ``wet``); unknown names get a suggestion."""
    key = SURFACE_ALIASES.get(name, name)
    if key not in SURFACES:
        choices = list(SURFACE_ALIASES) + list(SURFACES)
        raise BrakelabInputError(
            "unknown surface", field="surface", found=name,
            expected="one of " + ", ".join(choices), suggestion=did_you_mean(name, choices),
        )
    return SURFACES[key]


@njit(cache=True)
def burckhardt_mu(slip: float, c1: float, c2: float, c3: float, c4_spm: float, speed_mps: float) -> float:
    """Friction coefficient at |slip| (0..1) [-]: c1 (1 - e^(-c2 s)) - c3 s, times e^(-c4 V)."""
    s = min(abs(slip), 1.0)
    mu = c1 * (1.0 - math.exp(-c2 * s)) - c3 * s
    return mu * math.exp(-c4_spm * abs(speed_mps)) if c4_spm != 0.0 else mu


@njit(cache=True)
def initial_slope(c1: float, c2: float, c3: float) -> float:
    """dmu/ds at s = 0: c1 c2 - c3 [-]."""
    return c1 * c2 - c3


@njit(cache=True)
def peak_slip(c1: float, c2: float, c3: float) -> float:
    """Slip at the Burckhardt curve's peak, d mu/ds = 0: ln(c1 c2 / c3) / c2, within [0, 1] [-]."""
    if c3 <= 0.0:
        return 1.0
    if c1 * c2 <= c3:
        return 0.0
    return min(math.log(c1 * c2 / c3) / c2, 1.0)


@njit(cache=True)
def load_factor(fz_n: float, nominal_load_n: float, sensitivity: float) -> float:
    """Load sensitivity of friction: 1 - k (Fz/Fz0 - 1), kept within [0.5, 1.5] [-]."""
    f = 1.0 - sensitivity * (fz_n / nominal_load_n - 1.0)
    return min(max(f, 0.5), 1.5)


@njit(cache=True)
def steady_slip(speed_mps: float, omega_radps: float, radius_m: float, low_speed_mps: float) -> float:
    """Seed eq. 2.12, slip = (V - omega r)/V, with the denominator kept >= Vlow near standstill [-]."""
    return (speed_mps - omega_radps * radius_m) / max(abs(speed_mps), low_speed_mps)


# The relaxation length and the slip state's step are defined once, as plain float functions in
# brakelab.physics.plain (the analysis runs them without numba); the simulator compiles them.
relaxation_length = njit(cache=True)(plain.relaxation_length)
slip_state_step = njit(cache=True)(plain.slip_state_step)
# the analysis' slip state of a wheel over a log's samples, compiled for a process that has numba
# anyway (a campaign worker); brakelab.analysis.wheels chooses
slip_state_series = njit(cache=True)(plain.slip_state_series)


@njit(cache=True)
def tyre_force(slip: float, fz_n: float, mu_scale: float, c1: float, c2: float, c3: float,
               c4_spm: float, speed_mps: float) -> float:
    """Braking force at the contact patch, positive retarding, odd in slip [N]."""
    mu = burckhardt_mu(slip, c1, c2, c3, c4_spm, speed_mps) * mu_scale
    return math.copysign(mu * fz_n, slip) if slip != 0.0 else 0.0


@njit(cache=True)
def low_speed_damping(speed_mps: float, low_speed_mps: float, coefficient_nspm: float) -> float:
    """Damping coefficient of the tyre at standstill, fading out linearly up to Vlow [N s/m]."""
    w = 1.0 - abs(speed_mps) / low_speed_mps
    return coefficient_nspm * w if w > 0.0 else 0.0
