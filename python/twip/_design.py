"""Linearizations and designs as numpy arrays (docs/python.md): the
analytic models and the MuJoCo twin as `twip linearize` gives them, the
controller design of `twip design`, the CQLKF's design."""
import os

from . import _twip
from ._core import data_dir


def linearize(model="c", decoupled=False, discrete=None, source="model"):
    """The linearization of `twip linearize --model M [--decoupled]
    [--discrete dt] [--source mujoco]` as a dict: "states", "inputs" (names),
    "A", "B" (numpy), "dt" (0: continuous), "eigenvalues" (of A, complex,
    sorted by real part); with `discrete` also "continuous_eigenvalues".

    source "model": the analytic model of Table A.1 upright at rest, model
    "c" (with currents), "n" (without) or "g" (on the ground), in the
    thesis's state orders (docs/model.md); decoupled=True gives "forward" and
    "heading" systems (inputs u_Fw = u_R + u_L, u_He = u_R - u_L) and
    "coupling_residual". discrete: [s] ZOH sample time.

    source "mujoco": the twin (mjcf/scene.xml with linear friction) by
    finite differences around its settled upright pose, 16 states (qpos,
    qvel, currents), discrete over its physics step ("physics_dt") or over
    `discrete` (a multiple of it) with the input held; "continuous_eigenvalues"
    are log(z) / physics_dt, "z_equilibrium" [m] the settled axle height offset."""
    dt = 0.0 if discrete is None else float(discrete)
    if not 0 <= dt < float("inf"):
        raise ValueError(f"discrete must be a sample time > 0 [s] (got {discrete!r})")
    if source == "model":
        return _twip.linearize(model, bool(decoupled), dt)
    if source == "mujoco":
        if model != "c":
            raise ValueError("source 'mujoco' linearizes the twin, which has motor currents: model must be 'c'")
        if decoupled:
            raise ValueError("source 'mujoco' gives the twin's full state; decoupled applies to the analytic models")
        return _twip.linearize_mujoco(os.path.join(data_dir(), "mjcf", "scene.xml"), dt)
    raise ValueError(f"unknown source {source!r} (known: 'model', 'mujoco')")


def design():
    """The controller design of `twip design --json` (thesis 5.4) as numpy
    arrays: "K" (2 x 8, u_C = K e_C in the order "states", the c-d model's),
    "K_Fw" (1 x 5), "K_He" (1 x 3), the discrete models "coupled", "forward",
    "heading" (dicts as linearize returns), "closed_loop_eigenvalues",
    "dare_residual", "dt". The firmware runs K in float (the generated
    controller/runtime header). The domains of attraction: `twip design --json`."""
    return _twip.design()


def estimator_design(weights="twin"):
    """The CQLKF's design (thesis 6.3, estimator/design.h) as numpy arrays:
    the lower part's discrete model "A_l", "B_l" in x_l = "states" (alpha,
    v_alpha, v_d, v_theta, i_R, i_L), "C_l", the weights "Q_l", "R_l", the a
    priori covariance "P_l" and the update gain "M_l" (6 x 4, (6.16)), the
    heading gain "m_theta" (6.35) and its "p_theta", the Savitzky-Golay
    weights of the clock estimation "sg_smooth", "sg_derivative", the
    "weights" used, "dare_residual".

    weights: "twin" (what the firmware runs, the default), "table_c2" (the
    thesis's Table C.2), or a dict of Table C.2's weights by name
    ({"q_omega": 1e-9}) over the "twin" set, as a scenario's
    "estimator_weights" (docs/estimator.md)."""
    if isinstance(weights, str):
        return _twip.estimator_design(weights, {})
    if isinstance(weights, dict):
        return _twip.estimator_design("twin", {str(k): float(v) for k, v in weights.items()})
    raise TypeError(f"weights must be 'twin', 'table_c2' or a dict of weights (got {type(weights).__name__})")
