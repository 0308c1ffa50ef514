// Recording and replay end to end (issue: recording flights, deterministic replay): two
// recordings with one seed are identical but for wall-clock fields, replay --verify accepts a
// recording, one changed depth pixel makes it fail at that frame, a killed recording is
// recovered and replayed up to the cut, and a TUM sequence imports and replays.
#include <gtest/gtest.h>
#include <algorithm>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <atomic>

#include <filesystem>
#include <fstream>
#include <optional>

#include "foxglove/FrameTransform.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/RawImage.pb.h"
#include "log/log_reader.hpp"
#include "log/mcap/check.hpp"
#include "log/mcap/reader.hpp"
#include "log/mcap/writer.hpp"
#include "log/topics.hpp"
#include "recorder/sim_flight.hpp"
#include "recorder/tum_import.hpp"
#include "replay/replayer.hpp"
#include "semexp/map_delta.pb.h"
#include "semexp/pipeline_event.pb.h"
#include "semexp/planner.pb.h"

namespace semexp {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path p = fs::temp_directory_path() /
               (std::string("semexp_replay_") + info->name() + "_" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

recorder::RunConfig short_run(double seconds) {
  auto c = recorder::parse_run_config("{}", "test");
  EXPECT_TRUE(c.is_ok()) << c.status().message();
  c->max_time = seconds;
  c->seed = 7;
  c->log.flush_interval_s = 0;  // chunks by size only: reproducible bytes
  c->pipeline.planner.ompl_iterations = 600;
  return *c;
}

Result<recorder::FlightResult> record(const recorder::RunConfig& c, const fs::path& out) {
  recorder::FlightOptions o;
  o.config = c;
  o.output = out.string();
  return recorder::run_sim_flight(o);
}

// Replays `log` with verification, expecting it to verify; the result (none on failure).
std::optional<replay::ReplayResult> verified(const fs::path& log) {
  replay::ReplayOptions ro;
  ro.verify = true;
  auto r = replay::replay_log(log.string(), ro);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  if (!r.is_ok()) return std::nullopt;
  EXPECT_FALSE(r->divergence) << log << ": " << r->divergence->describe();
  return std::move(r).value();
}

// Every message of a log with its wall-clock fields cleared, as (topic, log time, bytes).
std::vector<std::tuple<std::string, uint64_t, std::string>> normalised(const fs::path& path) {
  auto r = log::LogReader::open(path.string());
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  std::vector<std::tuple<std::string, uint64_t, std::string>> out;
  (void)r->read({}, [&](const mcap::MessageView& v) {
    std::string bytes(reinterpret_cast<const char*>(v.data.data()), v.data.size());
    if (v.channel->topic == log::kTopicPipelineEvents) {
      auto e = r->decode<semexp::PipelineEvent>(v);
      e->clear_stage_timings();
      e->clear_wall_total_ns();
      bytes = e->SerializeAsString();
    } else if (v.channel->topic == log::kTopicPlan) {
      auto p = r->decode<semexp::Plan>(v);
      p->mutable_stats()->clear_stage_timings();
      p->mutable_stats()->clear_wall_total_ns();
      bytes = p->SerializeAsString();
    }
    out.emplace_back(v.channel->topic, v.log_time, std::move(bytes));
    return true;
  });
  return out;
}

TEST(RecordReplay, SameSeedSameLogAndVerifiedReplay) {
  const fs::path dir = temp_dir();
  const auto config = short_run(4.0);
  auto a = record(config, dir / "a.mcap");
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  EXPECT_NE(a->end, recorder::FlightEnd::kCollision) << a->message;
  EXPECT_NE(a->end, recorder::FlightEnd::kError) << a->message;
  EXPECT_GE(a->progress.frames, 30u);
  EXPECT_GE(a->progress.plans, 1u);
  auto b = record(config, dir / "b.mcap");
  ASSERT_TRUE(b.is_ok());
  const auto ma = normalised(dir / "a.mcap"), mb = normalised(dir / "b.mcap");
  ASSERT_EQ(ma.size(), mb.size());
  for (size_t i = 0; i < ma.size(); ++i) {
    ASSERT_EQ(ma[i], mb[i]) << "message " << i << " on " << std::get<0>(ma[i]);
  }

  auto r = verified(dir / "a.mcap");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->frames, a->progress.frames);
  EXPECT_EQ(r->plans, a->progress.plans);

  // A different seed gives a different run.
  auto c2 = config;
  c2.seed = 8;
  auto c = record(c2, dir / "c.mcap");
  ASSERT_TRUE(c.is_ok());
  EXPECT_NE(normalised(dir / "c.mcap"), ma);
  fs::remove_all(dir);
}

// Copies a log message by message, letting `edit` change a message's bytes, and leaving out the
// messages `keep` (when given) refuses; `reverse_ties` writes the messages of each log time in
// the reverse order, as another tool may.
void copy_log(const fs::path& in, const fs::path& out,
              const std::function<void(const mcap::MessageView&, std::string&)>& edit,
              const std::function<bool(const mcap::MessageView&)>& keep = {},
              bool reverse_ties = false,
              const std::function<void(mcap::Metadata&)>& edit_metadata = {}) {
  auto r = mcap::Reader::open(in.string());
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  mcap::WriterOptions wo;
  wo.profile = r->profile();
  auto w = mcap::Writer::open(out.string(), wo);
  ASSERT_TRUE(w.is_ok()) << w.status().message();
  auto metadata = r->read_metadata();
  ASSERT_TRUE(metadata.is_ok());
  for (auto md : *metadata) {
    if (edit_metadata) edit_metadata(md);
    ASSERT_TRUE((*w)->write_metadata(md.name, md.metadata).is_ok());
  }
  std::map<uint16_t, uint16_t> schema_ids, channel_ids;
  for (const auto& [id, s] : r->schemas()) {
    schema_ids[id] = *(*w)->add_schema(s.name, s.encoding, s.data);
  }
  for (const auto& [id, c] : r->channels()) {
    channel_ids[id] =
        *(*w)->add_channel(schema_ids[c.schema_id], c.topic, c.message_encoding, c.metadata);
  }
  struct Message {
    uint16_t channel;
    uint32_t sequence;
    uint64_t log_time, publish_time;
    std::string bytes;
  };
  std::vector<Message> messages;
  ASSERT_TRUE(r->read_messages({}, [&](const mcap::MessageView& v) {
                 if (keep && !keep(v)) return true;
                 std::string bytes(reinterpret_cast<const char*>(v.data.data()), v.data.size());
                 edit(v, bytes);
                 messages.push_back({channel_ids[v.channel->id], v.sequence, v.log_time,
                                     v.publish_time, std::move(bytes)});
                 return true;
               }).is_ok());
  for (size_t b = 0; reverse_ties && b < messages.size();) {
    size_t e = b;
    while (e < messages.size() && messages[e].log_time == messages[b].log_time) ++e;
    std::reverse(messages.begin() + std::ptrdiff_t(b), messages.begin() + std::ptrdiff_t(e));
    b = e;
  }
  for (const Message& m : messages) {
    ASSERT_TRUE(
        (*w)->write_message(m.channel, m.sequence, m.log_time, m.publish_time,
                            std::span<const uint8_t>(
                                reinterpret_cast<const uint8_t*>(m.bytes.data()), m.bytes.size()))
            .is_ok());
  }
  ASSERT_TRUE((*w)->close().is_ok());
}

// A what-if configuration that changes the plan, verified against the log: the divergence is
// named (the report once aborted inside protobuf's reflection on the plan's nested fields).
TEST(RecordReplay, ChangedPlanIsReportedAsADivergence) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(1.0), dir / "a.mcap").is_ok());
  replay::ReplayOptions ro;
  ro.verify = true;
  ro.config_yaml = "planner:\n  num_candidates: 5\n";
  ro.config_source = "whatif.yaml";
  ro.output = (dir / "b.mcap").string();
  auto rep = replay::replay_log((dir / "a.mcap").string(), ro);
  ASSERT_TRUE(rep.is_ok()) << rep.status().message();
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->topic, log::kTopicPlan);
  EXPECT_FALSE(rep->divergence->field.empty());
  EXPECT_NE(rep->divergence->logged, rep->divergence->replayed);
  fs::remove_all(dir);
}

// Another tool may write the messages of one log time in another order: replay neither relies
// on it nor reports a divergence (the history delta came first and was once "missing").
TEST(RecordReplay, OrderWithinALogTimeIsNotRelied) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(4.0), dir / "a.mcap").is_ok());
  copy_log(
      dir / "a.mcap", dir / "reversed.mcap", [](const mcap::MessageView&, std::string&) {}, {},
      /*reverse_ties=*/true);
  auto rep = verified(dir / "reversed.mcap");
  ASSERT_TRUE(rep);
  EXPECT_GT(rep->plans, 0u);
  fs::remove_all(dir);
}

// A key a logged configuration does not name is newer than the log: replay gives it the value
// that reproduces the recording build (goals were shifted within the map's bounds then).
TEST(RecordReplay, KeysNewerThanTheLogKeepTheOlderBehaviour) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(1.0), dir / "a.mcap").is_ok());
  const std::string key = "shift_within_sampling_bounds: true";
  bool removed = false;
  copy_log(
      dir / "a.mcap", dir / "older.mcap", [](const mcap::MessageView&, std::string&) {}, {}, false,
      [&](mcap::Metadata& md) {
        if (md.name != log::kMetadataRun) return;
        std::string& yaml = md.metadata["pipeline_config_yaml"];
        const size_t at = yaml.find(key);
        if (at == std::string::npos) return;
        yaml.erase(yaml.rfind('\n', at) + 1, yaml.find('\n', at) - yaml.rfind('\n', at));
        removed = true;
      });
  ASSERT_TRUE(removed);
  for (const auto& [file, expected] : {std::pair{"a.mcap", true}, std::pair{"older.mcap", false}}) {
    auto r = log::LogReader::open((dir / file).string());
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    auto c = replay::logged_pipeline_config(*r);
    ASSERT_TRUE(c.is_ok()) << c.status().message();
    EXPECT_EQ(c->planner.shift_within_sampling_bounds, expected) << file;
  }
  fs::remove_all(dir);
}

// 0.4 m from a wall of the house the MAV could not leave the free space seen around its start;
// the planner gave up for lack of progress and the run was reported "complete", exit 0. A run
// the planner ends before the MAV got two radii from its start is "stuck".
TEST(RecordReplay, EndingWithoutLeavingTheStartIsStuckNotComplete) {
  const fs::path dir = temp_dir();
  auto c = short_run(40.0);
  c.start_position = {0.4f, -5.0f, 1.2f};
  auto r = record(c, dir / "a.mcap");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  float furthest = 0;
  auto reader = mcap::Reader::open((dir / "a.mcap").string());
  ASSERT_TRUE(reader.is_ok());
  mcap::Reader::ReadOptions o;
  o.topics = {std::string(log::kTopicMavPose)};
  ASSERT_TRUE(reader
                  ->read_messages(
                      o,
                      [&](const mcap::MessageView& v) {
                        foxglove::PoseInFrame p;
                        EXPECT_TRUE(p.ParseFromArray(v.data.data(), int(v.data.size())));
                        const auto& q = p.pose().position();
                        furthest = std::max(
                            furthest, (Eigen::Vector3f(float(q.x()), float(q.y()), float(q.z())) -
                                       c.start_position)
                                          .norm());
                        return true;
                      })
                  .is_ok());
  if (r->end == recorder::FlightEnd::kComplete || r->end == recorder::FlightEnd::kMaxTime) {
    EXPECT_GE(furthest, 2.0f * c.mav.radius) << r->message;
  } else {
    EXPECT_EQ(r->end, recorder::FlightEnd::kStuck) << r->message;
    EXPECT_NE(r->message.find("start farther from surfaces"), std::string::npos) << r->message;
  }
  fs::remove_all(dir);
}

// A logged delta or plan missing from the middle of a log is a divergence, not "verified"; at
// the very end it is a cut log, and replay says so.
TEST(RecordReplay, MissingLoggedOutputsAreDivergences) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(8.0), dir / "a.mcap").is_ok());
  replay::ReplayOptions ro;
  ro.verify = true;
  for (const std::string_view topic : {log::kTopicBackgroundDelta, log::kTopicPlan}) {
    int seen = 0;
    copy_log(
        dir / "a.mcap", dir / "dropped.mcap", [](const mcap::MessageView&, std::string&) {},
        [&](const mcap::MessageView& v) { return v.channel->topic != topic || ++seen != 2; });
    ASSERT_GE(seen, 3) << topic;  // the second of several is left out
    auto rep = replay::replay_log((dir / "dropped.mcap").string(), ro);
    ASSERT_TRUE(rep.is_ok()) << rep.status().message();
    ASSERT_TRUE(rep->divergence.has_value()) << topic;
    EXPECT_EQ(rep->divergence->topic, topic);
    EXPECT_EQ(rep->divergence->logged, "(none)");
  }
  fs::remove_all(dir);
}

// A replay's own log replays as it was computed: its poses are the logged ones, bit for bit
// (re-derived from the float matrix, /tf differed in the last bits and the log diverged from
// itself; /mav/pose held the camera's pose instead of the body's).
TEST(RecordReplay, AReplaysLogVerifies) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(3.0), dir / "a.mcap").is_ok());
  replay::ReplayOptions ro;
  ro.output = (dir / "b.mcap").string();
  auto rep = replay::replay_log((dir / "a.mcap").string(), ro);
  ASSERT_TRUE(rep.is_ok()) << rep.status().message();
  EXPECT_TRUE(verified(dir / "b.mcap"));
  auto poses = [](const fs::path& p) {
    std::vector<std::string> out;
    auto r = mcap::Reader::open(p.string());
    EXPECT_TRUE(r.is_ok());
    mcap::Reader::ReadOptions o;
    o.topics = {std::string(log::kTopicTf), std::string(log::kTopicMavPose)};
    EXPECT_TRUE(r->read_messages(o, [&](const mcap::MessageView& v) {
                   out.emplace_back(
                       v.channel->topic + ":" +
                       std::string(reinterpret_cast<const char*>(v.data.data()), v.data.size()));
                   return true;
                 }).is_ok());
    return out;
  };
  const auto pa = poses(dir / "a.mcap"), pb = poses(dir / "b.mcap");
  EXPECT_GT(pa.size(), 10u);
  EXPECT_EQ(pa, pb);
  fs::remove_all(dir);
}

// A stop request (SIGINT, SIGTERM in the CLI) ends the replay after the current call, with the
// what-if log closed whole.
TEST(RecordReplay, StopRequestClosesTheWhatIfLog) {
  const fs::path dir = temp_dir();
  ASSERT_TRUE(record(short_run(2.0), dir / "a.mcap").is_ok());
  std::atomic<bool> stop{false};
  replay::ReplayOptions ro;
  ro.output = (dir / "b.mcap").string();
  ro.stop = &stop;
  auto rep = replay::replay_log((dir / "a.mcap").string(), ro,
                                [&](const pipeline::Pipeline&, const replay::LoggedCall&) {
                                  stop = true;  // as a signal during the first call would
                                  return true;
                                });
  ASSERT_TRUE(rep.is_ok()) << rep.status().message();
  EXPECT_TRUE(rep->interrupted);
  EXPECT_EQ(rep->calls, 1u);
  auto r = mcap::Reader::open((dir / "b.mcap").string());
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_TRUE(r->warnings().empty()) << r->warnings().front();
  EXPECT_TRUE(r->has_summary());
  fs::remove_all(dir);
}

TEST(RecordReplay, ChangedDepthPixelOrPayloadByteFailsVerificationThere) {
  // One pixel of the sixth frame (or the first after it whose centre reading lies in 1..9 m)
  // is set to the depth of a voxel centre 0.5 m in front of the centre reading, chosen so that
  // the centre projects onto that pixel: the background map takes it as a hit where it held
  // free space. A reading elsewhere may change no output at all (in projective integration a
  // pixel matters only to the voxels whose centres project onto it, and a voxel clamped free
  // or occupied stays as it is when confirmed), and then replay has nothing to detect.
  const fs::path dir = temp_dir();
  const auto config = short_run(2.0);
  ASSERT_TRUE(record(config, dir / "a.mcap").is_ok());
  // The camera poses by log time.
  std::map<uint64_t, Eigen::Isometry3f> T_WC;
  {
    auto r = mcap::Reader::open((dir / "a.mcap").string());
    ASSERT_TRUE(r.is_ok());
    ASSERT_TRUE(r->read_messages({}, [&](const mcap::MessageView& v) {
                   if (v.channel->topic != log::kTopicTf) return true;
                   foxglove::FrameTransform tf;
                   if (!tf.ParseFromArray(v.data.data(), int(v.data.size()))) return false;
                   Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
                   T.linear() =
                       Eigen::Quaternionf(float(tf.rotation().w()), float(tf.rotation().x()),
                                          float(tf.rotation().y()), float(tf.rotation().z()))
                           .normalized()
                           .toRotationMatrix();
                   T.translation() =
                       Eigen::Vector3f(float(tf.translation().x()), float(tf.translation().y()),
                                       float(tf.translation().z()));
                   T_WC[v.log_time] = T;
                   return true;
                 }).is_ok());
  }
  const pipeline::PipelineConfig resolved = config.resolved_pipeline();
  const pipeline::PinholeCamera cam = resolved.camera;
  const float r = resolved.background.resolution;
  int depth_seen = 0;
  uint64_t changed_time = 0;
  uint64_t changed_frame = 0;
  copy_log(dir / "a.mcap", dir / "b.mcap", [&](const mcap::MessageView& v, std::string& bytes) {
    if (v.channel->topic != log::kTopicCameraDepth || changed_time || depth_seen++ < 5) return;
    foxglove::RawImage img;
    ASSERT_TRUE(img.ParseFromString(bytes));
    std::string data = img.data();
    auto at = [&](int u, int w) { return size_t(w * cam.width + u) * 2; };  // 16-bit LE
    const size_t c = at(cam.width / 2, cam.height / 2);
    const float d = float(uint8_t(data[c]) | uint8_t(data[c + 1]) << 8) / 1000.0f;
    auto pose = T_WC.find(v.log_time);
    if (!(d >= 1.0f && d <= 9.0f) || pose == T_WC.end()) return;
    const Eigen::Vector3f q_W =
        pose->second * ((d - 0.5f) * cam.ray_C(float(cam.width / 2), float(cam.height / 2)));
    const Eigen::Vector3f centre_W =
        ((q_W / r).array().floor() + 0.5f).matrix() * r;  // that voxel's centre
    const Eigen::Vector3f p = pose->second.inverse() * centre_W;
    const int u = int(std::floor(cam.fx * p.x() / p.z() + cam.cx + 0.5f));
    const int w = int(std::floor(cam.fy * p.y() / p.z() + cam.cy + 0.5f));
    ASSERT_TRUE(u >= 0 && u < cam.width && w >= 0 && w < cam.height);
    const uint16_t mm = uint16_t(std::lround(p.z() * 1000.0f));
    data[at(u, w)] = char(mm & 0xff);
    data[at(u, w) + 1] = char(mm >> 8);
    img.set_data(data);
    bytes = img.SerializeAsString();
    changed_time = v.log_time;
    changed_frame = uint64_t(depth_seen - 1);
  });
  ASSERT_GT(changed_time, 0u);
  replay::ReplayOptions ro;
  ro.verify = true;
  auto good = replay::replay_log((dir / "a.mcap").string(), ro);
  ASSERT_TRUE(good.is_ok()) << good.status().message();
  EXPECT_FALSE(good->divergence);
  auto bad = replay::replay_log((dir / "b.mcap").string(), ro);
  ASSERT_TRUE(bad.is_ok()) << bad.status().message();
  ASSERT_TRUE(bad->divergence);
  EXPECT_EQ(bad->divergence->time_ns, changed_time) << bad->divergence->describe();
  EXPECT_EQ(bad->divergence->frame_index, changed_frame) << bad->divergence->describe();
  EXPECT_TRUE(bad->divergence->topic == log::kTopicBackgroundDelta ||
              bad->divergence->topic == log::kTopicHistoryDelta)
      << bad->divergence->describe();

  // One byte of a logged background delta's payload changed, every other field as logged (its
  // digest too): found at that delta, by the bytewise comparison, and located to the byte.
  int deltas_seen = 0;
  uint64_t payload_time = 0;
  size_t payload_at = 0;
  copy_log(dir / "a.mcap", dir / "c.mcap", [&](const mcap::MessageView& v, std::string& bytes) {
    if (v.channel->topic != log::kTopicBackgroundDelta || payload_time || deltas_seen++ < 5) return;
    semexp::MapDelta m;
    ASSERT_TRUE(m.ParseFromString(bytes));
    if (m.digest_only() || m.payload().size() < 16) return;
    std::string payload = m.payload();
    payload_at = payload.size() - 3;
    payload[payload_at] = char(payload[payload_at] ^ 0x10);
    m.set_payload(payload);
    bytes = m.SerializeAsString();
    payload_time = v.log_time;
  });
  ASSERT_GT(payload_time, 0u);
  auto bad_payload = replay::replay_log((dir / "c.mcap").string(), ro);
  ASSERT_TRUE(bad_payload.is_ok()) << bad_payload.status().message();
  ASSERT_TRUE(bad_payload->divergence);
  EXPECT_EQ(bad_payload->divergence->time_ns, payload_time) << bad_payload->divergence->describe();
  EXPECT_EQ(bad_payload->divergence->topic, log::kTopicBackgroundDelta);
  EXPECT_EQ(bad_payload->divergence->field, "payload[" + std::to_string(payload_at) + "]")
      << bad_payload->divergence->describe();
  fs::remove_all(dir);
}

TEST(RecordReplay, KilledRecordingIsRecoveredAndReplayedToTheCut) {
  const fs::path dir = temp_dir();
  auto config = short_run(30.0);
  config.log.flush_interval_s = 0.05;  // close chunks often so the cut keeps most of the run
  config.log.chunk_size = 64 * 1024;
  const fs::path path = dir / "killed.mcap";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    (void)record(config, path);
    _exit(0);
  }
  // Kill once the log has grown past a few chunks (no sleeps: poll the file size).
  for (int i = 0; i < 2000000 && (!fs::exists(path) || fs::file_size(path) < 6'000'000); ++i) {
    usleep(1000);
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(fs::exists(path));
  auto report = mcap::recover(path.string(), (dir / "recovered.mcap").string(), {});
  ASSERT_TRUE(report.is_ok()) << report.status().message();
  EXPECT_GT(report->messages_kept, 50u);  // frames are about 10 messages each
  EXPECT_TRUE(report->unfinished);
  replay::ReplayOptions ro;
  ro.verify = true;
  auto r = replay::replay_log((dir / "recovered.mcap").string(), ro);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_FALSE(r->divergence) << r->divergence->describe();
  EXPECT_GT(r->frames, 3u);
  // The recovered file is whole; the kill may have cut its last call between the call's event
  // and its outputs, which replay says.
  for (const auto& w : r->log_warnings) {
    EXPECT_NE(w.find("the log ends within its last pipeline call"), std::string::npos) << w;
  }
  // The killed log itself replays as far as it goes, and says it could be read only in part.
  auto cut = replay::replay_log(path.string(), ro);
  ASSERT_TRUE(cut.is_ok()) << cut.status().message();
  EXPECT_FALSE(cut->divergence) << cut->divergence->describe();
  ASSERT_FALSE(cut->log_warnings.empty());
  EXPECT_NE(cut->log_warnings.front().find("killed.mcap"), std::string::npos)
      << cut->log_warnings.front();
  fs::remove_all(dir);
}

TEST(RecordReplay, TumSequenceImportsAndReplays) {
  const fs::path dir = temp_dir();
  const fs::path seq = dir / "seq";
  fs::create_directories(seq / "depth");
  fs::create_directories(seq / "rgb");
  const fs::path src = "data/sequences/aws_house_loop100";
  std::ofstream depth(seq / "depth.txt"), rgb(seq / "rgb.txt"), gt(seq / "groundtruth.txt");
  depth << "# timestamp filename\n";
  rgb << "# timestamp filename\n";
  gt << "# timestamp tx ty tz qx qy qz qw\n";
  std::ifstream gt_in(src / "groundtruth.txt");
  std::string line;
  int n = 0;
  while (std::getline(gt_in, line) && n < 6) {
    if (line.empty() || line[0] == '#') continue;
    gt << line << "\n";
    const std::string stamp = line.substr(0, line.find(' '));
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", n);
    fs::copy_file(src / "depth" / name, seq / "depth" / name);
    fs::copy_file(src / "rgb" / name, seq / "rgb" / name);
    depth << stamp << " depth/" << name << "\n";
    rgb << stamp << " rgb/" << name << "\n";
    ++n;
  }
  depth.close();
  rgb.close();
  gt.close();
  recorder::TumImportOptions o;
  auto r = recorder::import_tum(seq.string(), (dir / "tum.mcap").string(), o);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->frames, 6u);
  auto rep = verified(dir / "tum.mcap");
  ASSERT_TRUE(rep);
  EXPECT_EQ(rep->frames, 6u);
  // A bad image is named with the list entry that named it.
  std::ofstream(seq / "depth" / "0003.png", std::ios::trunc).close();
  auto bad = recorder::import_tum(seq.string(), (dir / "bad.mcap").string(), o);
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("0003.png: empty"), std::string::npos)
      << bad.status().message();
  EXPECT_NE(bad.status().message().find("(listed at " + (seq / "depth.txt").string() + ":5)"),
            std::string::npos)
      << bad.status().message();
  fs::remove_all(dir);
}

TEST(RecordReplay, BadConfigurationsAreRefusedBeforeAnythingIsWritten) {
  const fs::path dir = temp_dir();
  auto c = short_run(1.0);
  c.start_position = {100.0f, 100.0f, 1.0f};  // far outside the house: fine, but...
  c.scene = "no/such/scene";
  auto r = record(c, dir / "x.mcap");
  EXPECT_FALSE(r.is_ok());
  EXPECT_FALSE(fs::exists(dir / "x.mcap"));
  auto bad = recorder::parse_run_config("pipeline:\n  planner:\n    alpha_ent: 0.9\n", "run.yaml");
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("run.yaml"), std::string::npos) << bad.status().message();
  // A class the detector cannot report, or classes of interest it never reports, found no
  // object without a word.
  for (const auto& [yaml, what] :
       {std::pair{"detector:\n  classes: [unicorn]\n", "detector.classes: unknown class 'unicorn'"},
        std::pair{"pipeline:\n  classes_of_interest: [table]\n",
                  "the detector reports none of them (detector.classes [chair])"}}) {
    auto c = recorder::parse_run_config(yaml, "run.yaml");
    ASSERT_FALSE(c.is_ok()) << yaml;
    EXPECT_NE(c.status().message().find(what), std::string::npos) << c.status().message();
  }
  auto unknown = recorder::parse_run_config("max_tiem: 3\n", "run.yaml");
  ASSERT_FALSE(unknown.is_ok());
  EXPECT_NE(unknown.status().message().find("max_tiem"), std::string::npos);
  // Flights refused before anything is recorded, each once flown:
  // - a start outside the region to explore ran to 'exploration complete' over 0 m3;
  // - flight heights that miss the region were ignored (goals anywhere);
  // - a start above the flight heights was accepted;
  // - a start inside a closed solid, 0.4 m from its faces, flew a whole run from within it.
  auto outside = short_run(1.0);
  outside.start_position = {100.0f, 100.0f, 1.0f};
  auto heights = short_run(1.0);
  heights.flight_z_min = 5.0f;
  heights.flight_z_max = 6.0f;
  auto high = short_run(1.0);
  high.start_position.z() = high.flight_z_max + 0.3f;
  auto inside = short_run(1.0);
  inside.scene = "tests/data/sim/tiny_scene.ply";
  inside.start_position = {0.0f, -0.9f, 0.375f};  // the table's centre
  inside.mav.radius = 0.1f;
  for (const auto& [config, what] : {std::pair{outside, "outside the region"},
                                     std::pair{heights, "misses the region to explore"},
                                     std::pair{high, "is outside flight_z_min/flight_z_max"},
                                     std::pair{inside, "is in collision: inside"}}) {
    auto r = record(config, dir / "refused.mcap");
    ASSERT_FALSE(r.is_ok()) << what;
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().message();
    EXPECT_FALSE(fs::exists(dir / "refused.mcap")) << what;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace semexp
