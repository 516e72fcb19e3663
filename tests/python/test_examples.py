"""The Python examples (examples/python/), reduced: the servo-controlled triaxial test and the Monte-Carlo wedge."""
import os
import sys

import numpy as np
import pytest

from conftest import dlsm, run_cli, source, summary

sys.path.insert(0, source("examples", "python"))
import triaxial  # noqa: E402
import wedge_monte_carlo  # noqa: E402

STEPS = 8000  # of the shear stage: axial strain 2.3e-4, past the elastic part


def modulus(strain, sigma1, lo=2e-5, hi=1.2e-4):
    """The slope of sigma1 over the axial strain in [lo, hi] (the elastic part of the curve)."""
    k = (strain > lo) & (strain < hi)
    assert k.sum() >= 10
    return np.polyfit(strain[k], sigma1[k], 1)[0]


def test_triaxial_servo_holds_the_confinement_and_gives_the_fixed_confinement_modulus(tmp):
    py = os.path.join(tmp, "py")
    args = triaxial.parse(["--out", py, "--steps", str(STEPS), "--plot"])
    result, header, data = triaxial.run(args)
    assert result["status"] == "completed"
    s = summary(py)
    assert s["stages"][0]["end"] == "script"  # the servo ended the confinement once it held sigma3
    assert s["stages"][1]["steps"] == STEPS
    lateral = data[:, [header.index(c) for c in ("sigma_east", "sigma_west", "sigma_north", "sigma_south")]]
    err = np.abs(lateral / args.sigma3 - 1).max()
    print(f"lateral stress within {100 * err:.3f} % of sigma3")
    assert err < 0.01
    strain, sigma1 = data[:, header.index("axial_strain")], data[:, header.index("sigma1")]
    assert strain[-1] == pytest.approx(args.rate * STEPS * s["time_step"], rel=0.02)
    assert os.path.getsize(os.path.join(py, "stress_strain.png")) > 10_000
    # The same cube under fixed pressures, from the CLI.
    cli = os.path.join(tmp, "cli")
    run_cli("run", source("examples", "python", "triaxial_pressure.toml"), "-q", "--out", cli, "--set",
            f"stages[1].steps={STEPS}")
    h = dlsm.read_history(cli)
    m = h["stage"] == "shear"
    gauge = 1.0 - 0.1
    dz = h["top.uz"][m] - h["bottom.uz"][m]
    e_cli = modulus(-(dz - dz[0]) / gauge, h["top.fz"][m] / 1.0)
    e_py = modulus(strain, sigma1)
    print(f"elastic modulus: servo {e_py / 1e9:.4f} GPa, fixed confinement {e_cli / 1e9:.4f} GPa")
    assert e_py == pytest.approx(e_cli, rel=0.02)


def test_monte_carlo_wedge_reduced(tmp):
    out = os.path.join(tmp, "mc")
    args = wedge_monte_carlo.parse(["--out", out, "--samples", "1", "--bisections", "1"])
    data, p_mc, p_hb = wedge_monte_carlo.run(args)  # checks that the wedge slides at 31.5 and stays at 35.5 deg
    lo, hi = data[0, 3], data[0, 4]
    assert hi - lo == pytest.approx(2.0)
    assert abs(0.5 * (lo + hi) - wedge_monte_carlo.HOEK_BRAY) < 0.05 * wedge_monte_carlo.HOEK_BRAY
    assert p_mc == pytest.approx(wedge_monte_carlo.normal_cdf((hi - args.friction_mean) / args.friction_sd))
    # A release resumed from the Python checkpoint is the CLI's run of the whole case at that friction.
    kn, ks = data[0, 1], data[0, 2]
    ck = os.path.join(out, "sample_0", "checkpoint.h5")
    resumed = os.path.join(out, "sample_0", f"phi_{hi:.4f}")
    cli = os.path.join(tmp, "cli")
    run_cli("run", wedge_monte_carlo.CASE, "-q", "--out", cli, "--set", f"joints[0].kn={kn!r}", "--set",
            f"joints[0].ks={ks!r}", "--set", f"{wedge_monte_carlo.FRICTION}={hi!r}")
    assert os.path.exists(ck)
    assert summary(resumed)["state_digest"] == summary(cli)["state_digest"]
