#include "assets/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>

namespace twip::assets {

MassProperties ComputeMassProperties(const TriMesh& mesh) {
  MassProperties p;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of r r^T dV
  // Relative to a point near the mesh, so that far-off meshes lose no digits.
  const Eigen::Vector3d o = mesh.vertices.empty() ? Eigen::Vector3d::Zero() : mesh.vertices[0];
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o, c = mesh.vertices[t[2]] - o;
    const double det = a.dot(b.cross(c));  // 6 x the signed volume of (0, a, b, c)
    p.volume += det / 6.0;
    const Eigen::Vector3d s = a + b + c;
    first += det / 24.0 * s;
    // Over the tetrahedron: det/120 (a a^T + b b^T + c c^T + s s^T).
    second += det / 120.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    p.area += 0.5 * (b - a).cross(c - a).norm();
  }
  if (!(std::abs(p.volume) > 0)) return p;
  const Eigen::Vector3d cm = first / p.volume;
  const Eigen::Matrix3d cov = second - p.volume * cm * cm.transpose();  // about the centroid
  p.centroid = cm + o;
  p.inertia = cov.trace() * Eigen::Matrix3d::Identity() - cov;
  return p;
}

Topology CheckTopology(const TriMesh& mesh) {
  Topology top;
  // Directed edge counts: a closed, consistently oriented mesh has each edge
  // once in each direction.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++top.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) {
    const auto back = directed.find({e.second, e.first});
    const int m = back == directed.end() ? 0 : back->second;
    if (e.first > e.second && m > 0) continue;  // counted from the other side
    if (n + m == 1) {
      ++top.boundary_edges;
    } else if (n + m > 2) {
      ++top.nonmanifold_edges;
    } else if (n != 1 || m != 1) {
      ++top.misoriented_edges;
    }
  }
  return top;
}

double UnitScale(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in") return 0.0254;
  if (unit == "ft") return 0.3048;
  throw MeshError("unit '" + unit + "' is not known (m, cm, mm, in, ft)");
}

TriMesh WeldVertices(const TriMesh& mesh) {
  // Formats with per-face attributes (STL normals, OBJ normals and texture
  // coordinates) keep a vertex per face corner; the solid needs them shared.
  std::map<std::array<double, 3>, int> index;
  TriMesh out;
  std::vector<int> remap(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    const auto [it, fresh] = index.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<int>(out.vertices.size()));
    if (fresh) out.vertices.push_back(v);
    remap[i] = it->second;
  }
  for (const auto& t : mesh.triangles) out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  return out;
}

TriMesh ImportMesh(const std::string& path, const ImportOptions& options) {
  if (!(options.scale > 0) || !std::isfinite(options.scale)) {
    throw MeshError(path + ": the scale must be a positive number of metres per unit");
  }
  if (options.up != 'y' && options.up != 'z') throw MeshError(path + ": the up axis must be y or z");
  Assimp::Importer importer;
  // Axes are ours to convert: Collada's <up_axis> is ignored (the caller
  // says what the file uses). Its <unit> assimp 5.2 applies (no option to
  // keep it), so Collada arrives in metres.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices | aiProcess_SortByPType |
                                  aiProcess_FindDegenerates);
  if (!scene || !scene->mRootNode) {
    throw MeshError(path + ": cannot import it: " + importer.GetErrorString());
  }
  TriMesh out;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& q = m->mVertices[v];
      Eigen::Vector3d p(q.x, q.y, q.z);
      if (options.up == 'y') p = Eigen::Vector3d(p.x(), -p.z(), p.y());
      out.vertices.push_back(options.scale * p);
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.triangles.push_back({base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                               base + static_cast<int>(face.mIndices[2])});
    }
  }
  if (out.triangles.empty()) throw MeshError(path + ": has no triangles (only points or lines?)");
  return WeldVertices(out);
}

void WriteStl(const std::string& path, const TriMesh& mesh, const std::string& header) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw MeshError(path + ": cannot write it");
  char head[80] = {};
  std::memcpy(head, header.data(), std::min(header.size(), sizeof head));
  // An ASCII STL starts with "solid"; a binary header must not.
  if (std::strncmp(head, "solid", 5) == 0) head[0] = 'S';
  f.write(head, sizeof head);
  const uint32_t n = static_cast<uint32_t>(mesh.triangles.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    if (nrm.norm() > 0) nrm.normalize();
    float rec[12];
    for (int i = 0; i < 3; ++i) {
      rec[i] = static_cast<float>(nrm[i]);
      rec[3 + i] = static_cast<float>(a[i]);
      rec[6 + i] = static_cast<float>(b[i]);
      rec[9 + i] = static_cast<float>(c[i]);
    }
    f.write(reinterpret_cast<const char*>(rec), sizeof rec);
    const uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  if (!f) throw MeshError(path + ": write failed");
}

std::array<Eigen::Vector3d, 2> Bounds(const TriMesh& mesh) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return {lo, hi};
}

}  // namespace twip::assets
