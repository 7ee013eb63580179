// fixture-controller end to end over DDS: a scripted robot-state stream in, fixture
// commands out with matching sequence numbers and the forces the paper's law gives.
// Run by fixture_controller_e2e.sh, which starts the real avf-fixture-controller.
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>
#include <thread>

#include "../support/driver_peer.hpp"
#include "avf/dds/participant.hpp"

using namespace std::chrono_literals;

namespace {

int failures = 0;
void check(bool ok, const std::string& what) {
  std::cout << (ok ? "ok: " : "FAIL: ") << what << std::endl;
  if (!ok) ++failures;
}

}  // namespace

int main() {
  namespace dds = avf::dds;
  namespace msg = avf::msg;
  const char* domain_env = std::getenv("AVF_DOMAIN_ID");
  dds::ParticipantOptions po;
  po.domain_id = domain_env ? std::atoi(domain_env) : 0;
  po.name = "fixture-e2e";
  dds::Participant participant(po);

  std::mutex m;
  std::condition_variable cv;
  std::map<std::uint64_t, msg::FixtureCommand> commands;
  std::uint32_t telemetry_path_version = 0;
  dds::Reader<msg::FixtureCommand> command_reader(participant, [&](const msg::FixtureCommand& c, const auto&) {
    std::lock_guard lock(m);
    commands[c.seq()] = c;
    cv.notify_all();
  });
  dds::Reader<msg::FixtureState> state_reader(participant, [&](const msg::FixtureState& s, const auto&) {
    std::lock_guard lock(m);
    telemetry_path_version = s.path_version();
  });
  // The answers to live parameter requests, by request id (the force checks below show
  // what was applied).
  std::map<std::uint64_t, msg::CommandReply> replies;
  dds::Reader<msg::CommandReply> reply_reader(participant, [&](const msg::CommandReply& r, const auto&) {
    std::lock_guard lock(m);
    replies.emplace(r.command_id(), r);
    cv.notify_all();
  });
  // This program plays robot-driver: its force budget (latched), as the driver publishes it.
  dds::Writer<msg::ForceBudget> budget_writer(participant);
  budget_writer.write(avf::test::driver_force_budget());
  dds::Writer<msg::RobotState> state_writer(participant);
  dds::Writer<msg::Path> path_writer(participant);
  // A straight path along +x; tool axis +z: e_n = z, e_b = x * z = -y.
  const msg::Path path_msg = avf::test::straight_path_msg("line", 1);

  for (int i = 0; i < 500 && state_writer.matched_readers() == 0; ++i) std::this_thread::sleep_for(20ms);
  check(state_writer.matched_readers() > 0, "fixture-controller subscribes to robot states");
  path_writer.write(path_msg);

  msg::RobotState st;
  st.enabled(true);
  std::uint64_t seq = 0;
  std::int64_t stamp = 0;
  auto send = [&](double x, double y, double z, bool enabled = true) {
    st.seq(seq++);
    stamp += 1'000'000;
    st.stamp_ns(stamp);
    st.tip_position({x, y, z});
    st.tip_velocity({0, 0, 0});
    st.enabled(enabled);
    state_writer.write(st);
    // Paced: the next state goes out once this one is answered (or after 50 ms), so the
    // answered fraction below measures lost samples, not how far a loaded machine lets
    // the controller fall behind a free-running 1 kHz publisher (a speed figure, not
    // what this wiring test checks).
    std::unique_lock lock(m);
    cv.wait_for(lock, 50ms, [&] { return commands.count(seq - 1) > 0; });
  };
  // Until the controller has the path, it answers with zero force and path_version 0.
  for (int i = 0; i < 3000; ++i) {
    send(0.05, 0, 0);
    std::lock_guard lock(m);
    if (telemetry_path_version == 1) break;
  }
  check(telemetry_path_version == 1, "the latched path reaches the controller");

  // The loop above engaged on the path; release the enable so the next state engages afresh.
  for (int i = 0; i < 20; ++i) send(0.05, -0.0025, 0, false);
  const std::uint64_t a0 = seq;
  for (int i = 0; i < 200; ++i) send(0.05, -0.0025, 0);  // engage 1 mm outside: corridor widens, no force
  const std::uint64_t b0 = seq;
  for (int i = 0; i < 300; ++i) send(0.05, -0.0035, 0);  // 1 mm beyond the widened boundary
  // Live parameters: revision 2 doubles k_b (3.0 N expected); the invalid ones after it
  // must be refused, keeping it.
  dds::Writer<msg::FixtureParameters> params_writer(participant);
  msg::FixtureParameters live;
  {
    std::mutex pm;
    std::condition_variable pcv;
    bool have = false;
    dds::Reader<msg::FixtureParameters> params_reader(participant, [&](const msg::FixtureParameters& p, const auto&) {
      std::lock_guard l(pm);
      if (!have) { live = p; have = true; pcv.notify_all(); }
    });
    std::unique_lock l(pm);
    pcv.wait_for(l, 5s, [&] { return have; });
    check(have && live.revision() == 1 && live.k_b() == 1500.0, "the controller latches its parameters (revision 1, k_b 1500)");
  }
  // Every request is answered (issue 15, item 2): sent, then re-sent with the same
  // request id until its reply arrives, as vfctl does.
  std::uint64_t next_request = 1000;
  auto request = [&](msg::FixtureParameters set) -> std::string {
    set.request_id(++next_request);
    set.requester("fixture-e2e");
    for (int attempt = 0; attempt < 12; ++attempt) {
      params_writer.write(set);
      std::unique_lock lock(m);
      if (cv.wait_for(lock, 250ms, [&] { return replies.count(set.request_id()) > 0; })) {
        const auto& r = replies.at(set.request_id());
        return std::string(r.ok() ? "ok: " : "refused: ") + r.message().to_string();
      }
    }
    return "no reply";
  };
  auto expect_reply = [&](const std::string& got, const std::string& want, const std::string& what) {
    check(got == want, what + " (reply '" + got + "')");
  };
  live.revision(2);
  live.k_b(3000.0);
  expect_reply(request(live), "ok: revision 2 applied", "live k_b 3000 is applied and acknowledged");
  for (int i = 0; i < 300; ++i) send(0.05, -0.0035, 0);
  const std::uint64_t p0 = seq;
  live.revision(3);
  live.k_b(-1.0);
  expect_reply(request(live), "refused: revision 3 refused, keeping revision 2: k_b: value -1 is out of range (0, inf)",
               "a negative stiffness is refused with the key and the reason");
  for (int i = 0; i < 100; ++i) send(0.05, -0.0035, 0);
  // Live sets are held to the configuration's bounds (issue 14, defect 5) and to the
  // robot's force budget (issue 15, item 1): the sequence that drove the robot into FAULT
  // (f_max 45 N with k 1e9, then f_max 100 N) is refused, and the restore that follows
  // is applied and acknowledged.
  live.revision(4);
  live.f_max(45.0);
  live.k_b(1e9);
  expect_reply(request(live),
               "refused: revision 4 refused, keeping revision 2: f_ve_max (field f_max): value 45 is out of range "
               "(0, 20]",
               "f_max 45 N with k_b 1e9 is refused (the file's bound first)");
  live.revision(5);
  live.f_max(100.0);
  expect_reply(request(live),
               "refused: revision 5 refused, keeping revision 2: f_ve_max (field f_max): value 100 is out of range "
               "(0, 20]",
               "f_max 100 N is refused with the key and the reason");
  live.revision(6);
  live.f_max(20.0);
  expect_reply(request(live),
               "refused: revision 6 refused, keeping revision 2: k_b: value 1e+09 N/m exceeds robot-driver's stable "
               "stiffness 40000 N/m; k_b: value 1e+09 N/m needs d_b >= 2e+06 N*s/m at a 1 ms period (k T <= 0.5 d), "
               "d_b is 15",
               "k_b 1e9 within the force limit is refused by the budget's stiffness bound");
  live.revision(7);
  live.f_max(10.0);
  live.k_b(1e9);
  live.delta_bar_b(1.0);
  expect_reply(request(live).substr(0, 40), "refused: revision 7 refused, keeping rev",
               "a 1 m corridor is refused");
  // The restore is applied; the same revision again is from the past.
  live.revision(8);
  live.k_b(3000.0);
  live.delta_bar_b(0.0015);
  expect_reply(request(live), "ok: revision 8 applied", "the restore after the refusals is applied and acknowledged");
  live.revision(8);
  expect_reply(request(live), "refused: revision 8 is not newer than revision 8 in force, keeping revision 8 (ask "
                              "with a revision above 8)",
               "a revision that is not newer is refused with its reason");
  // The revision cannot wrap: the largest is refused, and later updates still apply.
  live.revision(4294967295u);
  check(request(live).rfind("refused: revision 4294967295 is the last one", 0) == 0,
        "revision 4294967295 is refused, the counter never wraps");
  for (int i = 0; i < 100; ++i) send(0.05, -0.0035, 0);
  const std::uint64_t c0 = seq;
  for (int i = 0; i < 50; ++i) send(std::nan(""), 0, 0);  // invalid state
  const std::uint64_t d0 = seq;
  for (int i = 0; i < 50; ++i) send(0.05, -0.01, 0, false);  // operator enable released
  const std::uint64_t end = seq;

  {
    std::unique_lock lock(m);
    cv.wait_for(lock, 3s, [&] { return commands.count(end - 1) > 0; });
  }
  std::lock_guard lock(m);
  std::size_t answered = 0, mismatched = 0;
  for (std::uint64_t q = a0; q < end; ++q) {
    auto it = commands.find(q);
    if (it == commands.end()) continue;
    ++answered;
    if (it->second.stamp_ns() != static_cast<std::int64_t>((q + 1) * 1'000'000)) ++mismatched;
  }
  const double ratio = static_cast<double>(answered) / static_cast<double>(end - a0);
  std::cout << "answered " << answered << " of " << end - a0 << " states (" << 100 * ratio << " %)\n";
  check(ratio >= 0.98, "at least 98% of the robot states answered (best-effort QoS)");
  check(mismatched == 0, "every command echoes the seq and stamp of the state it answers");

  auto force_at = [&](std::uint64_t q) -> const msg::FixtureCommand* {
    auto it = commands.find(q);
    return it == commands.end() ? nullptr : &it->second;
  };
  double worst_a = 0;
  for (std::uint64_t q = a0; q < b0; ++q) {
    if (auto* c = force_at(q)) worst_a = std::max(worst_a, std::hypot(c->f_ve()[0], c->f_ve()[1], c->f_ve()[2]));
  }
  check(worst_a < 1e-9, "engaging outside the corridor gives no force (max " + std::to_string(worst_a) + " N)");
  // Phase B after the rate limit settled: the spring pulls back along -e_b = +y with
  // k_b * 1 mm (configured k_b = 1500 N/m) = 1.5 N.
  std::size_t good_b = 0, seen_b = 0;
  for (std::uint64_t q = b0 + 50; q < b0 + 300; ++q) {
    if (auto* c = force_at(q)) {
      ++seen_b;
      good_b += std::abs(c->f_ve()[1] - 1.5) < 1e-6 && std::abs(c->f_ve()[0]) < 1e-9 &&
                std::abs(c->f_ve()[2]) < 1e-9 && c->engaged() && c->path_version() == 1;
    }
  }
  check(seen_b > 0 && good_b == seen_b, "1 mm beyond the corridor: f_ve = (0, 1.5, 0) N, engaged (" +
                                            std::to_string(good_b) + "/" + std::to_string(seen_b) + ")");
  std::size_t good_p = 0, seen_p = 0;
  for (std::uint64_t q = p0 - 50; q < c0; ++q) {
    if (auto* c = force_at(q)) { ++seen_p; good_p += std::abs(c->f_ve()[1] - 3.0) < 1e-6; }
  }
  check(seen_p > 0 && good_p == seen_p, "live k_b = 3000 applied (f = 3.0 N) and every refused revision left it in force (" +
                                            std::to_string(good_p) + "/" + std::to_string(seen_p) + ")");
  std::size_t zero_c = 0, seen_c = 0;
  for (std::uint64_t q = c0; q < d0; ++q) {
    if (auto* c = force_at(q)) { ++seen_c; zero_c += c->f_ve()[1] == 0.0 && !c->engaged(); }
  }
  check(seen_c > 0 && zero_c == seen_c, "a non-finite state is answered with zero force");
  std::size_t zero_d = 0, seen_d = 0;
  for (std::uint64_t q = d0 + 20; q < end; ++q) {
    if (auto* c = force_at(q)) { ++seen_d; zero_d += std::abs(c->f_ve()[1]) < 1e-12 && !c->engaged(); }
  }
  check(seen_d > 0 && zero_d == seen_d, "operator enable released: no force");
  std::cout << (failures == 0 ? 1 : 0) << " passed, " << (failures == 0 ? 0 : 1) << " failed\n";
  return failures == 0 ? 0 : 1;
}
