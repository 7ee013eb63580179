// A scripted robot-driver for sim-operator alone: the simulation's clock, nothing else.
// Publishes RobotState(k) (stamp k * 1 ms, the tool at rest at a fixed point) and waits for
// sim-operator's HandWrench(k) before k + 1, repeating state k every 10 ms until it comes:
// simulated time moves only while sim-operator answers, and stands still while the process
// is stopped (SIGSTOP) or no sim-operator runs. Used by emg_calibration_prompt_test.sh,
// where the EMG stream (myo-bridge on the sim clock) follows sim-operator's muscle drive.
//
// usage: robot_state_clock [--timeout S]   (AVF_DOMAIN_ID, FASTDDS_DEFAULT_PROFILES_FILE)
// Runs until SIGTERM / SIGINT or S seconds of wall clock (default 600); prints the ticks.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <string>

#include "avf/dds/participant.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  namespace dds = avf::dds;
  namespace msg = avf::msg;
  double timeout_s = 600;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--timeout" && i + 1 < argc) {
      timeout_s = std::strtod(argv[++i], nullptr);
    } else {
      std::cerr << "robot_state_clock: unknown argument " << a << " (usage: robot_state_clock [--timeout S])\n";
      return 2;
    }
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  const char* domain_env = std::getenv("AVF_DOMAIN_ID");
  dds::ParticipantOptions po;
  po.domain_id = domain_env ? std::atoi(domain_env) : 0;
  po.name = "robot-state-clock";
  dds::Participant participant(po);
  dds::Writer<msg::RobotState> state_writer(participant);
  std::mutex mutex;
  std::condition_variable answered_cv;
  std::uint64_t answered = 0;  // 1 + the newest HandWrench seq
  dds::Reader<msg::HandWrench> wrench_reader(participant, [&](const msg::HandWrench& w, const auto&) {
    std::lock_guard lock(mutex);
    if (w.seq() + 1 > answered) answered = w.seq() + 1;
    answered_cv.notify_all();
  });

  msg::RobotState state;
  state.tip_position({0.5, 0.0, 0.1});
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::uint64_t k = 0;
  while (!g_stop.load() && std::chrono::steady_clock::now() < end) {
    state.seq(k);
    state.stamp_ns(static_cast<std::int64_t>(k) * 1'000'000);
    state_writer.write(state);
    // Lockstep: the next tick once this one is answered; else this state again in 10 ms.
    std::unique_lock lock(mutex);
    if (answered_cv.wait_for(lock, std::chrono::milliseconds(10), [&] { return answered > k; })) ++k;
  }
  std::cout << "ticks " << k << "\n";
  return 0;
}
