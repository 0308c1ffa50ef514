#pragma once
// A verb of the semexp command. Each cli/<verb>.cpp defines one and registers it with a
// static VerbRegistrar; cli/main.cpp builds the CLI11 app from the registry in name order.
//
// Exit status convention (STYLE.md): 0 success, 1 a check found problems, 2 bad input
// (file, log, config, command line), 3 partial success (e.g. recover lost records).

#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace semexp::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitProblems = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitPartial = 3;

struct Verb {
  std::string name;
  std::string description;
  // Adds options to `sub`; returns the function run when the verb is chosen, which returns the
  // exit status. The options' storage must be owned by the returned closure.
  std::function<std::function<int()>(CLI::App& sub)> setup;
};

std::vector<Verb>& verb_registry();

struct VerbRegistrar {
  explicit VerbRegistrar(Verb verb) { verb_registry().push_back(std::move(verb)); }
};

}  // namespace semexp::cli
