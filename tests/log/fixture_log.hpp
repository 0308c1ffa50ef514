#pragma once
// The generator of tests/data/logs/semexp_v1.mcap: a tiny run (two camera frames, one planning
// iteration) with a message on every semexp channel. FROZEN with format 1.0: the committed
// fixture is what a format-1 log looks like, and every later semexp must still read it, so this
// generator only changes if it is copied to a semexp_v<N> generator for a new major version.
// Regenerate the committed file (only when asked) with
//   SEMEXP_REGENERATE_FIXTURES=1 build/tests/log/test_log --gtest_filter='LogFixtureV1.*'

#include <memory>
#include <string>
#include <vector>

#include <google/protobuf/message.h>

#include "common/result.hpp"
#include "log/log_writer.hpp"

namespace semexp::log::testing {

struct FixtureMessage {
  std::string topic;
  uint64_t log_time_ns = 0;
  std::shared_ptr<google::protobuf::Message> message;
};

inline constexpr const char* kFixtureV1Path = "tests/data/logs/semexp_v1.mcap";

RunHeader fixture_v1_header();
// In the order they are written (which is log-time order).
std::vector<FixtureMessage> fixture_v1_messages();
LogWriterOptions fixture_v1_options();
// Writes the fixture log to `path`.
Status write_fixture_v1(const std::string& path);

}  // namespace semexp::log::testing
