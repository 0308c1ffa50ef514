// semexp recover IN -o OUT: rebuild a valid indexed MCAP file from a truncated or damaged one,
// keeping every intact record, and say what was lost (exit 0 nothing lost, 3 something lost).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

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
      };
      auto a = std::make_shared<Args>();
      sub.add_option("IN", a->in, "damaged MCAP file")->required();
      sub.add_option("-o,--output", a->out, "recovered file to write")->required();
      sub.add_option("--compression", a->compression, "chunk compression of the output")
          ->check(CLI::IsMember({"none", "zstd", "lz4"}));
      return [a]() -> int {
        std::error_code ec;
        if (!std::filesystem::is_regular_file(a->in, ec)) {
          std::cerr << "semexp: " << a->in << ": byte 0: no such file\n";
          return kExitBadInput;
        }
        if (std::filesystem::exists(a->out, ec) && std::filesystem::equivalent(a->in, a->out, ec)) {
          std::cerr << "semexp: " << a->out << ": byte 0: output is the input file\n";
          return kExitBadInput;
        }
        mcap::WriterOptions options;  // empty profile: keep the input's
        options.profile.clear();
        options.compression = a->compression == "none"  ? mcap::Compression::kNone
                              : a->compression == "lz4" ? mcap::Compression::kLz4
                                                        : mcap::Compression::kZstd;
        auto report = mcap::recover(a->in, a->out, options);
        if (!report.is_ok()) {
          std::cerr << "semexp: " << log::input_error(a->in, report.status()) << "\n";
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
        std::cout << a->in << ": lost about " << r.messages_lost_estimate << " messages ("
                  << r.chunks_damaged << " damaged chunks, " << r.bytes_discarded
                  << " bytes discarded)\n";
        return kExitPartial;
      };
    }}};

}  // namespace
}  // namespace semexp::cli
