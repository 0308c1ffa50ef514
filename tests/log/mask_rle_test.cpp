#include "log/mask_rle.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

namespace semexp::log {
namespace {

// Reference: the run lengths of a mask, written out plainly (first run background).
std::vector<uint64_t> reference_runs(const std::vector<uint8_t>& mask) {
  std::vector<uint64_t> runs;
  uint8_t current = 0;
  uint64_t run = 0;
  for (uint8_t px : mask) {
    const uint8_t v = px != 0 ? 1 : 0;
    if (v != current) {
      runs.push_back(run);
      run = 0;
      current = v;
    }
    ++run;
  }
  if (!mask.empty()) runs.push_back(run);
  return runs;
}

std::string varints(const std::vector<uint64_t>& runs) {
  std::string out;
  for (uint64_t v : runs) {
    do {
      uint8_t b = v & 0x7F;
      v >>= 7;
      if (v != 0) b |= 0x80;
      out.push_back(static_cast<char>(b));
    } while (v != 0);
  }
  return out;
}

TEST(LogMaskRle, HandWorkedExample) {
  // 4 x 2: . # # .
  //        . . . #
  const std::vector<uint8_t> mask = {0, 1, 1, 0, 0, 0, 0, 1};
  const std::string rle = encode_mask_rle(mask.data(), 4, 2);
  EXPECT_EQ(rle, std::string("\x01\x02\x04\x01", 4));
  auto back = decode_mask_rle(rle, 4, 2);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(*back, mask);
}

TEST(LogMaskRle, StartsWithEmptyBackgroundRunWhenFirstPixelIsForeground) {
  const std::vector<uint8_t> mask = {255, 255, 0};
  EXPECT_EQ(encode_mask_rle(mask.data(), 3, 1), std::string("\x00\x02\x01", 3));
  const std::vector<uint8_t> empty(12, 0);
  EXPECT_EQ(encode_mask_rle(empty.data(), 4, 3), std::string("\x0c", 1));
  EXPECT_EQ(encode_mask_rle(nullptr, 0, 5), "");
  auto none = decode_mask_rle("", 0, 5);
  ASSERT_TRUE(none.is_ok());
  EXPECT_TRUE(none->empty());
}

TEST(LogMaskRle, LongRunsUseMultiByteVarints) {
  const int w = 320, h = 240;
  std::vector<uint8_t> mask(w * h, 0);
  for (int i = 200; i < 200 + 70000; ++i) mask[i] = 1;
  const std::string rle = encode_mask_rle(mask.data(), w, h);
  EXPECT_EQ(rle, varints({200, 70000, static_cast<uint64_t>(w * h - 70200)}));
  auto back = decode_mask_rle(rle, w, h);
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(*back, mask);
}

TEST(LogMaskRle, SeededRandomMasksRoundTripAndMatchReference) {
  std::mt19937_64 rng(20230529);
  for (int trial = 0; trial < 300; ++trial) {
    const int w = static_cast<int>(rng() % 64);
    const int h = static_cast<int>(rng() % 48);
    // Blobby masks: flip with a per-mask probability so run lengths vary from 1 to long.
    const uint64_t flip_per_mille = 1 + rng() % 500;
    std::vector<uint8_t> mask(static_cast<size_t>(w) * h);
    uint8_t v = static_cast<uint8_t>(rng() % 2);
    for (auto& px : mask) {
      if (rng() % 1000 < flip_per_mille) v ^= 1;
      px = v != 0 ? static_cast<uint8_t>(1 + rng() % 255) : 0;  // any non-zero is foreground
    }
    const std::string rle = encode_mask_rle(mask.data(), w, h);
    ASSERT_EQ(rle, varints(reference_runs(mask))) << "trial " << trial;
    auto back = decode_mask_rle(rle, w, h);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    ASSERT_EQ(back->size(), mask.size());
    for (size_t i = 0; i < mask.size(); ++i) {
      ASSERT_EQ((*back)[i], mask[i] != 0 ? 1 : 0) << "trial " << trial << " pixel " << i;
    }
    EXPECT_EQ(encode_mask_rle(back->data(), w, h), rle);  // canonical
  }
}

TEST(LogMaskRle, RejectsRunsThatDoNotAddUp) {
  auto short_runs = decode_mask_rle(varints({3, 4}), 4, 2);
  ASSERT_FALSE(short_runs.is_ok());
  EXPECT_EQ(short_runs.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(short_runs.status().message().find("add up to 7"), std::string::npos)
      << short_runs.status().message();

  auto long_runs = decode_mask_rle(varints({3, 4, 2}), 4, 2);
  ASSERT_FALSE(long_runs.is_ok());
  EXPECT_NE(long_runs.status().message().find("byte 2"), std::string::npos)
      << long_runs.status().message();

  auto huge_run = decode_mask_rle(varints({uint64_t{1} << 40}), 4, 2);
  EXPECT_FALSE(huge_run.is_ok());
  EXPECT_FALSE(decode_mask_rle("", 4, 2).is_ok());
}

TEST(LogMaskRle, RejectsMalformedVarintsAndEmptyInteriorRuns) {
  EXPECT_FALSE(decode_mask_rle(std::string("\x02\x80", 2), 2, 2).is_ok());  // truncated
  const std::string eleven(11, '\xff');
  EXPECT_FALSE(decode_mask_rle(eleven, 8, 8).is_ok());  // longer than 10 bytes
  std::string overflow(9, '\xff');
  overflow.push_back('\x02');  // bit 64
  EXPECT_FALSE(decode_mask_rle(overflow, 8, 8).is_ok());
  auto interior = decode_mask_rle(varints({2, 0, 2}), 2, 2);
  ASSERT_FALSE(interior.is_ok());
  EXPECT_NE(interior.status().message().find("empty run"), std::string::npos);
  EXPECT_TRUE(decode_mask_rle(varints({0, 4}), 2, 2).is_ok());  // leading empty run is fine
}

TEST(LogMaskRle, RejectsBadSizesWithoutAllocating) {
  EXPECT_EQ(decode_mask_rle("\x01", -1, 1).status().code(), ErrorCode::kInvalidArgument);
  auto huge = decode_mask_rle(varints({uint64_t{1} << 60}), 1 << 30, 1 << 30);
  ASSERT_FALSE(huge.is_ok());
  EXPECT_NE(huge.status().message().find("exceeds"), std::string::npos);
}

TEST(LogMaskRle, StatsGiveAreaAndBox) {
  const std::vector<uint8_t> mask = {0, 0, 0, 0,  //
                                     0, 1, 0, 0,  //
                                     0, 1, 1, 0};
  const MaskStats s = mask_stats(mask.data(), 4, 3);
  EXPECT_EQ(s.area, 3u);
  EXPECT_EQ(s.x0, 1u);
  EXPECT_EQ(s.y0, 1u);
  EXPECT_EQ(s.x1, 3u);
  EXPECT_EQ(s.y1, 3u);
  const std::vector<uint8_t> empty(6, 0);
  const MaskStats e = mask_stats(empty.data(), 3, 2);
  EXPECT_EQ(e.area, 0u);
  EXPECT_EQ(e.x1, 0u);
}

}  // namespace
}  // namespace semexp::log
