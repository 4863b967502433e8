#!/usr/bin/env python3
"""How often a trajectory excites the clock parameter estimation (thesis
7.5.2): the variance of its heading rate v_theta over 1 s windows (every
second 5 ms sample, as a structure stores them) against sigma^2_min =
1 (rad/s)^2, and the recording rule applied to v_theta itself (a full
structure kept if above the threshold, then a 12 s break; else cleared and
refilled at once), for the file as it is and with its repeatable section
repeated (as a scenario's "repeat").

    .venv/bin/python scripts/clock_windows.py trajectory/reference/reference.csv [--repeat 98]

With --run DIR (a `twip run --out DIR` of that trajectory) it also prints how
much faster than the trajectory the closed loop turns: the rms of the true
v_theta minus its 285 ms moving average (the span of the tracker's
derivative filter, 15 x 20 ms), per interval of --interval seconds, beside
the trajectory's own.

    build/twip run --scenario scenarios/clock_761.json --duration 260 --out out/run260 --no-report
    .venv/bin/python scripts/clock_windows.py trajectory/reference/reference.csv --run out/run260
"""
import argparse
import statistics

SIGMA2_MIN = 1.0     # (rad/s)^2 (7.5.2)
GYRO_SETS = 100      # every second sample: 200 steps = 1 s
BREAK_STEPS = 2400   # 12 s at 5 ms
STRUCTURES = 8


def read(path):
    repeat_k, rows, header = None, [], None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                if line.startswith("# repeat_k:"):
                    repeat_k = [int(x) for x in line.split(":")[1].split()]
                continue
            if header is None:
                header = line.strip().split(",")
                continue
            rows.append(float(line.split(",")[header.index("v_theta")]))
    return rows, repeat_k


def variance(w):
    return statistics.variance(w)


def rule(v):
    kept, rejected, k, n = [], 0, 0, 2 * GYRO_SETS
    while k + n <= len(v):
        if variance(v[k:k + n:2]) > SIGMA2_MIN:
            kept.append(k)
            k += n + BREAK_STEPS
        else:
            rejected += 1
            k += n
    return kept, rejected


def fast_part_rms(v, n=57):
    """rms of v minus its centred n-sample moving average (edges left out)."""
    out = []
    for i in range(n, len(v) - n):
        w = v[i - n // 2:i + n // 2 + 1]
        out.append(v[i] - sum(w) / len(w))
    return statistics.fmean(x * x for x in out) ** 0.5 if out else float("nan")


def read_run(path):
    t, v = [], []
    with open(path) as f:
        header = f.readline().strip().split(",")
        it, iv = header.index("t_tick"), header.index("v_theta")
        for line in f:
            c = line.split(",")
            t.append(float(c[it]))
            v.append(float(c[iv]))
    return t, v


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trajectory")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--run", help="a `twip run --out` directory (its run.csv)")
    ap.add_argument("--interval", type=float, default=60.0)
    a = ap.parse_args()
    v, repeat_k = read(a.trajectory)
    n = 2 * GYRO_SETS
    vs = [variance(v[s:s + n:2]) for s in range(0, len(v) - n, 10)]
    vs_sorted = sorted(vs)
    print(f"{a.trajectory}: {len(v) * 0.005:.1f} s, max |v_theta| {max(abs(x) for x in v):.3f} rad/s, "
          f"rms {statistics.fmean(x * x for x in v) ** 0.5:.3f} rad/s")
    print(f"1 s windows (every 50 ms): variance median {vs_sorted[len(vs) // 2]:.3f}, largest "
          f"{vs_sorted[-1]:.3f} (rad/s)^2; above {SIGMA2_MIN}: {100 * sum(x > SIGMA2_MIN for x in vs) / len(vs):.1f} %")
    kept, rejected = rule(v)
    print(f"recording rule on the file: {len(kept)} kept at {[round(k * 0.005, 1) for k in kept]} s, {rejected} rejected")
    if a.repeat > 1:
        if not repeat_k:
            raise SystemExit(f"{a.trajectory}: no '# repeat_k:' line, cannot repeat")
        b, e = repeat_k
        full = v[:b] + v[b:e] * a.repeat + v[e:]
        kept, rejected = rule(full)
        gaps = [(kept[i + 1] - kept[i]) * 0.005 for i in range(len(kept) - 1)]
        first = kept[STRUCTURES - 1] * 0.005 + 1 if len(kept) >= STRUCTURES else None
        print(f"repeated x{a.repeat} ({len(full) * 0.005:.0f} s): {len(kept)} kept, {rejected} rejected, "
              f"one every {min(gaps):.0f}-{max(gaps):.0f} s; the 8th complete at {first} s")
    if a.run:
        print(f"fast part (minus a 285 ms average) of v_theta: trajectory {fast_part_rms(v):.3f} rad/s rms")
        t, vr = read_run(a.run + "/run.csv")
        a0 = 0.0
        while a0 < t[-1]:
            seg = [x for x, tt in zip(vr, t) if a0 <= tt < a0 + a.interval]
            if len(seg) > 200:
                print(f"  run {a0:.0f}-{a0 + a.interval:.0f} s: {fast_part_rms(seg):.3f} rad/s rms")
            a0 += a.interval


if __name__ == "__main__":
    main()
