#include "tests/viewer_export/test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

namespace semexp::viewer_export::test {

namespace fs = std::filesystem;

TriangleMesh make_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
    m.colors.push_back(
        {uint8_t((i & 1) ? 230 : 30), uint8_t((i & 2) ? 200 : 40), uint8_t((i & 4) ? 220 : 60)});
    m.min_distance.push_back(0.5f + 0.25f * float(i));
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
             {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

TriangleMesh make_sphere(const Eigen::Vector3f& centre, float radius, int rings, int segments) {
  TriangleMesh m;
  for (int r = 0; r <= rings; ++r) {
    const float theta = float(M_PI) * float(r) / float(rings);  // from the top
    for (int s = 0; s < segments; ++s) {
      const float phi = 2.0f * float(M_PI) * float(s) / float(segments);
      const Eigen::Vector3f n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
      m.vertices.push_back(centre + radius * n);
      m.colors.push_back(
          {uint8_t(127 + 120 * n.x()), uint8_t(127 + 120 * n.y()), uint8_t(127 + 120 * n.z())});
      m.min_distance.push_back(r == rings ? INFINITY : 3.0f * float(r) / float(rings));
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = uint32_t(r * segments + s);
      const uint32_t b = uint32_t(r * segments + (s + 1) % segments);
      const uint32_t c = a + uint32_t(segments);
      const uint32_t d = b + uint32_t(segments);
      if (r > 0) m.faces.push_back({a, c, b});
      if (r + 1 < rings) m.faces.push_back({b, c, d});
    }
  }
  return m;
}

MavPath make_path(int n) {
  MavPath p;
  for (int i = 0; i < n; ++i) {
    const float a = 0.3f * float(i);
    p.times_s.push_back(0.5 * i);
    p.positions.emplace_back(1.5f * std::cos(a), 1.5f * std::sin(a), 1.0f + 0.02f * float(i));
    p.yaws.push_back(a + float(M_PI) / 2.0f);
  }
  return p;
}

CandidateSet make_candidates(int n) {
  CandidateSet set;
  set.iteration = 3;
  for (int i = 0; i < n; ++i) {
    const float a = 2.0f * float(M_PI) * float(i) / float(n);
    set.candidates.push_back({Eigen::Vector3f(2.5f * std::cos(a), 2.5f * std::sin(a), 1.2f),
                              float((i * 7) % n) / float(n), i == 2});
  }
  return set;
}

namespace {

template <typename T>
T take(const std::string& bytes, size_t& at) {
  T v;
  if (at + sizeof(T) > bytes.size()) throw std::runtime_error("house PLY truncated");
  std::memcpy(&v, bytes.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}

}  // namespace

TriangleMesh load_house() {
  const fs::path path = source_dir() / "data/scenes/aws_small_house/aws_small_house_scene.ply";
  const std::string bytes = read_text(path);
  TriangleMesh m;
  const size_t end = bytes.find("end_header\n");
  if (end == std::string::npos) {
    ADD_FAILURE() << path << ": no PLY header";
    return m;
  }
  const std::string header = bytes.substr(0, end);
  // The layout this reader expects, checked rather than assumed.
  for (const char* line :
       {"format binary_little_endian 1.0", "property float x", "property uchar red",
        "property list uchar int vertex_indices", "property int instance_id"}) {
    if (header.find(line) == std::string::npos) {
      ADD_FAILURE() << path << ": header lacks '" << line << "'";
      return m;
    }
  }
  auto count_of = [&](const std::string& element) {
    const size_t at = header.find("element " + element + " ");
    return at == std::string::npos ? size_t{0}
                                   : size_t(std::stoull(header.substr(at + 9 + element.size())));
  };
  const size_t nv = count_of("vertex");
  const size_t nf = count_of("face");
  size_t at = end + 11;
  try {
    for (size_t i = 0; i < nv; ++i) {
      const float x = take<float>(bytes, at), y = take<float>(bytes, at),
                  z = take<float>(bytes, at);
      m.vertices.emplace_back(x, y, z);
      const uint8_t r = take<uint8_t>(bytes, at), g = take<uint8_t>(bytes, at),
                    b = take<uint8_t>(bytes, at);
      m.colors.push_back({r, g, b});
    }
    for (size_t i = 0; i < nf; ++i) {
      if (take<uint8_t>(bytes, at) != 3) throw std::runtime_error("non-triangle face");
      std::array<uint32_t, 3> f;
      for (auto& v : f) v = uint32_t(take<int32_t>(bytes, at));
      take<int32_t>(bytes, at);  // instance_id
      m.faces.push_back(f);
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": " << e.what();
  }
  // A made-up observed distance so distance colouring has something to show: height above 0.
  for (const auto& v : m.vertices) m.min_distance.push_back(std::abs(v.z()));
  return m;
}

fs::path source_dir() { return fs::path(SEMEXP_SOURCE_DIR); }

fs::path fresh_dir(const std::string& name) {
  // One folder per test: ctest runs each test in its own process, in parallel, and two
  // processes emptying one folder at once fail each other.
  fs::path dir = fs::path(SEMEXP_BINARY_DIR) / "test_tmp" / "viewer_export" / name;
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    dir /= std::string(info->test_suite_name()) + "." + info->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string find_tool(const std::string& name) {
  const char* path_env = std::getenv("PATH");
  std::stringstream ss(path_env ? path_env : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const fs::path candidate = fs::path(dir) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && access(candidate.c_str(), X_OK) == 0) {
      return candidate.string();
    }
  }
  return "";
}

int run(const std::string& command, const fs::path& log, int timeout_s) {
  const std::string full = "timeout -k 5 " + std::to_string(timeout_s) + " " + command + " > '" +
                           log.string() + "' 2>&1";
  const int rc = std::system(full.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace semexp::viewer_export::test
