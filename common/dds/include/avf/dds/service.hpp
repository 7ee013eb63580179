// The shell every service runs in: command line, configuration, logging, the DDS
// participant, the 1 Hz heartbeat, the systemd watchdog, and clean shutdown on
// SIGINT/SIGTERM.
//
//   int main(int argc, char** argv) {
//     return avf::run_service<MyParams>("my-service", argc, argv,
//         [](avf::ServiceContext& ctx, MyParams& p) { ...; ctx.ready(); while (ctx.wait_for_stop(100ms)) {...} });
//   }
//
// Exit codes: 0 clean stop, 1 runtime failure, 2 bad command line or configuration
// (also what the configuration names: a QoS profiles file or profile, and whatever the
// service's check_resources() finds, e.g. robot-driver's URDF).
#pragma once

#include <atomic>
#include <chrono>
#include <concepts>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "avf/core/config.hpp"
#include "avf/dds/participant.hpp"
#include "avf/core/periodic_loop.hpp"

namespace avf {

// Keys every service shares: dds.*, log.*, heartbeat.*.
struct CommonParams {
  std::int64_t domain_id = 0;
  std::filesystem::path profiles_file;
  std::string participant_profile = "avf_participant";
  // dds.security: DDS Security with the lab's certificates (docs/security.md). The
  // identity defaults to the service's name; AVF_SECURITY_DIR switches it on with that
  // directory (it can switch security on, never off).
  std::string peers;             // dds.peers: comma-separated IPv4 addresses
  std::string discovery_server;  // dds.discovery_server: IP:PORT;IP:PORT
  bool security_enabled = false;
  std::filesystem::path security_dir;
  std::string security_identity;
  std::string log_level = "info";
  double heartbeat_period_s = 1.0;
  void declare(config::Section& top);
};

// The participant's security options from the dds.security keys (after the environment).
dds::SecurityOptions security_options(const CommonParams& common);
// The participant's options from every dds.* key, for the service `name`.
dds::ParticipantOptions participant_options(const std::string& name, const CommonParams& common);

class ServiceContext {
 public:
  ServiceContext(std::string name, const CommonParams& common);
  ~ServiceContext();
  ServiceContext(const ServiceContext&) = delete;
  ServiceContext& operator=(const ServiceContext&) = delete;

  const std::string& name() const { return name_; }
  dds::Participant& participant() { return *participant_; }
  spdlog::logger& log() { return *log_; }

  // Call once the service is configured and active: state RUNNING, systemd READY=1.
  void ready(const std::string& status = "running", msg::ProcessState state = msg::PROCESS_RUNNING);
  // Thread-safe; shown in the heartbeat and by `vfctl status`.
  void set_state(msg::ProcessState state, const std::string& status);

  // A named counter reported in every heartbeat. Register before ready(); the returned
  // reference stays valid for the context's life and is safe to bump from any thread.
  std::atomic<std::int64_t>& counter(const std::string& name);

  // The main periodic loop, whose statistics go into the heartbeat.
  void attach_loop(PeriodicLoop* loop) { loop_.store(loop); }

  // Marks the main loop alive; the systemd watchdog is fed only while it is.
  void alive() { alive_.store(true, std::memory_order_relaxed); }

  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }
  // Sleeps up to `timeout`; returns false once a stop was requested. Marks alive.
  bool wait_for_stop(std::chrono::nanoseconds timeout);
  void request_stop();

  // Publishes a diagnostic event (and logs it). Not for the 1 kHz path.
  void diagnostic(msg::DiagnosticLevel level, const std::string& code, const std::string& message);

 private:
  void heartbeat_loop();
  void publish_heartbeat();

  std::string name_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::Heartbeat>> heartbeat_writer_;
  std::unique_ptr<dds::Writer<msg::Diagnostic>> diagnostic_writer_;
  msg::Heartbeat heartbeat_;
  msg::Diagnostic diagnostic_msg_;
  std::mutex diagnostic_mutex_;

  std::mutex state_mutex_;
  msg::ProcessState state_ = msg::PROCESS_STARTING;
  std::string status_ = "starting";

  std::mutex counters_mutex_;
  std::deque<std::pair<std::string, std::atomic<std::int64_t>>> counters_;

  std::atomic<PeriodicLoop*> loop_{nullptr};
  std::atomic<bool> alive_{true};
  std::atomic<bool> stop_{false};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;

  std::chrono::nanoseconds heartbeat_period_;
  std::int64_t started_ns_;
  std::thread heartbeat_thread_;
};

namespace detail {
// What the configuration names, checked after binding: issues with full key paths.
using ResourceCheck = std::function<std::vector<config::Issue>()>;

// Runs the whole lifecycle; `declare` declares the service's own keys on the top
// section, `check_resources` (may be empty) checks what they name, `body` runs until a
// stop is requested.
int run_service(const std::string& name, int argc, char** argv,
                const std::function<void(config::Section&)>& declare, const ResourceCheck& check_resources,
                const std::function<void(ServiceContext&)>& body);
}  // namespace detail

// Params: default-constructible, with `void declare(config::Section& top)`, and optionally
// `std::vector<config::Issue> check_resources() const`: the checks of the files,
// directories and models the configuration names that the start needs (each issue on its
// full key, e.g. "robot_driver.model.urdf"). run_service runs them, and its own of the QoS
// profiles (dds.*), after binding and before both `--check-config`'s answer and the body,
// so the check and the real start refuse the same things, with the same message and exit 2.
template <class Params>
int run_service(const std::string& name, int argc, char** argv,
                const std::function<void(ServiceContext&, Params&)>& body) {
  Params params;
  detail::ResourceCheck check;
  if constexpr (requires(const Params& p) {
                  { p.check_resources() } -> std::convertible_to<std::vector<config::Issue>>;
                }) {
    check = [&params] { return params.check_resources(); };
  }
  return detail::run_service(
      name, argc, argv, [&params](config::Section& top) { params.declare(top); }, check,
      [&](ServiceContext& ctx) { body(ctx, params); });
}

}  // namespace avf
