#!/usr/bin/python3
"""Plots a `dlsm sweep` directory: the monitor's displacement history per value (the paper's Fig. 11)
and its final displacement versus the value (Figs. 12 and 13b). Usage: plot_sweep.py SWEEP_DIR"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def history(path, monitor):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return [], []
    u0 = [float(rows[0][f"{monitor}.u{c}"]) for c in "xyz"]
    t = [float(r["time"]) - float(rows[0]["time"]) for r in rows]
    d = [math.dist([float(r[f"{monitor}.u{c}"]) for c in "xyz"], u0) for r in rows]
    return t, d


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    top = sys.argv[1]
    info = json.load(open(os.path.join(top, "sweep.json")))
    mon, param = info["monitor"], info["parameter"]
    name = param.split(".")[-1]
    rows = sorted(info["rows"], key=lambda r: r["value"])

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for r in rows:
        t, d = history(os.path.join(top, r["dir"], "history.csv"), mon)
        ax.plot(t, d, label=f"{name} = {r['value']:g}" + ("" if r["stable"] else " (unstable)"),
                linestyle="-" if r["stable"] else "--")
    ax.set_xlabel("time in the sweep stage (s)")
    ax.set_ylabel(f"displacement of monitor '{mon}' (m)")
    case = os.path.splitext(os.path.basename(info.get("case", top)))[0]
    ax.set_title(f"{case}: displacement history per {name}")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(top, "displacement_history.png"), dpi=130)

    # Final displacement versus the value (Figs. 12, 13b) and, for the velocity criterion, the final velocity
    # that decided stability.
    v = [r["value"] for r in rows]
    panels = [("displacement", "final displacement")]
    if info["criterion"] == "velocity":
        panels.append(("velocity", "final velocity"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4.5), squeeze=False)
    for ax, (key, label) in zip(axes[0], panels):
        y = [r[key] for r in rows]
        stable = [r["stable"] for r in rows]
        if key == info["criterion"]:
            ax.semilogy(v, [max(x, 1e-12) for x in y], "-", color="grey", alpha=0.5)
            ax.axhline(info["threshold"], color="grey", linestyle=":", label=f"threshold {info['threshold']:g}")
        else:
            ax.plot(v, y, "-", color="grey", alpha=0.5)
        ax.plot([a for a, s in zip(v, stable) if s], [max(b, 1e-12) for b, s in zip(y, stable) if s], "o",
                color="tab:blue", label="stable")
        ax.plot([a for a, s in zip(v, stable) if not s], [max(b, 1e-12) for b, s in zip(y, stable) if not s], "x",
                color="tab:red", label="unstable")
        if "critical" in info:
            ax.axvline(info["critical"], color="red", linestyle="--", label=f"critical {info['critical']:g}")
        ax.set_xlabel(param)
        ax.set_ylabel(f"{label} of '{mon}'" + (" (m/s)" if key == "velocity" else " (m)"))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(os.path.join(top, "final_vs_value.png"), dpi=130)
    print(f"plots: {os.path.join(top, 'displacement_history.png')}, {os.path.join(top, 'final_vs_value.png')}")


if __name__ == "__main__":
    main()
