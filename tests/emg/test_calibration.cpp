// Calibration: validation with reasons, the recorder's statistics, JSON persistence.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "avf/emg/calibration.hpp"
#include "avf/emg/emg_processor.hpp"
#include "emg_test_util.hpp"

namespace avf::emg {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const auto d = fs::temp_directory_path() /
                 ("avf_emg_cal_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                  "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

Calibration good() {
  Calibration c;
  c.subject = "S01";
  c.stamp_ns = 1'700'000'000'123'456'789;
  c.smoothing = "boxcar 0.5 s";
  c.rest << 1.25, 1.5, 2.0, 1.75, 1.5, 1.6, 1.4, 1.3;
  c.mvc << 20.5, 8.25, 15.0, 12.0, 6.0, 5.5, 9.0, 10.0;
  return c;
}

TEST(Calibration, ValidationNamesEveryFailingChannel) {
  EXPECT_TRUE(validate(good(), {}).empty());
  Calibration c = good();
  c.mvc[2] = 3.0;   // margin 1.0 < 2
  c.mvc[5] = 10.0;
  c.rest[5] = 7.0;  // margin 3 ok, ratio 1.43 < 1.5
  c.rest[7] = std::nan("");
  const auto reasons = validate(c, {});
  ASSERT_EQ(reasons.size(), 3u);
  EXPECT_NE(reasons[0].find("channel 2"), std::string::npos) << reasons[0];
  EXPECT_NE(reasons[0].find("margin"), std::string::npos) << reasons[0];
  EXPECT_NE(reasons[1].find("channel 5"), std::string::npos) << reasons[1];
  EXPECT_NE(reasons[1].find("ratio"), std::string::npos) << reasons[1];
  EXPECT_NE(reasons[2].find("channel 7"), std::string::npos) << reasons[2];
  // Only the channels gamma uses must pass the margin (non-finite always fails).
  CalibrationCriteria only01;
  only01.required_channels = 0x03;
  c.rest[7] = 1;
  EXPECT_TRUE(validate(c, only01).empty());
}

TEST(Calibration, ProcessorRejectsAnInvalidCalibration) {
  EmgProcessor proc;
  proc.configure(EmgProcessingParams{});
  Calibration c = good();
  c.mvc[0] = c.rest[0];
  try {
    proc.set_calibration(c);
    FAIL();
  } catch (const CalibrationError& e) {
    ASSERT_EQ(e.reasons().size(), 1u);
    EXPECT_NE(std::string(e.what()).find("channel 0"), std::string::npos);
  }
  EXPECT_FALSE(proc.calibrated());
}

TEST(Calibration, JsonRoundTripIsExactAndAtomic) {
  const auto dir = temp_dir();
  const auto file = dir / "sub" / "calibration.json";
  save_calibration(file, good());
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  const Calibration c = load_calibration(file, {});
  EXPECT_EQ(c.subject, "S01");
  EXPECT_EQ(c.stamp_ns, good().stamp_ns);
  EXPECT_EQ(c.smoothing, "boxcar 0.5 s");
  EXPECT_EQ(c.rest, good().rest);
  EXPECT_EQ(c.mvc, good().mvc);
  // Overwrite in place.
  Calibration d = good();
  d.mvc[0] = 30;
  save_calibration(file, d);
  EXPECT_EQ(load_calibration(file, {}).mvc[0], 30.0);
  fs::remove_all(dir);
}

TEST(Calibration, MalformedFilesAreRejectedWithReasons) {
  const auto dir = temp_dir();
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto reasons_of = [](const fs::path& f) {
    try {
      load_calibration(f, {});
    } catch (const CalibrationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(reasons_of(dir / "missing.json").find("cannot open"), std::string::npos);
  EXPECT_NE(reasons_of(write("broken.json", "{\"rest\": [1,2,")).find("malformed JSON"), std::string::npos);
  const auto wrong = reasons_of(write("wrong.json", R"({"format": "x", "version": 2, "rest": [1,2,3], "mvc": "no"})"));
  EXPECT_NE(wrong.find("format"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("version"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("rest must be an array of 8"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("mvc must be an array of 8"), std::string::npos) << wrong;
  const auto weak = reasons_of(write("weak.json",
      R"({"format": "avf-emg-calibration", "version": 1, "rest": [1,1,1,1,1,1,1,1], "mvc": [9,9,9,1.5,9,9,9,9]})"));
  EXPECT_NE(weak.find("channel 3"), std::string::npos) << weak;
  fs::remove_all(dir);
}

// The defect fuzz_config and fuzz_path_json found in config::read_json_file, here in the
// calibration file: a number beyond a double (1e400) made nlohmann throw out_of_range,
// not parse_error, and it escaped load_calibration (intent-estimator would have ended
// with std::terminate instead of refusing the file).
TEST(Calibration, ANumberBeyondADoubleIsMalformedJson) {
  const auto dir = temp_dir();
  const auto file = dir / "overflow.json";
  std::ofstream(file) << R"({"format": "avf-emg-calibration", "version": 1, "rest": [1e400,1,1,1,1,1,1,1]})";
  try {
    load_calibration(file, {});
    FAIL() << "accepted";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos) << e.what();
    ASSERT_EQ(e.reasons().size(), 1u);
    EXPECT_NE(e.reasons()[0].find("1e400"), std::string::npos) << e.reasons()[0];
  } catch (const std::exception& e) {
    FAIL() << "not a CalibrationError: " << e.what();
  }
  fs::remove_all(dir);
}

TEST(Calibration, RecorderDropsTheSettleTimeAndTakesThePercentile) {
  CalibrationParams p;
  p.settle_s = 0.1;        // 20 samples at 200 Hz
  p.mvc_percentile = 90;
  CalibrationRecorder r;
  r.start(CalibrationRecorder::Kind::kMvc, 0.5, 200, p);  // 100 samples
  EXPECT_THROW(r.result(), CalibrationError);
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(r.add(ChannelVector::Constant(1000)));  // settle: ignored
  bool done = false;
  for (int i = 0; i < 100; ++i) done = r.add(ChannelVector::Constant(i));  // 0..99
  EXPECT_TRUE(done);
  EXPECT_TRUE(r.complete());
  EXPECT_FALSE(r.active());
  // 90th percentile of 0..99 with linear interpolation: 0.9 * 99 = 89.1.
  EXPECT_NEAR(r.result()[0], 89.1, 1e-12);
  r.start(CalibrationRecorder::Kind::kRest, 0.5, 200, p);
  for (int i = 0; i < 120; ++i) r.add(ChannelVector::Constant(i < 20 ? 1000 : (i - 20) % 10));
  EXPECT_NEAR(r.result()[5], 4.5, 1e-12);  // median of 0..9 repeated
}

// held_fraction: the share of the window at which gamma's channels were, on average, at
// least half of the way from rest to MVC; channels outside the mask or without a span do
// not count.
TEST(Calibration, RecorderTellsHowMuchOfTheWindowTheContractionWasHeld) {
  CalibrationParams p;
  p.settle_s = 0;
  CalibrationRecorder r;
  EXPECT_EQ(r.held_fraction(ChannelVector::Zero(), ChannelVector::Constant(10), 0xFF), 0.0);  // nothing recorded
  r.start(CalibrationRecorder::Kind::kMvc, 0.5, 200, p);  // 100 samples
  for (int i = 0; i < 100; ++i) {
    ChannelVector v = ChannelVector::Constant(i < 70 ? 2.0 : 20.0);  // held for the last 30
    v[7] = 100.0;                                                    // outside the mask: ignored
    v[6] = i < 40 ? 2.0 : 20.0;                                      // one channel began earlier
    r.add(v);
  }
  const ChannelVector rest = ChannelVector::Constant(2.0), mvc = ChannelVector::Constant(20.0);
  EXPECT_DOUBLE_EQ(r.held_fraction(rest, mvc, 0x7F), 0.30);  // 40..69: channel 6 alone, 1/7 < 0.5
  EXPECT_DOUBLE_EQ(r.held_fraction(rest, mvc, 0x40), 0.60);  // channel 6 alone
  EXPECT_DOUBLE_EQ(r.held_fraction(rest, mvc, 0x80), 1.00);  // channel 7: far above its MVC
  // Exactly half of the way counts as held; no channel with mvc > rest: nothing is.
  EXPECT_DOUBLE_EQ(r.held_fraction(ChannelVector::Constant(2.0), ChannelVector::Constant(38.0), 0x3F), 0.30);
  EXPECT_EQ(r.held_fraction(mvc, rest, 0xFF), 0.0);
}

}  // namespace
}  // namespace avf::emg
