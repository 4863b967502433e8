// twip._twip's rendering (python/twip/_render.py): the video frames of a run
// folder as `twip render --run DIR` renders them (render/run_video.h: the
// same renderer, overlays and frame times), as numpy arrays instead of an MP4.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.h"
#include "render/run_video.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace twip::python {
namespace {

using Frame = nb::ndarray<nb::numpy, uint8_t, nb::shape<-1, -1, 3>, nb::c_contig>;

// The frames, each H x W x 3 RGB, row 0 at the top, owning its pixels.
nb::list RenderRun(const std::string& dir, const std::string& model, const std::string& camera,
                   const std::string& side_camera, bool side_model, double fps, int width, int height,
                   bool ghost, bool estimate, bool tracker, int tracker_trail, double ghost_resync, bool shadows,
                   bool reflections, int samples, long max_frames) {
  render::RunVideoOptions o;
  o.recorder.mp4 = false;
  o.recorder.png = false;
  o.recorder.video.width = width;
  o.recorder.video.height = height;
  o.recorder.video.fps = fps;
  o.recorder.render.shadows = shadows;
  o.recorder.render.reflections = reflections;
  o.recorder.render.samples = samples;
  o.recorder.camera.name = camera;
  if (!side_camera.empty()) {
    o.recorder.side_camera = render::CameraSpec{};
    o.recorder.side_camera->name = side_camera;
  }
  o.recorder.side_model = side_model;
  o.recorder.max_frames = max_frames;
  o.ghost = ghost;
  o.estimate = estimate;
  o.tracker = tracker;
  o.tracker_trail = tracker_trail;
  o.ghost_resync = ghost_resync;
  std::vector<std::vector<uint8_t>*> frames;
  o.recorder.on_frame = [&frames](const render::Image& image) {
    frames.push_back(new std::vector<uint8_t>(image.rgb));
  };
  try {
    nb::gil_scoped_release nogil;
    render::RenderRunLog(dir, o, model);
  } catch (...) {
    for (auto* f : frames) delete f;
    throw;
  }
  nb::list out;
  for (size_t k = 0; k < frames.size(); ++k) {
    std::vector<uint8_t>* f = frames[k];
    frames[k] = nullptr;
    nb::capsule owner(f, [](void* p) noexcept { delete static_cast<std::vector<uint8_t>*>(p); });
    out.append(Frame(f->data(), {static_cast<size_t>(height), static_cast<size_t>(width), 3}, owner));
  }
  return out;
}

}  // namespace

void BindRender(nb::module_& m) {
  m.def("render_run", &RenderRun, "dir"_a, "model"_a, "camera"_a, "side_camera"_a, "side_model"_a, "fps"_a,
        "width"_a, "height"_a, "ghost"_a, "estimate"_a, "tracker"_a, "tracker_trail"_a, "ghost_resync"_a,
        "shadows"_a, "reflections"_a, "samples"_a, "max_frames"_a);
}

}  // namespace twip::python
