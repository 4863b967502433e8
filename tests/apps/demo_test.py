"""`twip demo` (and scripts/demo.sh's main job) leaves the video, the report
and the MCAP file at the top of its folder and names them: a reduced demo
(6 s, a small video) checked for a video of its own length (ffprobe), a
report.html that opens in headless Chromium with the video loaded
(tests/apps/report_pages_test.py), and a run.mcap the mcap reader reads in
time order per channel, within the run. The full demo's length comes from its scenario.

    demo_test.py TWIP_EXE WORKDIR
"""
import json
import pathlib
import shutil
import subprocess
import sys

from mcap.reader import make_reader

import report_pages_test as pages

TWIP, WORK = sys.argv[1], pathlib.Path(sys.argv[2])
ROOT = pathlib.Path(__file__).resolve().parents[2]
DURATION = 6.0


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    out = WORK / "demo"
    r = subprocess.run([TWIP, "demo", "--out", str(out), "--duration", str(DURATION), "--width", "320",
                        "--height", "180", "--fps", "10"], capture_output=True, text=True)
    pages.check(r.returncode == 0, f"twip demo: exit {r.returncode}\n{r.stdout}\n{r.stderr}")
    for name in ("run.mp4", "report.html", "run.mcap"):
        pages.check((out / name).is_file(), f"{name} missing")
        pages.check(f"twip demo: {out / name}: " in r.stderr, f"twip demo does not name {name}:\n{r.stderr}")
    probe = json.loads(subprocess.run(
        ["ffprobe", "-v", "error", "-show_entries", "format=duration:stream=codec_name,width,height", "-of", "json",
         str(out / "run.mp4")], capture_output=True, text=True, check=True).stdout)
    pages.check(abs(float(probe["format"]["duration"]) - DURATION) <= 0.1, f"video duration: {probe}")
    pages.check(probe["streams"][0]["codec_name"] == "h264" and probe["streams"][0]["width"] == 320, f"{probe}")
    pages.open_page(out / "report.html", video=True)
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        pages.check(summary is not None and len(summary.channels) > 5, "run.mcap: too few channels")
        per_channel = {}
        for _, channel, m in reader.iter_messages(log_time_order=False):
            per_channel.setdefault(channel.topic, []).append(m.log_time)
    times = sorted(t for ts in per_channel.values() for t in ts)
    pages.check(len(times) > 100, f"run.mcap: {len(times)} messages")
    for topic, ts in per_channel.items():
        pages.check(ts == sorted(ts), f"run.mcap: {topic} out of time order")
    pages.check(times and 0 <= times[0] and times[-1] <= DURATION * 1e9 + 1, "run.mcap: times outside the run")
    # The full demo (scripts/demo.sh, twip demo without --duration): at least 20 s with set points to watch.
    sc = json.loads((ROOT / "scenarios/square_2m.json").read_text())
    pages.check(sc["duration"] >= 20 and len(sc["setpoints"]) >= 4, "the demo scenario is too short")
    if pages.failures:
        sys.exit(1)
    print("demo: all checks pass")


if __name__ == "__main__":
    main()
