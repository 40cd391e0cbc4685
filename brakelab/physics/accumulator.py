"""Accumulator: one-RC equivalent-circuit cell model scaled to the pack (series x parallel).

Cell model (current ``i`` [A] positive = discharge, parameters tabulated against SOC)::

    v_terminal = OCV(SOC) - R0 i - v1                      (R0 = R0_charge when i < 0)
    dv1/dt     = -v1 / tau1 + i / C1,   C1 = tau1 / R1
    dSOC/dt    = -i / (3600 Q)                              (Q = cell capacity [Ah])

The pack of ``Ns`` cells in series and ``Np`` in parallel carries ``I = Np i`` at
``V = Ns v_terminal`` (identical cells, no imbalance). A step of length ``dt`` holds the
current constant (zero-order hold) and the parameters at their values at the step start;
v1 and SOC are then integrated exactly over the step.

The hot functions are ``numba.njit`` pure functions of floats and 1-D float64 arrays, for the
simulation engine. :class:`PackParams` and :func:`simulate_pack` are the Python layer on top.
Tables: ``shared/data/fenice/ecm_batt_new_1s1p_1RC_*.csv`` (Samsung INR21700-40T).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from brakelab.errors import BrakelabInputError
from brakelab.vehicle.model import Accumulator

SECONDS_PER_HOUR = 3600.0


@numba.njit(cache=True)
def lookup(soc, soc_tab, val_tab):
    """Linear interpolation of ``val_tab`` against ``soc_tab`` (increasing), clamped at the ends."""
    n = soc_tab.shape[0]
    if soc <= soc_tab[0]:
        return val_tab[0]
    if soc >= soc_tab[n - 1]:
        return val_tab[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if soc_tab[mid] <= soc:
            lo = mid
        else:
            hi = mid
    w = (soc - soc_tab[lo]) / (soc_tab[hi] - soc_tab[lo])
    return val_tab[lo] + w * (val_tab[hi] - val_tab[lo])


@numba.njit(cache=True)
def cell_parameters(soc, current_cell_a, soc_tab, ocv_tab, r0c_tab, r0d_tab, r1_tab, tau_tab):
    """Cell (OCV [V], R0 [ohm], R1 [ohm], tau1 [s]) at ``soc``; R0 charge when current < 0."""
    ocv_v = lookup(soc, soc_tab, ocv_tab)
    if current_cell_a < 0.0:
        r0_ohm = lookup(soc, soc_tab, r0c_tab)
    else:
        r0_ohm = lookup(soc, soc_tab, r0d_tab)
    r1_ohm = lookup(soc, soc_tab, r1_tab)
    tau1_s = lookup(soc, soc_tab, tau_tab)
    return ocv_v, r0_ohm, r1_ohm, tau1_s


@numba.njit(cache=True)
def rc_step(v1_v, current_cell_a, r1_ohm, tau1_s, dt_s):
    """Exact zero-order-hold step of dv1/dt = -v1/tau1 + i/C1 (C1 = tau1/R1) [V].

    v1(t + dt) = a v1(t) + (1 - a) R1 i, a = exp(-dt / tau1).
    """
    a = math.exp(-dt_s / tau1_s)
    return a * v1_v + (1.0 - a) * r1_ohm * current_cell_a


@numba.njit(cache=True)
def pack_terminal_voltage(ocv_v, v1_v, r0_ohm, current_cell_a, cells_series):
    """Pack terminal voltage Ns (OCV - R0 i - v1) [V]."""
    return cells_series * (ocv_v - r0_ohm * current_cell_a - v1_v)


@numba.njit(cache=True)
def soc_step(soc, current_cell_a, capacity_ah, dt_s):
    """Coulomb counting: SOC - i dt / (3600 Q) [-]. Not clamped (the tables clamp instead)."""
    return soc - current_cell_a * dt_s / (SECONDS_PER_HOUR * capacity_ah)


@numba.njit(cache=True)
def max_charge_current_pack(
    soc, v1_v, ocv_v, r0_ohm, cells_series, cells_parallel, cell_max_v, cell_charge_limit_a, taper_start_soc
):
    """Largest charging current the pack accepts now [A], positive = charging allowed.

    Smallest of: ``Np`` times the cell charge limit; the current that holds the cell terminal
    voltage OCV + R0 i_c - v1 at ``cell_max_v`` (``r0_ohm`` should be the charge R0); the cell
    limit tapered linearly from full at ``taper_start_soc`` to zero at SOC 1. ``cells_series``
    is not needed at cell level; it is kept so that every pack function takes the same layout.
    """
    voltage_limit_a = (cell_max_v - ocv_v + v1_v) / r0_ohm
    if taper_start_soc < 1.0:
        taper = (1.0 - soc) / (1.0 - taper_start_soc)
    else:
        taper = 1.0 if soc < 1.0 else 0.0
    taper = min(max(taper, 0.0), 1.0)
    cell_a = min(cell_charge_limit_a, voltage_limit_a, taper * cell_charge_limit_a)
    return cells_parallel * max(cell_a, 0.0)


@numba.njit(cache=True)
def ocv_integral(soc_a, soc_b, soc_tab, ocv_tab):
    """Integral of OCV(s) ds from ``soc_a`` to ``soc_b`` for the clamped piecewise-linear table [V]."""
    sign = 1.0
    lo_s = soc_a
    hi_s = soc_b
    if soc_b < soc_a:
        sign = -1.0
        lo_s = soc_b
        hi_s = soc_a
    n = soc_tab.shape[0]
    total = 0.0
    # below the table: constant first value
    if lo_s < soc_tab[0]:
        total += ocv_tab[0] * (min(hi_s, soc_tab[0]) - lo_s)
    # above the table: constant last value
    if hi_s > soc_tab[n - 1]:
        total += ocv_tab[n - 1] * (hi_s - max(lo_s, soc_tab[n - 1]))
    for k in range(n - 1):
        a = max(lo_s, soc_tab[k])
        b = min(hi_s, soc_tab[k + 1])
        if b > a:
            total += 0.5 * (lookup(a, soc_tab, ocv_tab) + lookup(b, soc_tab, ocv_tab)) * (b - a)
    return sign * total


@numba.njit(cache=True)
def pack_energy_terms(
    soc, v1_v, current_cell_a, dt_s, r0_ohm, r1_ohm, tau1_s, capacity_ah, soc_tab, ocv_tab, cells_series, cells_parallel
):
    """Pack energies of one step (same hold as :func:`rc_step`/:func:`soc_step`) [J].

    Returns (terminal_out, chemical_out, loss, polarisation_stored), which satisfy exactly
    ``terminal_out = chemical_out - loss - polarisation_stored``:

    - chemical_out = Ns Np 3600 Q * integral of OCV dSOC from SOC_end to SOC_start (released
      chemical energy; negative while charging), a function of SOC alone;
    - loss = Ns Np (R0 i^2 dt + integral of v1(t)^2 / R1 dt), heat in R0 and R1, >= 0;
    - polarisation_stored = Ns Np C1 (v1_end^2 - v1_start^2) / 2, energy into the RC capacitor;
    - terminal_out = integral of V(t) I dt with OCV following SOC(t) along the step (energy out of
      the terminals; negative while charging).
    """
    cells = cells_series * cells_parallel
    soc_end = soc_step(soc, current_cell_a, capacity_ah, dt_s)
    v1_end = rc_step(v1_v, current_cell_a, r1_ohm, tau1_s, dt_s)
    chemical = cells * SECONDS_PER_HOUR * capacity_ah * ocv_integral(soc_end, soc, soc_tab, ocv_tab)
    # v1(t) = A + B exp(-t/tau): A = R1 i, B = v1_start - A
    a = math.exp(-dt_s / tau1_s)
    v_inf = r1_ohm * current_cell_a
    b = v1_v - v_inf
    v1_sq_integral = v_inf * v_inf * dt_s + 2.0 * v_inf * b * tau1_s * (1.0 - a) + 0.5 * b * b * tau1_s * (1.0 - a * a)
    loss = cells * (r0_ohm * current_cell_a * current_cell_a * dt_s + v1_sq_integral / r1_ohm)
    stored = cells * 0.5 * (tau1_s / r1_ohm) * (v1_end * v1_end - v1_v * v1_v)
    return chemical - loss - stored, chemical, loss, stored


@numba.njit(cache=True)
def simulate_cell_trace(t_s, current_cell_a, soc0, v1_0, capacity_ah, soc_tab, ocv_tab, r0c_tab, r0d_tab, r1_tab, tau_tab):
    """Cell terminal voltage [V], SOC [-] and v1 [V] at each sample; current held until the next one.

    The voltage at ``t_s[k]`` includes the R0 drop of ``current_cell_a[k]``.
    """
    n = t_s.shape[0]
    v_out = np.empty(n)
    soc_out = np.empty(n)
    v1_out = np.empty(n)
    soc = soc0
    v1 = v1_0
    for k in range(n):
        i = current_cell_a[k]
        ocv, r0, r1, tau = cell_parameters(soc, i, soc_tab, ocv_tab, r0c_tab, r0d_tab, r1_tab, tau_tab)
        v_out[k] = ocv - r0 * i - v1
        soc_out[k] = soc
        v1_out[k] = v1
        if k + 1 < n:
            dt = t_s[k + 1] - t_s[k]
            v1 = rc_step(v1, i, r1, tau, dt)
            soc = soc_step(soc, i, capacity_ah, dt)
    return v_out, soc_out, v1_out


@numba.njit(cache=True)
def arrhenius_factor(temperature_c, reference_c, activation_k):
    """R(T) / R(T_ref) = exp(E (1/T - 1/T_ref)), temperatures in degC, E = Ea/R [K] [-]."""
    return math.exp(activation_k * (1.0 / (temperature_c + 273.15) - 1.0 / (reference_c + 273.15)))


@numba.njit(cache=True)
def thermal_step(temperature_c, heat_j, heat_capacity_j_per_k, cooling_w_per_k, ambient_c, dt_s):
    """Exact step of C dT/dt = P - G (T - T_amb) with the heat ``heat_j`` spread evenly over ``dt_s`` [degC]."""
    if cooling_w_per_k <= 0.0:
        return temperature_c + heat_j / heat_capacity_j_per_k
    t_inf = ambient_c + heat_j / dt_s / cooling_w_per_k
    a = math.exp(-cooling_w_per_k * dt_s / heat_capacity_j_per_k)
    return t_inf + (temperature_c - t_inf) * a


@numba.njit(cache=True)
def simulate_cell_trace_thermal(t_s, current_cell_a, soc0, v1_0, temp0_c, capacity_ah, soc_tab, ocv_tab, r0c_tab,
                                r0d_tab, r1_tab, tau_tab, heat_capacity_j_per_k, cooling_w_per_k, ambient_c,
                                r0_reference_c, r0_activation_k):
    """As :func:`simulate_cell_trace`, with a lumped cell temperature [degC] (also returned).

    R0 = R0_table(SOC) x :func:`arrhenius_factor` (T); the heat of a step is the R0 and R1 loss
    of :func:`pack_energy_terms` for one cell; the temperature follows :func:`thermal_step`.
    """
    n = t_s.shape[0]
    v_out = np.empty(n)
    soc_out = np.empty(n)
    v1_out = np.empty(n)
    temp_out = np.empty(n)
    soc = soc0
    v1 = v1_0
    temp = temp0_c
    for k in range(n):
        i = current_cell_a[k]
        ocv, r0, r1, tau = cell_parameters(soc, i, soc_tab, ocv_tab, r0c_tab, r0d_tab, r1_tab, tau_tab)
        r0 = r0 * arrhenius_factor(temp, r0_reference_c, r0_activation_k)
        v_out[k] = ocv - r0 * i - v1
        soc_out[k] = soc
        v1_out[k] = v1
        temp_out[k] = temp
        if k + 1 < n:
            dt = t_s[k + 1] - t_s[k]
            _terminal, _chem, loss, _stored = pack_energy_terms(soc, v1, i, dt, r0, r1, tau, capacity_ah, soc_tab,
                                                               ocv_tab, 1, 1)
            temp = thermal_step(temp, loss, heat_capacity_j_per_k, cooling_w_per_k, ambient_c, dt)
            v1 = rc_step(v1, i, r1, tau, dt)
            soc = soc_step(soc, i, capacity_ah, dt)
    return v_out, soc_out, v1_out, temp_out


@dataclass(frozen=True)
class ThermalParams:
    """Lumped cell thermal model (``vehicle.accumulator.thermal``), SI and degC."""

    heat_capacity_j_per_k: float  # cell mass x specific heat
    cooling_w_per_k: float
    ambient_c: float
    r0_reference_c: float
    r0_activation_k: float


def _table(values) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class PackParams:
    """Pack layout, cell limits and the cell's 1RC tables (numpy float64, read-only)."""

    cells_series: int
    cells_parallel: int
    capacity_ah: float  # cell capacity [Ah]
    cell_max_voltage_v: float
    cell_min_voltage_v: float
    cell_charge_limit_a: float
    taper_start_soc: float
    soc_tab: np.ndarray
    ocv_tab: np.ndarray  # [V]
    r0c_tab: np.ndarray  # R0 charging [ohm]
    r0d_tab: np.ndarray  # R0 discharging [ohm]
    r1_tab: np.ndarray  # [ohm]
    tau_tab: np.ndarray  # [s]
    thermal: ThermalParams | None = None  # None: R0 at its table values, no temperature

    @classmethod
    def from_vehicle(cls, accumulator: Accumulator) -> "PackParams":
        """Build from ``vehicle.accumulator`` (validated schema)."""
        ec = accumulator.equivalent_circuit
        th = accumulator.thermal
        thermal = None if th is None else ThermalParams(
            heat_capacity_j_per_k=th.cell_mass_kg * th.cell_specific_heat_jpkgk,
            cooling_w_per_k=th.cell_cooling_w_per_k,
            ambient_c=th.ambient_temperature_c,
            r0_reference_c=th.r0_reference_temperature_c,
            r0_activation_k=th.r0_activation_temperature_k,
        )
        return cls(
            cells_series=accumulator.cells_series,
            cells_parallel=accumulator.cells_parallel,
            capacity_ah=accumulator.cell_capacity_ah,
            cell_max_voltage_v=accumulator.cell_max_voltage_v,
            cell_min_voltage_v=accumulator.cell_min_voltage_v,
            cell_charge_limit_a=accumulator.cell_charge_current_limit_a,
            taper_start_soc=accumulator.regen_soc_taper_start,
            soc_tab=_table(ec.soc),
            ocv_tab=_table(ec.ocv_v),
            r0c_tab=_table(ec.r0_charge_ohm),
            r0d_tab=_table(ec.r0_discharge_ohm),
            r1_tab=_table(ec.r1_ohm),
            tau_tab=_table(ec.tau1_s),
            thermal=thermal,
        )

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """(soc, ocv, r0 charge, r0 discharge, r1, tau1) in the order the jitted functions take."""
        return (self.soc_tab, self.ocv_tab, self.r0c_tab, self.r0d_tab, self.r1_tab, self.tau_tab)

    @property
    def pack_capacity_ah(self) -> float:
        return self.capacity_ah * self.cells_parallel


def simulate_pack(
    t_s: np.ndarray, current_a: np.ndarray, params: PackParams, soc0: float, v1_0: float = 0.0,
    temperature0_c: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pack terminal voltage [V] and SOC [-] at ``t_s`` for a measured pack current [A].

    The current is held from each sample to the next (zero-order hold); ``v1_0`` is the
    initial cell RC voltage [V]. With ``params.thermal`` the cells warm up and R0 follows
    their temperature (from ``temperature0_c``, default the ambient); see
    :func:`simulate_pack_states` for the temperature itself.
    """
    states = simulate_pack_states(t_s, current_a, params, soc0, v1_0, temperature0_c)
    return states[0], states[1]


def simulate_pack_states(
    t_s: np.ndarray, current_a: np.ndarray, params: PackParams, soc0: float, v1_0: float = 0.0,
    temperature0_c: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack terminal voltage [V], SOC [-] and cell temperature [degC] (NaN without a thermal model)."""
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    i_pack = np.ascontiguousarray(current_a, dtype=np.float64)
    if t.ndim != 1 or i_pack.shape != t.shape:
        raise BrakelabInputError(
            "time and current must be 1-D arrays of the same length",
            field="current_a",
            expected=f"shape {t.shape}",
            found=i_pack.shape,
        )
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        k = int(np.argmin(np.diff(t) > 0.0))
        raise BrakelabInputError(
            "time must be strictly increasing", field="t_s", expected=f"t[{k + 1}] > {t[k]}", found=float(t[k + 1])
        )
    i_cell = i_pack / params.cells_parallel
    th = params.thermal
    if th is None:
        v_cell, soc, _v1 = simulate_cell_trace(t, i_cell, float(soc0), float(v1_0), params.capacity_ah, *params.tables)
        return params.cells_series * v_cell, soc, np.full(t.shape, np.nan)
    temp0 = th.ambient_c if temperature0_c is None else float(temperature0_c)
    v_cell, soc, _v1, temp = simulate_cell_trace_thermal(
        t, i_cell, float(soc0), float(v1_0), temp0, params.capacity_ah, *params.tables,
        th.heat_capacity_j_per_k, th.cooling_w_per_k, th.ambient_c, th.r0_reference_c, th.r0_activation_k)
    return params.cells_series * v_cell, soc, temp


def zero_order_hold(t_src_s: np.ndarray, x_src: np.ndarray, t_dst_s: np.ndarray) -> np.ndarray:
    """Value of the held signal (last sample at or before each ``t_dst_s``; the first before it)."""
    idx = np.searchsorted(t_src_s, t_dst_s, side="right") - 1
    return np.asarray(x_src)[np.clip(idx, 0, len(t_src_s) - 1)]


def initial_soc_from_voltage(v_pack: float, params: PackParams, current_a: float = 0.0) -> float:
    """SOC at which the pack (v1 = 0) shows terminal voltage ``v_pack`` [V] at current ``current_a`` [A].

    Solves Ns (OCV(SOC) - R0(SOC) i) = v_pack by bisection; needs a strictly increasing OCV table.
    """
    if not np.all(np.diff(params.ocv_tab) > 0.0):
        raise BrakelabInputError(
            "the OCV table must increase with SOC to find the SOC from a voltage",
            field="accumulator.equivalent_circuit.ocv_v",
            expected="strictly increasing values",
        )
    i_cell = current_a / params.cells_parallel

    def v_of(soc: float) -> float:
        ocv, r0, _r1, _tau = cell_parameters(soc, i_cell, *params.tables)
        return params.cells_series * (ocv - r0 * i_cell)

    lo = float(params.soc_tab[0])
    hi = float(params.soc_tab[-1])
    v_lo, v_hi = v_of(lo), v_of(hi)
    if not v_lo <= v_pack <= v_hi:
        raise BrakelabInputError(
            "pack voltage outside the range the OCV table covers",
            field="pack voltage",
            expected=f"{v_lo:.2f} V to {v_hi:.2f} V at {current_a:g} A",
            found=float(v_pack),
        )
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if v_of(mid) < v_pack:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
