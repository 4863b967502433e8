"""twip.linearize, twip.design and twip.estimator_design against the numbers
`build/twip linearize` and `build/twip design` print (JSON keeps every bit
of a double) and the float gains the firmware is compiled with (the
generated runtime headers)."""
import json
import re
import subprocess

import numpy as np
import pytest

import twip
from conftest import BUILD


def tool_json(tool, *args):
    return json.loads(subprocess.run([str(tool), *args, "--json"], check=True, capture_output=True,
                                     text=True).stdout)


def complex_of(pairs):
    return np.array([re + 1j * im for re, im in pairs])


def assert_same_system(py, cli):
    assert py["states"] == cli["states"] and py["inputs"] == cli["inputs"]
    assert np.array_equal(py["A"], np.array(cli["A"]))
    assert np.array_equal(py["B"], np.array(cli["B"]))
    assert np.array_equal(py["eigenvalues"], complex_of(cli["eigenvalues"]))
    assert py["dt"] == cli["dt"]


def header_floats(path, start):
    """The float literals of the initializer that begins at `start` in a
    generated header, in order (written with 9 digits: each reads back to
    the float the firmware holds)."""
    text = path.read_text()
    block = text[text.index(start):]
    block = block[:block.index("};")]
    return np.array([float(x) for x in re.findall(r"(-?[0-9.]+(?:e[-+]?[0-9]+)?)f\b", block)], dtype=np.float32)


@pytest.mark.parametrize("args", [["--model", "c"], ["--model", "n", "--discrete", "0.005"],
                                  ["--model", "g"], ["--model", "c", "--decoupled", "--discrete", "0.005"]])
def test_analytic_linearization_is_the_tools(args, twip_tool):
    cli = tool_json(twip_tool, "linearize", *args)
    py = twip.linearize(args[1], decoupled="--decoupled" in args,
                        discrete=0.005 if "--discrete" in args else None)
    if "--decoupled" in args:
        for part in ("forward", "heading"):
            assert_same_system(py[part], cli[part])
            assert np.array_equal(py[part]["continuous_eigenvalues"],
                                  complex_of(cli[part]["continuous_eigenvalues"]))
        assert py["coupling_residual"] == cli["coupling_residual"]
    else:
        assert_same_system(py, cli)
    if args == ["--model", "c"]:  # the thesis's d-form order (docs/model.md)
        assert py["states"] == ["d", "theta", "alpha", "v_alpha", "v_d", "v_theta", "i_R", "i_L"]
        assert py["A"].shape == (8, 8) and py["B"].shape == (8, 2)


@pytest.mark.parametrize("discrete", [None, 0.005])
def test_mujoco_linearization_is_the_tools(discrete, twip_tool):
    cli = tool_json(twip_tool, "linearize", "--source", "mujoco",
                    *([] if discrete is None else ["--discrete", str(discrete)]))
    py = twip.linearize(source="mujoco", discrete=discrete)
    assert_same_system(py, cli)
    assert py["physics_dt"] == cli["physics_dt"] and py["z_equilibrium"] == cli["z_equilibrium"]
    assert np.array_equal(py["continuous_eigenvalues"], complex_of(cli["continuous_eigenvalues"]))
    assert py["A"].shape == (16, 16)


def test_bad_linearization_requests_name_the_option():
    with pytest.raises(ValueError, match="'x'"):
        twip.linearize("x")
    with pytest.raises(ValueError, match="multiple"):
        twip.linearize(source="mujoco", discrete=0.0015)
    with pytest.raises(ValueError, match="model must be 'c'"):
        twip.linearize("n", source="mujoco")
    with pytest.raises(ValueError, match="discrete"):
        twip.linearize(discrete=-1)


def test_the_lqr_gain_is_the_tools_and_the_firmwares(twip_tool):
    cli = tool_json(twip_tool, "design")
    d = twip.design()
    for name in ("K", "K_Fw", "K_He"):
        assert np.array_equal(d[name], np.array(cli[name])), name
    assert d["states"] == cli["states"] and d["K"].shape == (2, 8)
    for part in ("coupled", "forward", "heading"):
        assert_same_system(d[part], cli[part])
    assert np.array_equal(d["closed_loop_eigenvalues"], complex_of(cli["closed_loop_eigenvalues"]))
    # the closed loop of the discrete design is stable
    assert np.all(np.abs(d["closed_loop_eigenvalues"]) < 1)
    header = BUILD / "controller/generated/controller/generated/runtime_params.h"
    assert np.array_equal(d["K"].astype(np.float32).ravel(), header_floats(header, "kK["))


def test_the_estimator_gains_are_the_firmwares():
    e = twip.estimator_design()
    header = BUILD / "estimator/generated/estimator/generated/runtime_params.h"
    f = header_floats(header, "kCqlkf =")
    A_l, B_l, C_l, M_l = f[:36], f[36:48], f[48:72], f[72:96]
    assert e["states"] == ["alpha", "v_alpha", "v_d", "v_theta", "i_R", "i_L"]
    assert np.array_equal(e["A_l"].astype(np.float32).ravel(), A_l)
    assert np.array_equal(e["B_l"].astype(np.float32).ravel(), B_l)
    assert np.array_equal(e["C_l"].astype(np.float32).ravel(), C_l)
    assert np.array_equal(e["M_l"].astype(np.float32).ravel(), M_l)
    # M_l is the stationary Kalman gain of P_l (estimator/design.h)
    P, C, R = e["P_l"], e["C_l"], e["R_l"]
    assert np.allclose(e["M_l"], P @ C.T @ np.linalg.inv(C @ P @ C.T + R), rtol=1e-9, atol=0)
    assert len(e["sg_smooth"]) == 15 and np.isclose(e["sg_smooth"].sum(), 1.0, rtol=0, atol=1e-12)


def test_other_estimator_weights():
    twin, c2 = twip.estimator_design(), twip.estimator_design("table_c2")
    assert c2["weights"]["q_omega"] == 1.4464e-17 and not np.array_equal(twin["M_l"], c2["M_l"])
    more = twip.estimator_design({"q_omega": 1e-9})
    assert more["weights"]["q_omega"] == 1e-9 and not np.array_equal(more["M_l"], twin["M_l"])
    with pytest.raises(ValueError, match="q_alpha"):  # names the known weights
        twip.estimator_design({"q_nope": 1.0})
    with pytest.raises(ValueError, match="table_c2"):
        twip.estimator_design("nope")
