#pragma once
// A verb of the semexp command. Each cli/<verb>.cpp defines one and registers it with a
// static VerbRegistrar; cli/main.cpp builds the CLI11 app from the registry in name order.
//
// Exit status convention (STYLE.md): 0 success, 1 a check found problems, 2 bad input
// (file, log, config, command line), 3 partial success (e.g. recover lost records).

#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace CLI {
class App;
class Validator;
}  // namespace CLI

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

// Option checks shared by the verbs (cli/checks.cpp). CLI11 alone converts "-1" and values past
// 2^64 - 1 into an unsigned option without a word, and lets NaN through its number checks.
const CLI::Validator& unsigned_integer();  // digits only, at most 2^64 - 1
const CLI::Validator& non_negative();      // a finite number >= 0
const CLI::Validator& positive();          // a finite number > 0

// Whether `out` may be written: false, with an error line from `verb`, when it names one of
// `inputs` (also through another path or a link), since writing it would destroy that input.
bool output_is_not_input(const std::string& verb, const std::string& out,
                         std::span<const std::string> inputs);
inline bool output_is_not_input(const std::string& verb, const std::string& out,
                                std::initializer_list<std::string> inputs) {
  return output_is_not_input(verb, out, std::span<const std::string>(inputs.begin(), inputs.end()));
}

// Whether the new log `out` may be created: false, with an error line from `verb`, when a file
// is already there and not `force`: a recorded flight is not overwritten by accident.
bool new_log_may_be_written(const std::string& verb, const std::string& out, bool force);

// Prints a warning line from `verb` when the reader could read its log only in part (truncated,
// not closed, a damaged chunk skipped): `warnings` as replay returns them, the most telling first.
void warn_if_read_in_part(const std::string& verb, const std::vector<std::string>& warnings);

struct VerbRegistrar {
  explicit VerbRegistrar(Verb verb) { verb_registry().push_back(std::move(verb)); }
};

}  // namespace semexp::cli
