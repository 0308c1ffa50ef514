// semexp recover IN -o OUT: rebuild a valid indexed MCAP file from a truncated or damaged one,
// keeping every intact record, and say what was lost (exit 0 nothing lost, 3 something lost).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/verb.hpp"
#include "log/inspect.hpp"
#include "log/mcap/check.hpp"
#include "log/mcap/reader.hpp"

namespace semexp::cli {
namespace {

const VerbRegistrar kRecover{Verb{
    "recover", "Rebuild a valid indexed MCAP log from a truncated or damaged one",
    [](CLI::App& sub) -> std::function<int()> {
      struct Args {
        std::string in, out, compression = "zstd";
        bool keep_unverified = false, force = false;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("IN", a->in, "damaged MCAP file")->required();
      sub.add_option("-o,--output", a->out, "recovered file to write")->required();
      sub.add_option("--compression", a->compression, "chunk compression of the output")
          ->check(CLI::IsMember({"none", "zstd", "lz4"}));
      sub.add_flag("--keep-unverified", a->keep_unverified,
                   "keep the messages of chunks whose CRC does not match (they may be altered)");
      sub.add_flag("--force", a->force, "Overwrite an existing output file");
      return [a]() -> int {
        if (!output_is_not_input("recover", a->out, {a->in}) ||
            !new_log_may_be_written("recover", a->out, a->force)) {
          return kExitBadInput;
        }
        mcap::RecoverOptions options;
        options.writer.profile.clear();                                          // keep the input's
        options.writer.compression = *mcap::compression_option(a->compression);  // checked
        options.keep_unverified = a->keep_unverified;
        auto report = mcap::recover(a->in, a->out, options);
        if (!report.is_ok()) {
          // A failure writing the output names the output, not a byte of the input.
          const std::string m = report.status().message();
          std::cerr << "semexp: "
                    << (m.rfind(a->out + ": ", 0) == 0 ? m
                                                       : log::input_error(a->in, report.status()))
                    << "\n";
          return kExitBadInput;
        }
        // The result must itself be a clean file.
        auto check = mcap::Reader::open(a->out);
        if (!check.is_ok()) {
          std::cerr << "semexp: " << log::input_error(a->out, check.status()) << "\n";
          return kExitBadInput;
        }
        const auto& r = *report;
        std::cout << a->out << ": kept " << r.messages_kept << " messages in " << r.chunks_kept
                  << " chunks\n";
        for (const auto& note : r.notes) std::cout << "  " << note << "\n";
        if (r.lossless()) {
          std::cout << a->in << ": nothing lost\n";
          return kExitOk;
        }
        std::vector<std::string> lost;
        if (r.messages_lost_estimate > 0) {
          lost.push_back("about " + std::to_string(r.messages_lost_estimate) + " messages");
        }
        if (r.chunks_damaged > 0)
          lost.push_back(std::to_string(r.chunks_damaged) + " damaged chunks");
        if (r.bytes_discarded > 0)
          lost.push_back(std::to_string(r.bytes_discarded) + " damaged bytes");
        if (r.unfinished) lost.push_back("whatever was written after its end (it was not closed)");
        std::cout << a->in << ": lost ";
        for (size_t i = 0; i < lost.size(); ++i) {
          std::cout << (i == 0 ? "" : i + 1 == lost.size() ? " and " : ", ") << lost[i];
        }
        std::cout << "\n";
        return kExitPartial;
      };
    }}};

}  // namespace
}  // namespace semexp::cli
