#!/usr/bin/env python3
"""Pictures of paper example 3.5 continued past failure (examples/jointed_slope/collapse.toml) from a dlsm
result directory: the slope at several times, and its histories.

Runs nothing itself. Run with /usr/bin/python3 (numpy, matplotlib, vtk). DIR is the --out directory of
`dlsm run examples/jointed_slope/collapse.toml ...`; it reads resolved.toml (geometry, stages, gravity),
history.csv (monitors A and "slope", contacts, max_overlap) and the frames of particles.pvd.

  /usr/bin/python3 scripts/plot_collapse.py DIR [--out docs/img] [--name jointed_slope_collapse_d5]
                   [--frames 4]

Writes NAME_frames.png (cross-sections x-z of the particles of one y layer at --frames times, in their
current positions, coloured by the magnitude of their displacement) and NAME_history.png (the crest A's
displacement and the slope's mean displacement against time with the gravity level; contacts and the
largest overlap against time). Prints the collapse figures (tests/slow/jointed_slope_collapse_test.cpp
defines the criterion; the same definition is repeated here).
"""
import argparse
import csv
import math
import os
import tomllib
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from plot_slope import outline  # noqa: E402  (the same cross-section as the 3.5 plots)

G = 9.81


def read_csv(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        rows = list(r)
    col = {k: i for i, k in enumerate(header)}
    num = {k: np.array([float(row[i]) if k != "stage" else 0.0 for row in rows]) for k, i in col.items()}
    return num


def gravity_of_time(res):
    """g(t) in m/s^2 over the stages (each stage's |gravity| times its ramp; t counted from its start)."""
    pieces, t0 = [], 0.0
    gv, ramp = [0, 0, 0], {}
    for st in res["stages"]:
        if "gravity" in st:  # a stage that sets no gravity keeps the previous one's, with its time function
            gv, ramp = st["gravity"], st.get("gravity_ramp", {})
        g = math.sqrt(sum(c * c for c in gv))
        dur = st["duration"]
        pieces.append((t0, t0 + dur, g, ramp.get("duration") if ramp.get("type") == "ramp" else None))
        t0 += dur

    def f(t):
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for k, (a, b, g, rd) in enumerate(pieces):
            last = k == len(pieces) - 1
            m = (t >= a - 1e-12) & ((t <= b + 1e-12) | last)  # past the end: the last stage's gravity
            out[m] = g * (np.minimum((t[m] - a) / rd, 1.0) if rd else 1.0)
        return out

    return f


def frames(d):
    pvd = os.path.join(d, "particles.pvd")
    root = ET.parse(pvd).getroot()
    return [(float(ds.get("timestep")), os.path.join(d, ds.get("file"))) for ds in root.iter("DataSet")]


def read_frame(path):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    g = r.GetOutput()
    x = vtk_to_numpy(g.GetPoints().GetData())
    u = vtk_to_numpy(g.GetPointData().GetArray("displacement"))
    return x, u


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--out", default="docs/img")
    ap.add_argument("--name", default="jointed_slope_collapse_d5")
    ap.add_argument("--frames", type=int, default=4, help="number of cross-sections (evenly over the frames)")
    ap.add_argument("--times", type=str, default="", help="comma-separated times in ms (instead of --frames)")
    a = ap.parse_args()
    with open(os.path.join(a.dir, "resolved.toml"), "rb") as f:
        res = tomllib.load(f)
    d = res["lattice"]["particle_size"]
    gof = gravity_of_time(res)
    os.makedirs(a.out, exist_ok=True)
    h = read_csv(os.path.join(a.dir, "history.csv"))
    t = h["time"]
    gl = gof(t) / G
    sl = res["bodies"][1]
    zb, zc = sl["box"]["min"][2], sl["box"]["max"][2]
    H = zc - zb
    hs = sl["halfspaces"][0]
    x_foot = hs["point"][0] + H * hs["normal"][2] / hs["normal"][0]

    # Collapse: the crest point A has dropped by more than a tenth of the slope's height (the criterion of
    # the CI test); the onset: A's speed first above 0.1 m/s.
    drop = -h["A.uz"]
    k_c = next((k for k in range(len(t)) if drop[k] > 0.1 * H), None)
    speed = np.sqrt(h["A.vx"] ** 2 + h["A.vz"] ** 2)
    k_v = next((k for k in range(len(t)) if speed[k] > 0.1), None)
    if k_v is not None:
        print(f"crest A faster than 0.1 m/s at t = {1e3 * t[k_v]:.2f} ms, {gl[k_v]:.1f} g")
    if k_c is not None:
        print(f"collapse (A dropped > H/10 = {1e3 * 0.1 * H:.0f} mm) at t = {1e3 * t[k_c]:.2f} ms, "
              f"{gl[k_c]:.1f} g")
    else:
        print("no collapse: A dropped at most %.3g mm" % (1e3 * drop.max()))
    print(f"end: t = {1e3 * t[-1]:.2f} ms, A ux {1e3 * h['A.ux'][-1]:.1f} mm uz {1e3 * h['A.uz'][-1]:.1f} mm; "
          f"contacts {h['contacts'][-1]:.0f}; max overlap {h['max_overlap'].max() / d:.3f} d; "
          f"kinetic energy {h['kinetic_energy'][-1]:.3g} J")

    # History figure.
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True)
    tm = 1e3 * t
    ax.plot(tm, 1e3 * h["A.ux"], label="crest A, ux")
    ax.plot(tm, 1e3 * h["A.uz"], label="crest A, uz")
    if "slope.ux" in h:
        ax.plot(tm, 1e3 * h["slope.ux"], "--", label="slope (mean), ux")
        ax.plot(tm, 1e3 * h["slope.uz"], "--", label="slope (mean), uz")
    ax.axhline(-1e3 * 0.1 * H, color="0.5", lw=0.6, ls=":")
    if k_c is not None:
        ax.axvline(tm[k_c], color="r", lw=0.8, ls=":", label=f"collapse: A down H/10 ({gl[k_c]:.0f} g)")
    ax.set_ylabel("displacement (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ag = ax.twinx()
    ag.plot(tm, gl, "k-", lw=0.8)
    ag.set_ylabel("gravity level (g), black")
    bx.plot(tm, h["contacts"], label="touching contacts")
    bx.plot(tm, h["sliding_contacts"], label="sliding contacts")
    bx.set_ylabel("contacts")
    bx.set_xlabel("time (ms)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, loc="upper left")
    bo = bx.twinx()
    bo.plot(tm, h["max_overlap"] / d, "r-", lw=0.8)
    bo.set_ylabel("largest overlap now (d), red")
    ax.set_title(f"Jointed slope past failure, d = {1e3 * d:g} mm, large kinematics + contacts")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, a.name + "_history.png"), dpi=90)
    plt.close(fig)

    # Frames.
    fr = frames(a.dir)
    if a.times:
        want = [float(s) * 1e-3 for s in a.times.split(",")]
        pick = [min(fr, key=lambda f: abs(f[0] - w)) for w in want]
    else:
        idx = np.unique(np.linspace(0, len(fr) - 1, a.frames).round().astype(int))
        pick = [fr[k] for k in idx]
    n = len(pick)
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    fig, axs = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.4 * rows), squeeze=False)
    poly = outline(res)
    umax = None
    for k, (tf, path) in enumerate(pick):
        x, u = read_frame(path)
        x0 = x - u
        y0 = x0[:, 1].min()
        lay = np.abs(x0[:, 1] - y0) < 0.25 * d  # the first layer in y (every layer moves alike: plane strain)
        um = 1e3 * np.linalg.norm(u[lay], axis=1)
        if umax is None:
            umax = 1e3 * 0.5 * H
        axk = axs[k // cols][k % cols]
        axk.plot(poly[:, 0], poly[:, 1], color="0.6", lw=0.6)
        sc = axk.scatter(x[lay, 0], x[lay, 2], c=um, s=1.2, cmap="viridis", vmin=0, vmax=umax, rasterized=True)
        axk.set_aspect("equal")
        axk.set_xlim(poly[:, 0].min() - 0.01, poly[:, 0].max() + 0.01)
        axk.set_ylim(-0.01, zc + 0.02)
        g_f = gof(np.array([tf]))[0] / G
        axk.set_title(f"t = {1e3 * tf:.1f} ms, {g_f:.0f} g", fontsize=9)
        axk.tick_params(labelsize=7)
    for k in range(n, rows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.colorbar(sc, ax=axs, shrink=0.8, label="|u| (mm), grey: initial outline")
    fig.savefig(os.path.join(a.out, a.name + "_frames.png"), dpi=80, bbox_inches="tight")
    plt.close(fig)
    print("wrote", os.path.join(a.out, a.name + "_frames.png"), os.path.join(a.out, a.name + "_history.png"))
    beyond = None
    if fr:
        x, u = read_frame(fr[-1][1])
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy

        r = vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(fr[-1][1])
        r.Update()
        v = vtk_to_numpy(r.GetOutput().GetPointData().GetArray("velocity"))
        x0 = x - u
        body = x0[:, 2] >= zb  # the slope's particles (above the toe at the start)
        x_end = x0[:, 0].max()
        thrown = body & (x[:, 0] > x_end + 0.5 * d)  # past the model's end: no wall there, they fall freely
        over = body & ~thrown
        beyond = np.mean(x[over, 0] > x_foot)
        print(f"last frame (t = {1e3 * fr[-1][0]:.2f} ms): {100 * beyond:.1f} % of the slope's particles in front of "
              f"the foot of the face (x > {x_foot:.3f} m), {thrown.sum()} thrown past the model's end; lowest "
              f"slope particle over the toe z = {x[over, 2].min():.4f} m (toe's top layer "
              f"{x0[~body, 2].max():.4f} m)")
        v2 = (v**2).sum(axis=1)  # equal masses: the kinetic energy's shares
        print(f"  kinetic energy in the thrown particles {100 * v2[thrown].sum() / max(v2.sum(), 1e-300):.1f} %; "
              f"speed of the particles over the toe: median {np.median(np.sqrt(v2[over])):.3g} m/s, 99th "
              f"percentile {np.percentile(np.sqrt(v2[over]), 99):.3g} m/s")


if __name__ == "__main__":
    main()
