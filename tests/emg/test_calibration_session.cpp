// CalibrationSession: intent-estimator's calibration commands without DDS. Refusals,
// rest then MVC into a calibration in use (and saved), MVC before rest, warm-up, the
// calibration saved by an earlier run, the prompt announced for each recording, and the
// refusal of an MVC window that the subject did not contract through (a prompt seen late
// or not at all).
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

  // Feeds warmed-up outputs with the MAV `mav_at(i)` at the i-th sample since the start
  // (the lead-in's included) until the recording completes.
  template <class MavAt>
  std::optional<CalibrationOutcome> feed_profile(CalibrationSession& s, MavAt mav_at, int max_samples = 10'000) {
    ActivationOutput out;
    out.warmed_up = true;
    for (int i = 0; i < max_samples; ++i) {
      out.mav.setConstant(mav_at(i));
      if (auto r = s.add(out, processor_, 123)) return r;
    }
    return std::nullopt;
  }
  // Rest at 5, then an MVC at 50: a calibration in use.
  void calibrate(CalibrationSession& s) {
    ASSERT_FALSE(s.start(Kind::kRest, 0.5, ""));
    ASSERT_TRUE(feed(s, 5.0));
    ASSERT_FALSE(s.start(Kind::kMvc, 1.0, ""));
    const auto r = feed(s, 50.0);
    ASSERT_TRUE(r && r->ok) << (r ? r->message : "no outcome");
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

TEST_F(CalibrationSessionTest, EachRecordingIsAnnouncedWithItsLeadInAndWindowUntilItEnds) {
  p_.calibration.settle_s = 0.75;
  CalibrationSession s(p_);
  EXPECT_FALSE(s.prompt().active);
  ASSERT_FALSE(s.start(Kind::kRest, 0.5, ""));
  CalibrationPrompt prompt = s.prompt();
  EXPECT_TRUE(prompt.active);
  EXPECT_EQ(prompt.kind, Kind::kRest);
  EXPECT_DOUBLE_EQ(prompt.lead_in_s, 0.75);
  EXPECT_DOUBLE_EQ(prompt.window_s, 0.5);
  ASSERT_TRUE(feed(s, 5.0));
  EXPECT_FALSE(s.prompt().active);
  ASSERT_FALSE(s.start(Kind::kMvc, 2.0, "S01"));
  prompt = s.prompt();
  EXPECT_TRUE(prompt.active);
  EXPECT_EQ(prompt.kind, Kind::kMvc);
  EXPECT_DOUBLE_EQ(prompt.window_s, 2.0);
  // The lead-in is not recorded: a contraction that starts with it fills the window.
  const int lead_in = static_cast<int>(0.75 * p_.processing.sample_rate_hz);
  const auto r = feed_profile(s, [&](int i) { return i < lead_in ? 5.0 : 50.0; });
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ok) << r->message;
  EXPECT_DOUBLE_EQ(r->in_use->mvc[0], 50.0);
  EXPECT_FALSE(s.prompt().active);
}

// The prompt never reached the subject: the window is at rest.
TEST_F(CalibrationSessionTest, AnMvcWindowAtRestIsRefusedAndSaysWhatStays) {
  CalibrationSession s(p_);
  ASSERT_FALSE(s.start(Kind::kRest, 0.5, ""));
  ASSERT_TRUE(feed(s, 5.0));
  ASSERT_FALSE(s.start(Kind::kMvc, 2.0, ""));
  auto r = feed(s, 5.2);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->message.rfind("MVC refused: the window holds no contraction above rest (channel 0: mvc 5.2", 0), 0u)
      << r->message;
  EXPECT_NE(r->message.find("and 7 more channels): the subject did not contract while it was open (was the prompt "
                            "seen? it is announced on avf/calibration, the window opening 0.5 s after it)"),
            std::string::npos)
      << r->message;
  EXPECT_NE(r->message.find("No calibration is in use: the clutch stays closed; record it again with the subject "
                            "contracting from the prompt: vfctl emg calibrate mvc --seconds 2"),
            std::string::npos)
      << r->message;
  EXPECT_LT(r->message.size(), 512u);  // CommandReply.message
  EXPECT_FALSE(processor_.calibrated());

  calibrate(s);
  ASSERT_FALSE(s.start(Kind::kMvc, 2.0, ""));
  r = feed(s, 5.2);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_NE(r->message.find("The calibration in use is unchanged"), std::string::npos) << r->message;
  EXPECT_DOUBLE_EQ(processor_.calibration().mvc[0], 50.0);
}

// The prompt came late: the contraction ramps up in the window's last 15%. Its 90th
// percentile (a third up the ramp, 20) passes the margin and the ratio, a calibration at
// 40% of the subject's MVC; the hold check refuses it.
TEST_F(CalibrationSessionTest, AContractionBegunLateInTheWindowIsRefusedNotTakenFromItsRamp) {
  p_.calibration.settle_s = 0;
  CalibrationSession s(p_);
  calibrate(s);
  ASSERT_FALSE(s.start(Kind::kMvc, 1.0, ""));
  const int n = static_cast<int>(p_.processing.sample_rate_hz);  // the window's samples
  const int ramp_from = n - n * 15 / 100;
  const auto r = feed_profile(s, [&](int i) {
    return i < ramp_from ? 5.0 : 5.0 + 45.0 * (i - ramp_from + 1) / static_cast<double>(n - ramp_from);
  });
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->message.rfind("MVC refused: the contraction was held (at least half of the way from rest to MVC) for "
                             "13% of the 1 s window, calibration.mvc_hold_fraction asks for 50%: it began late",
                             0),
            0u)
      << r->message;
  EXPECT_DOUBLE_EQ(processor_.calibration().mvc[0], 50.0);  // the one in use stays

  // Checked off (0): the same window is taken, at its ramp's level.
  p_.calibration.mvc_hold_fraction = 0;
  CalibrationSession unchecked(p_);
  calibrate(unchecked);
  ASSERT_FALSE(unchecked.start(Kind::kMvc, 1.0, ""));
  const auto taken = feed_profile(unchecked, [&](int i) {
    return i < ramp_from ? 5.0 : 5.0 + 45.0 * (i - ramp_from + 1) / static_cast<double>(n - ramp_from);
  });
  ASSERT_TRUE(taken && taken->ok);
  EXPECT_NEAR(taken->in_use->mvc[0], 20.0, 1.0);
}

// A subject who tires: from 50 down to 30 over the window, held all along.
TEST_F(CalibrationSessionTest, AFadingButHeldContractionIsAccepted) {
  p_.calibration.settle_s = 0;
  CalibrationSession s(p_);
  calibrate(s);
  ASSERT_FALSE(s.start(Kind::kMvc, 2.0, ""));
  const double n = 2.0 * p_.processing.sample_rate_hz;
  const auto r = feed_profile(s, [&](int i) { return 50.0 - 20.0 * i / n; });
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ok) << r->message;
  EXPECT_NEAR(r->in_use->mvc[0], 48.0, 0.01);  // the 90th percentile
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
