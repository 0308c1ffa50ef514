// libFuzzer target for the MCAP readers: the streamed reader, the indexed reader (summary,
// messages, metadata, attachments), check_bytes and recover_buffer, all from memory. Nothing a
// file says may crash them, read out of bounds or allocate absurdly.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "log/mcap/mcap.hpp"

// libFuzzer's entropic scheduler spends ~90% of the time in its own bookkeeping on this target
// (measured: 35 vs 384 runs/s); LLVMFuzzerInitialize runs before flags are parsed, so it adds
// -entropic=0 unless the caller chose.
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  static std::vector<char*> args;
  bool chosen = false;
  for (int i = 0; i < *argc; ++i) {
    args.push_back((*argv)[i]);
    chosen = chosen || std::string_view((*argv)[i]).rfind("-entropic=", 0) == 0;
  }
  static char flag[] = "-entropic=0";
  if (!chosen) args.push_back(flag);
  args.push_back(nullptr);
  *argc = static_cast<int>(args.size() - 1);
  *argv = args.data();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace semexp::mcap;
  std::span<const uint8_t> bytes(data, size);
  {
    RecordReader rr(bytes, "fuzz.mcap");
    Record rec;
    for (int i = 0; i < 1'000'000; ++i) {
      auto more = rr.next(&rec);
      if (!more || !*more) break;
    }
  }
  auto r = Reader::open_buffer(std::vector<uint8_t>(bytes.begin(), bytes.end()), "fuzz.mcap");
  if (r) {
    uint64_t sum = 0;
    (void)r->read_messages({}, [&](const MessageView& m) {
      sum += m.log_time + m.data.size();
      return true;
    });
    Reader::ReadOptions o;
    o.topics = {"/a"};
    o.start = 10;
    o.end = 1000;
    (void)r->read_messages(o, [&](const MessageView& m) { return m.sequence != 7; });
    (void)r->read_metadata();
    (void)r->read_attachments();
  }
  (void)check_bytes(bytes, "fuzz.mcap");
  std::vector<uint8_t> out;
  WriterOptions wo;
  wo.flush_interval_ns = 0;
  wo.compression = Compression::kNone;  // the readers are under test, not the compressors
  wo.chunk_size = 64 << 10;
  // Both ways with chunks whose CRC fails, by the input's length.
  (void)recover_buffer(bytes, "fuzz.mcap", &out,
                       {.writer = wo, .keep_unverified = bytes.size() % 2 == 1});
  return 0;
}
