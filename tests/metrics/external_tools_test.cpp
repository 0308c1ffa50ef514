// Accuracy and completeness checked against tools nobody here wrote: CloudCompare's
// cloud-to-mesh distances (Debian's cloudcompare, headless) and Open3D's RaycastingScene /
// KDTreeFlann (Debian's python3-open3d). A missing tool FAILS the test with a message.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <optional>
#include <random>

#include "metrics/evaluation.hpp"
#include "metrics/mesh_distance.hpp"
#include "metrics/ply_io.hpp"
#include "metrics/surface_sampling.hpp"
#include "tests/metrics/tool_util.hpp"

namespace semexp::metrics {
namespace {

using pipeline::TriangleMesh;
namespace fs = std::filesystem;

const fs::path kSource = SEMEXP_SOURCE_DIR;

// The mesh with zero-area triangles removed: what SurfaceDistance keeps, and what Open3D needs.
TriangleMesh without_degenerate(const TriangleMesh& m) {
  TriangleMesh out;
  out.vertices = m.vertices;
  for (const auto& f : m.faces) {
    if (triangle_area(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]) > 0) {
      out.faces.push_back(f);
    }
  }
  return out;
}

TriangleMesh points_only(const std::vector<Eigen::Vector3f>& p) {
  TriangleMesh m;
  m.vertices = p;
  return m;
}

void write_xyz(const fs::path& path, const std::vector<Eigen::Vector3f>& p) {
  std::ofstream out(path);
  char buf[96];
  for (const auto& v : p) {
    std::snprintf(buf, sizeof(buf), "%.9g %.9g %.9g\n", double(v.x()), double(v.y()),
                  double(v.z()));
    out << buf;
  }
}

void write_faces(const fs::path& path, const TriangleMesh& m) {
  std::ofstream out(path);
  for (const auto& f : m.faces) out << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
}

std::vector<double> read_column(const fs::path& path, int column) {
  std::ifstream in(path);
  std::vector<double> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    double v = 0;
    for (int c = 0; c <= column && ls >> v; ++c) {
    }
    if (ls) out.push_back(v);
  }
  return out;
}

// CloudCompare's |C2M| distance of each point of `cloud` to `mesh`.
std::vector<double> cloudcompare_c2m(const fs::path& dir, const TriangleMesh& mesh,
                                     const std::vector<Eigen::Vector3f>& cloud) {
  const auto cc = test::find_program({"CloudCompare", "cloudcompare"});
  EXPECT_TRUE(cc) << "CloudCompare is required for this test and was not found on PATH "
                     "(Debian: apt-get install cloudcompare)";
  if (!cc) return {};
  EXPECT_TRUE(write_ply_ascii(dir / "cc_mesh.ply", mesh));
  EXPECT_TRUE(write_ply_ascii(dir / "cc_cloud.ply", points_only(cloud)));
  // -C2M_DIST: the first loaded cloud against the first mesh; signed by the mesh normals, so
  // take the magnitude. -PREC 9: float coordinates and distances exactly enough.
  const std::string cmd = "cd " + test::quote(dir) + " && QT_QPA_PLATFORM=offscreen " +
                          test::quote(*cc) +
                          " -SILENT -AUTO_SAVE OFF -C_EXPORT_FMT ASC -PREC 9 -O cc_cloud.ply"
                          " -O cc_mesh.ply -C2M_DIST -SAVE_CLOUDS FILE cc_out.asc"
                          " >cc.log 2>&1";
  const int rc = test::run(cmd);
  EXPECT_EQ(rc, 0) << test::read_text(dir / "cc.log");
  std::vector<double> d = read_column(dir / "cc_out.asc", 3);
  for (double& x : d) x = std::abs(x);
  EXPECT_EQ(d.size(), cloud.size()) << test::read_text(dir / "cc.log");
  return d;
}

constexpr const char* kOpen3dScript = R"(import sys
import numpy as np
import open3d as o3d
# One process for every case directory (importing open3d takes seconds).
for case in sys.argv[1:]:
    V = np.loadtxt(case + "/o3d_v.txt", dtype=np.float32).reshape(-1, 3)
    F = np.loadtxt(case + "/o3d_f.txt", dtype=np.uint32).reshape(-1, 3)
    P = np.loadtxt(case + "/o3d_p.txt", dtype=np.float32).reshape(-1, 3)
    Q = np.loadtxt(case + "/o3d_q.txt", dtype=np.float32).reshape(-1, 3)
    # RaycastingScene aborts on zero-area triangles: drop them (the caller did already).
    a = (V[F[:, 1]] - V[F[:, 0]]).astype(np.float64)
    b = (V[F[:, 2]] - V[F[:, 0]]).astype(np.float64)
    F = F[np.linalg.norm(np.cross(a, b), axis=1) > 0]
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(V), o3d.core.Tensor(F))
    d = scene.compute_distance(o3d.core.Tensor(P)).numpy()
    np.savetxt(case + "/o3d_d.txt", d, fmt="%.9g")
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(P.astype(np.float64)))
    kd = o3d.geometry.KDTreeFlann(pc)
    nn = [np.sqrt(kd.search_knn_vector_3d(q.astype(np.float64), 1)[2][0]) for q in Q]
    np.savetxt(case + "/o3d_nn.txt", nn, fmt="%.9g")
)";

struct Open3dResult {
  std::vector<double> distance;  // point to mesh, per cloud point
  std::vector<double> nn;        // nearest cloud point, per query
};

void write_open3d_case(const fs::path& dir, const TriangleMesh& mesh,
                       const std::vector<Eigen::Vector3f>& cloud,
                       const std::vector<Eigen::Vector3f>& queries) {
  write_xyz(dir / "o3d_v.txt", mesh.vertices);
  write_faces(dir / "o3d_f.txt", mesh);
  write_xyz(dir / "o3d_p.txt", cloud);
  write_xyz(dir / "o3d_q.txt", queries);
}

// Runs Open3D on every case directory in one Python process.
std::vector<Open3dResult> run_open3d(const fs::path& scratch, const std::vector<fs::path>& cases) {
  const fs::path python = "/usr/bin/python3";  // Debian's python3-open3d lives there
  EXPECT_TRUE(fs::exists(python)) << "/usr/bin/python3 (with python3-open3d) is required";
  std::ofstream(scratch / "o3d.py") << kOpen3dScript;
  std::ostringstream cmd;
  cmd << python.string() << ' ' << test::quote(scratch / "o3d.py");
  for (const auto& c : cases) cmd << ' ' << test::quote(c);
  cmd << " >" << test::quote(scratch / "o3d.log") << " 2>&1";
  const int rc = test::run(cmd.str());
  EXPECT_EQ(rc, 0) << "Open3D (Debian: apt-get install python3-open3d) failed or is missing:\n"
                   << test::read_text(scratch / "o3d.log");
  std::vector<Open3dResult> out;
  for (const auto& c : cases) {
    out.push_back({read_column(c / "o3d_d.txt", 0), read_column(c / "o3d_nn.txt", 0)});
  }
  return out;
}

// Reference for the test: the closest point on a triangle (Ericson, Real-Time Collision
// Detection, 5.1.5) in double, brute force over all triangles.
double reference_point_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double reference_distance(const TriangleMesh& m, const Eigen::Vector3f& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : m.faces) {
    best = std::min(best, reference_point_triangle(
                              p.cast<double>(), m.vertices[f[0]].cast<double>(),
                              m.vertices[f[1]].cast<double>(), m.vertices[f[2]].cast<double>()));
  }
  return best;
}

double rmse(const std::vector<double>& d) {
  double s = 0;
  for (double x : d) s += x * x;
  return std::sqrt(s / double(d.size()));
}

// Per-point agreement within 1e-4 m and agreement of the RMSEs. `allowed_outliers`: points
// where the tool may be further off, each of which must then be confirmed by the double
// reference to be OUR value (Open3D computes in float and errs on sliver triangles).
void compare_distances(const std::vector<double>& ours, const std::vector<double>& theirs,
                       const char* tool, const TriangleMesh& mesh,
                       const std::vector<Eigen::Vector3f>& cloud, size_t allowed_outliers) {
  ASSERT_EQ(ours.size(), theirs.size()) << tool;
  double worst = 0;
  size_t outliers = 0;
  for (size_t i = 0; i < ours.size(); ++i) {
    const double e = std::abs(ours[i] - theirs[i]);
    if (e < 1e-4) {
      worst = std::max(worst, e);
      continue;
    }
    ++outliers;
    const double ref = reference_distance(mesh, cloud[i]);
    EXPECT_NEAR(ours[i], ref, 1e-6) << tool << " disagrees at point " << i << " and so do we";
    std::cout << "[ " << tool << " ] point " << i << ": " << tool << " " << theirs[i] << ", ours "
              << ours[i] << ", double reference " << ref << "\n";
  }
  EXPECT_LE(outliers, allowed_outliers) << tool;
  EXPECT_NEAR(rmse(ours), rmse(theirs), 1e-4) << tool;
  const auto a = accuracy_stats(ours, 0.05), b = accuracy_stats(theirs, 0.05);
  EXPECT_NEAR(a.rmse_inlier_m, b.rmse_inlier_m, 1e-4) << tool;
  EXPECT_NEAR(a.inlier_share, b.inlier_share, 1e-3) << tool;
  std::cout << "[ " << tool << " ] " << ours.size() << " points, max |diff| (excluding " << outliers
            << " confirmed tool errors) " << worst << " m, RMSE ours " << rmse(ours) << " theirs "
            << rmse(theirs) << "\n";
}

// Our optimised distances against the brute-force double reference on a seeded subset.
void compare_reference(const std::vector<double>& ours, const TriangleMesh& mesh,
                       const std::vector<Eigen::Vector3f>& cloud, size_t count) {
  std::mt19937_64 rng(17);
  for (size_t k = 0; k < count; ++k) {
    const size_t i = rng() % cloud.size();
    ASSERT_NEAR(ours[i], reference_distance(mesh, cloud[i]), 1e-6) << "point " << i;
  }
}

// Completeness: our exact grid count against Open3D's kd-tree nearest distances; a query may
// differ only when its distance is within float rounding of the radius.
void compare_completeness(const std::vector<Eigen::Vector3f>& queries,
                          const std::vector<Eigen::Vector3f>& targets,
                          const std::vector<double>& nn) {
  ASSERT_EQ(nn.size(), queries.size());
  for (double r : {0.02, 0.05}) {
    size_t theirs = 0, borderline = 0;
    for (double d : nn) {
      theirs += d <= r ? 1 : 0;
      borderline += std::abs(d - r) < 1e-6 ? 1 : 0;
    }
    const double ours = completeness(queries, targets, r) * double(queries.size());
    EXPECT_LE(std::abs(ours - double(theirs)), double(borderline) + 0.5) << "radius " << r;
    std::cout << "[ completeness r=" << r << " ] ours " << ours / double(queries.size())
              << " Open3D " << double(theirs) / double(queries.size()) << "\n";
  }
}

struct Case {
  TriangleMesh gt;                     // zero-area triangles removed
  std::vector<Eigen::Vector3f> cloud;  // reconstructed vertices
  std::vector<double> ours;
  std::vector<double> cloudcompare;
  Open3dResult open3d;
};

Case sphere_case() {
  auto gt = read_ply(kSource / "tests/data/metrics/sphere_gt.ply");
  auto rec = read_ply(kSource / "tests/data/metrics/sphere_recon.ply");
  EXPECT_TRUE(gt) << gt.status().message();
  EXPECT_TRUE(rec) << rec.status().message();
  if (!gt || !rec) return {};
  EXPECT_EQ(gt->mesh.vertices.size(), 2562u);
  auto rec_surface = SurfaceDistance::build(rec->mesh, "sphere_recon.ply");
  EXPECT_TRUE(rec_surface);
  EXPECT_EQ(rec_surface->degenerate_count(), 1u);  // the fixture's zero-area face
  return {without_degenerate(gt->mesh), rec->mesh.vertices, {}, {}, {}};
}

Case house_case() {
  auto house = read_ply(kSource / "data/scenes/aws_small_house/aws_small_house_scene.ply");
  EXPECT_TRUE(house) << house.status().message();
  if (!house) return {};
  // The dining area: four chairs and a table, the floor and a wall.
  const Eigen::Vector3f lo(5.5f, -0.5f, -0.1f), hi(7.8f, 2.3f, 1.5f);
  TriangleMesh piece;
  std::vector<int64_t> remap(house->mesh.vertices.size(), -1);
  for (const auto& f : house->mesh.faces) {
    bool inside = true;
    for (uint32_t v : f) {
      const auto& p = house->mesh.vertices[v];
      inside = inside && (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
    }
    if (!inside) continue;
    std::array<uint32_t, 3> g{};
    for (int k = 0; k < 3; ++k) {
      if (remap[f[k]] < 0) {
        remap[f[k]] = int64_t(piece.vertices.size());
        piece.vertices.push_back(house->mesh.vertices[f[k]]);
      }
      g[k] = uint32_t(remap[f[k]]);
    }
    piece.faces.push_back(g);
  }
  EXPECT_GT(piece.faces.size(), 5000u);
  // A noisy "reconstruction": seeded surface samples moved by 1 cm Gaussian noise per axis,
  // and every 50th by up to 20 cm.
  const auto samples = sample_surface(piece, {}, 2000, 11);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::uniform_real_distribution<float> far(-0.2f, 0.2f);
  Case c;
  for (size_t i = 0; i < samples.points_W.size(); ++i) {
    Eigen::Vector3f p = samples.points_W[i] + Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
    if (i % 50 == 0) p += Eigen::Vector3f(far(rng), far(rng), far(rng));
    c.cloud.push_back(p);
  }
  EXPECT_GT(c.cloud.size(), 10000u);
  c.gt = without_degenerate(piece);
  std::cout << "house piece: " << piece.faces.size() << " faces ("
            << piece.faces.size() - c.gt.faces.size() << " zero-area dropped), " << c.cloud.size()
            << " points\n";
  return c;
}

// Case k (0: sphere, 1: house piece) with every tool's answer, computed once per process.
const Case& get_case(int k) {
  static std::optional<Case> cached[2];
  if (!cached[k]) {
    Case c = k == 0 ? sphere_case() : house_case();
    if (!c.gt.faces.empty()) {
      auto surface = SurfaceDistance::build(c.gt, "case " + std::to_string(k));
      EXPECT_TRUE(surface);
      c.ours = surface->distances(c.cloud);
      const auto dir = test::scratch_dir("tools" + std::to_string(k));
      c.cloudcompare = cloudcompare_c2m(dir, c.gt, c.cloud);
      write_open3d_case(dir, c.gt, c.cloud, c.gt.vertices);
      const auto o3d = run_open3d(dir, {dir});
      if (!o3d.empty()) c.open3d = o3d[0];
    }
    cached[k] = std::move(c);
  }
  return *cached[k];
}

TEST(ExternalTools, SphereAgainstCloudCompareAndOpen3d) {
  const Case& c = get_case(0);
  ASSERT_FALSE(c.gt.faces.empty());
  compare_reference(c.ours, c.gt, c.cloud, 300);
  compare_distances(c.ours, c.cloudcompare, "CloudCompare", c.gt, c.cloud, 0);
  compare_distances(c.ours, c.open3d.distance, "Open3D", c.gt, c.cloud, 0);
  compare_completeness(c.gt.vertices, c.cloud, c.open3d.nn);
  // The sphere with 1 cm noise: most distances are inliers, the 20 outliers are not.
  const auto a = accuracy_stats(c.ours, 0.05);
  EXPECT_GT(a.inlier_share, 0.98);
  EXPECT_LT(a.rmse_inlier_m, 0.02);
}

TEST(ExternalTools, HousePieceAgainstCloudCompareAndOpen3d) {
  const Case& c = get_case(1);
  ASSERT_FALSE(c.gt.faces.empty());
  compare_reference(c.ours, c.gt, c.cloud, 200);
  compare_distances(c.ours, c.cloudcompare, "CloudCompare", c.gt, c.cloud, 0);
  // Open3D errs by up to 3e-4 m near the house's sliver triangles (1.8 m x 4 mm); allow a
  // few such points (0.1 %), each confirmed against the double reference.
  compare_distances(c.ours, c.open3d.distance, "Open3D", c.gt, c.cloud, c.cloud.size() / 1000);
  compare_completeness(c.gt.vertices, c.cloud, c.open3d.nn);
}

}  // namespace
}  // namespace semexp::metrics
