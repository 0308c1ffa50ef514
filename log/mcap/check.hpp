#pragma once
// Structural checks (`semexp doctor`) and recovery (`semexp recover`) of MCAP files.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "log/mcap/writer.hpp"

namespace semexp::mcap {

// One problem found by check_file, at a byte offset of the file.
struct Problem {
  uint64_t offset = 0;
  std::string message;  // "run.mcap: byte 1234: chunk CRC mismatch: ..."
};

// Checks magic, record structure and order (header first, data end, summary, footer, magic),
// CRCs (chunks, attachments, data section, summary), message indexes against their chunk's
// messages, chunk / attachment / metadata indexes and summary offsets against the records they
// point at, statistics against the counted records, duplicate schema and channel ids with
// different content, and messages on unknown channels. An empty result means the file is clean.
std::vector<Problem> check_file(const std::string& path);
std::vector<Problem> check_bytes(std::span<const uint8_t> file, const std::string& name);

// What recover() kept and lost.
struct RecoveryReport {
  uint64_t messages_kept = 0;
  uint64_t messages_lost_estimate = 0;  // from the damaged file's statistics or indexes
  uint64_t chunks_kept = 0, chunks_damaged = 0;
  uint64_t bytes_discarded = 0;  // data section bytes that could not be used
  // The input has no DataEnd or footer: its writer did not finish, so whatever it wrote after
  // the input's last byte (an open chunk, the rest of the flight) is not in it, and the loss
  // cannot be counted.
  bool unfinished = false;
  std::vector<std::string> notes;  // one line per damaged or dropped part
  bool lossless() const {
    return messages_lost_estimate == 0 && chunks_damaged == 0 && bytes_discarded == 0 &&
           !unfinished;
  }
};

struct RecoverOptions {
  WriterOptions writer;  // an empty writer.profile keeps the input's profile
  // Keep the records of chunks whose CRC does not match (their bytes are not what was written:
  // any message in them may be altered) instead of dropping them.
  bool keep_unverified = false;
};

// Keeps every intact record of a truncated or damaged file (schemas, channels and their ids,
// messages in file order, attachments, metadata) and writes them to `out_path` as a valid
// indexed file. A chunk whose CRC does not match is dropped (options.keep_unverified keeps it).
// After damage in the middle of the file it resynchronises on the next intact chunk. Fails only
// when the input is not an MCAP file at all or the output cannot be written.
Result<RecoveryReport> recover(const std::string& in_path, const std::string& out_path,
                               RecoverOptions options);
// The same from and to memory (*out receives the new file).
Result<RecoveryReport> recover_buffer(std::span<const uint8_t> in, const std::string& name,
                                      std::vector<uint8_t>* out, RecoverOptions options);

}  // namespace semexp::mcap
