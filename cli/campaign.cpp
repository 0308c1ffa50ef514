// semexp campaign: many flights (scenes x methods x seeds), each its own process, metrics for
// each, then the report. Resumable: a run whose metrics.json exists is kept; a failed run is
// recorded with its error (error.txt) and does not stop the others.
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

#include "cli/verb.hpp"
#include "common/read_file.hpp"
#include "metrics/metrics_file.hpp"
#include "metrics/report.hpp"
#include "sim/sha256.hpp"

namespace semexp::cli {
namespace {

namespace fs = std::filesystem;

struct CampaignArgs {
  std::vector<std::string> scenes = {"data/scenes/aws_small_house"};
  std::string methods = "semantic,classic", seeds = "1-5", output, config;
  double max_time = 0;
  int jobs = 1;
};

// Digits only (no sign, space or suffix), at most 2^64 - 1.
std::optional<uint64_t> parse_seed(std::string_view s) {
  uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

Result<std::vector<uint64_t>> parse_seeds(const std::string& text) {
  std::vector<uint64_t> out;
  std::set<uint64_t> seen;
  std::stringstream s(text);
  for (std::string part; std::getline(s, part, ',');) {
    const auto dash = part.find('-');
    const auto a = parse_seed(std::string_view(part).substr(0, dash));
    const auto b =
        dash == std::string::npos ? a : parse_seed(std::string_view(part).substr(dash + 1));
    if (!a || !b || *b < *a || *b - *a > 10000) {
      return error(ErrorCode::kInvalidArgument,
                   "--seeds: '" + part + "' is not a seed or a range like 1-5 (of at most 10001)");
    }
    for (uint64_t v = *a;; ++v) {  // up to b inclusive, without wrapping past 2^64 - 1
      if (!seen.insert(v).second) {
        return error(ErrorCode::kInvalidArgument,
                     "--seeds: seed " + std::to_string(v) + " is given twice");
      }
      out.push_back(v);
      if (v == *b) break;
    }
  }
  if (out.empty()) return error(ErrorCode::kInvalidArgument, "--seeds: empty");
  return out;
}

// A scene's runs are named after its file or folder name ("s/base/" is "base").
std::string scene_run_name(const std::string& scene) {
  fs::path p = fs::path(scene).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") {
    std::error_code ec;
    name = fs::weakly_canonical(fs::path(scene), ec).filename().string();
  }
  return name.empty() ? "scene" : name;
}

struct RunSpec {
  std::string scene, method;
  uint64_t seed;
  fs::path dir;
  // What it is recorded with, as its `recorded` marker holds it (one key: value per line).
  std::string settings;
};

std::string run_settings(const std::string& scene, const std::string& method, uint64_t seed,
                         const CampaignArgs& a, const std::string& config_sha256) {
  return "scene: " + scene + "\nmethod: " + method + "\nseed: " + std::to_string(seed) +
         "\nmax_time: " + (a.max_time > 0 ? std::to_string(a.max_time) : "(the config's)") +
         "\nconfig: " + (a.config.empty() ? "(none)" : a.config + " sha256 " + config_sha256) +
         "\n";
}

// The first line of `a` that `b` does not have ("" when they agree).
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a);
  for (std::string line; std::getline(sa, line);) {
    if (b.find(line + "\n") == std::string::npos) return line;
  }
  return a == b ? "" : "(its settings)";
}

// Runs `argv` as a child process with stdout and stderr into `log`; returns its pid.
pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  FILE* f = std::fopen(log.c_str(), "a");
  if (f) {
    dup2(fileno(f), STDOUT_FILENO);
    dup2(fileno(f), STDERR_FILENO);
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv("/proc/self/exe", args.data());
  _exit(127);
}

int wait_for(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// One run: record (unless a complete log exists), then metrics. Returns "" or the error.
std::string run_one(const RunSpec& r, const CampaignArgs& a) {
  fs::create_directories(r.dir);
  const fs::path log = r.dir / "run.mcap", out = r.dir / "output.txt";
  const fs::path done = r.dir / "recorded";
  if (!fs::exists(done)) {
    // --force: a log without the marker is a flight that did not finish; it is flown again.
    std::vector<std::string> argv = {
        "semexp", "record",    "--quiet", "--force", "--scene",
        r.scene,  "--method",  r.method,  "--seed",  std::to_string(r.seed),
        "-o",     log.string()};
    if (!a.config.empty()) argv.insert(argv.end(), {"--config", a.config});
    if (a.max_time > 0) argv.insert(argv.end(), {"--max-time", std::to_string(a.max_time)});
    const int rc = wait_for(spawn(argv, out));
    if (rc != 0) return "record exited with " + std::to_string(rc) + " (see " + out.string() + ")";
    std::ofstream(done) << r.settings;
  }
  const int rc = wait_for(spawn(
      {"semexp", "metrics", log.string(), "--metrics-json", (r.dir / "metrics.json").string()},
      out));
  if (rc != 0) return "metrics exited with " + std::to_string(rc) + " (see " + out.string() + ")";
  return "";
}

int run_campaign(const CampaignArgs& a) {
  auto seeds = parse_seeds(a.seeds);
  if (!seeds) {
    std::cerr << "semexp campaign: " << seeds.status().message() << "\n";
    return kExitBadInput;
  }
  std::vector<std::string> methods;
  std::stringstream ms(a.methods);
  for (std::string m; std::getline(ms, m, ',');) {
    if (m != "semantic" && m != "classic") {
      std::cerr << "semexp campaign: --methods: '" << m << "' is not semantic or classic\n";
      return kExitBadInput;
    }
    if (std::find(methods.begin(), methods.end(), m) != methods.end()) {
      std::cerr << "semexp campaign: --methods: '" << m << "' is given twice\n";
      return kExitBadInput;
    }
    methods.push_back(m);
  }
  if (methods.empty()) {
    std::cerr << "semexp campaign: --methods: empty\n";
    return kExitBadInput;
  }
  // Runs are folders named scene-method-seed: two scenes of one name would share them.
  std::map<std::string, std::string> scene_of_name;
  for (const auto& scene : a.scenes) {
    const auto [at, fresh] = scene_of_name.emplace(scene_run_name(scene), scene);
    if (!fresh) {
      std::cerr << "semexp campaign: --scenes: " << at->second << " and " << scene
                << " are both named '" << at->first
                << "', and runs are named by it; give each scene once, under its own name\n";
      return kExitBadInput;
    }
  }
  if (a.jobs < 1 || a.jobs > 64) {
    std::cerr << "semexp campaign: -j: must be in 1..64\n";
    return kExitBadInput;
  }
  std::string config_sha256;
  if (!a.config.empty()) {
    auto text = read_file(a.config);
    if (!text) {
      std::cerr << "semexp campaign: --config: " << text.status().message() << "\n";
      return kExitBadInput;
    }
    config_sha256 = sim::sha256_hex(text->data(), text->size());
  }
  std::vector<RunSpec> runs;
  for (const auto& scene : a.scenes) {
    for (const auto& m : methods) {
      for (uint64_t s : *seeds) {
        const std::string name = scene_run_name(scene) + "-" + m + "-" + std::to_string(s);
        runs.push_back({scene, m, s, fs::path(a.output) / "runs" / name,
                        run_settings(scene, m, s, a, config_sha256)});
      }
    }
  }
  // Resuming keeps what was recorded: into runs recorded with other settings (another config
  // or --max-time) it would mix their results with the new ones under one report. Markers of
  // older campaigns ("ok") say nothing and are kept.
  {
    std::vector<std::string> stale;
    std::string why;
    for (const RunSpec& r : runs) {
      std::ifstream in(r.dir / "recorded", std::ios::binary);
      if (!in) continue;
      const std::string had((std::istreambuf_iterator<char>(in)), {});
      if (had == "ok\n" || had == r.settings) continue;
      if (stale.empty()) why = first_difference(had, r.settings);
      stale.push_back(r.dir.string());
    }
    if (!stale.empty()) {
      std::cerr << "semexp campaign: " << stale.front()
                << (stale.size() > 1 ? " and " + std::to_string(stale.size() - 1) + " more runs"
                                     : std::string())
                << (stale.size() > 1 ? " were" : " was") << " recorded with other settings (" << why
                << "); give another -o, or remove those runs to record them again\n";
      return kExitBadInput;
    }
  }
  // A job is one child process running one whole run (record then metrics) via this binary.
  size_t next = 0, failed = 0, kept = 0;
  std::map<pid_t, size_t> active;
  auto launch = [&](size_t i) {
    const RunSpec& r = runs[i];
    if (fs::exists(r.dir / "metrics.json")) {
      ++kept;
      return;
    }
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string err = run_one(r, a);
      std::error_code ec;
      if (err.empty()) {
        fs::remove(r.dir / "error.txt", ec);  // an earlier attempt's error no longer holds
      } else {
        std::ofstream(r.dir / "error.txt") << err << "\n";
      }
      _exit(err.empty() ? 0 : 1);
    }
    if (pid < 0) {
      std::fprintf(stderr, "semexp campaign: cannot start a process for %s\n", r.dir.c_str());
      ++failed;
      return;
    }
    active[pid] = i;
  };
  while (next < runs.size() || !active.empty()) {
    while (next < runs.size() && active.size() < size_t(a.jobs)) launch(next++);
    if (active.empty()) continue;
    int status = 0;
    const pid_t pid = wait(&status);
    auto it = active.find(pid);
    if (it == active.end()) continue;
    const RunSpec& r = runs[it->second];
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    std::printf("%s %s seed %llu: %s\n", r.scene.c_str(), r.method.c_str(),
                static_cast<unsigned long long>(r.seed),
                ok ? "ok" : ("FAILED: " + (r.dir / "error.txt").string()).c_str());
    if (!ok) ++failed;
    active.erase(it);
  }
  auto files = metrics::find_metrics_files({fs::path(a.output) / "runs"});
  std::vector<metrics::ReportRun> reports;
  if (files) {
    for (const auto& p : *files) {
      auto m = metrics::read_metrics_file(p);
      if (m) reports.push_back({std::move(m).value(), p.string()});
    }
  }
  if (!reports.empty()) {
    const fs::path html = fs::path(a.output) / "report.html";
    if (Status s = metrics::write_report(metrics::build_report(reports, {}), html); !s) {
      std::cerr << "semexp campaign: " << s.message() << "\n";
      return kExitProblems;
    }
    std::printf("report: %s\n", html.c_str());
  }
  std::printf("%zu runs: %zu kept from before, %zu failed\n", runs.size(), kept, failed);
  return failed ? kExitProblems : kExitOk;
}

const VerbRegistrar kCampaign{Verb{
    "campaign", "Many flights (scenes x methods x seeds) as processes, their metrics, the report",
    [](CLI::App& sub) -> std::function<int()> {
      auto a = std::make_shared<CampaignArgs>();
      sub.add_option("--scenes", a->scenes, "Scenes");
      sub.add_option("--methods", a->methods, "semantic,classic");
      sub.add_option("--seeds", a->seeds, "Seeds, e.g. 1-5 or 1,3,7");
      sub.add_option("--config", a->config, "Run configuration (YAML) for every flight");
      sub.add_option("--max-time", a->max_time, "Maximum simulated time per flight, seconds")
          ->check(positive());
      sub.add_option("-j", a->jobs, "Flights at once");
      sub.add_option("-o,--output", a->output, "Campaign folder")->required();
      return [a] { return run_campaign(*a); };
    }}};

}  // namespace
}  // namespace semexp::cli
