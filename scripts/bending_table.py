#!/usr/bin/env python3
"""Bending against Timoshenko beam theory (issue 14), with and without lattice.surface_correction.

Runs examples/bending/cantilever.toml and simply_supported.toml at n = 2, 4, 6, 10, 20 particles through the
depth (d = h / n), both settings, and writes the markdown table (results/bending/table.md, also printed) and
the plot docs/img/bending.png. The analytic deflections are computed here from the formulas and the resolved
input of each run (resolved.toml); the formulas and the modelling of the supports are in the case files.

    /usr/bin/python3 scripts/bending_table.py [--dlsm build/release/apps/dlsm/dlsm] [--depths 2,4,6,10,20]
        [--threads 2] [--cases cantilever,simply_supported,slope_column] [--reuse]
"""
import argparse
import json
import math
import pathlib
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
H = 0.4   # depth and width of the example beams, m
L = 4.0   # free length (cantilever) or span (simply supported), m


def kappa(nu):
    return 10 * (1 + nu) / (12 + 11 * nu)   # Cowper, rectangular section


def overrides(case, n, correction):
    if case == "slope_column":   # the example's d = 2 mm (5 particles across its 10 mm)
        return [f"lattice.surface_correction={'true' if correction else 'false'}"]
    d = H / n
    s = [f"lattice.particle_size={d!r}", f"lattice.surface_correction={'true' if correction else 'false'}"]
    if case == "simply_supported":
        xm = L / 2 + d / 2
        s += [f"bodies.0.box.max=[{L + d!r},{H},{H}]",
              f"output.monitors.0.region={{min=[{xm - d / 4!r},-1.0,-1.0],max=[{xm + d / 4!r},1.0,1.0]}}"]
    return s


def analytic(case, inp, d):
    m = inp["materials"]["rock"]
    E, nu, rho = m["E"], m["nu"], m["density"]
    g = -inp["stages"][0]["gravity"][2]
    box = inp["bodies"][0]["box"]
    b = box["max"][1] - box["min"][1]
    h = box["max"][2] - box["min"][2]
    A, I, G = b * h, b * h**3 / 12, E / (2 * (1 + nu))
    q = rho * g * A
    k_ = kappa(nu)
    if case == "slope_column":
        # Vertical column, lateral load along x, bending across its x width h, plane strain (y faces fixed).
        h = box["max"][0] - box["min"][0]
        b = box["max"][1] - box["min"][1]
        g = inp["stages"][0]["gravity"][0]
        A, I = b * h, b * h**3 / 12
        Ep = E / (1 - nu**2)
        clamp = inp["stages"][0]["fix"][0]["region"]["max"][2] - d / 2
        Lc = box["max"][2] - d / 2 - clamp
        P = rho * g * A * d
        return sum(P * (k * d)**2 * (3 * Lc - k * d) / (6 * Ep * I) + P * (k * d) / (5 / 6 * G * A)
                   for k in range(1, round(Lc / d) + 1))
    if case == "cantilever":
        # Clamped at the centres of the last fixed layer (docs/CONVENTIONS.md: a prescribed layer acts at its
        # particles' centres), the weight of each free layer a point load at its centre, the tip at the last.
        clamp = inp["stages"][0]["fix"][0]["region"]["max"][0] - d / 2
        tip = box["max"][0] - d / 2
        Lc = tip - clamp
        P = q * d
        w = 0.0
        for k in range(1, round(Lc / d) + 1):
            a = k * d
            w += P * a**2 * (3 * Lc - a) / (6 * E * I) + P * a / (k_ * G * A)
        return w
    span = box["max"][0] - box["min"][0] - d
    # Supported at the end layers' centres (held in z), span between them.
    return 5 * q * span**4 / (384 * E * I) + q * span**2 / (8 * k_ * G * A)


def run(dlsm, case, n, correction, threads, out, reuse=False):
    out.mkdir(parents=True, exist_ok=True)
    if reuse and (out / "summary.json").exists():
        return result(case, out)
    cmd = [dlsm, "run", str(ROOT / "examples" / "bending" / f"{case}.toml"), "-q", "--threads", str(threads),
           "--out", str(out), "--force"]
    for s in overrides(case, n, correction):
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    return result(case, out)


def result(case, out):
    summary = json.loads((out / "summary.json").read_text())
    inp = tomllib.loads((out / "resolved.toml").read_text())
    name = "mid" if case == "simply_supported" else "tip"
    w = (summary["monitors"][name]["ux"] if case == "slope_column" else -summary["monitors"][name]["uz"])
    d = inp["lattice"]["particle_size"]
    return w, analytic(case, inp, d), summary["steps"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dlsm", default=str(ROOT / "build" / "release" / "apps" / "dlsm" / "dlsm"))
    ap.add_argument("--depths", default="2,4,6,10,20")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cases", default="cantilever,simply_supported")
    ap.add_argument("--out", default=str(ROOT / "results" / "bending"))
    ap.add_argument("--reuse", action="store_true",
                    help="no new runs: the table and plot of the runs in --out that have a summary.json")
    a = ap.parse_args()
    depths = [int(x) for x in a.depths.split(",")]
    cases = a.cases.split(",")
    out = pathlib.Path(a.out)
    rows, data = [], {}
    for case in cases:
        for n in ([5] if case == "slope_column" else depths):
            res = {}
            dirs = [out / f"{case}_n{n}_{'on' if c else 'off'}" for c in (False, True)]
            if a.reuse and not all((x / "summary.json").exists() for x in dirs):
                continue   # --reuse: only the runs already made
            for corr in (False, True):
                res[corr] = run(a.dlsm, case, n, corr, a.threads, out / f"{case}_n{n}_{'on' if corr else 'off'}",
                                a.reuse)
            w_off, ref, _ = res[False]
            w_on, _, steps = res[True]
            data.setdefault(case, []).append((n, w_off / ref - 1, w_on / ref - 1))
            what = ("one column of 3.5, 5 across (d = 2 mm)" if case == "slope_column"
                    else f"{case.replace('_', ' ')}, {n} through the depth (d = {H / n:.4g} m)")
            rows.append(f"| {what} | {ref:.5g} m "
                        f"| {w_off:.5g} m ({100 * (w_off / ref - 1):+.1f} %) | {w_on:.5g} m "
                        f"({100 * (w_on / ref - 1):+.1f} %) |")
            print(rows[-1], flush=True)
    head = ("| case | Timoshenko | plain DLSM (`surface_correction = false`, default) | corrected (`true`) |\n"
            "|---|---|---|---|\n")
    (out / "table.md").write_text(head + "\n".join(rows) + "\n")
    print(head + "\n".join(rows))
    if not any(c != "slope_column" for c in cases):
        return
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        print("matplotlib not found: no plot (run with /usr/bin/python3)")
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for case, style in zip([c for c in cases if c != "slope_column"], ("o", "s")):
        if case not in data:
            continue
        ns = [r[0] for r in data[case]]
        ax.plot(ns, [100 * r[1] for r in data[case]], style + "--", label=f"{case.replace('_', ' ')}, plain DLSM")
        ax.plot(ns, [100 * r[2] for r in data[case]], style + "-", label=f"{case.replace('_', ' ')}, corrected")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xscale("log")
    ax.set_xticks(depths)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticklabels([str(n) for n in depths])
    ax.set_xlabel("particles through the depth")
    ax.set_ylabel("deflection error vs Timoshenko (%)")
    ax.set_title("Beams under self-weight, L/h = 10")
    ax.legend(fontsize=8)
    fig.tight_layout()
    img = ROOT / "docs" / "img" / "bending.png"
    fig.savefig(img, dpi=120)
    print(f"plot: {img}")


if __name__ == "__main__":
    main()
