// The EMG CSV format (ours and LibEMG's) and the offline processing command.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "avf/core/csv.hpp"
#include "avf/emg/offline.hpp"
#include "emg_test_util.hpp"

namespace avf::emg {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const auto d = fs::temp_directory_path() /
                 ("avf_emg_rec_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  fs::create_directories(d);
  return d;
}

EmgRecording small_recording() {
  EmgRecording r;
  for (std::uint64_t k = 0; k < 50; ++k) {
    EmgSample s;
    s.sample_index = k < 30 ? k : k + 4;  // a gap of 4 samples
    s.device_time_ns = 1'234'567'890'123 + static_cast<std::int64_t>(s.sample_index) * 5'000'000 + 17;
    for (std::size_t c = 0; c < kChannels; ++c) {
      s.channel[c] = static_cast<std::int8_t>(static_cast<int>((k * 37 + c * 11) % 256) - 128);
    }
    r.samples.push_back(s);
  }
  return r;
}

TEST(EmgRecording, RoundTripIsSampleExact) {
  const auto dir = temp_dir();
  const auto rec = small_recording();
  write_emg_csv(dir / "r.csv", rec);
  const auto back = read_emg_csv(dir / "r.csv");
  EXPECT_EQ(back.format, "avf");
  EXPECT_DOUBLE_EQ(back.sample_rate_hz, 200.0);
  ASSERT_EQ(back.samples.size(), rec.samples.size());
  for (std::size_t i = 0; i < rec.samples.size(); ++i) {
    EXPECT_EQ(back.samples[i].device_time_ns, rec.samples[i].device_time_ns) << i;
    EXPECT_EQ(back.samples[i].sample_index, rec.samples[i].sample_index) << i;
    EXPECT_EQ(back.samples[i].channel, rec.samples[i].channel) << i;
  }
  fs::remove_all(dir);
}

TEST(EmgRecording, ReadsTheLibEmgFormat) {
  const auto dir = temp_dir();
  // The first rows of LibEMG's emg_data_myo.csv (MIT License).
  std::ofstream(dir / "libemg.csv") << "-3,1,1,-8,0,3,3,2\r\n1,-4,-3,11,14,-1,-5,0\r\n3,2,1,-3,-16,-5,0,0\r\n";
  const auto r = read_emg_csv(dir / "libemg.csv");
  EXPECT_EQ(r.format, "libemg");
  ASSERT_EQ(r.samples.size(), 3u);
  EXPECT_EQ(r.samples[1].channel[3], 11);
  EXPECT_EQ(r.samples[2].channel[4], -16);
  EXPECT_EQ(r.samples[2].device_time_ns, 10'000'000);
  EXPECT_EQ(r.samples[2].sample_index, 2u);
  fs::remove_all(dir);
}

TEST(EmgRecording, RejectsBadFilesWithTheLine) {
  const auto dir = temp_dir();
  auto error_of = [&](const std::string& text) {
    std::ofstream(dir / "bad.csv") << text;
    try {
      read_emg_csv(dir / "bad.csv");
    } catch (const csv::CsvError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string header = "t,seq,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7\n";
  EXPECT_NE(error_of(header + "0,0,1,2,3,4,5,6,7,200\n").find("[-128, 127]"), std::string::npos);
  EXPECT_NE(error_of(header + "0,0,1,2,3,4,5,6,7,1.5\n").find("ch7"), std::string::npos);
  EXPECT_NE(error_of(header + "0.01,0,1,2,3,4,5,6,7,1\n0.005,1,1,2,3,4,5,6,7,1\n").find("increase"),
            std::string::npos);
  EXPECT_NE(error_of("t,ch0\n0,1\n").find("missing column"), std::string::npos);
  EXPECT_NE(error_of("1,2,3\n").find("LibEMG"), std::string::npos);
  fs::remove_all(dir);
}

// Issue 15: a range error named data row 1001 for what an editor shows as line 1003, and
// "0x10" passed as 16. Lines are the file's (comment and header counted); numbers decimal.
TEST(EmgRecording, ErrorsNameTheFilesLineAndNumbersAreDecimal) {
  const auto dir = temp_dir();
  auto error_of = [&](const std::string& text) {
    std::ofstream(dir / "bad.csv", std::ios::binary) << text;
    try {
      read_emg_csv(dir / "bad.csv");
    } catch (const csv::CsvError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::string text = "# avf-emg-recording v1; sample_rate_hz=200\nt,seq,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7\n";
  for (int k = 0; k < 1000; ++k) text += std::to_string(k * 0.005) + "," + std::to_string(k) + ",1,2,3,4,5,6,7,8\n";
  const std::string range = error_of(text + "5.0,1000,1,2,3,4,5,6,7,300\n");
  EXPECT_NE(range.find("line 1003, column 'ch7': 300 is not an integer in [-128, 127]"), std::string::npos) << range;
  const std::string order = error_of(text + "1.0,1000,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(order.find("line 1003: t and seq must increase"), std::string::npos) << order;
  const std::string seq = error_of(text + "5.0,-1,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(seq.find("line 1003, column 'seq'"), std::string::npos) << seq;

  const std::string header = "t,seq,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7\n";
  const std::string hex = error_of(header + "0,0,0x10,2,3,4,5,6,7,8\n");
  EXPECT_NE(hex.find("line 2, column 'ch0': '0x10' is not a decimal number"), std::string::npos) << hex;
  EXPECT_NE(error_of("0x10,1,2,3,4,5,6,7\n1,2,3,4,5,6,7,8\n").find("missing column"), std::string::npos)
      << "a LibEMG file starting with hex is not taken as numbers";
  const std::string libemg_hex = error_of("1,2,3,4,5,6,7,8\n# c\n1,2,3,4,5,6,7,0x7f\n");
  EXPECT_NE(libemg_hex.find("line 3, column 'ch7': '0x7f' is not a decimal number"), std::string::npos) << libemg_hex;
  const std::string far = error_of(header + "1e300,0,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(far.find("line 2, column 't'"), std::string::npos) << far;
  // Found by fuzz_csv (docs/reliability.md, Fuzzing, finding 8): a seq beyond 2^64 was cast
  // to uint64_t, undefined behaviour; bounded as t is.
  const std::string big_seq = error_of(header + "0,1e300,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(big_seq.find("line 2, column 'seq': 1.0000000000000001e+300 is not an integer in [0, 9007199254740992]"),
            std::string::npos)
      << big_seq;
  const std::string seq_2_64 = error_of(header + "0,18446744073709551616,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(seq_2_64.find("column 'seq': 1.8446744073709552e+19 is not an integer"), std::string::npos) << seq_2_64;
  EXPECT_EQ(error_of(header + "0,9007199254740992,1,2,3,4,5,6,7,8\n"), "accepted");
  const std::string rate = error_of("# sample_rate_hz=0x10\n" + header + "0,0,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(rate.find("line 1: sample_rate_hz '0x10' is not a positive decimal number"), std::string::npos) << rate;
  // Raw bytes never reach the message.
  const std::string binary = error_of(header + "0,0,1,2,3,4,5,6,7,\x01\xfe\n");
  EXPECT_NE(binary.find("'\\x01\\xfe' is not a decimal number"), std::string::npos) << binary;
  for (unsigned char c : binary) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << int(c) << " in " << binary;
  fs::remove_all(dir);
}

TEST(EmgOffline, ProcessesAFileWithAServiceConfiguration) {
  const auto dir = temp_dir();
  // Rest for 1 s then a strong contraction for 1 s, as a recording.
  EmgRecording rec;
  for (std::uint64_t k = 0; k < 400; ++k) {
    rec.samples.push_back(test::constant(k, 200, (k % 2 ? 1 : -1) * (k < 200 ? 2 : 30)));
  }
  write_emg_csv(dir / "in.csv", rec);
  save_calibration(dir / "cal.json", test::uniform_calibration(2, 22));
  std::ofstream(dir / "intent-estimator.json") << R"({
    "dds": {"domain_id": 0}, "log": {"level": "info"},
    "intent": {"processing": {"smoothing_window_s": 0.25}, "calibration": {"file": "cal.json"}}})";
  const auto sum = process_emg_csv(dir / "in.csv", dir / "intent-estimator.json", dir / "out.csv");
  EXPECT_EQ(sum.samples, 400u);
  EXPECT_TRUE(sum.calibrated);
  EXPECT_EQ(sum.clutch_transitions, 1u);
  EXPECT_NEAR(sum.processing_delay_s, (4.5 + 24.5) / 200, 1e-12);
  const auto t = csv::read(dir / "out.csv", output_columns());
  ASSERT_EQ(t.rows.size(), 400u);
  EXPECT_DOUBLE_EQ(t.rows[150][t.column("mav0")], 2.0);
  EXPECT_DOUBLE_EQ(t.rows[150][t.column("gamma")], 0.0);
  EXPECT_DOUBLE_EQ(t.rows[399][t.column("mav7")], 30.0);
  EXPECT_DOUBLE_EQ(t.rows[399][t.column("gamma")], 1.0);
  EXPECT_DOUBLE_EQ(t.rows[399][t.column("clutch_open")], 1.0);
  EXPECT_NEAR(t.rows[399][t.column("t")], 1.995, 1e-12);
  // The section alone works too; without a calibration nothing opens.
  std::ofstream(dir / "section.json") << R"({"processing": {"smoothing": "exponential"}})";
  const auto raw = process_emg_csv(dir / "in.csv", dir / "section.json", dir / "out2.csv");
  EXPECT_FALSE(raw.calibrated);
  EXPECT_EQ(raw.clutch_transitions, 0u);
  // A misspelt key is an error naming it.
  std::ofstream(dir / "typo.json") << R"({"processing": {"smoothing_windw_s": 0.25}})";
  try {
    process_emg_csv(dir / "in.csv", dir / "typo.json", dir / "out3.csv");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("smoothing_windw_s"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avf::emg
