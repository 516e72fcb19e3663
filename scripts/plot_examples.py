#!/usr/bin/env python3
"""Plots of the paper's joint examples from dlsm result directories. Runs nothing itself.

Run with /usr/bin/python3 (needs numpy and matplotlib). Each result directory is an --out directory of
`dlsm run`: summary.json, history.csv and resolved.toml. The analytic curves use the values in resolved.toml.

  --sliding DIR [DIR ...]       3.2 sliding block: u(t) after the release vs Eq. 45 (the paper's Fig. 9b)
  --jointed DIR [DIR ...]       3.1 jointed block: top displacement vs kn^J vs Eq. 44 (the paper's Fig. 8b)
  --jointed-table FILE.csv      the same from a table (columns d,kn,u[,...]), e.g. one written by --write-table
  --write-table FILE.csv        write the 3.1 table (d, kn, u, analytic, error, steps, wall_seconds) of --jointed
  --history DIR --columns a,b   any history.csv columns against time (or --x COLUMN)
  --out DIR                     where the PNGs go (default docs/img)

Example:
  /usr/bin/python3 scripts/plot_examples.py --sliding results/verify/sliding_block/phi10 ... --out docs/img
"""
import argparse
import csv
import json
import math
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load_resolved(d):
    with open(os.path.join(d, "resolved.toml"), "rb") as f:
        return tomllib.load(f)


def load_summary(d):
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f)


def load_history(d):
    """history.csv as a dict of columns: numbers as numpy arrays, 'stage' as a list of strings."""
    with open(os.path.join(d, "history.csv"), newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(header):
        vals = [r[k] for r in body]
        if name == "stage":
            cols[name] = vals
        else:
            cols[name] = np.array([float(v) for v in vals])
    return cols


# ----------------------------------------------------------------------------------------------- 3.2
def sliding_run(d, monitor="block", stage="slide"):
    """(phi_deg, accel, t, u): history after the release (the last row before `stage`), and Eq. 45's acceleration."""
    r = load_resolved(d)
    h = load_history(d)
    stages = r["stages"]
    idx = next((k for k, s in enumerate(stages) if s.get("name") == stage), len(stages) - 1)
    g = None
    for s in stages[: idx + 1]:  # gravity is inherited from earlier stages
        g = s.get("gravity", g)
    gx, gz = g[0], g[2]
    alpha = math.atan2(gx, -gz)
    gn = math.hypot(gx, gz)
    jt = stages[idx].get("joints", {})
    phi = None
    for name, vals in jt.items():
        phi = vals.get("friction", phi)
    if phi is None:
        phi = r["joints"][0]["friction"]
    accel = gn * (math.sin(alpha) - math.tan(math.radians(phi)) * math.cos(alpha))
    st = h["stage"]
    first = next((k for k, s in enumerate(st) if s == stage), None)
    if first is None:
        sys.exit(f"{d}: history.csv has no rows of stage '{stage}'")
    k0 = max(first - 1, 0)
    t = h["time"][k0:] - h["time"][k0]
    u = h[f"{monitor}.ux"][k0:] - h[f"{monitor}.ux"][k0]
    return phi, accel, t, u


def plot_sliding(dirs, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    rows = []
    for k, d in enumerate(dirs):
        phi, accel, t, u = sliding_run(d)
        c = colors[k % len(colors)]
        tt = np.linspace(0, t[-1], 200)
        ax.plot(tt, 0.5 * max(accel, 0.0) * tt**2, "-", color=c, lw=1.2)
        step = max(1, len(t) // 25)
        ax.plot(t[::step], u[::step], "o", color=c, ms=4, mfc="none", label=f"DLSM, φ = {phi:g}°")
        errs = []
        for at in (0.5, 1.0):
            if at <= t[-1] and accel > 0:
                errs.append(f"{(np.interp(at, t, u) / (0.5 * accel * at * at) - 1) * 100:+.2f} %")
        rows.append(f"phi={phi:g}: errors at 0.5 s, 1 s: {', '.join(errs) or 'n/a'}")
    ax.plot([], [], "k-", lw=1.2, label="Eq. 45")
    ax.set_xlabel("time since release t (s)")
    ax.set_ylabel("sliding distance u (m)")
    ax.set_title("3.2 Sliding block on a 45° table")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "sliding_block.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(path)
    for r in rows:
        print("  " + r)


# ----------------------------------------------------------------------------------------------- 3.1
def jointed_row(d):
    r = load_resolved(d)
    s = load_summary(d)
    E = r["materials"]["rock"]["E"]
    dd = r["lattice"]["particle_size"]
    kn = r["joints"][0]["kn"]
    p = r["stages"][0]["pressure"][0]["value"]
    box = r["bodies"][0]["box"]
    L = box["max"][2] - box["min"][2]
    analytic = (L - dd) * p / E + p / kn
    m = s["monitors"]
    u = -(m["top"]["uz"] - m["bottom"]["uz"])
    return {"d": dd, "kn": kn, "u": u, "analytic": analytic, "error": u / analytic - 1, "steps": s["steps"],
            "wall_seconds": s["wall_seconds"], "E": E, "p": p, "L": L}


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in row.items() if v != ""} for row in rows]


def write_table(rows, path):
    keys = ["d", "kn", "u", "analytic", "error", "steps", "wall_seconds", "E", "p", "L"]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in sorted(rows, key=lambda r: (-r["d"], r["kn"])):
            w.writerow([repr(r[k]) if isinstance(r[k], float) else r[k] for k in keys])
    print(path)


def plot_jointed(rows, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    markers = ["s", "^", "o", "D", "v"]
    ds = sorted({r["d"] for r in rows}, reverse=True)
    kk = np.logspace(np.log10(min(r["kn"] for r in rows)) - 0.1, np.log10(max(r["kn"] for r in rows)) + 0.1, 200)
    for k, d in enumerate(ds):
        sel = sorted((r for r in rows if r["d"] == d), key=lambda r: r["kn"])
        kn = np.array([r["kn"] for r in sel])
        u = np.array([r["u"] for r in sel])
        ax.plot(kn / 1e6, u * 1e3, markers[k % len(markers)], mfc="none", ms=7, label=f"DLSM, d = {d:g} m")
        r0 = sel[0]
        if all(key in r0 for key in ("E", "p", "L")):
            ua = (r0["L"] - d) * r0["p"] / r0["E"] + r0["p"] / kk
            ax.plot(kk / 1e6, ua * 1e3, "-", lw=0.8, color=ax.lines[-1].get_color(), alpha=0.6)
        for r in sel:
            print(f"  d={d:g} kn={r['kn'] / 1e6:g} MPa/m: u={r['u']:.6g} m, Eq. 44 {r.get('analytic', float('nan')):.6g} m,"
                  f" error {r.get('error', float('nan')) * 100:+.3f} %")
    ax.plot([], [], "k-", lw=0.8, label="Eq. 44, u = (L − d)p/E + p/kn")
    ax.set_xscale("log")
    ax.set_xlabel("joint normal stiffness kn (MPa/m)")
    ax.set_ylabel("top displacement u (mm)")
    ax.set_title("3.1 Jointed block under p = 1 MPa")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "jointed_block.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(path)

    # Errors vs kn, one line per d.
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for k, d in enumerate(ds):
        sel = sorted((r for r in rows if r["d"] == d and "error" in r), key=lambda r: r["kn"])
        if sel:
            ax.plot([r["kn"] / 1e6 for r in sel], [r["error"] * 100 for r in sel], markers[k % len(markers)] + "-",
                    mfc="none", label=f"d = {d:g} m")
    ax.axhline(2.0, color="k", ls="--", lw=0.8)
    ax.axhline(-2.0, color="k", ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("joint normal stiffness kn (MPa/m)")
    ax.set_ylabel("error of u vs Eq. 44 (%)")
    ax.set_title("3.1 Jointed block: error of the top displacement")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "jointed_block_error.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(path)


# ----------------------------------------------------------------------------------------------- generic
def plot_history(d, columns, x, out, name):
    h = load_history(d)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for c in columns:
        if c not in h or c == "stage":
            sys.exit(f"{d}/history.csv has no numeric column '{c}'; columns: {', '.join(k for k in h if k != 'stage')}")
        ax.plot(h[x], h[c], label=c)
    ax.set_xlabel(x)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(os.path.basename(os.path.normpath(d)))
    fig.tight_layout()
    path = os.path.join(out, name or f"history_{os.path.basename(os.path.normpath(d))}.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sliding", nargs="+", metavar="DIR", help="3.2 result directories, one per friction angle")
    ap.add_argument("--jointed", nargs="+", metavar="DIR", help="3.1 result directories (any d and kn)")
    ap.add_argument("--jointed-table", metavar="CSV", help="3.1 table with columns d,kn,u (and E,p,L for the curve)")
    ap.add_argument("--write-table", metavar="CSV", help="write the 3.1 table of the --jointed directories")
    ap.add_argument("--history", metavar="DIR", help="a result directory for a generic history plot")
    ap.add_argument("--columns", default="kinetic_energy", help="comma-separated history.csv columns")
    ap.add_argument("--x", default="time", help="history.csv column for the x axis (default time)")
    ap.add_argument("--name", help="file name of the --history PNG")
    ap.add_argument("--out", default="docs/img", help="output directory for the PNGs (default docs/img)")
    a = ap.parse_args(argv)
    if not (a.sliding or a.jointed or a.jointed_table or a.history):
        ap.error("nothing to plot: give --sliding, --jointed, --jointed-table or --history")
    os.makedirs(a.out, exist_ok=True)
    if a.sliding:
        plot_sliding(a.sliding, a.out)
    rows = []
    if a.jointed:
        rows += [jointed_row(d) for d in a.jointed]
        if a.write_table:
            write_table(rows, a.write_table)
    if a.jointed_table:
        rows += read_table(a.jointed_table)
    if rows:
        plot_jointed(rows, a.out)
    if a.history:
        plot_history(a.history, [c for c in a.columns.split(",") if c], a.x, a.out, a.name)


if __name__ == "__main__":
    main()
