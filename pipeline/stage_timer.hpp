#pragma once
// Wall-clock stage timings. The pipeline reads no clock of its own: a caller that wants
// per-stage timings hands it one (the recorder does, for the /pipeline/events timings), and the
// timings never enter an output's bytes or digest.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace semexp::pipeline {

// Monotonic nanoseconds; nullptr means "no timings".
using StageClock = uint64_t (*)();

using StageTimings = std::vector<std::pair<std::string, uint64_t>>;

// Appends (stage, nanoseconds since the previous lap) to `out` at each lap; does nothing
// without a clock.
class StageTimer {
 public:
  StageTimer(StageClock clock, StageTimings* out)
      : clock_(clock), out_(out), last_(clock ? clock() : 0) {}
  void lap(const char* stage) {
    if (!clock_ || !out_) return;
    const uint64_t now = clock_();
    out_->emplace_back(stage, now - last_);
    last_ = now;
  }

 private:
  StageClock clock_;
  StageTimings* out_;
  uint64_t last_;
};

}  // namespace semexp::pipeline
