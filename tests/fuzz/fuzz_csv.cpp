// libFuzzer target: the CSV readers of the offline tools.
//
// Input: [reader: u8][the CSV file]. The first byte picks (mod 4):
//   0 csv::read, no required column        (common/core/csv.hpp, the reader under all)
//   1 csv::read with the columns of `vfctl fixture replay`'s trajectory
//       (t,x,y,z,vx,vy,vz,fx,fy,fz,gamma: services/vfctl/offline.cpp reads it this way)
//   2 path::demonstration_from_csv         (`vfctl path fit`, the library's *.demo.csv)
//   3 emg::read_emg_csv                    (`vfctl emg process`, replay: avf and LibEMG)
// Seeds (corpus/csv/): the project's EMG recordings (tests/emg/data, the LibEMG Myo set),
// a demonstration of the path library, a replay trajectory, each behind its byte and cut
// to a few KB.
//
// Properties (the headers promise them): a table's rows all have the header's size and
// finite values; a demonstration has one sample per row; an EMG recording's times and
// sample indexes strictly increase. Expected errors: csv::CsvError, path::PathError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "avf/core/csv.hpp"
#include "avf/emg/emg_recording.hpp"
#include "avf/path/library.hpp"
#include "fuzz_util.hpp"

namespace {

void check_table(const avf::csv::Table& t) {
  for (const auto& row : t.rows) {
    AVF_FUZZ_CHECK(row.size() == t.columns.size(), "a row of " + std::to_string(row.size()) +
                                                       " values under " + std::to_string(t.columns.size()) +
                                                       " columns");
    for (double v : row) AVF_FUZZ_CHECK(std::isfinite(v), "a value that is not finite");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto file = avf::fuzz::scratch_file("input.csv", std::span(data + 1, size - 1));
  try {
    switch (data[0] % 4) {
      case 0: check_table(avf::csv::read(file, {})); break;
      case 1:
        check_table(avf::csv::read(file, {"t", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "gamma"}));
        break;
      case 2: {
        const auto demo = avf::path::demonstration_from_csv(file);
        for (const auto& d : demo) {
          AVF_FUZZ_CHECK(std::isfinite(d.t) && d.position.allFinite() && d.axis.allFinite(),
                         "a demonstration sample that is not finite");
        }
        break;
      }
      default: {
        const auto rec = avf::emg::read_emg_csv(file);
        for (std::size_t i = 1; i < rec.samples.size(); ++i) {
          AVF_FUZZ_CHECK(rec.samples[i].device_time_ns > rec.samples[i - 1].device_time_ns,
                         "EMG time does not increase at sample " + std::to_string(i));
          AVF_FUZZ_CHECK(rec.samples[i].sample_index > rec.samples[i - 1].sample_index,
                         "EMG index does not increase at sample " + std::to_string(i));
        }
        break;
      }
    }
  } catch (const avf::csv::CsvError& e) {
    avf::fuzz::check_message(e.what());
  } catch (const avf::path::PathError& e) {
    avf::fuzz::check_message(e.what());
  }
  return 0;
}
