#include "avf/logger/sequence_tracker.hpp"

#include <cmath>
#include <cstdio>

namespace avf::logger {

namespace {

std::string seconds(std::int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f s", static_cast<double>(ns) * 1e-9);
  return buf;
}
std::string num(std::uint64_t v) { return std::to_string(v); }

// The kind of clock a stamp is on: the wall clock (near the logger's own), or another.
bool on_wall_clock(std::int64_t stamp_ns, std::int64_t recv_ns) {
  const std::int64_t d = stamp_ns > recv_ns ? stamp_ns - recv_ns : recv_ns - stamp_ns;  // both >= 0: no overflow
  return d <= SequenceTracker::kWallClockSlack;
}

}  // namespace

const char* to_string(GapReason r) {
  switch (r) {
    case GapReason::kRestart: return "restart";
    case GapReason::kWriterLost: return "writer_lost";
    case GapReason::kSequence: break;
  }
  return "sequence";
}

SequenceTracker::Observation SequenceTracker::observe(std::uint32_t table, std::uint64_t writer, std::uint64_t seq,
                                                      std::int64_t recv_ns, std::int64_t stamp_ns,
                                                      std::uint32_t trial) {
  auto& c = per_table_[table];
  auto [it, inserted] = streams_.try_emplace({table, writer});
  auto& s = it->second;
  if (s.has_floor && seq <= s.floor && s.floor - seq <= kSeqRestartWindow) {
    ++c.duplicates;
    Observation o;
    o.duplicate = true;
    return o;
  }
  ++c.received;
  if (!inserted && s.last > kSeqRestartWindow && seq < s.last - kSeqRestartWindow) {
    Observation o;
    o.seq_restart = seq_restart(it->first, s, seq, recv_ns, stamp_ns, trial);
    return o;
  }
  if (stamp_ns != 0 && (inserted || seq > s.last || !s.seen)) {
    // One clock: stamps in seq order never run backwards nor change kind.
    const bool wall = on_wall_clock(stamp_ns, recv_ns);
    if (s.prev_stamp_ns == 0) s.wall_stamps = wall;
    else if (stamp_ns < s.prev_stamp_ns || wall != s.wall_stamps) s.one_clock = false;
    s.prev_stamp_ns = stamp_ns;
  }
  if (!s.seen) {
    s.seen = true;
    s.first_seq = seq;
    s.first_recv_ns = recv_ns;
    s.first_stamp_ns = stamp_ns;
    s.first_trial = trial;
  }
  s.last_recv_ns = recv_ns;
  s.last_trial = trial;
  if (seq >= s.last || inserted) s.last_stamp_ns = stamp_ns;  // the stamp of the newest seq
  if (s.lost && !s.outage_recorded) s.lost = false;  // the same writer back before anyone took over
  if (inserted) {
    s.last = seq;
    s.dirty = true;
    // A new writer: does it take over from a lost one of this table? The most recent
    // outage that ended before this sample.
    Stream* from = nullptr;
    const Key* from_key = nullptr;
    for (auto jt = streams_.lower_bound({table, 0}); jt != streams_.end() && jt->first.first == table; ++jt) {
      Stream& o = jt->second;
      if (&o == &s || !o.lost || o.outage_recorded || o.last_recv_ns > recv_ns) continue;
      if (from == nullptr || o.last_recv_ns > from->last_recv_ns) {
        from = &o;
        from_key = &jt->first;
      }
    }
    Observation obs;
    if (from != nullptr) {
      s.took_over = true;
      obs.gap = outage(*from_key, *from, &s, recv_ns, "");
    }
    return obs;
  }
  const bool was_restored = s.restored;
  s.restored = false;
  if (seq <= s.last) {
    ++c.out_of_order;
    return {};
  }
  Observation o;
  if (seq > s.last + 1) {
    Gap g{table, writer, s.last + 1, seq - 1, seq - s.last - 1,
          was_restored ? GapReason::kRestart : GapReason::kSequence, false, ""};
    if (was_restored) {
      g.detail = "logger restart: after seq " + num(s.last) + ", the last one committed before it, the next was " +
                 num(seq);
      if (s.resumed_ns != 0 && recv_ns != 0) {
        g.detail += ", received " + seconds(recv_ns - s.resumed_ns) + " after the logger resumed";
        if (s.matched_ns != 0) g.detail += " (its writer matched after " + seconds(s.matched_ns - s.resumed_ns) + ")";
      }
    } else {
      g.detail = "sequence jump: seq " + num(s.last) + " then " + num(seq) +
                 " from the same writer (lost in transit or to a full queue)";
    }
    c.missing += g.count;
    ++c.gaps;
    o.gap = std::move(g);
  }
  s.last = seq;
  s.dirty = true;
  return o;
}

SeqRestart SequenceTracker::seq_restart(const Key& key, Stream& s, std::uint64_t seq, std::int64_t recv_ns,
                                        std::int64_t stamp_ns, std::uint32_t trial) {
  SeqRestart r;
  r.table = key.first;
  r.writer = key.second;
  r.last_seq = s.last;
  r.first_seq = seq;
  if (s.restored) {
    r.detail = "logger restart: seq " + num(s.last) + " was the last committed before it, the same writer's next " +
               num(seq) + ": its numbering started again while the logger was down (a restart upstream, e.g. the " +
               "driver's tick); a new stream from seq " + num(seq) + ", the logger's outage of it not countable by seq";
  } else {
    if (s.seen && recv_ns != 0 && s.last_recv_ns != 0) r.silent_ns = recv_ns - s.last_recv_ns;
    r.detail = "seq went back from " + num(s.last) + " to " + num(seq) + " on the same writer" +
               (r.silent_ns != 0 ? ", " + seconds(r.silent_ns) + " after its previous sample" : std::string()) +
               ": its numbering started again (a restart upstream, e.g. the driver's tick after robot-driver's " +
               "restart); a new stream from seq " + num(seq) + ", nothing counted missing by seq across it";
  }
  ++per_table_[key.first].seq_restarts;
  s.last = seq;
  s.dirty = true;
  s.restored = false;
  s.has_floor = false;
  if (s.lost && !s.outage_recorded) s.lost = false;  // the same writer, heard again
  // Rate and clock of the new numbering only.
  s.seen = true;
  s.first_seq = seq;
  s.first_recv_ns = s.last_recv_ns = recv_ns;
  s.first_stamp_ns = s.last_stamp_ns = s.prev_stamp_ns = stamp_ns;
  s.first_trial = s.last_trial = trial;
  s.one_clock = true;
  s.wall_stamps = stamp_ns != 0 && on_wall_clock(stamp_ns, recv_ns);
  return r;
}

std::optional<Gap> SequenceTracker::outage(const Key& from_key, Stream& from, Stream* to, std::int64_t end_ns,
                                           const std::string& why) {
  from.outage_recorded = true;
  // Gone between trials: nothing the study records was missed (the events remain); a
  // writer heard first in the next trial joined it late, as any stream may.
  const std::uint32_t trial = from.last_trial != 0 ? from.last_trial : from.lost_trial;
  if (trial == 0) return std::nullopt;
  Gap g;
  g.trial = trial;
  g.table = from_key.first;
  g.writer = from_key.second;
  g.reason = GapReason::kWriterLost;
  g.from_seq = from.last + 1;
  const std::int64_t silent_ns = end_ns - from.last_recv_ns;
  const std::string head = "writer lost after seq " + num(from.last);
  if (to != nullptr && to->first_seq > from.last) {
    // The new writer continues the numbering (a tick): the seqs in between are missing.
    g.count = to->first_seq - from.last - 1;
    g.detail = head + "; the next writer's first seq " + num(to->first_seq) + " came " + seconds(silent_ns) +
               " later: " + num(g.count) + " missing by seq";
  } else {
    // A per-publisher counter started again (or nobody took over): the lost writer's own
    // rate over its seq span says how many it would have sent in the silence.
    g.estimated = true;
    const std::uint64_t span = from.last - from.first_seq;
    // The publisher's clock where it can be used: both writers stamped, running forward,
    // on one clock (the top of sequence_tracker.hpp).
    const bool both_stamped = to != nullptr && from.first_stamp_ns > 0 && to->first_stamp_ns > 0;
    const bool one_clock =
        both_stamped && from.one_clock && on_wall_clock(to->first_stamp_ns, to->first_recv_ns) == from.wall_stamps;
    const bool stamps = one_clock && to->first_stamp_ns > from.last_stamp_ns && from.last_stamp_ns > from.first_stamp_ns;
    const std::int64_t span_ns =
        stamps ? from.last_stamp_ns - from.first_stamp_ns : from.last_recv_ns - from.first_recv_ns;
    const std::int64_t gap_ns = stamps ? to->first_stamp_ns - from.last_stamp_ns : silent_ns;
    double rate_hz = 0.0;
    if (span >= 1 && span_ns > 0 && gap_ns > 0) {
      rate_hz = static_cast<double>(span) * 1e9 / static_cast<double>(span_ns);
      const double slots = static_cast<double>(gap_ns) * 1e-9 * rate_hz;
      // Between two samples the slots strictly inside; up to a moment, those before it.
      const double n = to != nullptr ? static_cast<double>(std::llround(slots)) - 1.0 : std::floor(slots);
      g.count = n > 0 ? static_cast<std::uint64_t>(n) : 0;
    }
    const char* by = stamps                      ? "by its stamps"
                     : !both_stamped || one_clock ? "by reception times"
                                                  : "by reception times: the stamps are not of one clock";
    char rate[96];
    std::snprintf(rate, sizeof(rate), "%.1f Hz (%s)", rate_hz, by);
    g.detail = head +
               (to != nullptr ? "; the next writer started its seq again at " + num(to->first_seq) + ", received " +
                                    seconds(silent_ns) + " later" +
                                    (stamps ? " (stamped " + seconds(gap_ns) + " later)" : std::string())
                              : "; no writer took over within " + seconds(silent_ns) + " (" + why + ")") +
               ": " + num(g.count) + " missing, estimated from the lost writer's " + rate;
  }
  if (g.count == 0) return std::nullopt;
  g.to_seq = g.from_seq + g.count - 1;
  auto& c = per_table_[g.table];
  c.missing += g.count;
  c.writer_lost_missing += g.count;
  ++c.gaps;
  return g;
}

std::optional<Gap> SequenceTracker::writer_lost(std::uint32_t table, std::uint64_t writer, std::int64_t now_ns,
                                                std::uint32_t trial) {
  const auto it = streams_.find({table, writer});
  if (it == streams_.end() || !it->second.seen || it->second.lost) return std::nullopt;
  Stream& s = it->second;
  s.lost = true;
  s.lost_ns = now_ns;
  s.lost_trial = trial;
  ++per_table_[table].writers_lost;
  // A writer that took over already (a crashed publisher restarted before its lease
  // ran out): the earliest stream that began after this one's last sample.
  Stream* to = nullptr;
  for (auto jt = streams_.lower_bound({table, 0}); jt != streams_.end() && jt->first.first == table; ++jt) {
    Stream& o = jt->second;
    if (&o == &s || !o.seen || o.took_over || o.has_floor || o.first_recv_ns <= s.last_recv_ns) continue;
    if (to == nullptr || o.first_recv_ns < to->first_recv_ns) to = &o;
  }
  if (to == nullptr) return std::nullopt;
  to->took_over = true;
  return outage(it->first, s, to, to->first_recv_ns, "");
}

void SequenceTracker::writer_matched(std::uint32_t table, std::uint64_t writer, std::int64_t now_ns) {
  const auto it = streams_.find({table, writer});
  if (it != streams_.end()) it->second.matched_ns = now_ns;
}

std::vector<Gap> SequenceTracker::close_outages(std::int64_t now_ns, const std::string& why,
                                                std::int64_t lost_since_ns) {
  std::vector<Gap> out;
  for (auto& [key, s] : streams_) {
    if (!s.lost || s.outage_recorded || s.lost_ns < lost_since_ns) continue;
    if (auto g = outage(key, s, nullptr, now_ns, why)) out.push_back(std::move(*g));
  }
  return out;
}

void SequenceTracker::restore(std::uint32_t table, std::uint64_t writer, std::uint64_t last_seq,
                              std::int64_t resumed_ns) {
  auto& s = streams_[{table, writer}];
  s.last = last_seq;
  s.restored = true;
  s.has_floor = true;
  s.floor = last_seq;
  s.dirty = false;
  s.resumed_ns = resumed_ns;
}

std::vector<SequenceTracker::StreamState> SequenceTracker::take_dirty() {
  std::vector<StreamState> out;
  for (auto& [key, s] : streams_) {
    if (!s.dirty) continue;
    out.push_back({key.first, key.second, s.last});
    s.dirty = false;
  }
  return out;
}

StreamCounts SequenceTracker::total() const {
  StreamCounts t;
  for (const auto& c : per_table_) {
    t.received += c.received;
    t.missing += c.missing;
    t.gaps += c.gaps;
    t.out_of_order += c.out_of_order;
    t.duplicates += c.duplicates;
    t.writers_lost += c.writers_lost;
    t.writer_lost_missing += c.writer_lost_missing;
    t.seq_restarts += c.seq_restarts;
  }
  return t;
}

}  // namespace avf::logger
