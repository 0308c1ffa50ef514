// semexp doctor FILE: structural checks of an MCAP file (CRCs, indexes against chunks, record
// order, duplicate ids); one line per problem with its byte offset.
#include <CLI/CLI.hpp>

#include <cstring>
#include <iostream>
#include <memory>
#include <string>

#include "cli/verb.hpp"
#include "log/inspect.hpp"
#include "log/mcap/check.hpp"
#include "log/mcap/reader.hpp"
#include "log/mcap/records.hpp"

namespace semexp::cli {
namespace {

// Whether `path` is a readable file that starts with the MCAP magic: anything else is bad
// input (exit 2), not a damaged log (exit 1).
Status check_is_mcap(const std::string& path) {
  auto file = mcap::FileBytes::map(path);  // says why a path cannot be read
  if (!file) return file.status();
  const auto b = (*file)->bytes();
  if (b.size() < sizeof mcap::kMagic || std::memcmp(b.data(), mcap::kMagic, sizeof mcap::kMagic)) {
    return error(ErrorCode::kBadInput, "byte 0: not an MCAP file (no magic)");
  }
  return Status::ok();
}

const VerbRegistrar kDoctor{
    Verb{"doctor", "Check an MCAP log's structure: CRCs, indexes, order, ids (exit 1 on problems)",
         [](CLI::App& sub) -> std::function<int()> {
           auto file = std::make_shared<std::string>();
           sub.add_option("FILE", *file, "MCAP file")->required();
           return [file]() -> int {
             if (Status s = check_is_mcap(*file); !s) {
               std::cerr << "semexp: " << log::input_error(*file, s) << "\n";
               return kExitBadInput;
             }
             const auto problems = mcap::check_file(*file);
             for (const auto& p : problems) {
               std::cout << log::input_error(*file, Status(ErrorCode::kCorrupt, p.message)) << "\n";
             }
             if (problems.empty()) {
               std::cout << *file << ": ok\n";
               return kExitOk;
             }
             std::cout << *file << ": " << problems.size() << " problem"
                       << (problems.size() == 1 ? "" : "s") << "\n";
             return kExitProblems;
           };
         }}};

}  // namespace
}  // namespace semexp::cli
