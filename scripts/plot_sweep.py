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
    ax.set_title(f"{os.path.basename(os.path.normpath(top))}: displacement history per {name}")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(top, "displacement_history.png"), dpi=130)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    v = [r["value"] for r in rows]
    d = [r["displacement"] if info["criterion"] == "displacement" else r["velocity"] for r in rows]
    ax.semilogy(v, [max(x, 1e-12) for x in d], "o-")
    ax.axhline(info["threshold"], color="grey", linestyle=":", label=f"threshold {info['threshold']:g}")
    if "critical" in info:
        ax.axvline(info["critical"], color="red", linestyle="--", label=f"critical {info['critical']:g}")
    ax.set_xlabel(param)
    ax.set_ylabel(f"final {info['criterion']} of '{mon}'")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(os.path.join(top, "final_vs_value.png"), dpi=130)
    print(f"plots: {os.path.join(top, 'displacement_history.png')}, {os.path.join(top, 'final_vs_value.png')}")


if __name__ == "__main__":
    main()
