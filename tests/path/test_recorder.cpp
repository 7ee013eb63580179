// The kinesthetic-teaching recorder (common/path/src/recorder.cpp): order and gaps.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "avf/path/recorder.hpp"

namespace avf::path {
namespace {

TEST(RecorderTest, RecordsInOrderAndRefusesGaps) {
  Recorder r;
  r.start("demo");
  for (std::uint64_t k = 0; k < 1000; ++k) {
    if (k % 200 == 7) continue;  // 5 single lost states in 1000: 0.5 %, accepted
    r.add(k, k * 1e-3, Eigen::Vector3d(k * 1e-4, 0, 0), Eigen::Vector3d(0, 0, -1));
  }
  const auto ok = r.stop();
  EXPECT_EQ(ok.demonstration.size(), 995u);
  EXPECT_EQ(ok.lost, 5u);
  EXPECT_FALSE(r.recording());

  r.start("gappy");
  for (std::uint64_t k = 0; k < 1000; ++k) {
    if (k >= 400 && k < 480) continue;  // one 80-state gap
    r.add(k, k * 1e-3, Eigen::Vector3d(k * 1e-4, 0, 0), Eigen::Vector3d(0, 0, -1));
  }
  try {
    r.stop();
    FAIL() << "a demonstration with an 80-state gap was accepted";
  } catch (const PathError& e) {
    EXPECT_NE(std::string(e.what()).find("gaps in the sequence numbers: 80"), std::string::npos) << e.what();
  }
  r.start("empty");
  EXPECT_THROW(r.stop(), PathError);
}

}  // namespace
}  // namespace avf::path
