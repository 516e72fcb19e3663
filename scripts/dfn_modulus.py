#!/usr/bin/env python3
"""Rock-mass modulus of a DFN cube over realisations, against Oda's crack tensor (issue 16).

Runs examples/rock_mass/rock_mass_dfn.toml (or --case) once per seed and once without joints (the intact
cube: the lattice's own modulus E_i, with its free-surface softness), and compares each realisation's
measured modulus along z,
    E_z = p (L - d) / (u_bottom - u_top)            (the face monitors; p the pressure on both z faces)
with Oda's non-interacting crack estimate from the bonds that represent the network (summary.json
"crack_tensors": the compliance the joints add along z, per unit volume of the model),
    1/E_oda = 1/E_i + (L / (L - d)) * dS_z.
The factor L / (L - d): the crack tensor is per model volume L^3, the gauge spans the L - d between the outer
particle layers' centres, and every joint bond lies inside that span (a persistent plane set gives exactly
n_planes / ((L - d) kn) at beta = 0 with it). Prints the table and the spread (mean, sample standard deviation)
and writes dfn_modulus.csv (and dfn_modulus.png when matplotlib is there) in --out.

    scripts/dfn_modulus.py [--seeds 10] [--case FILE] [--out DIR] [--dlsm BINARY] [--threads N] [--set K=V ...]
                           [--mpi P]
With --mpi P the realisations run as one `mpirun -np P dlsm sweep --parameter seed`, P at a time (a build
with MPI; on several machines add the launcher's options through MPIRUN, e.g. MPIRUN="mpirun --hostfile h").
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(dlsm, case, out, threads, sets):
    cmd = [dlsm, "run", case, "-q", "--force", "--threads", str(threads), "--out", out]
    for s in sets:
        cmd += ["--set", s]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"dfn_modulus.py: {' '.join(cmd)} failed ({done.returncode}):\n{done.stdout}{done.stderr}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "resolved.toml"), "rb") as f:
        resolved = tomllib.load(f)
    return summary, resolved


def modulus(summary, resolved):
    """E_z from the face monitors: p (L - d) / (u_bottom - u_top), and the gauge factor L / (L - d)."""
    d = resolved["lattice"]["particle_size"]
    box = resolved["bodies"][0]["box"]
    length = box["max"][2] - box["min"][2]
    pressure = resolved["stages"][-1]["pressure"][0]["value"]
    mon = summary["monitors"]
    return pressure * (length - d) / (mon["bottom"]["uz"] - mon["top"]["uz"]), length / (length - d)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--case", default=os.path.join(ROOT, "examples/rock_mass/rock_mass_dfn.toml"))
    ap.add_argument("--out", default="results/dfn_modulus")
    ap.add_argument("--dlsm", default=os.path.join(ROOT, "build/release/apps/dlsm/dlsm"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--mpi", type=int, default=0, help="run the realisations on P MPI ranks (dlsm sweep)")
    a = ap.parse_args()
    if a.seeds < 2:
        sys.exit("dfn_modulus.py: --seeds must be at least 2 (a spread needs two realisations)")
    os.makedirs(a.out, exist_ok=True)

    intact_summary, intact_resolved = run(a.dlsm, a.case, os.path.join(a.out, "intact"), a.threads,
                                          a.sets + ["joints=[]"])
    e_intact, _ = modulus(intact_summary, intact_resolved)
    e_input = intact_resolved["materials"][next(iter(intact_resolved["materials"]))]["E"]
    print(f"intact cube: E_i = {e_intact:.6g} Pa (input E {e_input:.6g} Pa, {100 * (e_intact / e_input - 1):+.2f} %)")

    results = {}
    if a.mpi:
        # One sweep over the seeds, P realisations at a time; each writes seed_<value>/ (run/sweep.cpp).
        sweep_dir = os.path.join(a.out, "sweep")
        cmd = os.environ.get("MPIRUN", "mpirun").split() + ["-np", str(a.mpi), a.dlsm, "sweep", a.case,
                                                             "--parameter", "seed", "--values",
                                                             ",".join(str(k) for k in range(1, a.seeds + 1)),
                                                             "--monitor", "top", "--threshold", "1e300",
                                                             "--no-plot", "--threads", str(a.threads),
                                                             "--out", sweep_dir]
        for v in a.sets:
            cmd += ["--set", v]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"dfn_modulus.py: {' '.join(cmd)} failed ({done.returncode}):\n{done.stdout}{done.stderr}")
        for seed in range(1, a.seeds + 1):
            d = os.path.join(sweep_dir, f"seed_{seed:.4f}")
            with open(os.path.join(d, "summary.json")) as f:
                summary = json.load(f)
            with open(os.path.join(d, "resolved.toml"), "rb") as f:
                results[seed] = (summary, tomllib.load(f))
    rows = []
    for seed in range(1, a.seeds + 1):
        if a.mpi:
            s, r = results[seed]
        else:
            s, r = run(a.dlsm, a.case, os.path.join(a.out, f"seed_{seed}"), a.threads, a.sets + [f"seed={seed}"])
        e, gauge = modulus(s, r)
        ct = s["crack_tensors"]
        ds = ct["added_compliance"][2]
        p32 = [j["p32"] for j in ct["joints"]]
        e_oda = 1.0 / (1.0 / e_intact + gauge * ds)
        e_oda_input = 1.0 / (1.0 / e_input + gauge * ds)
        rows.append({"seed": seed, "E": e, "E_oda": e_oda, "error": e / e_oda - 1, "E_oda_input_E": e_oda_input,
                     "error_input_E": e / e_oda_input - 1, "added_compliance_z": ds,
                     "p32": ";".join(f"{v:.4f}" for v in p32),
                     "joint_bonds": s["global"]["joint_bonds"], "steps": s["steps"]})
        print(f"seed {seed:3d}: E_z {e:.5g} Pa, Oda {e_oda:.5g} Pa ({100 * rows[-1]['error']:+.2f} %; with the input E "
              f"{e_oda_input:.5g} Pa, {100 * rows[-1]['error_input_E']:+.2f} %), P32 per set {rows[-1]['p32']}, "
              f"{rows[-1]['joint_bonds']} joint bonds, {s['steps']} steps", flush=True)

    def spread(key):
        v = [r[key] for r in rows]
        mean = sum(v) / len(v)
        sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1))
        return mean, sd

    for key, name in (("E", "measured E_z"), ("E_oda", "Oda estimate"), ("error", "E_z / Oda - 1")):
        mean, sd = spread(key)
        unit = "" if key == "error" else " Pa"
        print(f"{name:16s} over {len(rows)} realisations: mean {mean:.5g}{unit}, sd {sd:.3g}{unit} "
              f"({100 * sd / abs(mean):.1f} % of the mean)")

    with open(os.path.join(a.out, "dfn_modulus.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot: run with /usr/bin/python3 (matplotlib) for dfn_modulus.png")
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    seeds = [r["seed"] for r in rows]
    ax.plot(seeds, [r["E"] / 1e9 for r in rows], "o-", label="dlsm, measured E_z")
    ax.plot(seeds, [r["E_oda"] / 1e9 for r in rows], "s--", label="Oda crack tensor (with E_i)")
    ax.axhline(e_intact / 1e9, color="grey", lw=0.8, label="intact cube E_i")
    ax.set_xlabel("realisation (seed)")
    ax.set_ylabel("modulus along z, GPa")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "dfn_modulus.png"), dpi=120)
    print(f"plot: {os.path.join(a.out, 'dfn_modulus.png')}")


if __name__ == "__main__":
    main()
