// Off-screen rendering of a MuJoCo model with MuJoCo's renderer (mjv_* scene,
// mjr_* OpenGL) in an OSMesa context, plus the twin's overlays:
//   - a translucent ghost of the robot at another pose (e.g. the analytic
//     c-model's, render/ghost.h), drawn as copies of the robot's visible geoms;
//   - a desired path on the floor and the current target point;
//   - a heads-up text block (time, mode, ...).
//
// Usage: one Renderer per model and thread; per frame,
//   const Image& img = renderer.Render(m, d, camera, overlays);
// `d` is only read (MuJoCo's mjv_updateScene takes it as non-const).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "render/gl_context.h"
#include "render/image.h"

namespace twip::render {

// Image size and the renderer's quality levers (docs/rendering.md; their cost
// is measured by `twip render-bench`, docs/performance.md).
struct RenderSettings {
  int width = 1280, height = 720;  // [px]
  // Shadow mapping of shadow-casting lights. Off by default: on llvmpipe it
  // multiplies the frame time at 1280x720 by 5 (4096 map) and shows shadow
  // acne on the far floor of mjcf/scene.xml (docs/rendering.md).
  bool shadows = false;
  bool reflections = true;         // floor reflections (materials with reflectance)
  bool skybox = true;
  int shadow_size = -1;            // shadow map side [px]; -1: the model's visual/quality/shadowsize
  // Multisamples (anti-aliasing); -1: the model's visual/quality/offsamples.
  // 0 by default: on llvmpipe 4x multisampling more than doubles the frame
  // time at 1280x720 (rasterization and the resolve on read-back;
  // docs/performance.md).
  int samples = 0;
  int font_scale = -1;  // mjtFontScale of the heads-up text; -1: 150 from 960 px wide, else 100
  std::string robot_body = "body";  // the ghost copies the geoms of this body's tree
};

// Which camera looks at the scene.
struct CameraSpec {
  // "chase": follows the robot's axle and heading (a free camera set per frame);
  // "top", "side" or any other name: that camera of the MJCF (mjcf/scene.xml
  // has `side` and `top`).
  std::string name = "chase";
  // Chase camera: distance to the look-at point [m], elevation [deg] (negative:
  // from above), azimuth relative to the robot's heading [deg] (0: from
  // straight behind; positive turns the camera to the robot's right side),
  // look-at height above the axle [m].
  double distance = 0.6;
  double elevation_deg = -15.0;
  double azimuth_deg = 60.0;
  double lookat_height = 0.06;
};

struct Rgba {
  float r, g, b, a;
};

struct Overlays {
  // Ghost: a full qpos (m->nq values) for the robot; nullptr: no ghost.
  const mjtNum* ghost_qpos = nullptr;
  Rgba ghost_rgba{1.0f, 0.5f, 0.0f, 0.45f};  // translucent orange
  // An estimated pose (e.g. the firmware's): a rod along the estimated body
  // axis sticking out of the top of the housing (kEstimateMast), and a
  // heading arrow on the floor below the estimated axle.
  struct TiltedPose {
    double x = 0, y = 0, z = 0, theta = 0, alpha = 0;  // axle midpoint [m], heading, tilt [rad]
  };
  std::optional<TiltedPose> estimate;
  Rgba estimate_rgba{0.2f, 0.4f, 1.0f, 1.0f};  // blue
  // Measured planar poses (x, y, theta) [m, m, rad], e.g. the tracker's
  // samples as they arrive: small discs on the floor, the last one larger and
  // with a heading tick.
  std::vector<std::array<double, 3>> poses;
  Rgba poses_rgba{0.0f, 0.85f, 0.95f, 1.0f};  // cyan
  // Desired path on the floor (x, y) [m], drawn as a polyline; target point.
  std::vector<std::array<double, 2>> path;
  std::optional<std::array<double, 2>> target;
  Rgba path_rgba{0.1f, 0.75f, 0.2f, 1.0f};
  Rgba target_rgba{0.9f, 0.1f, 0.55f, 1.0f};
  // Set points (x, y) [m]: a thin pole at each, in the target's colour.
  std::vector<std::array<double, 2>> markers;
  // A push on the robot: an arrow from `from` to `to` [m], pointing at the body.
  struct Arrow {
    std::array<double, 3> from, to;
  };
  std::optional<Arrow> push;
  Rgba push_rgba{0.95f, 0.1f, 0.1f, 1.0f};  // red
  // A fault in effect: an amber disc on the floor around (x, y) [m].
  std::optional<std::array<double, 2>> fault_at;
  Rgba fault_rgba{1.0f, 0.75f, 0.0f, 0.7f};
  // Legend, bottom left: a colour swatch and a label per line.
  std::vector<std::pair<std::string, Rgba>> legend;
  // Heads-up text, top left: one (label, value) pair per line.
  std::vector<std::pair<std::string, std::string>> hud;
};

// Ghost geoms are the robot's grown by this margin on every size parameter, so
// that where the ghost and the robot agree the ghost is a thin shell around
// the robot instead of fighting it for the same depth.
inline constexpr double kGhostMargin = 0.0015;  // [m]
// The estimate's rod runs along the estimated body axis from and to these
// distances from the axle [m]: through the top of the housing (0.162 m above
// the axle) into a mast above it, whose angle to the housing is the error.
inline constexpr double kEstimateMast[2] = {0.12, 0.26};
// A thin upright rod lit from above is dark at its sides: more emission.
inline constexpr float kEstimateEmission = 0.8f;
inline constexpr float kOverlayEmission = 0.4f;  // path, target, ghost: visible in shade
inline constexpr int kMaxPathSegments = 2000;    // longer paths are drawn subsampled
inline constexpr int kMaxPoses = 200;            // measured poses drawn (the last ones)
inline constexpr int kMaxMarkers = 200;          // set-point markers drawn (the first ones)

class Renderer {
 public:
  // `m` supplies the meshes, textures and visual settings (copied; `m` may go
  // away). Creates its own OSMesa context on the calling thread.
  Renderer(const mjModel* m, const RenderSettings& settings = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the state in `d` (of `m`, the model given to the constructor or
  // one with the same structure). The image is valid until the next call.
  const Image& Render(const mjModel* m, mjData* d, const CameraSpec& camera,
                      const Overlays& overlays = {});

  // Geom ids per pixel (row 0 at the top; -1: background or an overlay) by
  // MuJoCo's segmentation rendering of the same scene (no ghost or path).
  // Anti-aliasing blends ids at edges: use settings.samples = 0 for exact ids.
  std::vector<int> RenderGeomIds(const mjModel* m, mjData* d, const CameraSpec& camera);

  // Pixel (x to the right, y down, pixel centres at .5) where the world point
  // p projects in the last rendered frame; nullopt behind the camera.
  std::optional<std::array<double, 2>> Project(const mjtNum p[3]) const;

  const RenderSettings& settings() const { return settings_; }
  const GlContext& gl() const { return *gl_; }

 private:
  void UpdateScene(const mjModel* m, mjData* d, const CameraSpec& camera);
  void AddGhost(const mjModel* m, const mjtNum* qpos, const Rgba& rgba, double margin);
  void AddPath(const Overlays& o);
  void AddPoses(const Overlays& o);
  void AddEstimate(const Overlays& o);
  void AddEvents(const Overlays& o);  // set-point markers, the push arrow, the fault disc
  void DrawLegend(const Overlays& o);
  mjvGeom* NewGeom();
  mjvGeom* AddConnector(int type, double radius, const mjtNum from[3], const mjtNum to[3], const Rgba& rgba,
                        float emission = kOverlayEmission);
  void ReadPixels();

  RenderSettings settings_;
  std::unique_ptr<GlContext> gl_;
  mjModel* model_ = nullptr;   // private copy with the settings applied
  mjData* ghost_ = nullptr;    // kinematics of the ghost pose
  int robot_root_ = -1;        // root body id of the robot's tree (-1: none)
  mjvScene scene_;
  mjvOption option_;
  mjvCamera camera_;
  mjrContext context_;
  std::vector<unsigned char> pixels_;  // bottom-up, as OpenGL reads them
  Image image_;
};

// The robot's heading theta [rad] from its body frame (rotation about world z
// of the axle direction; independent of the tilt alpha).
double HeadingOf(const mjData* d, int body);

}  // namespace twip::render
