// semexp cat FILE [--topic T]... [--start NS] [--end NS]: one JSON line per message, in log-time
// order, with the fields decoded where the schema allows (any protobuf or JSON MCAP file).
#include <CLI/CLI.hpp>
#include <algorithm>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/verb.hpp"
#include "log/inspect.hpp"
#include "log/mcap/reader.hpp"
#include "log/message_json.hpp"
#include "log/protobuf_schema.hpp"

namespace semexp::cli {
namespace {

std::string quoted(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

const VerbRegistrar kCat{Verb{
    "cat", "Print messages as JSON lines (topic, times, sequence, decoded fields)",
    [](CLI::App& sub) -> std::function<int()> {
      struct Args {
        std::string file;
        std::vector<std::string> topics;
        uint64_t start = 0, end = UINT64_MAX;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("FILE", a->file, "MCAP file")->required();
      sub.add_option("--topic", a->topics, "only this topic (repeatable)");
      sub.add_option("--start", a->start, "first log time, ns (inclusive)")
          ->check(unsigned_integer());
      sub.add_option("--end", a->end, "end log time, ns (exclusive; 2^64-1: no end)")
          ->check(unsigned_integer());
      return [a]() -> int {
        if (a->start >= a->end) {
          std::cerr << "semexp cat: --start " << a->start << " is not before --end " << a->end
                    << "\n";
          return kExitBadInput;
        }
        log::silence_protobuf_logging();
        auto reader = mcap::Reader::open(a->file);
        if (!reader.is_ok()) {
          std::cerr << "semexp: " << log::input_error(a->file, reader.status()) << "\n";
          return kExitBadInput;
        }
        std::ios::sync_with_stdio(false);
        log::MessageJsonDecoder decoder;
        uint64_t undecoded = 0;
        std::string first_error;
        mcap::Reader::ReadOptions options;
        options.topics = a->topics;
        options.start = a->start;
        options.end = a->end;
        std::string line;
        Status st = reader->read_messages(options, [&](const mcap::MessageView& m) {
          line.clear();
          line += "{\"topic\":" + quoted(m.channel->topic);
          line += ",\"channel_id\":" + std::to_string(m.channel->id);
          line += ",\"sequence\":" + std::to_string(m.sequence);
          line += ",\"log_time\":" + std::to_string(m.log_time);
          line += ",\"publish_time\":" + std::to_string(m.publish_time);
          line += ",\"schema\":" + (m.schema ? quoted(m.schema->name) : std::string("null"));
          auto decoded = decoder.to_json(m);
          if (decoded.is_ok()) {
            line += ",\"message\":" + *decoded;
          } else {
            ++undecoded;
            if (first_error.empty()) first_error = decoded.status().message();
            line += ",\"message\":null,\"error\":" + quoted(decoded.status().message());
          }
          line += "}\n";
          std::cout << line;
          return static_cast<bool>(std::cout);
        });
        std::cout.flush();
        // One line for a damaged file: the read error, else the reader's main warning.
        if (!st) {
          std::cerr << "semexp: " << log::input_error(a->file, st) << "\n";
          return kExitBadInput;
        }
        if (!reader->warnings().empty()) {
          std::cerr << "semexp: "
                    << log::input_error(a->file, Status(ErrorCode::kBadInput,
                                                        log::primary_warning(reader->warnings())))
                    << "\n";
          return kExitBadInput;
        }
        // A misspelt topic printed nothing and said nothing.
        for (const std::string& t : a->topics) {
          const bool known = std::any_of(reader->channels().begin(), reader->channels().end(),
                                         [&](const auto& c) { return c.second.topic == t; });
          if (!known) {
            std::cerr << "semexp cat: warning: " << a->file << " has no channel with topic '" << t
                      << "'\n";
          }
        }
        if (undecoded > 0) {
          std::cerr << "semexp: " << a->file << ": " << undecoded
                    << " messages could not be decoded (first: " << first_error << ")\n";
          return kExitProblems;
        }
        return kExitOk;
      };
    }}};

}  // namespace
}  // namespace semexp::cli
