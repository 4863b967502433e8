#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace twip::render {
namespace {

constexpr double kPathRadius = 0.005;   // [m] capsule radius of the path line
constexpr double kPathHeight = 0.002;   // [m] capsule axis above the floor
constexpr double kTargetRadius = 0.02;  // [m] sphere marking the target point
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kPoseRadius = 0.007;   // [m] disc of a measured pose (the newest: 2 x), wider than the path
constexpr double kPoseTick = 0.04;      // [m] heading tick of the newest measured pose
constexpr double kMarkerRadius = 0.004;   // [m] set-point pole
constexpr double kMarkerHeight = 0.12;    // [m] its height, below the robot's 0.195 m
constexpr double kPushArrowRadius = 0.006;  // [m] shaft of the push arrow
constexpr double kFaultRadius = 0.14;     // [m] the fault disc under the robot

std::string CameraNames(const mjModel* m) {
  std::string names = "chase";
  for (int i = 0; i < m->ncam; ++i) {
    const char* n = mj_id2name(m, mjOBJ_CAMERA, i);
    if (n) names += std::string(", ") + n;
  }
  return names;
}

std::string JoinLines(const std::vector<std::pair<std::string, std::string>>& hud, bool first) {
  std::string s;
  for (size_t i = 0; i < hud.size(); ++i) {
    if (i) s += "\n";
    s += first ? hud[i].first : hud[i].second;
  }
  return s;
}

}  // namespace

double HeadingOf(const mjData* d, int body) {
  const mjtNum* R = d->xmat + 9 * body;  // row-major; column 1 is the axle direction A_y
  return std::atan2(-R[1], R[4]);
}

Renderer::Renderer(const mjModel* m, const RenderSettings& settings) : settings_(settings) {
  if (settings.width <= 0 || settings.height <= 0) {
    throw RenderError("render size " + std::to_string(settings.width) + "x" +
                      std::to_string(settings.height) + " must be positive");
  }
  gl_ = std::make_unique<GlContext>();
  model_ = mj_copyModel(nullptr, m);
  if (!model_) throw RenderError("could not copy the model for rendering");
  model_->vis.global.offwidth = settings.width;
  model_->vis.global.offheight = settings.height;
  if (settings.shadow_size >= 0) model_->vis.quality.shadowsize = settings.shadow_size;
  if (settings.samples >= 0) model_->vis.quality.offsamples = settings.samples;
  ghost_ = mj_makeData(model_);
  const int robot = mj_name2id(model_, mjOBJ_BODY, settings.robot_body.c_str());
  if (robot > 0) robot_root_ = model_->body_rootid[robot];

  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  mjv_defaultScene(&scene_);
  // Room for the model's geoms and decorations, a ghost copy of them, the path.
  const int maxgeom =
      3 * (model_->ngeom + model_->nsite + 64) + kMaxPathSegments + 2 * kMaxPoses + kMaxMarkers + 12;
  mjv_makeScene(model_, &scene_, maxgeom);
  scene_.flags[mjRND_SHADOW] = settings.shadows;
  scene_.flags[mjRND_REFLECTION] = settings.reflections;
  scene_.flags[mjRND_SKYBOX] = settings.skybox;

  mjr_defaultContext(&context_);
  const int font = settings.font_scale > 0 ? settings.font_scale
                                           : (settings.width >= 960 ? mjFONTSCALE_150 : mjFONTSCALE_100);
  mjr_makeContext(model_, &context_, font);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth != settings.width ||
      context_.offHeight != settings.height) {
    const std::string got = std::to_string(context_.offWidth) + "x" + std::to_string(context_.offHeight);
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    mj_deleteData(ghost_);
    mj_deleteModel(model_);
    throw RenderError("the OpenGL context has no offscreen buffer of " + std::to_string(settings.width) +
                      "x" + std::to_string(settings.height) + " (got " + got + ")");
  }
  pixels_.resize(static_cast<size_t>(settings.width) * settings.height * 3);
  image_ = Image(settings.width, settings.height);
}

Renderer::~Renderer() {
  gl_->MakeCurrent();
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  mj_deleteData(ghost_);
  mj_deleteModel(model_);
}

void Renderer::UpdateScene(const mjModel* m, mjData* d, const CameraSpec& camera) {
  if (m->nq != model_->nq || m->ngeom != model_->ngeom || m->nbody != model_->nbody) {
    throw RenderError("Render: the model differs from the one the renderer was made for");
  }
  if (camera.name == "chase") {
    const int body = mj_name2id(m, mjOBJ_BODY, settings_.robot_body.c_str());
    if (body < 0) {
      throw RenderError("camera 'chase' follows body '" + settings_.robot_body +
                        "', which the model does not have");
    }
    camera_.type = mjCAMERA_FREE;
    for (int i = 0; i < 3; ++i) camera_.lookat[i] = d->xpos[3 * body + i];
    camera_.lookat[2] += camera.lookat_height;
    camera_.distance = camera.distance;
    camera_.elevation = camera.elevation_deg;
    camera_.azimuth = HeadingOf(d, body) * kRadToDeg + camera.azimuth_deg;
  } else {
    const int id = mj_name2id(m, mjOBJ_CAMERA, camera.name.c_str());
    if (id < 0) {
      throw RenderError("camera '" + camera.name + "' is not in the model (cameras: " + CameraNames(m) + ")");
    }
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = id;
  }
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
}

mjvGeom* Renderer::NewGeom() {
  if (scene_.ngeom >= scene_.maxgeom) {
    throw RenderError("Render: the scene's geom buffer (" + std::to_string(scene_.maxgeom) + ") is full");
  }
  return scene_.geoms + scene_.ngeom++;
}

void Renderer::AddGhost(const mjModel* m, const mjtNum* qpos, const Rgba& rgba, double margin) {
  if (robot_root_ < 0) {
    throw RenderError("ghost: the model has no body '" + settings_.robot_body + "' to copy");
  }
  mju_copy(ghost_->qpos, qpos, m->nq);
  mj_kinematics(m, ghost_);
  const int first = scene_.ngeom;
  mjv_addGeoms(m, ghost_, &option_, nullptr, mjCAT_DYNAMIC, &scene_);
  int kept = first;
  for (int i = first; i < scene_.ngeom; ++i) {
    mjvGeom g = scene_.geoms[i];
    if (g.objtype != mjOBJ_GEOM || m->body_rootid[m->geom_bodyid[g.objid]] != robot_root_) continue;
    if (g.type == mjGEOM_MESH) {
      const float s = 1.0f + static_cast<float>(margin / std::max(1e-6, m->geom_rbound[g.objid]));
      for (float& v : g.size) v *= s;
    } else {
      for (float& v : g.size) v += static_cast<float>(margin);
    }
    g.rgba[0] = rgba.r;
    g.rgba[1] = rgba.g;
    g.rgba[2] = rgba.b;
    g.rgba[3] = rgba.a;
    g.matid = -1;
    g.texid = -1;
    g.emission = kOverlayEmission;
    g.reflectance = 0;
    g.category = mjCAT_DECOR;
    g.segid = -1;
    g.label[0] = 0;
    scene_.geoms[kept++] = g;
  }
  scene_.ngeom = kept;
}

void Renderer::AddPath(const Overlays& o) {
  const float path_rgba[4] = {o.path_rgba.r, o.path_rgba.g, o.path_rgba.b, o.path_rgba.a};
  const size_t n = o.path.size();
  if (n >= 2) {
    const size_t stride = std::max<size_t>(1, (n - 2) / kMaxPathSegments + 1);
    size_t prev = 0;
    for (size_t k = stride;; k += stride) {
      const size_t cur = std::min(k, n - 1);
      const mjtNum from[3] = {o.path[prev][0], o.path[prev][1], kPathHeight};
      const mjtNum to[3] = {o.path[cur][0], o.path[cur][1], kPathHeight};
      if (mju_dist3(from, to) > 1e-9) {
        mjvGeom* g = NewGeom();
        mjv_initGeom(g, mjGEOM_CAPSULE, nullptr, nullptr, nullptr, path_rgba);
        mjv_connector(g, mjGEOM_CAPSULE, kPathRadius, from, to);
        g->emission = kOverlayEmission;
        g->category = mjCAT_DECOR;
        g->segid = -1;
      }
      prev = cur;
      if (cur == n - 1) break;
    }
  }
  if (o.target) {
    const float rgba[4] = {o.target_rgba.r, o.target_rgba.g, o.target_rgba.b, o.target_rgba.a};
    const mjtNum size[3] = {kTargetRadius, kTargetRadius, kTargetRadius};
    const mjtNum pos[3] = {(*o.target)[0], (*o.target)[1], kTargetRadius};
    mjvGeom* g = NewGeom();
    mjv_initGeom(g, mjGEOM_SPHERE, size, pos, nullptr, rgba);
    g->emission = kOverlayEmission;
    g->category = mjCAT_DECOR;
    g->segid = -1;
  }
}

mjvGeom* Renderer::AddConnector(int type, double radius, const mjtNum from[3], const mjtNum to[3],
                                const Rgba& c, float emission) {
  const float rgba[4] = {c.r, c.g, c.b, c.a};
  mjvGeom* g = NewGeom();
  mjv_initGeom(g, type, nullptr, nullptr, nullptr, rgba);
  mjv_connector(g, type, radius, from, to);
  g->emission = emission;
  g->category = mjCAT_DECOR;
  g->segid = -1;
  return g;
}

void Renderer::AddPoses(const Overlays& o) {
  const size_t first = o.poses.size() > kMaxPoses ? o.poses.size() - kMaxPoses : 0;
  for (size_t i = first; i < o.poses.size(); ++i) {
    const auto& p = o.poses[i];
    const bool last = i + 1 == o.poses.size();
    const double r = (last ? 2.0 : 1.0) * kPoseRadius;
    const mjtNum from[3] = {p[0], p[1], 0.0}, to[3] = {p[0], p[1], 0.009};  // above the path (7 mm)
    AddConnector(mjGEOM_CYLINDER, r, from, to, o.poses_rgba);
    if (last) {
      const mjtNum a[3] = {p[0], p[1], 0.010};
      const mjtNum b[3] = {p[0] + kPoseTick * std::cos(p[2]), p[1] + kPoseTick * std::sin(p[2]), 0.010};
      AddConnector(mjGEOM_CAPSULE, 0.5 * kPoseRadius, a, b, o.poses_rgba);
    }
  }
}

void Renderer::AddEstimate(const Overlays& o) {
  if (!o.estimate) return;
  const Overlays::TiltedPose& e = *o.estimate;
  const double ct = std::cos(e.theta), st = std::sin(e.theta), sa = std::sin(e.alpha);
  const auto along = [&](double l, mjtNum* p) {
    p[0] = e.x + l * sa * ct;
    p[1] = e.y + l * sa * st;
    p[2] = e.z + l * std::cos(e.alpha);
  };
  mjtNum from[3], to[3];
  along(kEstimateMast[0], from);
  along(kEstimateMast[1], to);
  AddConnector(mjGEOM_CAPSULE, 0.004, from, to, o.estimate_rgba, kEstimateEmission);
  const mjtNum a[3] = {e.x, e.y, 0.007};
  const mjtNum b[3] = {e.x + 0.06 * ct, e.y + 0.06 * st, 0.007};
  AddConnector(mjGEOM_ARROW, 0.004, a, b, o.estimate_rgba, kEstimateEmission);
}

void Renderer::AddEvents(const Overlays& o) {
  const size_t n = std::min<size_t>(o.markers.size(), kMaxMarkers);
  for (size_t i = 0; i < n; ++i) {
    const mjtNum from[3] = {o.markers[i][0], o.markers[i][1], 0.0};
    const mjtNum to[3] = {o.markers[i][0], o.markers[i][1], kMarkerHeight};
    AddConnector(mjGEOM_CYLINDER, kMarkerRadius, from, to, o.target_rgba);
  }
  if (o.push) {
    AddConnector(mjGEOM_ARROW, kPushArrowRadius, o.push->from.data(), o.push->to.data(), o.push_rgba, kEstimateEmission);
  }
  if (o.fault_at) {
    const mjtNum from[3] = {(*o.fault_at)[0], (*o.fault_at)[1], 0.0};
    const mjtNum to[3] = {(*o.fault_at)[0], (*o.fault_at)[1], 0.004};
    AddConnector(mjGEOM_CYLINDER, kFaultRadius, from, to, o.fault_rgba);
  }
}

// Bottom left, over a dark band: per line a swatch in the overlay's colour
// (opaque) and its label in white.
void Renderer::DrawLegend(const Overlays& o) {
  if (o.legend.empty()) return;
  const int line = static_cast<int>(1.25 * context_.charHeight);
  const int swatch = std::max(4, context_.charHeight * 3 / 4);
  const int pad = std::max(2, line / 4);
  int width = 0;
  for (const auto& [label, rgba] : o.legend) {
    int w = 0;
    for (unsigned char c : label) w += c < 127 ? context_.charWidth[c] : context_.charWidth[int('?')];
    width = std::max(width, w);
  }
  const int h = static_cast<int>(o.legend.size()) * line + 2 * pad;
  const int w = std::min(settings_.width, swatch + 3 * pad + width);
  mjr_rectangle(mjrRect{0, 0, w, h}, 0.0f, 0.0f, 0.0f, 0.55f);
  for (size_t k = 0; k < o.legend.size(); ++k) {
    const auto& [label, c] = o.legend[k];
    const int y = h - pad - static_cast<int>(k + 1) * line;  // from the top of the band down
    mjr_rectangle(mjrRect{pad, y + (line - swatch) / 2, swatch, swatch}, c.r, c.g, c.b, 1.0f);
    // mjr_text places text relative to the viewport, which mjr_rectangle sets
    // to the rectangle it draws: a transparent rectangle where the label goes
    // makes that the label's line.
    mjr_rectangle(mjrRect{2 * pad + swatch, y, width, line}, 0.0f, 0.0f, 0.0f, 0.0f);
    mjr_text(mjFONT_NORMAL, label.c_str(), &context_, 0.0f, 0.2f, 1.0f, 1.0f, 1.0f);
  }
}

void Renderer::ReadPixels() {
  const mjrRect viewport{0, 0, settings_.width, settings_.height};
  mjr_readPixels(pixels_.data(), nullptr, viewport, &context_);
  const size_t row = static_cast<size_t>(settings_.width) * 3;
  for (int y = 0; y < settings_.height; ++y) {
    std::memcpy(image_.at(0, y), &pixels_[(settings_.height - 1 - y) * row], row);
  }
}

const Image& Renderer::Render(const mjModel* m, mjData* d, const CameraSpec& camera,
                              const Overlays& overlays) {
  gl_->MakeCurrent();
  UpdateScene(m, d, camera);
  if (overlays.ghost_qpos) AddGhost(m, overlays.ghost_qpos, overlays.ghost_rgba, kGhostMargin);
  AddEstimate(overlays);
  AddPoses(overlays);
  AddPath(overlays);
  AddEvents(overlays);
  const mjrRect viewport{0, 0, settings_.width, settings_.height};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  if (!overlays.hud.empty()) {
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, JoinLines(overlays.hud, true).c_str(),
                JoinLines(overlays.hud, false).c_str(), &context_);
  }
  DrawLegend(overlays);
  ReadPixels();
  return image_;
}

std::vector<int> Renderer::RenderGeomIds(const mjModel* m, mjData* d, const CameraSpec& camera) {
  gl_->MakeCurrent();
  UpdateScene(m, d, camera);
  const mjrRect viewport{0, 0, settings_.width, settings_.height};
  scene_.flags[mjRND_SEGMENT] = 1;
  scene_.flags[mjRND_IDCOLOR] = 1;
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  scene_.flags[mjRND_SEGMENT] = 0;
  scene_.flags[mjRND_IDCOLOR] = 0;
  ReadPixels();
  std::vector<int> ids(static_cast<size_t>(settings_.width) * settings_.height, -1);
  for (size_t i = 0; i < ids.size(); ++i) {
    const unsigned char* p = &image_.rgb[3 * i];
    const int seg = (p[0] | (p[1] << 8) | (p[2] << 16)) - 1;  // colour = segid + 1
    if (seg >= 0 && seg < scene_.ngeom && scene_.geoms[seg].objtype == mjOBJ_GEOM) {
      ids[i] = scene_.geoms[seg].objid;
    }
  }
  return ids;
}

std::optional<std::array<double, 2>> Renderer::Project(const mjtNum p[3]) const {
  const mjvGLCamera cam = mjv_averageCamera(&scene_.camera[0], &scene_.camera[1]);
  double v[3], right[3];
  for (int i = 0; i < 3; ++i) v[i] = p[i] - cam.pos[i];
  right[0] = cam.forward[1] * cam.up[2] - cam.forward[2] * cam.up[1];
  right[1] = cam.forward[2] * cam.up[0] - cam.forward[0] * cam.up[2];
  right[2] = cam.forward[0] * cam.up[1] - cam.forward[1] * cam.up[0];
  const double zc = v[0] * cam.forward[0] + v[1] * cam.forward[1] + v[2] * cam.forward[2];
  double xc = v[0] * right[0] + v[1] * right[1] + v[2] * right[2];
  double yc = v[0] * cam.up[0] + v[1] * cam.up[1] + v[2] * cam.up[2];
  if (!cam.orthographic) {
    if (zc <= 0) return std::nullopt;
    xc *= cam.frustum_near / zc;
    yc *= cam.frustum_near / zc;
  }
  // mjr_render sets left/right to the viewport's aspect around frustum_center.
  const double aspect = static_cast<double>(settings_.width) / settings_.height;
  const double half_w = 0.5 * aspect * (cam.frustum_top - cam.frustum_bottom);
  const double left = cam.frustum_center - half_w;
  const double px = (xc - left) / (2 * half_w) * settings_.width;
  const double py_up = (yc - cam.frustum_bottom) / (cam.frustum_top - cam.frustum_bottom) * settings_.height;
  return std::array<double, 2>{px, settings_.height - py_up};
}

}  // namespace twip::render
