// A synthetic 1 kHz control stream for the logger's wiring tests: RobotState,
// FixtureCommand and FixtureState with consecutive seq, the tool tip moving along a task
// path with a known in-plane offset, in contact, with a known user force, so the trial
// metrics have analytic values (tracking error = offset; |f_h . e_n| = FN, |f_h . e_b| = FB).
//
//   avf_logger_test_publisher TASK.json --offset M [--speed M/S] [--seconds S] [--rate HZ] [--marks 1]
//                             [--topics all|robot|fixture] [--tick-base NS] [--activation HZ]
//
// --marks 1: instead of tracing, visit the task's targets in turn: 150 ms lifted 5 mm
// above the plane, then 200 ms pressed (2 N) at the target centre moved `offset` across the
// path in the plane (Task 2's marks; the binormal error is offset * |P e_b|).
//
// --topics robot: RobotState only (as robot-driver); fixture: FixtureCommand and
// FixtureState only (as fixture-controller); all (default): the three.
// --tick-base NS: the first seq is the tick of the wall clock (CLOCK_REALTIME - NS, in
// periods) at start instead of 0, so that two processes started with the same NS share
// the tick numbering, and a restarted one continues it (a restarted fixture-controller
// answers the driver's current tick): the logger's publisher-restart test.
// --activation HZ: also an Activation stream at HZ with its own seq from 0 (as
// intent-estimator: a restarted publisher counts from 0 again).
//
// Runs until SIGTERM/SIGINT (or S seconds); sleeps to absolute deadlines. Prints
// "published N" (samples per topic) on exit.
#include <signal.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "avf/dds/participant.hpp"
#include "avf/path/tasks.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
constexpr double kForceN = 0.8;  // along e_n [N]
constexpr double kForceB = 0.3;  // along e_b [N]
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: avf_logger_test_publisher TASK.json --offset M [--speed M/S] [--seconds S] [--rate HZ]\n";
    return 2;
  }
  double offset = 1e-3, speed = 0.02, seconds = 0, rate = 1000, activation_hz = 0;
  bool marks = false;
  std::string topics = "all";
  long long tick_base = -1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const double v = std::atof(argv[i + 1]);
    if (a == "--topics") {
      topics = argv[i + 1];
      if (topics != "all" && topics != "robot" && topics != "fixture") {
        std::cerr << "--topics must be all, robot or fixture\n";
        return 2;
      }
    } else if (a == "--tick-base") tick_base = std::atoll(argv[i + 1]);
    else if (a == "--activation") activation_hz = v;
    else if (a == "--offset") offset = v;
    else if (a == "--speed") speed = v;
    else if (a == "--seconds") seconds = v;
    else if (a == "--rate") rate = v;
    else if (a == "--marks") marks = v != 0;
    else { std::cerr << "unknown option " << a << "\n"; return 2; }
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  const auto task = avf::path::load_task(argv[1]);
  const auto& path = task.path;
  const Eigen::Vector3d n = task.plane.normal;

  const char* dom = std::getenv("AVF_DOMAIN_ID");
  avf::dds::ParticipantOptions o;
  o.domain_id = dom ? std::atoi(dom) : 0;
  o.name = "logger-test-publisher";
  avf::dds::Participant participant(o);
  std::optional<avf::dds::Writer<avf::msg::RobotState>> rs_writer;
  std::optional<avf::dds::Writer<avf::msg::FixtureCommand>> cmd_writer;
  std::optional<avf::dds::Writer<avf::msg::FixtureState>> fs_writer;
  std::optional<avf::dds::Writer<avf::msg::Activation>> act_writer;
  if (topics != "fixture") rs_writer.emplace(participant);
  if (topics != "robot") {
    cmd_writer.emplace(participant);
    fs_writer.emplace(participant);
  }
  if (activation_hz > 0) act_writer.emplace(participant);
  avf::msg::RobotState rs;
  avf::msg::FixtureCommand cmd;
  avf::msg::FixtureState fs;
  avf::msg::Activation act;
  std::uint64_t act_seq = 0;
  rs.enabled(true);
  rs.mode(avf::msg::ROBOT_MODE_ACTIVE);
  rs.in_contact(true);

  const auto period_ns = static_cast<std::int64_t>(1e9 / rate);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::uint64_t seq = 0;
  if (tick_base >= 0) {
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    const long long ns = static_cast<long long>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
    seq = static_cast<std::uint64_t>((ns - tick_base) / period_ns);
  }
  const std::uint64_t first_seq = seq;
  const auto act_every = activation_hz > 0 ? static_cast<std::uint64_t>(std::llround(rate / activation_hz)) : 0;
  avf::path::Frame f;
  const std::uint64_t limit = seconds > 0 ? first_seq + static_cast<std::uint64_t>(seconds * rate) : ~0ull;
  while (!g_stop.load() && seq < limit) {
    const double t = static_cast<double>(seq) / rate;
    // Back and forth along the open path, away from its ends.
    const double span = path.length() * 0.8;
    double u = std::fmod(speed * t, 2 * span);
    if (u > span) u = 2 * span - u;
    double s = path.length() * 0.1 + u;
    bool contact = true;
    double lift = 0;
    if (marks && !task.targets.empty()) {
      // 350 ms per target: 150 ms lifted, 200 ms pressed.
      const auto k = static_cast<std::size_t>(t / 0.35);
      s = task.targets[k % task.targets.size()].s;
      contact = std::fmod(t, 0.35) >= 0.15;
      lift = contact ? 0.0 : 5e-3;
    }
    path.evaluate(s, f);
    const Eigen::Vector3d e_b = f.e_t.cross(f.e_n);
    // In-plane direction across the path: the binormal with its plane-normal part removed.
    const Eigen::Vector3d across = (e_b - n * n.dot(e_b)).normalized();
    const Eigen::Vector3d tip = f.position + offset * across + lift * n;
    rs.in_contact(contact);
    rs.contact_force(contact ? 2.0 : 0.0);  // pressed firmly enough to mark (1 N)
    const Eigen::Vector3d force = kForceN * f.e_n + kForceB * e_b;
    const auto stamp = static_cast<std::int64_t>(seq) * period_ns;
    rs.stamp_ns(stamp);
    rs.seq(seq);
    rs.tip_position({tip.x(), tip.y(), tip.z()});
    rs.tool_axis({f.e_n.x(), f.e_n.y(), f.e_n.z()});
    rs.f_h({force.x(), force.y(), force.z()});
    if (rs_writer) rs_writer->write(rs);
    cmd.stamp_ns(stamp);
    cmd.seq(seq);
    cmd.engaged(true);
    if (cmd_writer) cmd_writer->write(cmd);
    fs.stamp_ns(stamp);
    fs.seq(seq);
    fs.s(s);
    fs.x_d({f.position.x(), f.position.y(), f.position.z()});
    if (fs_writer) fs_writer->write(fs);
    if (act_writer && (seq - first_seq) % act_every == 0) {
      act.stamp_ns(stamp);
      act.seq(act_seq++);
      act.gamma(0.5);
      act_writer->write(act);
    }
    ++seq;
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  std::cout << "published " << seq - first_seq << std::endl;
  return 0;
}
