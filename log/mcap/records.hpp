#pragma once
// MCAP record types, as the public MCAP specification (format version 0, magic "\x89MCAP0\r\n")
// defines them. Plain values: the algorithms live in reader.cpp / writer.cpp. Times are
// nanoseconds since an epoch the producer chooses; offsets are bytes from the start of the file.
// Byte spans inside records (Message::data, Chunk::records, Attachment::data) borrow from the
// buffer the record was parsed from and are valid only as long as that buffer.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace semexp::mcap {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// "Header", "Chunk", ... or "Unknown(0x42)" for opcodes the specification does not define.
std::string opcode_name(uint8_t opcode);

enum class Compression { kNone, kZstd, kLz4 };  // lz4 = LZ4 frame format
// The chunk's compression string: "", "zstd", "lz4".
const char* compression_name(Compression c);
// The compression an option names: "none", "zstd" or "lz4" (nothing for any other name).
std::optional<Compression> compression_option(std::string_view name);

struct Header {
  std::string profile, library;
};
struct Footer {
  uint64_t summary_start = 0, summary_offset_start = 0;
  uint32_t summary_crc = 0;
};
// id 0 is reserved (a channel with schema_id 0 has no schema).
struct Schema {
  uint16_t id = 0;
  std::string name, encoding;
  std::vector<uint8_t> data;
  bool operator==(const Schema&) const = default;
};
struct Channel {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const Channel&) const = default;
};
struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::span<const uint8_t> data;
};
struct Chunk {
  uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  uint32_t uncompressed_crc = 0;  // 0 = not computed
  std::string compression;
  std::span<const uint8_t> records;  // compressed
};
struct MessageIndex {
  uint16_t channel_id = 0;
  std::vector<std::pair<uint64_t, uint64_t>> records;  // (log_time, offset in uncompressed chunk)
};
struct ChunkIndex {
  uint64_t message_start_time = 0, message_end_time = 0;
  uint64_t chunk_start_offset = 0, chunk_length = 0;
  std::vector<std::pair<uint16_t, uint64_t>> message_index_offsets;  // file order
  uint64_t message_index_length = 0;
  std::string compression;
  uint64_t compressed_size = 0, uncompressed_size = 0;
};
struct Attachment {
  uint64_t log_time = 0, create_time = 0;
  std::string name, media_type;
  std::span<const uint8_t> data;
  uint32_t crc = 0;  // 0 = not computed
};
struct AttachmentIndex {
  uint64_t offset = 0, length = 0, log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};
struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time = 0, message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
  bool operator==(const Statistics&) const = default;
};
struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};
struct MetadataIndex {
  uint64_t offset = 0, length = 0;
  std::string name;
};
struct SummaryOffset {
  uint8_t group_opcode = 0;
  uint64_t group_start = 0, group_length = 0;
};
struct DataEnd {
  uint32_t data_section_crc = 0;  // 0 = not computed
};
// A record with an opcode the specification does not define: readers skip it.
struct UnknownRecord {
  uint8_t opcode = 0;
  std::span<const uint8_t> body;
};

using RecordValue = std::variant<Header, Footer, Schema, Channel, Message, Chunk, MessageIndex,
                                 ChunkIndex, Attachment, AttachmentIndex, Statistics, Metadata,
                                 MetadataIndex, SummaryOffset, DataEnd, UnknownRecord>;

// One record as a streamed reader reports it. `offset` is the record's first byte (its opcode)
// in the file; for a record inside a chunk, `chunk_offset` is the chunk record's offset and
// `offset` the record's offset inside the uncompressed chunk.
struct Record {
  uint8_t opcode = 0;
  uint64_t offset = 0;
  uint64_t length = 0;  // the record's declared content length (without opcode and length)
  bool in_chunk = false;
  uint64_t chunk_offset = 0;
  RecordValue value;
};

}  // namespace semexp::mcap
