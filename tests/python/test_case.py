"""The case in Python: the library's reader and check, with the CLI's validation and messages."""
import os
import shlex

import pytest

from conftest import UNIT_TESTS, dlsm, run_cli, source
import subprocess

SLIDING = source("tests", "data", "restart_sliding.toml")


def test_overrides_as_a_dict_are_the_set_options(tmp):
    over = {"materials.rock.E": 2.5e9, "stages[0].steps": 37, "output.vtk": False, "stages[0].gravity": [1.0, 0.0, -9.0],
            "title": "renamed"}
    c = dlsm.load_case(SLIDING, over)
    assert c.input["materials"]["rock"]["E"] == 2.5e9
    assert c.input["stages"][0]["steps"] == 37
    assert c.input["output"]["vtk"] is False
    assert c.input["stages"][0]["gravity"] == [1.0, 0.0, -9.0]
    assert c.title == "renamed"
    # The same overrides as --set give the same resolved input: the CLI's resolved.toml against Python's.
    sets = []
    for k, v in [("materials.rock.E", "2.5e9"), ("stages[0].steps", "37"), ("output.vtk", "false"),
                 ("stages[0].gravity", "[1.0, 0.0, -9.0]"), ("title", "renamed")]:
        sets += ["--set", f"{k}={v}"]
    run_cli("run", SLIDING, "-q", "--out", os.path.join(tmp, "cli"), *sets)
    sim = dlsm.Simulation(c, os.path.join(tmp, "py"))
    sim.finish()
    assert open(os.path.join(tmp, "cli", "resolved.toml")).read() == open(os.path.join(tmp, "py", "resolved.toml")).read()


def test_parse_case_from_python_data_is_the_case_file():
    c = dlsm.load_case(SLIDING)
    d = dlsm.parse_case(c.input, base_dir=os.path.dirname(SLIDING))
    assert d.input == c.input
    assert d.check()["derived"] == c.check()["derived"]
    with open(SLIDING) as fh:
        t = dlsm.parse_case(fh.read(), overrides={"stages[0].steps": 5})
    assert t.input["stages"][0]["steps"] == 5


def test_check_returns_the_derived_values():
    r = dlsm.load_case(SLIDING).check()
    sim_particles = r["derived"]["particles"] if "particles" in r["derived"] else None
    assert r["dt"] > 0 and r["seconds_per_step"] > 0
    assert r["stages"][0]["name"] == "slide" and r["stages"][0]["steps"] == 400
    assert abs(r["stages"][0]["simulated"] - 400 * r["dt"]) < 1e-12 * 400 * r["dt"] + 1e-15
    _, out = run_cli("check", SLIDING)
    assert r["report"].splitlines()[0].split("(")[0].strip() in out
    assert sim_particles is None or sim_particles > 0


def test_a_python_value_that_is_no_toml_value_is_refused_by_key():
    with pytest.raises(dlsm.InputError, match=r"materials.rock.E = .*expected a bool, int, float, str, dict or list"):
        dlsm.load_case(SLIDING, {"materials.rock.E": object()})


def probes(tmpdir):
    """The bad-input probes of tests/io/bad_input_test.cpp, written by its BadInputProbes test."""
    env = dict(os.environ, DLSM_BAD_INPUT_DUMP=tmpdir)
    subprocess.run([UNIT_TESTS, "--gtest_filter=BadInputProbes.*"], env=env, check=True, stdout=subprocess.DEVNULL)
    names = sorted(f[:-5] for f in os.listdir(tmpdir) if f.endswith(".toml"))
    assert len(names) >= 40
    return names


def test_every_bad_input_probe_raises_the_clis_message(tmp):
    for name in probes(tmp):
        case = os.path.join(tmp, name + ".toml")
        extra = shlex.split(open(os.path.join(tmp, name + ".args")).read())
        sets = [extra[k + 1] for k in range(0, len(extra), 2) if extra[k] in ("--set", "-s")]
        assert len(sets) * 2 == len(extra), f"{name}: arguments other than --set: {extra}"
        code, out = run_cli("check", case, *extra, check=False)
        assert code == 2, f"{name}: {out}"
        with pytest.raises(dlsm.InputError) as e:
            dlsm.load_case(case, sets).check()
        assert f"error: {e.value}" in out, f"{name}: Python says\n  {e.value}\nthe CLI:\n{out}"
        assert "internal" not in str(e.value)


def test_a_missing_case_file_raises_the_clis_message(tmp):
    f = os.path.join(tmp, "nope.toml")
    _, out = run_cli("check", f, check=False)
    with pytest.raises(dlsm.InputError) as e:
        dlsm.load_case(f)
    assert f"error: {e.value}" in out


def test_the_case_fuzzers_regressions_raise_the_clis_message():
    """fuzz/regressions/case/: each file whose first line is '# expect: TEXT' is refused with TEXT, by the
    module as by the program ('#set key=value' lines are its overrides)."""
    d = source("fuzz", "regressions", "case")
    checked = 0
    for name in sorted(os.listdir(d)):
        path = os.path.join(d, name)
        text = open(path, encoding="utf-8", errors="replace").read()
        if not text.startswith("# expect: ") or text.startswith("# expect: ok"):
            continue
        expect = text[len("# expect: "):text.index("\n")]
        sets = [line[len("#set "):] for line in text.splitlines() if line.startswith("#set ")]
        code, out = run_cli("check", path, *sum((["--set", s] for s in sets), []), check=False)
        assert code == 2, f"{name}: {out}"
        with pytest.raises(dlsm.InputError) as e:
            dlsm.load_case(path, sets).check()
        assert expect in str(e.value), name
        assert f"error: {e.value}" in out, f"{name}: Python says\n  {e.value}\nthe CLI:\n{out}"
        checked += 1
    assert checked >= 10
