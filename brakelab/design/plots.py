"""Matplotlib figures of the brake design diagrams (data from :mod:`brakelab.design.diagrams`).

Forces are drawn in kN, decelerations in m/s^2; each figure says which seed figure and
equation it shows.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from brakelab.design.diagrams import AxleForceLimits, BalanceDiagram, ForceDiagram, SlipCurves
from brakelab.plotting import COLOURS, DASHES, new_figure, style
from brakelab.units import G_MPS2

KN = 1.0e-3


def axle_forces_figure(d: AxleForceLimits) -> Figure:
    """Fig. 2.2: maximum axle braking forces against deceleration (eq. 2.13)."""
    with style():
        fig = new_figure()
        ax = fig.add_subplot()
        ax.plot(d.decel_mps2, d.front_max_n * KN, color=COLOURS[0], label=f"front max, mu {d.mu:g} (eq. 2.13)")
        ax.plot(d.decel_mps2, d.rear_max_n * KN, color=COLOURS[1], label=f"rear max, mu {d.mu:g} (eq. 2.13)")
        ax.plot(
            d.decel_mps2,
            d.front_installed_n * KN,
            color=COLOURS[0],
            ls="--",
            label=f"front, installed balance {d.balance_front:.2f}",
        )
        ax.plot(
            d.decel_mps2,
            d.rear_installed_n * KN,
            color=COLOURS[1],
            ls="--",
            label=f"rear, installed balance {d.balance_front:.2f}",
        )
        if d.lockup_decel_mps2 <= d.decel_mps2[-1]:
            ax.plot([d.lockup_decel_mps2], [d.lockup_force_n * KN], "ko")
            ax.annotate(
                f"{d.lockup_axle} lock-up at {d.lockup_decel_mps2:.1f} m/s$^2$\nefficiency {d.efficiency:.2f} (eq. 2.17)",
                (d.lockup_decel_mps2, d.lockup_force_n * KN),
                # in the empty lower right (the lines start at the origin): never on the title or a line label
                xytext=(0.97, 0.06),
                textcoords="axes fraction",
                ha="right",
                va="bottom",
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.6", "lw": 0.6},
                arrowprops={"arrowstyle": "->", "lw": 0.8},
            )
        ax.set_xlabel("deceleration $D_x$ [m/s$^2$]")
        ax.set_ylabel("axle braking force [kN]")
        # above the secondary axis [g] (its ticks and label), not on it
        ax.set_title("Maximum axle braking forces against deceleration (seed Fig. 2.2)", pad=34)
        ax.set_xlim(0.0, d.decel_mps2[-1])
        ax.set_ylim(0.0, None)
        ax.legend(loc="upper left")
        sec = ax.secondary_xaxis("top", functions=(lambda x: x / G_MPS2, lambda g: g * G_MPS2))
        sec.set_xlabel("deceleration [g]")
    return fig


def force_diagram_figure(d: ForceDiagram) -> Figure:
    """Fig. 2.3: front against rear braking force, lock-up boundaries (eq. 2.14), lines of
    constant deceleration, I-curve and the installed distribution (valve knee, regen)."""
    with style():
        fig = new_figure(7.0, 7.2)
        ax = fig.add_subplot()
        x_max = 1.35 * max(b.ideal_rear_n for b in d.boundaries) * KN
        y_max = 1.15 * max(b.ideal_front_n for b in d.boundaries) * KN
        for decel in d.decel_lines_mps2:
            total = d.mass_kg * decel * KN
            ax.plot([0.0, total], [total, 0.0], color="0.6", lw=0.7, ls=":")
            # label where the line leaves the plot (right edge, else top), or near the front axis
            label = f" {decel / G_MPS2:.1f} g "
            if 0.0 < total - x_max < y_max:
                ax.text(x_max, total - x_max, label, fontsize=7, color="0.35", ha="right", va="bottom")
            elif total > y_max and total - y_max < x_max:
                ax.text(total - y_max, y_max, label, fontsize=7, color="0.35", ha="left", va="top")
            elif total <= y_max:
                ax.text(0.0, total, label, fontsize=7, color="0.35", ha="left", va="top")
        for i, b in enumerate(d.boundaries):
            c = COLOURS[(i + 2) % len(COLOURS)]
            ax.plot(
                b.front_line_rear_n * KN,
                b.front_line_front_n * KN,
                color=c,
                ls="-",
                label=f"front lock-up boundary, mu {b.mu:g}",
            )
            ax.plot(
                b.rear_line_rear_n * KN,
                b.rear_line_front_n * KN,
                color=c,
                ls="-.",
                label=f"rear lock-up boundary, mu {b.mu:g}",
            )
            ax.plot([b.installed.rear_force_n * KN], [b.installed.front_force_n * KN], "o", color=c, mec="k")
            ax.annotate(
                f"{b.installed.limited_by} limit {b.installed.decel_mps2:.1f} m/s$^2$, "
                f"eff. {b.installed.efficiency:.2f}",
                (b.installed.rear_force_n * KN, b.installed.front_force_n * KN),
                xytext=(8, -4),
                textcoords="offset points",
                fontsize=7,
            )
        ax.plot(d.ideal_rear_n * KN, d.ideal_front_n * KN, color="k", lw=2.0, label="ideal distribution (I-curve)")
        inst = d.installed
        ax.plot(
            inst.rear_force_n * KN,
            inst.front_force_n * KN,
            color=COLOURS[0],
            lw=2.4,
            label=f"installed, balance {d.balance_front:.2f}, valve and torque limits",
        )
        if d.regen.force_n > 0.0:
            ax.plot(
                (inst.rear_force_n + d.regen.force_n) * KN,
                inst.front_force_n * KN,
                color=COLOURS[0],
                ls="--",
                label=f"installed + full regen {d.regen.force_n:.0f} N on the rear at {d.regen.speed_mps * 3.6:.0f} km/h "
                f"({d.regen.limited_by} limit)",
            )
        if inst.knee_request_nm is not None:
            k = int(np.searchsorted(inst.torque_request_nm, inst.knee_request_nm))
            if k < len(inst.torque_request_nm):
                ax.plot(
                    [inst.rear_force_n[k] * KN],
                    [inst.front_force_n[k] * KN],
                    "s",
                    color=COLOURS[0],
                    mec="k",
                    label="proportioning valve knee",
                )
        ax.set_xlim(0.0, x_max)
        ax.set_ylim(0.0, y_max)
        ax.set_xlabel("rear axle braking force $F_{xr}$ [kN]")
        ax.set_ylabel("front axle braking force $F_{xf}$ [kN]")
        ax.set_title(f"Front against rear braking force, {d.vehicle_name} (seed Fig. 2.3, eq. 2.14)")
        fig.legend(loc="outside lower center", ncols=2, fontsize=7)
    return fig


def balance_figure(d: BalanceDiagram) -> Figure:
    """Ideal front share against mu (eq. 2.16) and braking efficiency (eq. 2.17)."""
    with style():
        fig = new_figure(7.0, 6.0)
        top, bottom = fig.subplots(2, 1, sharex=True)
        top.plot(d.mu, d.ideal_share, color="k", label="ideal front share (eq. 2.16)")
        top.axhline(d.balance_front, color=COLOURS[0], ls="--", label=f"installed {d.balance_front:.2f}")
        top.axhline(d.best_balance, color=COLOURS[2], ls="-.", label=f"best worst-case {d.best_balance:.3f}")
        top.set_ylabel("front share of braking force [-]")
        top.set_title("Ideal brake balance against friction (seed eq. 2.16)")
        top.legend(loc="lower right")
        bottom.plot(d.mu, d.efficiency_linear, color=COLOURS[0], ls="--", label=f"balance {d.balance_front:.2f}")
        bottom.plot(
            d.mu, d.efficiency_installed, color=COLOURS[1], ls=DASHES[3], label="installed (valve knee, torque limits)"
        )
        bottom.plot(
            d.mu,
            d.efficiency_best,
            color=COLOURS[2],
            ls="-.",
            label=f"balance {d.best_balance:.3f} (worst {d.best_worst_efficiency:.2f})",
        )
        bottom.set_xlabel("peak friction coefficient mu [-]")
        bottom.set_ylabel("braking efficiency [-]")
        bottom.set_ylim(min(0.5, float(np.min(d.efficiency_installed)) - 0.05), 1.02)
        bottom.set_title("Braking efficiency at first-axle lock-up (seed eq. 2.17)")
        bottom.legend(loc="lower right")
    return fig


def slip_curves_figure(d: SlipCurves) -> Figure:
    """Fig. 2.1: braking friction coefficient against slip, peaks marked."""
    with style():
        fig = new_figure(7.0, 5.2)
        ax = fig.add_subplot()
        for i, (name, mu) in enumerate(d.mu.items()):
            c = COLOURS[i % len(COLOURS)]
            ax.plot(
                d.slip * 100.0,
                mu,
                color=c,
                ls=DASHES[i % len(DASHES)],
                label=f"{name} (peak {d.peak_mu[name]:.2f} at {100 * d.peak_slip[name]:.0f} %)",
            )
            ax.plot([100.0 * d.peak_slip[name]], [d.peak_mu[name]], "o", color=c, ms=4)
        ax.set_xlim(0.0, 100.0)
        ax.set_ylim(0.0, None)
        ax.set_xlabel("braking slip (V - omega r)/V [%] (eq. 2.12)")
        ax.set_ylabel("friction coefficient Fx/Fz [-]")
        ax.set_title("Friction against slip, Burckhardt curves (seed Fig. 2.1)")
        fig.legend(loc="outside lower center", ncols=3, fontsize=7)
    return fig
