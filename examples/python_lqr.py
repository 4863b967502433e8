"""An LQR on the robot's own sensors, written in Python, in the loop of the twin.

Each 5 ms tick it gets the raw registers the MCU reads and returns PWM
duties: the tilt from a complementary filter of the gyro and the
accelerometer, the distance from the encoders (thesis 3.29), the heading
from the gyro; the gain is the in-tree design of the encoder_lqr example
(twip.encoder_lqr_gain: the n-model's LQR, discretized at 5 ms).

    PYTHONPATH=build/python .venv/bin/python examples/python_lqr.py [scenario.json]
"""
import math
import sys

import twip

DT = 0.005  # [s] the robot's tick
ACC_LSB = 3.9e-3 * 9.81  # [m/s^2 per LSB] ADXL345 (thesis 3.2.1)
GYRO_LSB = math.pi / 180 / 16.4  # [rad/s per LSB] ITG-3050 (3.2.2)
COUNTS_PER_RAD = 3600 / (2 * math.pi)  # encoders: 900 CPR x 4 (2.3.2)
R_W = 0.033  # [m] wheel radius (Table A.1)
U_BATTERY = 7.4  # [V] the PWM's full scale
FALL = math.radians(45)  # [rad] motors off beyond this tilt


class Lqr:
    def __init__(self):
        self.K = twip.encoder_lqr_gain(DT)
        self.x = None  # d, theta, alpha, v_alpha, v_d, v_theta
        self.enc = None
        self.phi = 0.0  # [rad] mean wheel angle relative to the body

    def __call__(self, registers, rx_bytes):
        acc, gyro = registers["acc"], registers["gyro"]
        enc = (registers["encoder_R"], registers["encoder_L"])
        tilt_acc = math.atan2(acc[2] * ACC_LSB, acc[0] * ACC_LSB)
        rate, heading_rate = gyro[1] * GYRO_LSB, gyro[0] * GYRO_LSB
        if self.x is None:
            self.x, self.enc = [0.0, 0.0, tilt_acc, 0.0, 0.0, 0.0], enc
        step = [((e - e0 + 32768) % 65536 - 32768) for e, e0 in zip(enc, self.enc)]  # counters wrap
        self.enc = enc
        dphi = 0.5 * (step[0] + step[1]) / COUNTS_PER_RAD
        self.phi += dphi
        x = self.x
        x[2] = 0.98 * (x[2] + rate * DT) + 0.02 * tilt_acc
        x[3] = rate
        x[0] = R_W * (self.phi + x[2])
        x[4] = R_W * (dphi / DT + rate)
        x[1] += heading_rate * DT
        x[5] = heading_rate
        if abs(x[2]) > FALL:
            return 0, 0
        duties = []
        for row in self.K:
            u = -sum(k * xi for k, xi in zip(row, x))  # [V]
            duties.append(round(max(-1000.0, min(1000.0, u / U_BATTERY * 1000))))
        return duties[0], duties[1]


if __name__ == "__main__":
    scenario = sys.argv[1] if len(sys.argv) > 1 else "scenarios/balance_5deg.json"
    summary = twip.run(scenario, controller=Lqr())
    print(f"fell: {summary['fell']}, max |alpha| {summary['max_abs_alpha_deg']:.2f} deg, hold {summary['hold']}")
