"""Running from Python: the library's run loop, bitwise the CLI's; callbacks; checkpoints; views of the state."""
import gc
import os
import threading

import numpy as np
import pytest

from conftest import assert_same_run, dlsm, run_cli, source, summary

SLIDING = source("tests", "data", "restart_sliding.toml")
STEPS = 400


def address(a):
    return a.__array_interface__["data"][0]


@pytest.mark.parametrize("kinematics", ["small", "large"])
def test_python_and_cli_runs_are_bitwise_the_same(tmp, kinematics):
    over = {"solver.kinematics": kinematics}
    cli, py = os.path.join(tmp, "cli"), os.path.join(tmp, "py")
    run_cli("run", SLIDING, "-q", "--out", cli, "--set", f"solver.kinematics={kinematics}")
    sim = dlsm.Simulation(dlsm.load_case(SLIDING, over), py)
    calls = []
    # A callback that reads (a monitor, the views) changes nothing.
    sim.run_stage(lambda: calls.append((sim.stage_step, sim.monitor("block")["u"][0], float(sim.u[:, 0].sum()))), 7)
    result = sim.finish()
    assert result["status"] == "completed" and result["steps"] == STEPS
    assert [c[0] for c in calls] == list(range(7, STEPS, 7))
    assert_same_run(cli, py)
    s = summary(cli)
    # The probe breaks and slides bonds: the histories a run must carry are exercised.
    assert s["global"]["broken_continuum_bonds"] > 0 and s["global"]["sliding_joint_bonds"] > 0
    assert sim.state_digest() == s["state_digest"]
    h = dlsm.read_history(py)
    assert h["step"][-1] == STEPS and np.all(np.diff(h["step"]) > 0)
    assert h["block.ux"][-1] == pytest.approx(s["monitors"]["block"]["ux"], rel=1e-9)  # the CSV has 10 digits


def test_steps_and_stage_control_run_the_same_loop(tmp):
    cli, py = os.path.join(tmp, "cli"), os.path.join(tmp, "py")
    run_cli("run", SLIDING, "-q", "--out", cli)
    sim = dlsm.Simulation(dlsm.load_case(SLIDING), py)
    assert sim.stage_index == -1 and sim.start_stage() and sim.stage == "slide"
    done = 0
    for n in (1, 13, 100, 7):
        done += sim.step(n)
    assert done == sim.stage_step == sim.steps == 121
    assert sim.step(10_000) == STEPS - 121 and not sim.ongoing
    assert sim.step(5) == 0
    assert not sim.start_stage()
    sim.finish()
    assert_same_run(cli, py)


def test_checkpoint_and_resume_from_python_are_the_clis(tmp):
    full, cli_part, py_part = (os.path.join(tmp, d) for d in ("full", "cli_part", "py_part"))
    run_cli("run", SLIDING, "-q", "--out", full)
    # Python stops at step 150 with a checkpoint, as --stop-after 150 does.
    sim = dlsm.Simulation(dlsm.load_case(SLIDING), py_part)
    sim.start_stage()
    sim.step(150)
    ck = sim.checkpoint()
    del sim
    gc.collect()
    # ... the CLI resumes Python's checkpoint to the end: the uninterrupted run.
    run_cli("run", "--resume", str(ck), "-q")
    assert_same_run(full, py_part)
    # The CLI stops, Python resumes the CLI's checkpoint.
    run_cli("run", SLIDING, "-q", "--out", cli_part, "--stop-after", "150")
    ck = os.path.join(cli_part, "checkpoint.h5")
    res = dlsm.Simulation(dlsm.resume_case(ck), cli_part, resume=ck)
    res.run_stage()
    assert res.finish()["status"] == "completed"
    assert_same_run(full, cli_part)


def test_resume_refuses_what_the_cli_refuses(tmp):
    run_cli("run", SLIDING, "-q", "--out", tmp, "--stop-after", "20")
    ck = os.path.join(tmp, "checkpoint.h5")
    code, out = run_cli("run", "--resume", ck, "--set", "materials.rock.E=2e9", check=False)
    assert code == 2
    with pytest.raises(dlsm.InputError) as e:
        dlsm.resume_case(ck, {"materials.rock.E": 2e9})
    assert f"error: {e.value}" in out


def test_a_view_is_a_view(tmp):
    sim = dlsm.Simulation(dlsm.load_case(SLIDING), tmp)
    sim.start_stage()
    u, v, f, x0, exx, state = sim.u, sim.v, sim.f, sim.x0, sim.strain["xx"], sim.bond_state
    flags = sim.joint_bonds["mohr_coulomb"]["flags"]
    assert u.shape == (sim.particle_count, 3) and u.dtype == np.float64
    before = u.copy()
    sim.step(200)
    # The same memory, seeing the new state.
    assert address(sim.u) == address(u) and address(sim.v) == address(v) and address(sim.f) == address(f)
    assert address(sim.strain["xx"]) == address(exx) and address(sim.bond_state) == address(state)
    assert not np.array_equal(before, u)
    assert np.array_equal(u, sim.u)
    assert np.abs(exx).max() > 0
    m = sim.monitor_particles("block")
    assert np.allclose(u[m].mean(axis=0), sim.monitor("block")["u"], rtol=1e-12, atol=0)
    assert (state != 0).sum() == sim.metrics()["broken_bonds"]
    assert np.count_nonzero(flags & 2) == sim.metrics()["sliding_joint_bonds"]
    # Read-only.
    with pytest.raises(ValueError):
        u[0, 0] = 1.0
    # The views keep the engine alive.
    last = u.copy()
    del sim
    gc.collect()
    assert np.array_equal(u, last) and np.array_equal(x0[:, 0], x0[:, 0])


def test_the_gil_is_released_while_steps_run(tmp):
    sim = dlsm.Simulation(dlsm.load_case(SLIDING, {"stages[0].steps": 20_000}), tmp)
    sim.start_stage()
    count, stop = [0], threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    before = count[0]
    sim.step(3000)
    during = count[0] - before
    stop.set()
    t.join()
    # With the GIL held for the whole call, the thread could not run at all during it.
    assert during > 1000


def test_a_servo_changes_velocities_and_pressures_and_stops_the_stage(tmp):
    uniaxial = source("examples", "uniaxial", "uniaxial.toml")
    over = {"lattice.particle_size": 1.0, "output.vtk": False, "stages[0].until_ratio": 1e-9,
            "stages[0].max_steps": 5000}
    # The CLI's case with a pressure of 0.5 MPa and a bottom moving at 1 mm/s from the start ...
    cli = os.path.join(tmp, "cli")
    run_cli("run", uniaxial, "-q", "--out", cli, *sum((["--set", f"{k}={str(v).lower()}"] for k, v in over.items()), []),
            "--set", "stages[0].steps=100", "--set", "stages[0].pressure[0].value=0.5e6",
            "--set", "stages[0].fix[0].velocity=[0.0, 0.0, 1e-3]")
    # ... is the case of 1 MPa and a fixed bottom whose servo sets them when the stage starts (x 0.5 is exact).
    out = os.path.join(tmp, "py")
    sim = dlsm.Simulation(dlsm.load_case(uniaxial, over), out)
    sim.start_stage()
    sim.set_pressure(0, 0.5e6)
    sim.set_velocity(0, [0.0, 0.0, 1e-3])
    assert np.array_equal(sim.velocity(0), [0.0, 0.0, 1e-3])
    seen = []

    def servo():
        seen.append(sim.stage_step)
        if sim.stage_step >= 100:
            sim.stop_stage()

    sim.run_stage(servo, 20)
    assert seen == [20, 40, 60, 80, 100] and sim.stage_step == 100 and not sim.ongoing
    assert np.all(sim.v[sim.monitor_particles("bottom"), 2] == 1e-3)
    sim.finish()
    assert summary(out)["stages"][0]["end"] == "script"
    assert summary(out)["state_digest"] == summary(cli)["state_digest"]
    with pytest.raises(dlsm.InputError, match="pressure 3: the current stage has 0 pressures"):
        sim.set_pressure(3, 1.0)


def test_errors_in_a_callback_stop_the_run_and_reach_the_caller(tmp):
    sim = dlsm.Simulation(dlsm.load_case(SLIDING), tmp)

    def bad():
        raise KeyError("servo failed")

    with pytest.raises(KeyError, match="servo failed"):
        sim.run_stage(bad, 10)
    assert sim.stage_step == 10
    with pytest.raises(dlsm.InputError, match="every = 0: expected a positive number"):
        sim.run_stage(bad, 0)


def test_finishing_before_the_last_stage_is_a_stop(tmp):
    sim = dlsm.Simulation(dlsm.load_case(SLIDING), tmp)
    r = sim.finish()
    assert r["status"] == "stopped" and r["steps"] == 0
    assert "before stage 'slide' at step 0" in r["message"]
    s = summary(tmp)
    assert s["status"] == "stopped" and s["stages"] == []
    assert dlsm.read_history(tmp)["step"].tolist() == [0.0]
    again = sim.finish()  # once: the same result, summary.json untouched
    assert again["status"] == r["status"] and again["message"] == r["message"]
