"""`dolphin-plant validate`'s report as a reader sees it: a few text tables, and PNG plots
of the frequency sweep, the power and efficiency, and the turning diameters (the report
itself is measured by sitl_plant/validate.py)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np


def _reference_bands(report: dict[str, Any], quantity: str) -> list[tuple[float, float, Any]]:
    """(low, high, frequency or None) of the vehicle's references of one quantity."""
    return [
        (t["low"], t["high"], t["frequency_hz"])
        for t in report["targets"]
        if t.get("quantity") == quantity
    ]


def format_report(report: dict[str, Any]) -> str:
    """The report as a few readable tables."""
    lines = [
        f"vehicle: {report.get('vehicle', 'dolphin')}, plant model: {report['model']}",
        "",
        "frequency sweep (open water, the vehicle's gait):",
    ]
    lines.append("  f [Hz]  U [m/s]  U [L/s]  stride [L]   St    k    P [W]  η_F   α_max [°]")
    for r in report["frequency_sweep"]["rows"]:
        lines.append(
            f"  {r['frequency_hz']:5.2f}  {r['speed_mps']:7.3f}  {r['speed_L_s']:7.3f}"
            f"  {r['stride_L']:9.3f}  {r['strouhal']:5.2f} {r['reduced_frequency']:5.2f}"
            f"  {r['power_w']:6.3f} {r['froude_efficiency']:5.2f}"
            f"  {r['fluke_alpha_max_deg']:7.1f}"
        )
    fit = report["frequency_sweep"]["fit"]
    lines.append(
        f"  fit {fit['range_hz'][0]}–{fit['range_hz'][1]} Hz: U = {fit['slope']:.4f} f"
        f" {fit['intercept']:+.4f} m/s, R² = {fit['r2']:.4f}"
    )
    lines += ["", "turning (steady diameter):"]
    for t in report["turning"]:
        d = (
            "n/a"
            if t["diameter_m"] is None
            else f"{t['diameter_m']:.3f} m = {t['diameter_L']:.2f} L"
        )
        lines.append(
            f"  {t['model']:14s} offset {t['yaw_offset_deg']:4.0f}°: {d}, yaw rate"
            f" {t['yaw_rate_deg_s']:.1f}°/s, speed {t['turn_speed_mps']:.3f} m/s"
        )
    lines += ["", "zig-zag overshoots:"]
    for z in report["zigzag"]:
        shoots = ", ".join(f"{o:.1f}°" for o in z["overshoot_deg"])
        lines.append(f"  {z['model']:14s} 20°/{z['yaw_offset_deg']:.0f}°: {shoots}")
    if "momentum" in report:
        mo = report["momentum"]
        lines += [
            "",
            f"vacuum, {mo['duration_s']:.0f} s of gait: centre of mass drift"
            f" {mo['com_drift_m'] * 1e3:.4f} mm, |h_z| ≤ {mo['angular_momentum_max_kg_m2_s']:.2e}"
            f" kg·m²/s (bodies' shares up to {mo['angular_momentum_scale_kg_m2_s']:.2e}),"
            f" head yaw range {mo['head_yaw_range_deg']:.1f}°",
        ]
    dc = report["dt_convergence"]
    lines.append(
        f"substep {dc['substep_s'] * 1e3:.1f} ms → half: a {dc['distance_m']:.1f} m run"
        f" changes by {dc['halving_change_m'] * 1e3:.3f} mm"
        f" (next halving {dc['second_halving_change_m'] * 1e3:.4f} mm)"
    )
    lines += ["", "targets:"]
    for t in report["targets"]:
        v = t["value"]
        shown = (
            "n/a"
            if v is None
            else ", ".join(f"{x:.4g}" for x in v)
            if isinstance(v, list)
            else f"{v:.4g}"
        )
        lines.append(f"  [{'met' if t['met'] else 'NOT MET'}] {t['target']}: {shown} ({t['band']})")
        if "citation" in t:
            lines.append(f"        reference: {t['reference']} — {t['citation']}")
    return "\n".join(lines)


def write_plots(report: dict[str, Any], out_dir: Path) -> list[Path]:
    """speed/stride/Strouhal against frequency and the turning results, as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    rows = report["frequency_sweep"]["rows"]
    f = np.array([r["frequency_hz"] for r in rows])
    fit = report["frequency_sweep"]["fit"]
    written = []

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    ax.plot(f, [r["speed_L_s"] for r in rows], "o-", label="plant")
    length = rows[0]["speed_mps"] / rows[0]["speed_L_s"]
    lo, hi = fit["range_hz"]
    ff = np.linspace(lo, hi, 20)
    fitted = (fit["slope"] * ff + fit["intercept"]) / length
    ax.plot(ff, fitted, "--", label=f"fit, R²={fit['r2']:.3f}")
    ax.set_xlabel("CPG frequency [Hz]")
    ax.set_ylabel("speed [L/s]")
    ax.legend()
    for lo_ref, hi_ref, at in _reference_bands(report, "speed"):
        if at is not None:
            ax.plot([at, at], [lo_ref, hi_ref], "k-", lw=3, label=f"reference at {at:g} Hz")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(f, [r["stride_L"] for r in rows], "o-")
    for lo_ref, hi_ref, at in _reference_bands(report, "stride"):
        if at is None:
            ax.axhspan(lo_ref, hi_ref, color="g", alpha=0.12, label="reference band")
        else:
            ax.plot([at, at], [lo_ref, hi_ref], "k-", lw=3, label=f"reference at {at:g} Hz")
    ax.set_xlabel("CPG frequency [Hz]")
    ax.set_ylabel("stride length [L per beat]")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(f, [r["strouhal"] for r in rows], "o-", label="St")
    ax.axhspan(0.2, 0.4, color="g", alpha=0.12, label="efficient swimmers 0.2–0.4")
    for lo_ref, hi_ref, at in _reference_bands(report, "strouhal"):
        if at is not None:
            ax.plot([at, at], [lo_ref, hi_ref], "k-", lw=3, label=f"reference at {at:g} Hz")
    ax.set_xlabel("CPG frequency [Hz]")
    ax.set_ylabel("Strouhal number")
    ax.legend(fontsize=8)
    vehicle = report.get("vehicle", "dolphin")
    fig.suptitle(f"Frequency sweep, {vehicle}, {report['model']} model (open water, its gait)")
    fig.tight_layout()
    path = out_dir / "frequency_sweep.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.plot(f, [r["power_w"] for r in rows], "o-", label="power to the water [W]")
    ax2 = ax.twinx()
    ax2.plot(f, [r["froude_efficiency"] for r in rows], "s--", color="C1", label="Froude η")
    ax.set_xlabel("CPG frequency [Hz]")
    ax.set_ylabel("power [W]")
    ax2.set_ylabel("Froude efficiency (towed-drag estimate)")
    fig.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    path = out_dir / "power_efficiency.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    labels = [
        f"{t['model'].replace('+', chr(10) + '+')}\n{t['yaw_offset_deg']:.0f}°"
        for t in report["turning"]
    ]
    values = [t["diameter_L"] or 0.0 for t in report["turning"]]
    palette = {"full": "C0", "paper": "C1"}
    colours = [palette.get(t["model"], "C2") for t in report["turning"]]
    ax.bar(labels, values, color=colours)
    for lo_ref, hi_ref, _ in _reference_bands(report, "turning_diameter"):
        ax.axhspan(
            lo_ref, hi_ref, color="g", alpha=0.12, label="reference (full model, full offset)"
        )
    ax.set_ylabel("steady turning diameter [L]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out_dir / "turning.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


def progress_to_stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


__all__ = ["format_report", "progress_to_stderr", "write_plots"]
