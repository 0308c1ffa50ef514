#pragma once
// Deterministic re-execution of a log (DESIGN.md "Data flow": the log is the schedule). The
// pipeline is built from the log's own resolved pipeline configuration (or a what-if override)
// and the logged calls are made again with the logged inputs, in the logged order. With
// verification, every output (map deltas, plans) is compared with the logged one and the first
// difference is reported with its time, topic and field; with an output path, a new log of the
// same inputs and the new outputs is written (what-if debugging).

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <atomic>

#include "common/result.hpp"
#include "pipeline/pipeline.hpp"
#include "replay/log_codec.hpp"

namespace semexp::replay {

struct ReplayOptions {
  uint64_t until_ns = std::numeric_limits<uint64_t>::max();  // stop after this log time
  bool verify = false;
  // Pipeline YAML (the keys of a run configuration's `pipeline:` section) applied on top of the
  // logged configuration; empty = the logged one as it is.
  std::string config_yaml;
  std::string config_source;  // names config_yaml in errors
  std::string output;         // write a new log here (what-if); empty = none
  // Times (log time, ns, ascending) at which `on_pause` sees the pipeline's state: after every
  // call at or before the time and before any later one (the map "at" that time). Times after
  // the last call see the final state.
  std::vector<uint64_t> pause_ns;
  std::function<void(const pipeline::Pipeline&, uint64_t time_ns)> on_pause;
  // Set by a signal handler: stop after the current call, closing the output log cleanly.
  const std::atomic<bool>* stop = nullptr;
};

struct Divergence {
  uint64_t time_ns = 0;
  std::string topic;
  uint64_t event_sequence = 0;
  uint64_t frame_index = 0;
  std::string field;  // e.g. "payload[1234]" or "chosen.utility"
  std::string logged, replayed;
  std::string describe() const;
};

struct ReplayResult {
  uint64_t calls = 0, frames = 0, plans = 0;
  uint64_t first_ns = 0, last_ns = 0;  // log times of the first and last call replayed
  double wall_seconds = 0.0;
  // Where the wall time went, summed over the run: "read" (decoding the log), the pipeline's
  // stages, "verify" (comparing outputs), "write" (the what-if log), in first-seen order.
  pipeline::StageTimings wall_stages;
  std::optional<Divergence> divergence;  // with verify: the first difference
  // The log could be read only in part (truncated, not closed, a damaged chunk skipped): the
  // reader's warnings, the most telling first. The replay covers the part that was read.
  std::vector<std::string> log_warnings;
  bool interrupted = false;  // stopped by ReplayOptions::stop before the log's end
  double speed() const;      // log time replayed per wall second (a multiple of real time)
};

// Called after each call with the pipeline's state then (for metrics and export: the map at
// any time); return false to stop.
using CallObserver = std::function<bool(const pipeline::Pipeline&, const LoggedCall&)>;

// Called once after the last call with the final state (unless replay failed or stopped).
using EndObserver = std::function<void(const pipeline::Pipeline&)>;

Result<ReplayResult> replay_log(const std::string& path, const ReplayOptions& options,
                                const CallObserver& observer = {}, const EndObserver& on_end = {});

// The pipeline configuration a log was recorded with (its pipeline_config_yaml).
Result<pipeline::PipelineConfig> logged_pipeline_config(const log::LogReader& reader);

}  // namespace semexp::replay
