"""twip.render_frames against the PNG frames `build/twip render --run` writes
for the same run folder: the same renderer, overlays and frame times, so the
same pixels."""
import subprocess

import numpy as np
import pytest
from PIL import Image

import twip

SIZE = (320, 180)  # [px] width, height: small, the suite's share
FPS = 8.0
SHORT = {"version": 1, "model": "scene.xml", "duration": 1.0, "seed": 7, "start": {"alpha_deg": 5},
         "settle_time": 0.5}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("render_run")
    twip.run(SHORT, out=d)
    return d


def tool_frames(tool, run_dir, out, *extra):
    subprocess.run([str(tool), "render", "--run", str(run_dir), "--png", "--no-mp4", "--width", str(SIZE[0]),
                    "--height", str(SIZE[1]), "--fps", str(FPS), "--out", str(out), *extra],
                   check=True, capture_output=True)
    return [np.asarray(Image.open(p).convert("RGB")) for p in sorted((out / "frames").glob("frame_*.png"))]


@pytest.mark.parametrize("extra", [[], ["--camera", "top", "--no-ghost", "--no-tracker"]])
def test_frames_are_the_tools_pngs(run_dir, tmp_path, twip_tool, extra):
    kwargs = {"camera": "top", "ghost": False, "tracker": False} if extra else {}
    frames = twip.render_frames(run_dir, fps=FPS, width=SIZE[0], height=SIZE[1], **kwargs)
    pngs = tool_frames(twip_tool, run_dir, tmp_path / "cli", *extra)
    assert len(frames) == len(pngs) >= SHORT["duration"] * FPS
    for k, (frame, png) in enumerate(zip(frames, pngs)):
        assert frame.shape == (SIZE[1], SIZE[0], 3) and frame.dtype == np.uint8
        assert np.array_equal(frame, png), f"frame {k}"
    # the robot moves and the frames show it: not one picture repeated
    assert not np.array_equal(frames[0], frames[-1])
    assert frames[0].std() > 10  # a scene, not a blank


def test_max_frames_and_bad_input(run_dir, tmp_path):
    assert len(twip.render_frames(run_dir, fps=FPS, width=SIZE[0], height=SIZE[1], max_frames=2)) == 2
    with pytest.raises(ValueError, match="even"):
        twip.render_frames(run_dir, width=321)
    with pytest.raises(FileNotFoundError, match="trace.json"):
        twip.render_frames(tmp_path)
    with pytest.raises(RuntimeError, match="nope"):
        twip.render_frames(run_dir, camera="nope", width=SIZE[0], height=SIZE[1], max_frames=1)
