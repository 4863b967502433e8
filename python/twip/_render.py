"""Frames of a closed-loop run as numpy arrays, rendered as `twip render
--run DIR` renders them (docs/rendering.md, docs/python.md)."""
import os

from . import _twip


def render_frames(run_dir, camera="chase", fps=30.0, width=640, height=360, *, ghost=True, estimate=True,
                  tracker=True, tracker_trail=10, ghost_resync=1.0, side_camera=None, side_by_side=False,
                  shadows=False, reflections=True, samples=0, model=None, max_frames=None):
    """The video frames of the run in `run_dir` (written by twip.run(...,
    out=run_dir) or `twip run --out`; it reads trace.json, trace.csv and
    tracker.csv), each a (height, width, 3) uint8 RGB numpy array, row 0 at
    the top: the pixels of the PNG frames of `twip render --run run_dir
    --png` with the same options (--camera, --fps, --width, --height,
    --no-ghost, --no-estimate, --no-tracker, --tracker-trail, --ghost-resync,
    --side-camera, --side-by-side, --shadows, --no-reflections, --samples,
    --model). Frame k shows the run at k / fps. Rendered off screen (OSMesa);
    each 640 x 360 frame takes 0.7 MB, so a long run at full size wants
    max_frames (the first frames only) or a lower fps."""
    if not hasattr(_twip, "render_run"):
        raise RuntimeError("this build of twip has no rendering (render/ needs OSMesa, docs/rendering.md)")
    for name, v, lo in (("width", width, 2), ("height", height, 2), ("tracker_trail", tracker_trail, 0),
                        ("samples", samples, -1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo} (got {v!r})")
    if width % 2 or height % 2:
        raise ValueError(f"width and height must be even, as the tool's videos (got {width} x {height})")
    if not 1 <= float(fps) <= 1000:
        raise ValueError(f"fps must be in [1, 1000] (got {fps!r})")
    if max_frames is not None and (isinstance(max_frames, bool) or not isinstance(max_frames, int)
                                   or max_frames < 0):
        raise ValueError(f"max_frames must be an integer >= 0 (got {max_frames!r})")
    if (side_camera or side_by_side) and width % 4:
        raise ValueError(f"side by side, width must be a multiple of 4 (two even halves; got {width})")
    if side_camera and side_by_side:
        raise ValueError("side_camera and side_by_side exclude each other (one right half)")
    if side_by_side and not ghost:
        raise ValueError("side_by_side draws the c-model: it needs ghost=True")
    run_dir = os.fspath(run_dir)
    if not os.path.isfile(os.path.join(run_dir, "trace.json")):
        raise FileNotFoundError(f"{run_dir}/trace.json: not a run folder (twip.run(scenario, out=DIR) writes one)")
    return _twip.render_run(run_dir, "" if model is None else os.fspath(model), camera, side_camera or "",
                            bool(side_by_side), float(fps), width, height, bool(ghost), bool(estimate),
                            bool(tracker), tracker_trail, float(ghost_resync), bool(shadows), bool(reflections),
                            samples, -1 if max_frames is None else max_frames)
