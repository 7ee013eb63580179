// Received versus expected samples per stream, from the messages' sequence numbers
// (idl/Common.idl: seq starts at 0 and grows by 1 per sample of one publisher; the
// control topics answering a RobotState carry its tick instead), and the outages of
// the publishers (docs/logger.md, "Loss accounting").
// A stream is (table, writer). Per sample:
//   - first sample of a stream: counted, no sequence gap (the logger may join a stream
//     late); but if it takes over from a stream of the same table whose writer was lost
//     (below), the outage between the two is a gap with reason kWriterLost;
//   - seq == last + 1: counted;
//   - seq >  last + 1: a gap [last + 1, seq - 1] of seq - last - 1 samples;
//   - last - kSeqRestartWindow <= seq <= last: out of order or duplicated (counted apart,
//     never a gap);
//   - seq <  last - kSeqRestartWindow: the numbering started again (the tick the control
//     topics echo, after robot-driver's restart, while their own publisher lives on as
//     the same writer): a new stream from this sample on, whose losses count by seq as
//     any stream's; the restart is reported (Observation::seq_restart: the silence before
//     it, the seqs either side), not a gap: nothing is known missing by seq across it
//     (the upstream's outage is the gap of its own topic).
// A stream restored from the database after a logger restart reports its first jump
// with reason kRestart (the outage), later ones with kSequence. Samples of a restored
// stream at or below the restored seq, by at most kSeqRestartWindow, are duplicates of
// what the database holds (a reliable writer re-sends its history, at most 256 samples,
// to the new reader): the caller drops them. Further below, the numbering started again
// while the logger was down: a new stream, as above.
//
// A writer lost (DDS: its reader side unmatched, because the publisher stopped or its
// participant's lease ran out after a crash) is linked to the stream that took over on
// the same table: the first one whose first sample came after the lost writer's last,
// whichever of the two events comes first (a crashed publisher is usually restarted
// before its lease runs out). The outage is then
//   - counted by seq when the new writer continues the numbering (first seq > the lost
//     writer's last: the tick-numbered control topics): [last + 1, first - 1];
//   - else (a restarted per-publisher counter) estimated from the lost writer's rate
//     over the time between its last sample and the new writer's first, as
//     [last + 1, last + n] in the lost writer's numbering. Rate and silence come from
//     the samples' stamps (the publisher's clock: simulated time in lockstep, and not
//     bunched by a late discovery or a history re-sent at once) where both writers
//     have them, they run forward and they are one clock, else from the reception times.
//     One clock: the lost writer's stamps never ran backwards and were all of one kind,
//     and the new writer's first stamp is of that kind too. The kind: the wall clock (a
//     stamp within kWallClockSlack of the logger's reception time) or another (the
//     simulated time of the sim backend, from 0). sim-operator stamps its pedals with
//     the driver's simulated time but its keep-alive pedals with the wall clock, and a
//     restarted sim-operator's first pedal is a keep-alive: a silence from one clock to
//     the other spans 56 years, an estimate of 5e10 samples (fault matrix, lockstep);
//   - a lost writer nobody took over from is closed by close_outages() (the stop of the
//     trial it was lost in): estimated up to then.
// An outage of no sample (a seamless take-over) is no gap, nor is one that began between
// trials (no trial open at the lost writer's last sample nor at its loss: a publisher
// stopped between two trials missed nothing the study records, and its successor heard
// first in the next trial joined that trial late, as any stream may; the writer_lost and
// writer_matched events remain).
// Every gap carries `detail`, a sentence saying how it was found and counted.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace avf::logger {

enum class GapReason { kSequence, kRestart, kWriterLost };
const char* to_string(GapReason r);  // "sequence", "restart", "writer_lost" (gaps.reason)

struct Gap {
  std::uint32_t table = 0;
  std::uint64_t writer = 0;    // the stream that missed them (for kWriterLost: the lost writer)
  std::uint64_t from_seq = 0;  // first missing
  std::uint64_t to_seq = 0;    // last missing
  std::uint64_t count = 0;     // to - from + 1
  GapReason reason = GapReason::kSequence;
  bool estimated = false;      // count from a rate, not from sequence numbers
  std::string detail;          // how it was found and counted (gaps.detail)
  std::uint32_t trial = 0;     // kWriterLost: the trial the outage began in
};

struct StreamCounts {
  std::uint64_t received = 0;      // samples seen (in order or not)
  std::uint64_t missing = 0;       // sum of gap counts
  std::uint64_t gaps = 0;          // number of gaps
  std::uint64_t out_of_order = 0;  // seq <= last
  std::uint64_t duplicates = 0;    // seq <= the restored seq after a restart (not in received)
  std::uint64_t writers_lost = 0;  // writers of this table that went away
  std::uint64_t writer_lost_missing = 0;  // of `missing`: in outages of lost writers
  std::uint64_t seq_restarts = 0;  // streams whose seq started again (same writer)
  std::uint64_t expected() const { return received - out_of_order + missing; }
};

// A stream whose seq started again (see the top of this file).
struct SeqRestart {
  std::uint32_t table = 0;
  std::uint64_t writer = 0;
  std::uint64_t last_seq = 0;   // the newest seq of the numbering before
  std::uint64_t first_seq = 0;  // the first of the new one
  std::int64_t silent_ns = 0;   // reception time between the two (0: unknown)
  std::string detail;           // a sentence for the events table
};

class SequenceTracker {
 public:
  // A seq more than this below its stream's newest starts a new numbering (a 1 kHz tick
  // that restarted after at least 1 s of running; tests/lab/fault_matrix.py splits a
  // stream at the same drop). Late samples and re-sent history lie well within it.
  static constexpr std::uint64_t kSeqRestartWindow = 1000;
  // A stamp this close to its reception time is on the wall clock (the publishers run on
  // this machine or one synchronised with it); simulated time since a start is decades
  // away from it.
  static constexpr std::int64_t kWallClockSlack = 86'400'000'000'000;  // one day [ns]

  explicit SequenceTracker(std::size_t tables) : per_table_(tables) {}

  struct Observation {
    std::optional<Gap> gap;  // the gap this sample reveals
    bool duplicate = false;  // already in the database before a restart: drop the row
    std::optional<SeqRestart> seq_restart;  // this sample starts a new numbering of its stream
  };
  // Counts one sample received at `recv_ns` (logger wall clock [ns]), published with
  // `stamp_ns` (its stamp_ns field; 0: none), during `trial` (0: none).
  Observation observe(std::uint32_t table, std::uint64_t writer, std::uint64_t seq, std::int64_t recv_ns = 0,
                      std::int64_t stamp_ns = 0, std::uint32_t trial = 0);
  // A sample of a topic without sequence numbers: only counted.
  void count(std::uint32_t table) { ++per_table_[table].received; }

  // The writer of a stream went away at `now_ns`. The outage, if a stream has already
  // taken over from it; nullopt if it has not yet (or the writer never sent a sample,
  // or it was lost before).
  std::optional<Gap> writer_lost(std::uint32_t table, std::uint64_t writer, std::int64_t now_ns,
                                 std::uint32_t trial = 0);
  // A writer matched at `now_ns` (for the detail of the restart gap it will reveal).
  void writer_matched(std::uint32_t table, std::uint64_t writer, std::int64_t now_ns);
  // The outages of writers lost at or after `lost_since_ns` that nobody took over from,
  // up to `now_ns` (estimated); they are then closed (a stream taking over later reveals
  // no second gap). Writers lost before stay open. `why` names the moment in the
  // detail, e.g. "the trial stop".
  std::vector<Gap> close_outages(std::int64_t now_ns, const std::string& why, std::int64_t lost_since_ns);

  // Last seq of a stream known from before a restart (the database's seq_state);
  // `resumed_ns`: when the logger resumed (for the restart gap's detail).
  void restore(std::uint32_t table, std::uint64_t writer, std::uint64_t last_seq, std::int64_t resumed_ns = 0);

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
    // Since the first sample this logger saw (none for a restored stream yet).
    bool seen = false;
    std::uint64_t first_seq = 0;
    std::int64_t first_recv_ns = 0, last_recv_ns = 0;
    std::int64_t first_stamp_ns = 0, last_stamp_ns = 0;  // 0: no stamp
    std::int64_t prev_stamp_ns = 0;  // the previous sample's stamp, in arrival order
    bool one_clock = true;           // no stamp ran backwards nor changed kind (wall or not)
    bool wall_stamps = false;        // the kind of its first stamp: the wall clock
    std::uint32_t first_trial = 0, last_trial = 0, lost_trial = 0;  // trial open then (0: none)
    std::int64_t resumed_ns = 0;  // restored: when the logger resumed
    std::int64_t matched_ns = 0;  // when its writer last matched (0: not seen)
    bool lost = false;            // its writer went away
    std::int64_t lost_ns = 0;
    bool outage_recorded = false; // lost: the outage was linked or closed
    bool took_over = false;       // this stream ended another's outage
  };
  using Key = std::pair<std::uint32_t, std::uint64_t>;

  // The gap of lost `from`'s outage ended by `to`'s first sample (to == nullptr: at
  // `end_ns`, nobody took over); nullopt if no sample is missing.
  std::optional<Gap> outage(const Key& from_key, Stream& from, Stream* to, std::int64_t end_ns,
                            const std::string& why);
  // Starts stream `s` again at `seq` (a new numbering); the report of it.
  SeqRestart seq_restart(const Key& key, Stream& s, std::uint64_t seq, std::int64_t recv_ns, std::int64_t stamp_ns,
                         std::uint32_t trial);
  std::map<Key, Stream> streams_;
  std::vector<StreamCounts> per_table_;
};

}  // namespace avf::logger
