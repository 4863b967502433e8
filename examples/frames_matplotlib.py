"""Frames of a run into matplotlib: a closed-loop run written to a folder,
its video frames as numpy arrays (twip.render_frames, the renderer and
overlays of `twip render --run`), four of them in one figure saved as a PNG
(no display needed).

    PYTHONPATH=build/python .venv/bin/python examples/frames_matplotlib.py [scenario.json] [out.png]
"""
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402

import twip  # noqa: E402


def strip(scenario, out_png, panels=4, fps=4.0):
    """Runs the scenario, renders it at `fps`, draws `panels` frames spread
    over the run side by side into out_png; returns the frames drawn."""
    with tempfile.TemporaryDirectory() as run_dir:
        summary = twip.run(scenario, out=run_dir)
        frames = twip.render_frames(run_dir, fps=fps, width=480, height=270)
    picks = [round(k * (len(frames) - 1) / (panels - 1)) for k in range(panels)]
    fig, axes = plt.subplots(1, panels, figsize=(3 * panels, 2))
    for ax, k in zip(axes, picks):
        ax.imshow(frames[k])
        ax.set_title(f"t = {k / fps:.2f} s", fontsize=9)
        ax.axis("off")
    fig.suptitle(f"{summary['controller']}: max |alpha| {summary['max_abs_alpha_deg']:.1f} deg", fontsize=10)
    fig.savefig(out_png, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return [frames[k] for k in picks]


if __name__ == "__main__":
    strip(sys.argv[1] if len(sys.argv) > 1 else "scenarios/balance_5deg.json",
          sys.argv[2] if len(sys.argv) > 2 else "frames.png")
