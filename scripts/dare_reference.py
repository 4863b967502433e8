#!/usr/bin/env python3
"""The CQLKF's lower gain M_l of Table C.2 in 90-digit arithmetic: the reference the design tests.

Solves the filter DARE of the lower model (6.11) with the weights of (6.27),
(6.28) by the structure-preserving doubling algorithm in mpmath at 90
significant digits and prints the slowest error pole of (I - M_l C_l) A_l
and M_l. The model is read from the generated estimator header (A_l, C_l
as the firmware has them, in float), the weights are Table C.2's unless
given. tests/estimator/design_test.cc holds the design, solved in quad
precision from the double model, to these numbers (`EstimatorDesign.
TableC2GainAgainstNinetyDigits`); in double precision the same iteration
returns a slowest pole of 0.99957 instead of 0.93924 (docs/decisions.md,
"The DARE in quadruple precision").

    .venv/bin/python scripts/dare_reference.py [--header H] [--weights JSON] [--digits 90]

Needs mpmath (installed by scripts/bootstrap.sh).
"""
import argparse
import json
import os
import re
import sys

import mpmath as mp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEADER = os.path.join(ROOT, "build", "estimator", "generated", "estimator", "generated",
                      "runtime_params.h")
TABLE_C2 = {"q_alpha": "1", "q_valpha": "8.6756e-28", "q_omega": "1.4464e-17", "q_i": "5.0793e12",
            "r_Ed": "3.4009e5", "r_Gx": "8333", "r_Gy": "4.3985e-27", "r_Sz": "6.5133e13"}
R_W, D_W = "0.033", "0.049"  # Table A.1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--header", default=HEADER)
    ap.add_argument("--weights", default="{}", help="JSON object of lower weights over Table C.2's")
    ap.add_argument("--digits", type=int, default=90)
    a = ap.parse_args()
    mp.mp.dps = a.digits
    if not os.path.exists(a.header):
        sys.exit("dare_reference: %s not found (build the project first)" % a.header)
    text = open(a.header).read()
    i = text.find("kCqlkf = {")
    rows = [[v.strip().rstrip("f") for v in r.split(",") if v.strip()]
            for r in re.findall(r"\{([-0-9.e, f]+)\}", text[i:])]
    six = [r for r in rows if len(r) == 6]
    A = mp.matrix([[mp.mpf(v) for v in r] for r in six[:6]])
    C = mp.matrix([[mp.mpf(v) for v in r] for r in six[6:10]])
    w = dict(TABLE_C2)
    w.update({k: str(v) for k, v in json.loads(a.weights).items()})
    rw, dw = mp.mpf(R_W), mp.mpf(D_W)
    T = mp.eye(6)
    T[2, 1], T[2, 2], T[2, 3] = -1, 1 / rw, dw / rw  # (6.26)
    T[3, 1], T[3, 2], T[3, 3] = -1, 1 / rw, -dw / rw
    D = mp.diag([mp.mpf(w[k]) for k in ("q_alpha", "q_valpha", "q_omega", "q_omega", "q_i", "q_i")])
    r = [mp.mpf(w[k]) for k in ("r_Ed", "r_Gx", "r_Gy", "r_Sz")]
    Q = T.T * D * T  # (6.27)
    # SDA on the dual (A^T, C^T): A_k, G_k = C^T R^-1 C, H_k = Q -> P.
    Ak, Gk, Hk, I = A.T, C.T * mp.diag([1 / x for x in r]) * C, Q, mp.eye(6)
    for _ in range(100):
        W = mp.inverse(I + Gk * Hk)
        Ak, Gk, Hk = Ak * W * Ak, Gk + Ak * W * Gk * Ak.T, Hk + Ak.T * Hk * W * Ak
    P = Hk
    M = P * C.T * mp.inverse(C * P * C.T + mp.diag(r))
    lam = max(abs(e) for e in mp.eig((I - M * C) * A)[0])
    print("slowest error pole |lambda| %s, time constant %s s" % (
        mp.nstr(lam, 15), mp.nstr(-mp.mpf("0.005") / mp.log(lam), 10)))
    print("M_l (rows alpha, v_alpha, v_d, v_theta, i_R, i_L; columns y_E,delta, y_G,x, y_G,y, y_S,z):")
    for i in range(6):
        print("  " + "  ".join(mp.nstr(M[i, j], 12) for j in range(4)))


if __name__ == "__main__":
    main()
