// semexp campaign: many flights (scenes x methods x seeds), each its own process, metrics for
// each, then the report. Resumable: a run whose metrics.json exists is kept; a failed run is
// recorded with its error (error.txt) and does not stop the others.
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "cli/verb.hpp"
#include "metrics/metrics_file.hpp"
#include "metrics/report.hpp"

namespace semexp::cli {
namespace {

namespace fs = std::filesystem;

struct CampaignArgs {
  std::vector<std::string> scenes = {"data/scenes/aws_small_house"};
  std::string methods = "semantic,classic", seeds = "1-5", output, config;
  double max_time = 0;
  int jobs = 1;
};

Result<std::vector<uint64_t>> parse_seeds(const std::string& text) {
  std::vector<uint64_t> out;
  std::stringstream s(text);
  for (std::string part; std::getline(s, part, ',');) {
    try {
      const auto dash = part.find('-');
      size_t used = 0;
      if (dash == std::string::npos) {
        out.push_back(std::stoull(part, &used));
        if (used != part.size()) throw std::invalid_argument("");
      } else {
        const uint64_t a = std::stoull(part.substr(0, dash));
        const uint64_t b = std::stoull(part.substr(dash + 1));
        if (b < a || b - a > 10000) throw std::invalid_argument("");
        for (uint64_t v = a; v <= b; ++v) out.push_back(v);
      }
    } catch (const std::exception&) {
      return error(ErrorCode::kInvalidArgument,
                   "--seeds: '" + part + "' is not a seed or a range like 1-5");
    }
  }
  if (out.empty()) return error(ErrorCode::kInvalidArgument, "--seeds: empty");
  return out;
}

struct RunSpec {
  std::string scene, method;
  uint64_t seed;
  fs::path dir;
};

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
    std::ofstream(done) << "ok\n";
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
    methods.push_back(m);
  }
  if (a.jobs < 1 || a.jobs > 64) {
    std::cerr << "semexp campaign: -j: must be in 1..64\n";
    return kExitBadInput;
  }
  std::vector<RunSpec> runs;
  for (const auto& scene : a.scenes) {
    for (const auto& m : methods) {
      for (uint64_t s : *seeds) {
        const std::string name =
            fs::path(scene).filename().string() + "-" + m + "-" + std::to_string(s);
        runs.push_back({scene, m, s, fs::path(a.output) / "runs" / name});
      }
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
