// The renderer draws what the state says: a known primitive in its known
// colour where its pose projects, and the robot's parts where its pose puts
// them (geom ids by MuJoCo's segmentation rendering).
#include <cmath>

#include <gtest/gtest.h>

#include "render/renderer.h"
#include "tests/render/render_test_util.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

// A flat emissive tile seen straight down; no lights, no headlight, no
// anti-aliasing, so every covered pixel has one colour. With no light active
// MuJoCo 3.17's renderer draws a surface in rgba * (emission + 0.3) (measured
// on llvmpipe: emission 0, 0.5, 1 give 0.30, 0.80, 1.30 rgba; the 0.3 is an
// ambient term that no MJCF attribute here changes), so emission 0.7 draws the
// material's rgba itself.
constexpr char kTileScene[] = R"(
<mujoco>
  <visual>
    <headlight active="0" ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
    <quality offsamples="0"/>
  </visual>
  <asset>
    <material name="red" rgba="0.8 0.2 0.1 1" emission="0.7" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <camera name="down" pos="0 0 2" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <body name="tile">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.0005" material="red" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>)";

constexpr int kW = 320, kH = 240;
// The material's rgba in 8 bits; allow one step of rounding per channel.
constexpr int kColourTol = 1;
const std::array<int, 3> kTileRgb = {204, 51, 26};  // 255 * (0.8, 0.2, 0.1)
// Without anti-aliasing a pixel is covered when its centre lies inside the
// projected square, so the covered set's centroid is within half a pixel of
// the projected centre in each axis.
constexpr double kCentroidTolPx = 0.5;

class RenderPixelsTest : public MuJoCoTest {};

TEST_F(RenderPixelsTest, KnownPrimitiveHasItsColourWhereItsPoseSays) {
  sim::Loaded l = sim::LoadMjcfString(kTileScene, "tile scene");
  mjModel* m = l.model.get();
  mjData* d = l.data.get();
  render::RenderSettings s;
  s.width = kW;
  s.height = kH;
  render::Renderer r(m, s);
  render::CameraSpec cam;
  cam.name = "down";
  mj_forward(m, d);
  const int cam_id = mj_name2id(m, mjOBJ_CAMERA, "down");
  const double poses[][2] = {{0, 0}, {0.35, 0.2}, {-0.5, -0.3}, {0.123, -0.456}};
  for (const auto& xy : poses) {
    d->qpos[0] = xy[0];
    d->qpos[1] = xy[1];
    mj_forward(m, d);
    const render::Image& img = r.Render(m, d, cam);
    const mjtNum top[3] = {xy[0], xy[1], 0.0005};  // centre of the visible face
    const auto p = PinholeProject(m, d, cam_id, top, kW, kH);
    const auto c = Centroid(img, [&](const std::uint8_t* px) { return Near(px, kTileRgb, kColourTol); });
    // The tile is 0.2 m wide at 2 m with fovy 60 deg: 0.2 / (2 * 2 tan 30 deg) * 240
    // = 20.8 px; the covered pixels' count can be one row or column off.
    EXPECT_NEAR(std::sqrt(c[2]), 20.8, 1.0) << "tile at " << xy[0] << ", " << xy[1];
    EXPECT_NEAR(c[0], p[0], kCentroidTolPx) << "tile at " << xy[0] << ", " << xy[1];
    EXPECT_NEAR(c[1], p[1], kCentroidTolPx) << "tile at " << xy[0] << ", " << xy[1];
    // Its centre pixel has exactly the tile's colour, a corner of the image the background's.
    const std::uint8_t* centre = img.at(static_cast<int>(p[0]), static_cast<int>(p[1]));
    EXPECT_TRUE(Near(centre, kTileRgb, kColourTol))
        << "centre pixel " << int(centre[0]) << " " << int(centre[1]) << " " << int(centre[2]);
    EXPECT_TRUE(Near(img.at(0, 0), {0, 0, 0}, kColourTol));
    // The renderer's own projection (used for overlays and tests) agrees.
    const auto q = r.Project(top);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR((*q)[0], p[0], 1e-3);
    EXPECT_NEAR((*q)[1], p[1], 1e-3);
  }
}

// The robot in mjcf/scene.xml: at several poses, points on its body axis fall
// on the housing, points beyond its ends do not, and the right wheel's centre
// falls on the right wheel (geom ids, not colours: lighting does not matter).
TEST_F(RenderPixelsTest, RobotIsWhereItsPoseSays) {
  sim::Twin twin(Mjcf("scene.xml"));
  mjModel* m = twin.model();
  mjData* d = twin.data();
  const auto& lay = twin.layout();
  render::RenderSettings s;
  s.width = 640;
  s.height = 360;
  s.samples = 0;  // exact ids at edges
  render::Renderer r(m, s);
  // The body: the housing shells and the board between them (mjcf/meshes/).
  const int housing = mj_name2id(m, mjOBJ_GEOM, "housing");
  const int board = mj_name2id(m, mjOBJ_GEOM, "board");
  const int wheel_R = mj_name2id(m, mjOBJ_GEOM, "wheel_R_visual");
  ASSERT_GE(housing, 0);
  ASSERT_GE(board, 0);
  ASSERT_GE(wheel_R, 0);
  struct Pose {
    double x, y, theta, alpha;
  };
  const Pose poses[] = {{0, 0, 0, 0}, {0.15, 0, 0, 0.5}, {-0.1, 0.05, 0.3, -0.4}, {0.05, -0.1, -0.6, 0.2}};
  for (const char* camera : {"side", "chase"}) {
    render::CameraSpec cam;
    cam.name = camera;
    for (const Pose& pose : poses) {
      twin.ResetUpright(pose.alpha);
      d->qpos[lay.x] = pose.x;
      d->qpos[lay.y] = pose.y;
      d->qpos[lay.theta] = pose.theta;
      mj_forward(m, d);
      const std::vector<int> ids = r.RenderGeomIds(m, d, cam);
      auto id_at = [&](const mjtNum p[3]) {
        const auto q = r.Project(p);
        if (!q) return -2;
        const int px = static_cast<int>((*q)[0]), py = static_cast<int>((*q)[1]);
        if (px < 0 || py < 0 || px >= s.width || py >= s.height) return -2;
        return ids[static_cast<size_t>(py) * s.width + px];
      };
      // A point at height h [m] above the axle along the body's z axis, and
      // one at offset `out` [m] along its x axis (forward, out of the housing).
      auto body_point = [&](double h, double out, mjtNum p[3]) {
        const mjtNum* R = d->xmat + 9 * lay.body;
        const mjtNum* o = d->xpos + 3 * lay.body;
        for (int i = 0; i < 3; ++i) p[i] = o[i] + R[3 * i + 2] * h + R[3 * i + 0] * out;
      };
      const std::string where = std::string(camera) + " camera, pose x=" + std::to_string(pose.x) +
                                " theta=" + std::to_string(pose.theta) + " alpha=" + std::to_string(pose.alpha);
      // The housing spans heights -0.025 .. 0.162 m (mjcf/twip.xml: centre 0.0685,
      // half-height 0.0935), 0.0165 m along x and 0.040 m along y to either
      // side. At 0.07 m along x a point is outside its silhouette in these
      // views: the line of sight is at least 55 deg off the body's x axis, and
      // 0.07 sin 55 = 0.057 m > 0.0165 sin 55 + 0.040 cos 55 = 0.037 m.
      for (double h : {0.06, 0.10, 0.15}) {
        mjtNum p[3];
        body_point(h, 0.0, p);
        const int id = id_at(p);
        EXPECT_TRUE(id == housing || id == board) << where << ", axis point at h=" << h << " on geom " << id;
      }
      for (double h : {0.20, 0.24}) {
        mjtNum p[3];
        body_point(h, 0.0, p);
        EXPECT_NE(id_at(p), housing) << where << ", point above the housing at h=" << h;
        EXPECT_NE(id_at(p), board) << where << ", point above the housing at h=" << h;
      }
      for (double out : {-0.07, 0.07}) {
        mjtNum p[3];
        body_point(0.10, out, p);
        EXPECT_NE(id_at(p), housing) << where << ", point beside the housing at x=" << out;
        EXPECT_NE(id_at(p), board) << where << ", point beside the housing at x=" << out;
      }
      if (std::string(camera) == "side") {
        // The right wheel (at -y, facing the side camera at y = -1 m) covers its centre.
        mjtNum* c = d->geom_xpos + 3 * wheel_R;
        EXPECT_EQ(id_at(c), wheel_R) << where;
      }
    }
  }
}

TEST_F(RenderPixelsTest, UnknownCameraIsNamedWithTheChoices) {
  sim::Twin twin(Mjcf("scene.xml"));
  render::RenderSettings s;
  s.width = 64;
  s.height = 48;
  render::Renderer r(twin.model(), s);
  render::CameraSpec cam;
  cam.name = "front";
  try {
    r.Render(twin.model(), twin.data(), cam);
    FAIL() << "expected a RenderError";
  } catch (const render::RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'front' is not in the model (cameras: chase, side, top)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace twip::testing
