// The semexp command: one verb per use (cli/verb.hpp).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <memory>
#include <new>

#include "cli/verb.hpp"
#include "common/huge_pages.hpp"

namespace semexp::cli {
std::vector<Verb>& verb_registry() {
  static std::vector<Verb> verbs;
  return verbs;
}
}  // namespace semexp::cli

int main(int argc, char** argv) {
  using semexp::cli::verb_registry;
  semexp::keep_freed_memory();
  CLI::App app{"semexp: semantic, object-centric exploration with an MAV, log-first"};
  app.set_version_flag("--version", std::string("semexp ") + SEMEXP_VERSION);
  app.require_subcommand(1);
  auto verbs = verb_registry();
  std::sort(verbs.begin(), verbs.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::function<int()> chosen;
  for (auto& verb : verbs) {
    CLI::App* sub = app.add_subcommand(verb.name, verb.description);
    auto run = std::make_shared<std::function<int()>>(verb.setup(*sub));
    sub->callback([run, &chosen] { chosen = *run; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : semexp::cli::kExitBadInput;
  }
  int code = semexp::cli::kExitBadInput;
  try {
    if (chosen) code = chosen();
  } catch (const std::bad_alloc&) {
    // Logs written so far are closed by their writers' destructors during the unwinding.
    std::cerr << "semexp: out of memory; a configuration asking for a very fine map "
                 "(background.resolution, class resolutions) or very large planner budgets "
                 "needs more than this machine has\n";
    return semexp::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "semexp: " << e.what() << "\n";
    return semexp::cli::kExitBadInput;
  }
  // What a verb printed must have reached its destination: `cat > /dev/full` exited 0 with its
  // output cut short.
  std::cout.flush();
  errno = 0;
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::cerr << "semexp: standard output: write error"
              << (errno != 0 ? std::string(": ") + std::strerror(errno) : std::string()) << "\n";
    return code == 0 ? semexp::cli::kExitBadInput : code;
  }
  return code;
}
