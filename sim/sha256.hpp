#pragma once
// SHA-256 (FIPS 180-4), used for the checksum of a scene's source file so a log can name the
// exact ground truth it was recorded against. Written here to avoid a crypto dependency.

#include <cstddef>
#include <cstdint>
#include <string>

namespace semexp::sim {

// Incremental SHA-256. Not thread safe; one instance per stream.
class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t size);
  // Finishes the digest and returns it as 64 lower-case hex digits. Call once.
  std::string hex_digest();

 private:
  void block(const uint8_t* p);
  uint32_t h_[8];
  uint8_t buffer_[64];
  size_t buffered_ = 0;
  uint64_t length_ = 0;
};

std::string sha256_hex(const void* data, size_t size);

}  // namespace semexp::sim
