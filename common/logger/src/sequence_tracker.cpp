#include "avf/logger/sequence_tracker.hpp"

namespace avf::logger {

const char* to_string(GapReason r) { return r == GapReason::kRestart ? "restart" : "sequence"; }

SequenceTracker::Observation SequenceTracker::observe(std::uint32_t table, std::uint64_t writer, std::uint64_t seq) {
  auto& c = per_table_[table];
  auto [it, inserted] = streams_.try_emplace({table, writer});
  auto& s = it->second;
  if (s.has_floor && seq <= s.floor) {
    ++c.duplicates;
    return {std::nullopt, true};
  }
  ++c.received;
  if (inserted) {
    s.last = seq;
    s.dirty = true;
    return {};
  }
  const bool was_restored = s.restored;
  s.restored = false;
  if (seq <= s.last) {
    ++c.out_of_order;
    return {};
  }
  Observation o;
  if (seq > s.last + 1) {
    o.gap = Gap{table, writer, s.last + 1, seq - 1, seq - s.last - 1,
                was_restored ? GapReason::kRestart : GapReason::kSequence};
    c.missing += o.gap->count;
    ++c.gaps;
  }
  s.last = seq;
  s.dirty = true;
  return o;
}

void SequenceTracker::restore(std::uint32_t table, std::uint64_t writer, std::uint64_t last_seq) {
  auto& s = streams_[{table, writer}];
  s.last = last_seq;
  s.restored = true;
  s.has_floor = true;
  s.floor = last_seq;
  s.dirty = false;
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
  }
  return t;
}

}  // namespace avf::logger
