#!/usr/bin/python3
"""Cost of a Python callback every k steps (a servo) on the bench model, docs/PERFORMANCE.md "Python callbacks".

The block of `dlsm bench --n N` (cubic II, d = 1 m, n^3 particles, E = 1 GPa, nu = 0.2, rho = 2450) as a case:
gravity, the bottom face fixed in z, one monitor (the top face). Per round, the same stage of S steps runs
without a callback and with one every K steps that does what a servo does (reads the monitor's u, v, f and
sets the fix's velocity, to zero: the state is unchanged), in alternating order; the step loops are timed
and so is every callback itself (time.perf_counter around its body and its call). Reports the best loop time of
each, the callbacks' mean cost, and the cost as a fraction of the K steps between two calls.

  PYTHONPATH=build/release/python OMP_WAIT_POLICY=passive /usr/bin/python3 bench/python_callback.py --n 40
"""
import argparse
import os
import tempfile
import time

import dlsm

CASE = """title = "bench block for the Python callback cost"
[lattice]
type = "cubic2"
particle_size = 1.0
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2450.0
[[bodies]]
name = "block"
material = "rock"
box = {{ min = [0.0, 0.0, 0.0], max = [{n}.0, {n}.0, {n}.0] }}
[output]
history_every = 1000000
vtk = false
[[output.monitors]]
name = "top"
face = "z+"
[[stages]]
name = "run"
steps = {steps}
gravity = [0.0, 0.0, -9.81]
[[stages.fix]]
face = "z-"
components = "z"
"""


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=40)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--every", type=int, default=100)
    p.add_argument("--threads", type=int, default=0, help="OpenMP threads (0: the default)")
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    dlsm.set_log_level("warn")
    if a.threads:
        dlsm.set_threads(a.threads)
    case = dlsm.parse_case(CASE.format(n=a.n, steps=a.steps))
    best = {"none": float("inf"), "callback": float("inf")}
    call_times = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            for mode in (("none", "callback") if r % 2 == 0 else ("callback", "none")):
                sim = dlsm.Simulation(case, os.path.join(tmp, f"{mode}_{r}"), force=True)
                sim.start_stage()
                sim.step(1)  # warm-up
                calls = []

                def servo():
                    t0 = time.perf_counter()
                    m = sim.monitor("top")
                    v = 0.0 * (m["u"][2] + m["v"][2] + m["f"][2])
                    sim.set_velocity(0, [0.0, 0.0, v])
                    calls.append(time.perf_counter() - t0)

                t0 = time.perf_counter()
                if mode == "none":
                    sim.run_stage()
                else:
                    sim.run_stage(servo, a.every)
                best[mode] = min(best[mode], time.perf_counter() - t0)
                call_times += calls
                digest = sim.state_digest()
                sim.finish()
                print(f"round {r} {mode:8s}: {best[mode]:.3f} s best so far, {len(calls)} calls, digest {digest}",
                      flush=True)
    steps = a.steps - 1
    per_step = best["none"] / steps
    per_call = sum(call_times) / len(call_times)
    print(f"n = {a.n} ({a.n**3} particles), kernel {dlsm.kernel()}, {steps} steps, callback every {a.every}")
    print(f"step loop: {per_step * 1e3:.3f} ms a step without callback, {best['callback'] / steps * 1e3:.3f} ms with "
          f"({100 * (best['callback'] / best['none'] - 1):+.2f} %)")
    print(f"callback: {per_call * 1e6:.1f} us a call (mean of {len(call_times)}) = "
          f"{100 * per_call / (a.every * per_step):.4f} % of the {a.every} steps between calls")


if __name__ == "__main__":
    main()
