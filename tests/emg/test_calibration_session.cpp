// CalibrationSession: intent-estimator's calibration commands without DDS. Refusals,
// rest then MVC into a calibration in use (and saved), MVC before rest, warm-up, and
// the calibration saved by an earlier run.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "avf/emg/calibration_session.hpp"

namespace avf::emg {
namespace {

using Kind = CalibrationRecorder::Kind;

class CalibrationSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = std::filesystem::temp_directory_path() /
            ("avf_cal_session_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json");
    std::filesystem::remove(file_);
    processor_.configure(p_.processing);
  }
  void TearDown() override { std::filesystem::remove(file_); }

  // Feeds warmed-up outputs at a constant MAV until the recording completes.
  std::optional<CalibrationOutcome> feed(CalibrationSession& s, double mav, int max_samples = 10'000) {
    ActivationOutput out;
    out.warmed_up = true;
    out.mav.setConstant(mav);
    for (int i = 0; i < max_samples; ++i) {
      if (auto r = s.add(out, processor_, 123)) return r;
    }
    return std::nullopt;
  }

  EmgPipelineParams p_;
  EmgProcessor processor_;
  std::filesystem::path file_;
};

TEST_F(CalibrationSessionTest, RefusesABadLengthAndASecondRecording) {
  CalibrationSession s(p_);
  EXPECT_EQ(s.start(Kind::kRest, 0.0, ""), "calibration length must be in (0, 120] s, got 0.000000");
  EXPECT_TRUE(s.start(Kind::kRest, 121.0, ""));
  EXPECT_TRUE(s.start(Kind::kRest, std::nan(""), ""));
  EXPECT_FALSE(s.recording());
  EXPECT_FALSE(s.start(Kind::kRest, 0.2, ""));
  EXPECT_TRUE(s.recording());
  EXPECT_EQ(s.start(Kind::kMvc, 0.2, ""), "a calibration recording is already running");
}

TEST_F(CalibrationSessionTest, RestThenMvcPutsACalibrationInUseAndSavesIt) {
  p_.calibration.file = file_;
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kRest, 0.2, "ignored for rest"));
  auto r = feed(s, 5.0);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ok);
  EXPECT_EQ(r->message, "rest recorded; now: vfctl emg calibrate mvc --seconds N");
  EXPECT_FALSE(r->in_use);
  EXPECT_FALSE(s.recording());
  EXPECT_FALSE(processor_.calibrated());

  ASSERT_FALSE(s.start(Kind::kMvc, 0.2, "P07"));
  r = feed(s, 50.0);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->ok) << r->message;
  EXPECT_EQ(r->message, "calibration in use and saved to " + file_.string());
  ASSERT_TRUE(r->in_use);
  EXPECT_EQ(r->in_use->subject, "P07");
  EXPECT_EQ(r->in_use->stamp_ns, 123);
  EXPECT_DOUBLE_EQ(r->in_use->rest[0], 5.0);
  EXPECT_DOUBLE_EQ(r->in_use->mvc[0], 50.0);
  EXPECT_TRUE(processor_.calibrated());
  EXPECT_TRUE(std::filesystem::exists(file_));

  // A restarted estimator resumes with it.
  EmgProcessor again;
  again.configure(p_.processing);
  const auto loaded = CalibrationSession(p_).load_saved(again);
  ASSERT_TRUE(loaded);
  EXPECT_TRUE(loaded->ok) << loaded->message;
  EXPECT_TRUE(again.calibrated());
  ASSERT_TRUE(loaded->in_use);
  EXPECT_EQ(loaded->in_use->subject, "P07");
}

TEST_F(CalibrationSessionTest, WithoutAFileTheCalibrationIsNotPersisted) {
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kRest, 0.1, ""));
  ASSERT_TRUE(feed(s, 5.0));
  ASSERT_FALSE(s.start(Kind::kMvc, 0.1, ""));
  const auto r = feed(s, 50.0);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ok);
  EXPECT_EQ(r->message, "calibration in use (not persisted: intent.calibration.file is empty)");
  EXPECT_FALSE(CalibrationSession(p_).load_saved(processor_));
}

TEST_F(CalibrationSessionTest, MvcBeforeRestIsRefused) {
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kMvc, 0.1, ""));
  const auto r = feed(s, 50.0);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->message.rfind("MVC recorded before rest", 0), 0u) << r->message;
  EXPECT_NE(r->message.find("record rest first"), std::string::npos) << r->message;
  EXPECT_FALSE(processor_.calibrated());
}

TEST_F(CalibrationSessionTest, AnMvcTooCloseToRestIsRefusedWithTheChannels) {
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kRest, 0.1, ""));
  ASSERT_TRUE(feed(s, 5.0));
  ASSERT_FALSE(s.start(Kind::kMvc, 0.1, ""));
  const auto r = feed(s, 5.5);  // below the margin on every channel
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_NE(r->message.find("; "), std::string::npos) << r->message;
  EXPECT_FALSE(r->in_use);
  EXPECT_FALSE(processor_.calibrated());
}

TEST_F(CalibrationSessionTest, OutputsBeforeWarmUpAreNotRecorded) {
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kRest, 0.1, ""));
  ActivationOutput cold;
  cold.mav.setConstant(5.0);
  for (int i = 0; i < 10'000; ++i) ASSERT_FALSE(s.add(cold, processor_, 0));
  EXPECT_DOUBLE_EQ(s.progress(), 0.0);
  EXPECT_TRUE(s.recording());
}

TEST_F(CalibrationSessionTest, AnUnusableSavedFileIsReported) {
  p_.calibration.file = file_;
  std::ofstream(file_) << "{ not a calibration";
  const auto r = CalibrationSession(p_).load_saved(processor_);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_FALSE(r->message.empty());
  EXPECT_FALSE(processor_.calibrated());
}

}  // namespace
}  // namespace avf::emg
