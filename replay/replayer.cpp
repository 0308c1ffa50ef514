#include "replay/replayer.hpp"

#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <sstream>

#include "log/inspect.hpp"
#include "log/topics.hpp"
#include "pipeline/config_yaml.hpp"

namespace semexp::replay {

namespace {

namespace pb = google::protobuf;

std::string hex64(uint64_t v) {
  std::ostringstream s;
  s << "0x" << std::hex << v;
  return s.str();
}

// The replayed delta a logged one stands for: the first one not yet matched of its kind and
// object. A call's messages share one log time, and a file rewritten by another tool may hold
// them in another order: the order is not relied on. o.size() when there is none.
size_t replayed_counterpart(const std::vector<pipeline::MapDeltaOutput>& o,
                            const std::vector<bool>& matched, const semexp::MapDelta& logged) {
  for (size_t j = 0; j < o.size(); ++j) {
    if (!matched[j] && delta_kind(o[j]) == logged.kind() &&
        (logged.kind() != semexp::MapDelta::KIND_OBJECT || o[j].object_id == logged.object_id()))
      return j;
  }
  return o.size();
}

// Reports the first field that differs between two messages of the same type, with both
// values; wall-clock fields (named wall_* or stage_timings) are not compared.
class FirstDifference : public pb::util::MessageDifferencer::Reporter {
 public:
  void ReportAdded(const pb::Message&, const pb::Message& m2,
                   const std::vector<pb::util::MessageDifferencer::SpecificField>& path) override {
    record(path, "(absent)", value(m2, path));
  }
  void ReportDeleted(
      const pb::Message& m1, const pb::Message&,
      const std::vector<pb::util::MessageDifferencer::SpecificField>& path) override {
    record(path, value(m1, path), "(absent)");
  }
  void ReportModified(
      const pb::Message& m1, const pb::Message& m2,
      const std::vector<pb::util::MessageDifferencer::SpecificField>& path) override {
    record(path, value(m1, path), value(m2, path));
  }

  bool found = false;
  std::string field, a, b;

 private:
  static std::string name(const std::vector<pb::util::MessageDifferencer::SpecificField>& path) {
    std::string out;
    for (const auto& f : path) {
      if (!out.empty()) out += ".";
      out += f.field ? f.field->name() : "?";
      if (f.index >= 0) out += "[" + std::to_string(f.index) + "]";
    }
    return out;
  }
  static std::string value(const pb::Message& root,
                           const std::vector<pb::util::MessageDifferencer::SpecificField>& path) {
    // The differencer passes the messages at the innermost level compared, not always the
    // top-level ones: the walk starts at the last path element that belongs to `root`, and each
    // step checks that the field belongs to the message reached (a mismatch aborted the
    // program inside protobuf's reflection).
    if (path.empty()) return "?";
    size_t start = path.size();
    for (size_t j = path.size(); j-- > 0;) {
      if (path[j].field && path[j].field->containing_type() == root.GetDescriptor()) {
        start = j;
        break;
      }
    }
    if (start == path.size()) return "?";
    const pb::Message* m = &root;
    for (size_t i = start; i + 1 < path.size(); ++i) {
      const auto& f = path[i];
      if (!f.field || f.field->containing_type() != m->GetDescriptor() ||
          f.field->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        return "?";
      }
      const pb::Reflection* r = m->GetReflection();
      if (f.field->is_repeated()) {
        if (f.index < 0 || f.index >= r->FieldSize(*m, f.field)) return "?";
        m = &r->GetRepeatedMessage(*m, f.field, f.index);
      } else {
        m = &r->GetMessage(*m, f.field);
      }
    }
    const auto& last = path.back();
    const pb::FieldDescriptor* fd = last.field;
    const pb::Reflection* r = m->GetReflection();
    if (fd == nullptr || fd->containing_type() != m->GetDescriptor()) return "?";
    const bool rep = fd->is_repeated();
    const int idx = last.index;
    if (rep && (idx < 0 || idx >= r->FieldSize(*m, fd))) return "?";
    std::ostringstream s;
    s.precision(9);
    switch (fd->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_INT32:
        s << (rep ? r->GetRepeatedInt32(*m, fd, idx) : r->GetInt32(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        s << (rep ? r->GetRepeatedInt64(*m, fd, idx) : r->GetInt64(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT32:
        s << (rep ? r->GetRepeatedUInt32(*m, fd, idx) : r->GetUInt32(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        s << (rep ? r->GetRepeatedUInt64(*m, fd, idx) : r->GetUInt64(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        s << (rep ? r->GetRepeatedDouble(*m, fd, idx) : r->GetDouble(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT:
        s << (rep ? r->GetRepeatedFloat(*m, fd, idx) : r->GetFloat(*m, fd));
        break;
      case pb::FieldDescriptor::CPPTYPE_BOOL:
        s << ((rep ? r->GetRepeatedBool(*m, fd, idx) : r->GetBool(*m, fd)) ? "true" : "false");
        break;
      case pb::FieldDescriptor::CPPTYPE_ENUM:
        s << (rep ? r->GetRepeatedEnum(*m, fd, idx) : r->GetEnum(*m, fd))->name();
        break;
      case pb::FieldDescriptor::CPPTYPE_STRING: {
        const std::string v = rep ? r->GetRepeatedString(*m, fd, idx) : r->GetString(*m, fd);
        if (fd->type() == pb::FieldDescriptor::TYPE_BYTES) {
          s << v.size() << " bytes";
        } else {
          s << '"' << v << '"';
        }
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        s << "(message)";
        break;
    }
    return s.str();
  }
  void record(const std::vector<pb::util::MessageDifferencer::SpecificField>& path, std::string va,
              std::string vb) {
    if (found) return;
    found = true;
    field = name(path);
    a = std::move(va);
    b = std::move(vb);
  }
};

// Compares two messages; on a difference fills field/logged/replayed. Byte fields are located
// to the first differing byte.
bool differ(const pb::Message& logged, const pb::Message& replayed, Divergence& d) {
  pb::util::MessageDifferencer diff;
  FirstDifference report;
  diff.ReportDifferencesTo(&report);
  const pb::Descriptor* desc = logged.GetDescriptor();
  for (int i = 0; i < desc->field_count(); ++i) {
    const pb::FieldDescriptor* f = desc->field(i);
    if (f->name().rfind("wall_", 0) == 0) diff.IgnoreField(f);
  }
  if (diff.Compare(logged, replayed)) return false;
  d.field = report.field;
  d.logged = report.a;
  d.replayed = report.b;
  // Locate the first differing byte of a payload.
  const pb::FieldDescriptor* payload = desc->FindFieldByName("payload");
  if (payload && report.field == "payload") {
    const std::string& x = logged.GetReflection()->GetString(logged, payload);
    const std::string& y = replayed.GetReflection()->GetString(replayed, payload);
    size_t i = 0;
    while (i < x.size() && i < y.size() && x[i] == y[i]) ++i;
    d.field = "payload[" + std::to_string(i) + "]";
    d.logged = i < x.size() ? std::to_string(uint8_t(x[i]))
                            : "(end, " + std::to_string(x.size()) + " bytes)";
    d.replayed = i < y.size() ? std::to_string(uint8_t(y[i]))
                              : "(end, " + std::to_string(y.size()) + " bytes)";
  }
  return true;
}

std::string_view delta_topic(semexp::MapDelta::Kind kind) {
  switch (kind) {
    case semexp::MapDelta::KIND_OBJECT:
      return log::kTopicObjectsDelta;
    case semexp::MapDelta::KIND_HISTORY:
      return log::kTopicHistoryDelta;
    default:
      return log::kTopicBackgroundDelta;
  }
}

}  // namespace

std::string Divergence::describe() const {
  std::ostringstream s;
  s << "divergence at log time " << time_ns << " ns (" << double(time_ns) / 1e9 << " s), " << topic
    << ", event " << event_sequence << ", frame " << frame_index << ": " << field << ": logged "
    << logged << ", replayed " << replayed;
  return s.str();
}

double ReplayResult::speed() const {
  if (wall_seconds <= 0.0 || last_ns <= first_ns) return 0.0;
  return double(last_ns - first_ns) / 1e9 / wall_seconds;
}

Result<pipeline::PipelineConfig> logged_pipeline_config(const log::LogReader& reader) {
  const std::string& yaml = reader.run_info().pipeline_config_yaml();
  if (yaml.empty()) {
    return error(ErrorCode::kBadInput, reader.name() +
                                           ": the run metadata holds no pipeline configuration "
                                           "(pipeline_config_yaml): it cannot be replayed");
  }
  // A key the logged configuration does not name is newer than the log: it takes the value
  // that reproduces what the recording build did.
  pipeline::PipelineConfig before_keys_existed;
  before_keys_existed.planner.shift_within_sampling_bounds = false;
  return pipeline::parse_pipeline_config(yaml, reader.name() + ": pipeline_config_yaml",
                                         before_keys_existed);
}

namespace {

uint64_t steady_ns() {
  return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now().time_since_epoch())
                      .count());
}

void add_stages(pipeline::StageTimings& totals, const pipeline::StageTimings& stages) {
  for (const auto& [name, ns] : stages) {
    auto it =
        std::find_if(totals.begin(), totals.end(), [&](const auto& t) { return t.first == name; });
    if (it == totals.end()) {
      totals.emplace_back(name, ns);
    } else {
      it->second += ns;
    }
  }
}

}  // namespace

Result<ReplayResult> replay_log(const std::string& path, const ReplayOptions& options,
                                const CallObserver& observer, const EndObserver& on_end) {
  auto reader = log::LogReader::open(path);
  if (!reader) return reader.status();
  auto config = logged_pipeline_config(*reader);
  if (!config) return config.status();
  if (!options.config_yaml.empty()) {
    config = pipeline::parse_pipeline_config(
        options.config_yaml, options.config_source.empty() ? "config" : options.config_source,
        *config);
    if (!config) return config.status();
  }
  const pipeline::PinholeCamera camera = config->camera;
  pipeline::Pipeline pipe(*config, reader->run_info().seed());
  pipe.set_clock(&steady_ns);

  std::unique_ptr<log::LogWriter> out_log;
  std::unique_ptr<ScheduleWriter> out;
  if (!options.output.empty()) {
    log::RunHeader h;
    const auto& info = reader->run_info();
    h.config_yaml = info.config_yaml();
    if (!options.config_yaml.empty()) {
      h.config_yaml += "\n# replayed with the pipeline override from " + options.config_source +
                       ":\n# " + options.config_yaml;
    }
    h.pipeline_config_yaml = pipeline::pipeline_config_to_yaml(*config);
    h.seed = info.seed();
    h.method = info.method();
    h.scene_name = info.scene_name();
    h.scene_sha256 = info.scene_sha256();
    h.scene_instances_sha256 = info.scene_instances_sha256();
    h.source = "replay:" + path;
    auto w = log::LogWriter::open(options.output, log::LogWriterOptions{}, h);
    if (!w) return w.status();
    out_log = std::move(*w);
    out = std::make_unique<ScheduleWriter>(*out_log, ScheduleWriter::Options{});
  }

  ReplayResult result;
  Status failure;
  const auto wall0 = std::chrono::steady_clock::now();
  ScheduleReader schedule(*reader, /*with_deltas=*/options.verify);
  size_t next_pause = 0;
  auto pause_until = [&](uint64_t t_ns, bool inclusive) {
    while (
        options.on_pause && next_pause < options.pause_ns.size() &&
        (inclusive ? options.pause_ns[next_pause] <= t_ns : options.pause_ns[next_pause] < t_ns)) {
      options.on_pause(pipe, options.pause_ns[next_pause++]);
    }
  };
  uint64_t last_return_ns = steady_ns();
  auto lap = [&](const char* stage, uint64_t& since) {
    const uint64_t now = steady_ns();
    add_stages(result.wall_stages, {{stage, now - since}});
    since = now;
  };
  // A logged output that is missing (a delta or plan the replay made and the log lacks) is a
  // divergence unless its call is the log's last: a log cut by a crash can end between a call's
  // event and its outputs.
  std::optional<Divergence> missing;
  Status s = schedule.read(options.until_ns, [&](LoggedCall& call) -> bool {
    if (missing) {
      result.divergence = missing;
      return false;
    }
    if (options.stop && options.stop->load()) {
      result.interrupted = true;
      return false;
    }
    uint64_t t = last_return_ns;
    lap("read", t);
    struct Stamp {
      uint64_t& at;
      ~Stamp() { at = steady_ns(); }
    } stamp{last_return_ns};
    pause_until(call.time_ns, false);
    const auto& e = call.event;
    if (result.calls == 0) result.first_ns = call.time_ns;
    result.last_ns = call.time_ns;
    ++result.calls;
    auto divergence = [&](std::string_view topic, std::string field, std::string logged,
                          std::string replayed) {
      Divergence d;
      d.time_ns = call.time_ns;
      d.topic = std::string(topic);
      d.event_sequence = e.sequence();
      d.frame_index = e.frame_index();
      d.field = std::move(field);
      d.logged = std::move(logged);
      d.replayed = std::move(replayed);
      return d;
    };
    auto diverge = [&](std::string_view topic, std::string field, std::string logged,
                       std::string replayed) {
      result.divergence =
          divergence(topic, std::move(field), std::move(logged), std::move(replayed));
    };
    auto missing_output = [&](std::string_view topic, std::string field, std::string replayed) {
      missing = divergence(topic, std::move(field), "(none)", std::move(replayed));
    };
    switch (e.call()) {
      case semexp::PipelineEvent::CALL_INITIALISE: {
        const Eigen::Vector3f p(float(e.mav_position().x()), float(e.mav_position().y()),
                                float(e.mav_position().z()));
        const uint64_t before = pipe.map_version();
        const auto o = pipe.initialise(p);
        (void)before;
        if (out) {
          if (Status w = out->write_initialise(call.time_ns, p, o, {}); !w) {
            failure = w;
            return false;
          }
        }
        if (options.verify && o.digest != e.output_digest()) {
          std::vector<bool> matched(o.deltas.size(), false);
          for (const auto& logged : call.deltas) {
            const size_t j = replayed_counterpart(o.deltas, matched, logged);
            if (j == o.deltas.size()) continue;
            matched[j] = true;
            Divergence d;
            if (differ(logged, delta_message(o.deltas[j], 0, o.map_version, false), d)) {
              diverge(delta_topic(logged.kind()), d.field, d.logged, d.replayed);
              return false;
            }
          }
          diverge(log::kTopicPipelineEvents, "output_digest", hex64(e.output_digest()),
                  hex64(o.digest));
          return false;
        }
        break;
      }
      case semexp::PipelineEvent::CALL_INTEGRATE: {
        if (e.status() != "ok") {
          // The recorder refused this frame; nothing was integrated.
          break;
        }
        pipeline::FrameInput in = std::move(*call.frame);
        in.frame.camera = camera;
        const uint64_t before = pipe.map_version();
        auto o = pipe.integrate(in);
        ++result.frames;
        if (o) add_stages(result.wall_stages, o->wall_stages);
        t = steady_ns();
        if (!o) {
          if (options.verify) {
            diverge(log::kTopicPipelineEvents, "status", "\"ok\"",
                    "\"" + o.status().message() + "\"");
            return false;
          }
          failure = o.status();
          return false;
        }
        if (out) {
          if (Status w = out->write_logged_frame(call.time_ns, in, *call.T_WC, call.T_WB); !w) {
            failure = w;
            return false;
          }
          if (Status w = out->write_integrate(call.time_ns, in, before, *o, {}); !w) {
            failure = w;
            return false;
          }
          lap("write", t);
        }
        if (options.verify) {
          // Compare every logged delta with the replayed one of the same kind, in order; a
          // replayed delta that no logged one matches is a divergence too (the log lost it).
          std::vector<bool> matched(o->deltas.size(), false);
          for (auto& logged : call.deltas) {
            const size_t j = replayed_counterpart(o->deltas, matched, logged);
            if (j == o->deltas.size()) {
              diverge(delta_topic(logged.kind()), "kind",
                      semexp::MapDelta::Kind_Name(logged.kind()), "(none)");
              return false;
            }
            // Every field but the payload by the message comparison, the payload (hundreds of
            // kilobytes) bytewise in place; the whole messages again only to report a
            // difference.
            const pipeline::MapDeltaOutput& r = o->deltas[j];
            std::string payload;
            logged.mutable_payload()->swap(payload);
            const bool same_payload =
                logged.digest_only() ||  // neither message holds one
                (payload.size() == r.payload.size() &&
                 (payload.empty() ||
                  std::memcmp(payload.data(), r.payload.data(), payload.size()) == 0));
            Divergence d;
            bool differs = differ(
                logged,
                delta_message(r, in.frame_index, o->map_version, logged.digest_only(), false), d);
            logged.mutable_payload()->swap(payload);
            if (!differs && !same_payload) {
              differs =
                  differ(logged,
                         delta_message(r, in.frame_index, o->map_version, logged.digest_only()), d);
            }
            if (differs) {
              diverge(delta_topic(logged.kind()), d.field, d.logged, d.replayed);
              return false;
            }
            matched[j] = true;
          }
          for (size_t k = 0; k < matched.size() && !missing; ++k) {
            if (matched[k]) continue;
            const auto kind = delta_kind(o->deltas[k]);
            missing_output(delta_topic(kind), "kind", semexp::MapDelta::Kind_Name(kind));
          }
          if (o->digest != e.output_digest()) {
            diverge(log::kTopicPipelineEvents, "output_digest", hex64(e.output_digest()),
                    hex64(o->digest));
            return false;
          }
          lap("verify", t);
        }
        break;
      }
      case semexp::PipelineEvent::CALL_PLAN: {
        if (e.status() != "ok") break;
        const Eigen::Vector3f p(float(e.mav_position().x()), float(e.mav_position().y()),
                                float(e.mav_position().z()));
        t = steady_ns();
        auto plan = pipe.plan(p, float(e.mav_yaw()), float(e.elapsed_time_s()));
        ++result.plans;
        if (plan) {
          pipeline::StageTimings named;
          for (const auto& [stage, ns] : plan->stats.wall_stages)
            named.emplace_back("plan." + stage, ns);
          add_stages(result.wall_stages, named);
        }
        t = steady_ns();
        if (!plan) {
          if (options.verify) {
            diverge(log::kTopicPipelineEvents, "status", "\"ok\"",
                    "\"" + plan.status().message() + "\"");
            return false;
          }
          failure = plan.status();
          return false;
        }
        if (out) {
          if (Status w = out->write_plan(call.time_ns, p, float(e.mav_yaw()), e.elapsed_time_s(),
                                         pipe.map_version(), *plan, {});
              !w) {
            failure = w;
            return false;
          }
          lap("write", t);
        }
        if (options.verify) {
          if (!call.plan) {  // every successful planning call logs its plan
            missing_output(log::kTopicPlan, "plan", "a plan");
          } else {
            semexp::Plan logged = *call.plan;
            logged.mutable_stats()->clear_stage_timings();
            logged.mutable_stats()->clear_wall_total_ns();
            const semexp::Plan replayed = plan_message(*plan, pipe.map_version());
            Divergence d;
            if (differ(logged, replayed, d)) {
              diverge(log::kTopicPlan, d.field, d.logged, d.replayed);
              return false;
            }
          }
          if (pipeline::digest(*plan) != e.output_digest()) {
            diverge(log::kTopicPipelineEvents, "output_digest", hex64(e.output_digest()),
                    hex64(pipeline::digest(*plan)));
            return false;
          }
          lap("verify", t);
        }
        break;
      }
      default:
        break;
    }
    if (observer && !observer(pipe, call)) return false;
    return true;
  });
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (!s) return s;
  if (!failure) return failure;
  if (!result.divergence && !result.interrupted) {
    pause_until(std::numeric_limits<uint64_t>::max(), true);
    if (on_end) on_end(pipe);
  }
  if (out_log) {
    if (Status c = out_log->close(); !c) return c;
  }
  if (const auto& w = reader->mcap().warnings(); !w.empty()) {
    result.log_warnings.push_back(log::primary_warning(w));
    for (const auto& line : w) {
      if (line != result.log_warnings.front()) result.log_warnings.push_back(line);
    }
  }
  if (missing && !result.divergence) {
    result.log_warnings.push_back(path + ": the log ends within its last pipeline call (" +
                                  missing->topic +
                                  " is missing there): it was cut, and that "
                                  "call's outputs are not all in it");
  }
  return result;
}

}  // namespace semexp::replay
