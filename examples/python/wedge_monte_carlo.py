#!/usr/bin/python3
"""Monte-Carlo study of a slope wedge's critical friction angle over joint-stiffness and friction scatter.

The wedge of paper example 3.3 (planes 40/130 and 60/220) on fixed rock slabs, at d = 0.2 m (wedge/wedge_mc.toml,
written by `dlsm wedge`; Hoek & Bray: 33.36 deg). For each of `--samples` draws of the joint stiffnesses kn, ks
(independent lognormals around 10 MPa/m, coefficient of variation `--stiffness-cv`):
  1. the consolidation stage runs once (gravity at 89 deg friction), and a checkpoint is written after it;
  2. the release stage is resumed from that checkpoint at the frictions of a bisection over `--bracket`
     (`--bisections` halvings); a callback every 200 steps ends a release early once the wedge has slid 10 mm;
     otherwise the wedge is stable if its velocity at the end is below 1e-4 m/s (the criterion of `dlsm sweep`).
The critical angle of a sample is the final bracket's upper end (the smallest friction found stable). With the
friction itself scattered (normal, `--friction-mean`, `--friction-sd`) the probability of sliding is the mean over
the stiffness samples of P(friction < critical angle). Writes OUT/monte_carlo.csv and, with --plot, a figure.

  /usr/bin/python3 examples/python/wedge_monte_carlo.py --out results/wedge_mc --plot
  PYTHONPATH=build/ci/python is needed when dlsm is not installed.
"""
import argparse
import csv
import math
import os

import numpy as np

import dlsm

HERE = os.path.dirname(os.path.abspath(__file__))
CASE = os.path.join(HERE, "wedge", "wedge_mc.toml")
HOEK_BRAY = 33.357  # deg, `dlsm wedge --plane 40/130 --plane 60/220` (the case's header)
FRICTION = "stages[1].joints.faces.friction"


def consolidate(overrides, out):
    """Runs the consolidation stage and writes a checkpoint at the start of the release stage."""
    sim = dlsm.Simulation(dlsm.load_case(CASE, overrides), out, force=True)
    sim.start_stage()
    sim.run_stage()
    sim.end_stage()
    ck = sim.checkpoint()
    sim.finish()
    return ck


def slides(checkpoint, friction, out, slid=0.01):
    """Resumes the release stage at this friction; True when the wedge slides."""
    sim = dlsm.Simulation(dlsm.resume_case(checkpoint, {FRICTION: friction}), out, force=True, resume=checkpoint,
                          fresh_outputs=True)
    sim.start_stage()
    u0 = sim.monitor("wedge")["u"]

    def watch():
        if np.linalg.norm(sim.monitor("wedge")["u"] - u0) > slid:
            sim.stop_stage()

    sim.run_stage(watch, 200)
    moved = np.linalg.norm(sim.monitor("wedge")["u"] - u0)
    speed = np.linalg.norm(sim.monitor("wedge")["v"])
    sim.finish()
    return moved > slid or speed > 1e-4


def critical_angle(checkpoint, lo, hi, bisections, out):
    """Bisection of the smallest stable friction in (lo, hi]: lo slides, hi is stable (both checked)."""
    runs = 0
    for phi in (lo, hi):
        runs += 1
        if slides(checkpoint, phi, os.path.join(out, f"phi_{phi:.4f}")) != (phi == lo):
            raise SystemExit(f"bracket {lo}:{hi}: expected the wedge to slide at {lo} deg and stay at {hi} deg")
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        runs += 1
        if slides(checkpoint, mid, os.path.join(out, f"phi_{mid:.4f}")):
            lo = mid
        else:
            hi = mid
    return lo, hi, runs


def normal_cdf(x):
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def run(args):
    rng = np.random.default_rng(args.seed)
    s = math.sqrt(math.log(1.0 + args.stiffness_cv**2))  # lognormal with mean 1 and this CV
    lo, hi = (float(x) for x in args.bracket.split(":"))
    rows = []
    for i in range(args.samples):
        kn, ks = 10e6 * rng.lognormal(-0.5 * s * s, s, size=2)
        out = os.path.join(args.out, f"sample_{i}")
        ck = consolidate({"joints[0].kn": float(kn), "joints[0].ks": float(ks)}, out)
        a, b, runs = critical_angle(ck, lo, hi, args.bisections, out)
        p = normal_cdf((b - args.friction_mean) / args.friction_sd)
        rows.append([i, kn, ks, a, b, runs, p])
        print(f"sample {i}: kn = {kn / 1e6:.2f} MPa/m, ks = {ks / 1e6:.2f} MPa/m: critical friction in "
              f"({a:.3f}, {b:.3f}] deg ({runs} runs); P(slide) = {p:.3f}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "monte_carlo.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sample", "kn", "ks", "slides_at", "stable_at", "runs", "p_slide"])
        w.writerows(rows)
    data = np.array(rows)
    crit = data[:, 4]
    p_mc = float(data[:, 6].mean())
    p_hb = normal_cdf((HOEK_BRAY - args.friction_mean) / args.friction_sd)
    print(f"critical friction over {args.samples} stiffness samples: mean {crit.mean():.3f} deg, sd "
          f"{crit.std(ddof=1) if len(crit) > 1 else 0.0:.3f} deg (Hoek & Bray {HOEK_BRAY} deg, resolution "
          f"{(hi - lo) / 2**args.bisections:.3f} deg); P(slide) with friction N({args.friction_mean}, "
          f"{args.friction_sd}): {p_mc:.3f} (Hoek & Bray: {p_hb:.3f})")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.errorbar(data[:, 1] / 1e6, 0.5 * (data[:, 3] + data[:, 4]), yerr=0.5 * (data[:, 4] - data[:, 3]), fmt="o",
                    label="critical friction (bisection bracket)")
        ax.axhline(HOEK_BRAY, ls=":", c="k", label="Hoek & Bray")
        ax.set_xlabel("joint normal stiffness kn (MPa/m)")
        ax.set_ylabel("critical friction angle (deg)")
        ax.set_title(f"Wedge 40/130, 60/220: {args.samples} stiffness samples")
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "monte_carlo.png"), dpi=120)
    return data, p_mc, p_hb


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="results/wedge_mc")
    p.add_argument("--samples", type=int, default=8)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--stiffness-cv", type=float, default=0.5, help="coefficient of variation of kn and ks")
    p.add_argument("--friction-mean", type=float, default=35.0, help="deg")
    p.add_argument("--friction-sd", type=float, default=2.0, help="deg")
    p.add_argument("--bracket", default="31.5:35.5", help="LO:HI, deg: the wedge slides at LO, stays at HI")
    p.add_argument("--bisections", type=int, default=3)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--plot", action="store_true")
    return p.parse_args(argv)


if __name__ == "__main__":
    a = parse()
    dlsm.set_log_level("warn")
    if a.threads:
        dlsm.set_threads(a.threads)
    run(a)
