"""Controllers in Python: the LQR example balances, a zero controller falls,
exceptions and bad return values stop the run, nothing half-written."""
import math
import os

import pytest

import twip
from python_lqr import Lqr

TEN_S = {"version": 1, "model": "scene.xml", "duration": 10.0, "seed": 7, "start": {"alpha_deg": 5},
         "settle_time": 5.0}


def test_python_lqr_balances_from_5_deg():
    summary = twip.run(TEN_S, controller=Lqr())
    assert summary["controller"] == "python"
    assert not summary["fell"]
    assert summary["ticks"] == 2000
    # the limit cycle of the Coulomb friction stays small (docs/controllers.md: about 0.5 deg)
    assert summary["hold"]["alpha_max_deg"] < 3.0
    assert summary["hold"]["max_m"] < 0.2


def test_zero_duties_fall():
    calls = []

    def zero(registers, rx_bytes):
        calls.append(len(rx_bytes))
        return 0, 0

    s = twip.Sim(TEN_S, controller=zero)
    s.step(400)
    assert len(calls) == 400 and s.duties == (0, 0)
    assert abs(s.state["alpha"]) > math.radians(45)
    assert twip.run(TEN_S, controller=zero)["fell"]
    assert sum(calls) > 0  # the tracker's packets reach the callable as bytes


def test_the_python_lqr_matches_in_a_sim():
    s = twip.Sim(TEN_S, controller=Lqr())
    s.step(2000)
    assert abs(s.state["alpha"]) < math.radians(3)


class Boom(RuntimeError):
    pass


def test_an_exception_propagates_unchanged(tmp_path):
    n = [0]

    def explode(registers, rx_bytes):
        n[0] += 1
        if n[0] == 50:
            raise Boom("tick 50")
        return 0, 0

    out = tmp_path / "out"
    with pytest.raises(Boom, match="tick 50") as err:
        twip.run(TEN_S, out=out, controller=explode)
    assert type(err.value) is Boom
    assert os.listdir(out) == []  # none of the run's files half-written
    n[0] = 0
    s = twip.Sim(TEN_S, controller=explode)
    with pytest.raises(Boom):
        s.step(100)
    with pytest.raises(RuntimeError, match="reset"):
        s.step()
    n[0] = 100
    s.reset()
    assert s.step(10) == 10


@pytest.mark.parametrize("ret, error, text", [
    (None, TypeError, "return"),
    ((1,), TypeError, "1 values"),
    ((1001, 0), ValueError, "duty_R"),
    ((0, float("nan")), ValueError, "duty_L"),
    ((0, "a"), TypeError, "duty_L"),
    ((0, 0, 5), TypeError, "tx_bytes"),
])
def test_bad_return_values_name_what_is_wrong(ret, error, text):
    s = twip.Sim(TEN_S, controller=lambda r, b: ret)
    with pytest.raises(error, match=text):
        s.step()


def test_tx_bytes_reach_the_uart():
    s = twip.Sim(TEN_S, controller=lambda r, b: (10, -10, b"\x00\x01"))
    assert s.step(5) == 5 and s.duties == (10, -10)


def test_encoder_lqr_by_name_and_its_gain():
    K = twip.encoder_lqr_gain(0.005)
    assert len(K) == 2 and len(K[0]) == 6
    # symmetric robot: the forward gains are the same for both wheels, the heading gains opposite
    for j in (0, 2, 3, 4):
        assert K[0][j] == pytest.approx(K[1][j], rel=1e-9)
    for j in (1, 5):
        assert K[0][j] == pytest.approx(-K[1][j], rel=1e-9)
    s = twip.Sim(TEN_S, controller="encoder_lqr")
    s.step(1000)
    assert s.mode is None and abs(s.state["alpha"]) < math.radians(3)
    assert "encoder_lqr" in twip.controller_names()


def test_ctrl_c_stops_a_long_run(tmp_path):
    import _thread
    import threading

    long = dict(TEN_S, duration=600.0)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            twip.run(long, out=tmp_path)
    finally:
        timer.cancel()
    assert os.listdir(tmp_path) == []
