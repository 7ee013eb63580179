// Received versus expected samples per stream, from the messages' sequence numbers
// (idl/Common.idl: seq starts at 0 and grows by 1 per sample of one publisher).
// A stream is (table, writer). Per sample:
//   - first sample of a stream: counted, no gap (the logger may join a stream late);
//   - seq == last + 1: counted;
//   - seq >  last + 1: a gap [last + 1, seq - 1] of seq - last - 1 samples;
//   - seq <= last: out of order or duplicated (counted apart, never a gap).
// A stream restored from the database after a logger restart reports its first jump
// with reason kRestart (the outage), later ones with kSequence. Samples of a restored
// stream at or below the restored seq are duplicates of what the database holds (a
// reliable writer re-sends its history to the new reader): the caller drops them.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace avf::logger {

enum class GapReason { kSequence, kRestart };
const char* to_string(GapReason r);

struct Gap {
  std::uint32_t table = 0;
  std::uint64_t writer = 0;
  std::uint64_t from_seq = 0;  // first missing
  std::uint64_t to_seq = 0;    // last missing
  std::uint64_t count = 0;     // to - from + 1
  GapReason reason = GapReason::kSequence;
};

struct StreamCounts {
  std::uint64_t received = 0;      // samples seen (in order or not)
  std::uint64_t missing = 0;       // sum of gap counts
  std::uint64_t gaps = 0;          // number of gaps
  std::uint64_t out_of_order = 0;  // seq <= last
  std::uint64_t duplicates = 0;    // seq <= the restored seq after a restart (not in received)
  std::uint64_t expected() const { return received - out_of_order + missing; }
};

class SequenceTracker {
 public:
  explicit SequenceTracker(std::size_t tables) : per_table_(tables) {}

  struct Observation {
    std::optional<Gap> gap;  // the gap this sample reveals
    bool duplicate = false;  // already in the database before a restart: drop the row
  };
  // Counts one sample.
  Observation observe(std::uint32_t table, std::uint64_t writer, std::uint64_t seq);
  // A sample of a topic without sequence numbers: only counted.
  void count(std::uint32_t table) { ++per_table_[table].received; }

  // Last seq of a stream known from before a restart (the database's seq_state).
  void restore(std::uint32_t table, std::uint64_t writer, std::uint64_t last_seq);

  // Streams whose last seq changed since the last call (for persisting seq_state).
  struct StreamState { std::uint32_t table; std::uint64_t writer; std::uint64_t last_seq; };
  std::vector<StreamState> take_dirty();

  const StreamCounts& counts(std::uint32_t table) const { return per_table_[table]; }
  StreamCounts total() const;

 private:
  struct Stream {
    std::uint64_t last = 0;
    bool restored = false;  // last came from the database, no sample seen since
    bool has_floor = false; // restored from the database: seq <= floor are duplicates
    std::uint64_t floor = 0;
    bool dirty = false;
  };
  std::map<std::pair<std::uint32_t, std::uint64_t>, Stream> streams_;
  std::vector<StreamCounts> per_table_;
};

}  // namespace avf::logger
