#!/usr/bin/python3
"""Servo-controlled triaxial test of a jointed cube (examples/python/triaxial.toml), driven from Python.

Stage "confine": a servo on each of the six rigid platens (their fixed normal velocity) brings the cube to an
isotropic stress sigma3. Stage "shear": the bottom platen stays, the top one moves at the prescribed axial strain
rate, and the servo keeps sigma3 on the four lateral platens. Every `--every` steps the script reads each
platen's reaction (its monitor's resultant force: -f is the platen's push) and sets the platen's velocity
v = gain (e + sum(e) / n), e = sigma - sigma3 (a proportional-integral servo: outward when the measured stress
exceeds the target; the integral removes the lag a proportional servo has while the cube dilates). Writes stress_strain.csv
(axial strain, sigma1, the four lateral stresses) and, with --plot, stress_strain.png.

  /usr/bin/python3 examples/python/triaxial.py --out results/triaxial --plot
  PYTHONPATH=build/ci/python is needed when dlsm is not installed.
"""
import argparse
import csv
import os
import sys

import numpy as np

import dlsm

HERE = os.path.dirname(os.path.abspath(__file__))
# Platens: monitor name, fix index in the stage, axis, outward sign.
LATERAL = [("east", 0, 0, +1), ("west", 1, 0, -1), ("north", 2, 1, +1), ("south", 3, 1, -1)]
AXIAL = [("top", 4, 2, +1), ("bottom", 5, 2, -1)]


def platen_stress(sim, name, axis, sign, area):
    """Compressive stress on a platen: the bonds push its particles outward (f along +sign), the platen holds."""
    return sign * sim.monitor(name)["f"][axis] / area


def run(args):
    overrides = {"lattice.particle_size": args.particle_size, "stages[1].steps": args.steps}
    for k, v in args.set or []:
        overrides[k] = v
    case = dlsm.load_case(os.path.join(HERE, "triaxial.toml"), overrides)
    box = case.input["bodies"][0]["box"]
    side = [box["max"][k] - box["min"][k] for k in range(3)]
    d = args.particle_size
    gauge = side[2] - d  # between the centres of the top and bottom particle layers
    area = {0: side[1] * side[2], 1: side[0] * side[2], 2: side[0] * side[1]}
    sim = dlsm.Simulation(case, args.out, force=True)
    # Gain: a platen moving at v for `every` steps changes its stress by about E v every dt / L; this is a
    # fraction `alpha` of the error per update.
    E = case.input["materials"]["rock"]["E"]
    gain = {a: args.alpha * side[a] / (E * sim.dt * args.every) for a in range(3)}
    vmax = args.vmax
    rows = []
    integral = {}  # per platen: the sum of its errors over the updates (the integral part of the servo)

    def servo(platens):
        worst = 0.0
        for name, fix, axis, sign in platens:
            s = platen_stress(sim, name, axis, sign, area[axis])
            err = s - args.sigma3
            integral[name] = integral.get(name, 0.0) + err
            worst = max(worst, abs(err) / args.sigma3)
            v = np.clip(gain[axis] * (err + integral[name] / args.integral), -vmax, vmax)
            sim.set_velocity(fix, [sign * v if c == axis else 0.0 for c in range(3)])
        return worst

    # Stage 1: isotropic confinement, until every platen is within 0.1 % of sigma3 and the cube is at rest.
    sim.start_stage()
    settled = [0]

    def confine():
        worst = servo(LATERAL + AXIAL)
        settled[0] = settled[0] + 1 if worst < 1e-3 else 0
        if settled[0] >= 20:
            sim.stop_stage()

    sim.run_stage(confine, args.every)
    if sim.stage_step >= sim.stage_limit:
        sys.exit(f"confinement did not settle within {sim.stage_limit} steps")
    # Stage 2: axial strain rate on the top platen, servo on the lateral ones.
    sim.start_stage()
    uz0 = sim.monitor("top")["u"][2] - sim.monitor("bottom")["u"][2]
    sim.set_velocity(4, [0.0, 0.0, -args.rate * gauge])
    sim.set_velocity(5, [0.0, 0.0, 0.0])

    def shear():
        servo(LATERAL)
        top, bottom = sim.monitor("top"), sim.monitor("bottom")
        strain = -((top["u"][2] - bottom["u"][2]) - uz0) / gauge
        s1 = 0.5 * (top["f"][2] - bottom["f"][2]) / area[2]
        lat = [platen_stress(sim, n, a, s, area[a]) for n, _, a, s in LATERAL]
        rows.append([sim.time, strain, s1] + lat + [sim.metrics()["sliding_joint_bonds"]] if args.sliding else
                    [sim.time, strain, s1] + lat)

    sim.run_stage(shear, args.every)
    result = sim.finish()
    header = ["time", "axial_strain", "sigma1", "sigma_east", "sigma_west", "sigma_north", "sigma_south"]
    if args.sliding:
        header.append("sliding_joint_bonds")
    with open(os.path.join(args.out, "stress_strain.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    data = np.array(rows)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(1e3 * data[:, 1], data[:, 2] / 1e6, label="sigma1 (axial)")
        ax.plot(1e3 * data[:, 1], data[:, 3:7].mean(axis=1) / 1e6, label="sigma3 (mean of the 4 platens)")
        ax.axhline(3 * args.sigma3 / 1e6, ls=":", c="k", label="joint slides: sigma1 = 3 sigma3")
        ax.set_xlabel("axial strain (1e-3)")
        ax.set_ylabel("stress (MPa)")
        ax.set_title("Triaxial test of a jointed cube (servo confinement)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "stress_strain.png"), dpi=120)
    return result, header, data


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="results/triaxial")
    p.add_argument("--particle-size", type=float, default=0.1)
    p.add_argument("--steps", type=int, default=20000, help="steps of the shear stage")
    p.add_argument("--sigma3", type=float, default=1e6, help="confining stress, Pa")
    p.add_argument("--rate", type=float, default=2e-3, help="axial strain rate, 1/s")
    p.add_argument("--every", type=int, default=10, help="steps between servo updates")
    p.add_argument("--alpha", type=float, default=0.03, help="servo gain as a fraction of the error per update")
    p.add_argument("--integral", type=float, default=10.0, help="updates of the servo's integral time")
    p.add_argument("--vmax", type=float, default=0.05, help="largest platen velocity, m/s")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--sliding", action="store_true", help="record the sliding joint bonds (a bond pass per row)")
    p.add_argument("--plot", action="store_true", help="write stress_strain.png (matplotlib)")
    p.add_argument("--set", nargs=2, action="append", metavar=("KEY", "VALUE"), help="a case override")
    return p.parse_args(argv)


if __name__ == "__main__":
    a = parse()
    dlsm.set_log_level("warn")
    if a.threads:
        dlsm.set_threads(a.threads)
    res, _, d = run(a)
    print(f"{res['status']}: {res['steps']} steps; peak sigma1 {d[:, 2].max() / 1e6:.3f} MPa at sigma3 "
          f"{a.sigma3 / 1e6:.3f} MPa; lateral stress within {np.abs(d[:, 3:7] / a.sigma3 - 1).max() * 100:.2f} %")
