#pragma once
// Helpers for tests that run external tools (CloudCompare, Open3D's Python, Chromium): find
// them and run them. A missing tool is a test failure with a clear message, never a skip.

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics::test {

// The first of `names` found on PATH (or as an absolute path), or nullopt.
inline std::optional<std::filesystem::path> find_program(const std::vector<std::string>& names) {
  const char* path = std::getenv("PATH");
  for (const auto& n : names) {
    if (!n.empty() && n[0] == '/') {
      if (std::filesystem::exists(n)) return std::filesystem::path(n);
      continue;
    }
    std::stringstream ss(path ? path : "");
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      const auto p = std::filesystem::path(dir) / n;
      std::error_code ec;
      if (std::filesystem::is_regular_file(p, ec)) return p;
    }
  }
  return std::nullopt;
}

// Runs a shell command; returns its exit status.
inline int run(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A fresh scratch directory below the build tree, per process (ctest runs tests in parallel).
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::path(SEMEXP_BINARY_DIR) / "test_scratch" /
                   (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Single-quoted for the shell (paths here never contain a quote).
inline std::string quote(const std::filesystem::path& p) {
  std::string out;
  out.reserve(p.native().size() + 2);
  out.push_back('\'');
  out.append(p.native());
  out.push_back('\'');
  return out;
}

}  // namespace semexp::metrics::test
