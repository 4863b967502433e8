"""The examples of examples/ run, on short scenarios (the LQR example:
test_controllers.py)."""
import numpy as np
import pandas as pd
from PIL import Image

from frames_matplotlib import strip
from rollout_pandas import summarize

SHORT = {"version": 1, "model": "scene.xml", "duration": 1.5, "seed": 7, "start": {"alpha_deg": 5},
         "settle_time": 0.5, "setpoints": [[0.2, 0.02, 0.0, 0.0]]}


def test_a_rollout_into_pandas(capsys):
    runs = summarize(SHORT, 4, threads=2)
    assert isinstance(runs, pd.DataFrame)
    assert runs["index"].tolist() == [0, 1, 2, 3] and runs["seed"].is_unique
    assert runs["success"].dtype == bool and runs["p_body_mass"].nunique() == 4
    assert "4 runs" in capsys.readouterr().out


def test_frames_into_matplotlib(tmp_path):
    out = tmp_path / "strip.png"
    frames = strip(SHORT, out)
    assert len(frames) == 4 and all(f.shape == (270, 480, 3) for f in frames)
    assert not np.array_equal(frames[0], frames[-1])  # the robot moved between the first and the last
    figure = np.asarray(Image.open(out).convert("RGB"))
    assert figure.shape[1] > 4 * 200 and figure.std() > 10
