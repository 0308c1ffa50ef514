// The option checks and the output-over-input guard of cli/verb.hpp.
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "cli/verb.hpp"

namespace semexp::cli {

const CLI::Validator& unsigned_integer() {
  static const CLI::Validator v(
      [](std::string& s) -> std::string {
        uint64_t x = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
        if (s.empty() || ec != std::errc() || end != s.data() + s.size()) {
          return "'" + s + "' is not a whole number from 0 to 18446744073709551615";
        }
        return {};
      },
      "UINT");
  return v;
}

namespace {
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& s) -> std::string {
        double x = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
        const bool ok = !s.empty() && ec == std::errc() && end == s.data() + s.size() &&
                        std::isfinite(x) && (allow_zero ? x >= 0 : x > 0);
        if (!ok) return "'" + s + "' is not a finite number " + (allow_zero ? ">= 0" : "> 0");
        return {};
      },
      allow_zero ? "NUMBER>=0" : "NUMBER>0");
}
}  // namespace

const CLI::Validator& non_negative() {
  static const CLI::Validator v = number_check(true);
  return v;
}

const CLI::Validator& positive() {
  static const CLI::Validator v = number_check(false);
  return v;
}

bool output_is_not_input(const std::string& verb, const std::string& out,
                         std::span<const std::string> inputs) {
  for (const auto& in : inputs) {
    std::error_code ec;
    if (in.empty() || !std::filesystem::exists(out, ec)) continue;
    if (std::filesystem::equivalent(in, out, ec)) {
      std::cerr << "semexp " << verb << ": " << out << ": is the input " << in
                << "; writing it would destroy the input\n";
      return false;
    }
  }
  return true;
}

bool new_log_may_be_written(const std::string& verb, const std::string& out, bool force) {
  std::error_code ec;
  if (force || !std::filesystem::exists(out, ec)) return true;
  std::cerr << "semexp " << verb << ": " << out
            << ": already exists; give --force to overwrite it (a recorded log is not replaced "
               "by accident)\n";
  return false;
}

void warn_if_read_in_part(const std::string& verb, const std::vector<std::string>& warnings) {
  if (warnings.empty()) return;
  std::cerr << "semexp " << verb << ": warning: " << warnings.front()
            << " (the results cover the part that could be read)\n";
}

}  // namespace semexp::cli
