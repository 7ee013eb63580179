// path-server: kinesthetic teaching, the path library on disk, and the latched active
// path (paper Sec. II-A; issue 6). A thin shell around avf::path::PathServerCore
// (common/path): recording runs in the robot-state listener, which exists only while a
// recording runs (StateFeed), fitting and file I/O in the command listener (never in a
// control loop: no 1 kHz loop lives here). The messages
// are converted by avf/dds/path_msg.hpp.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>

#include "avf/core/resource_check.hpp"
#include "avf/dds/path_msg.hpp"
#include "avf/dds/command_responder.hpp"
#include "avf/dds/service.hpp"
#include "avf/dds/session_msg.hpp"
#include "avf/path/path_server_core.hpp"
#include "avf/path/tasks.hpp"

namespace avf {
namespace {

struct Params {
  std::filesystem::path library_dir = "paths";
  std::filesystem::path default_task;  // selected at start when no path is active
  bool teach_with_pedal = false;
  path::FitOptions fit;
  std::int64_t max_samples = 600'000;
  double max_lost_fraction = 0.01;

  void declare(config::Section& top) {
    top.section("path_server", "path-server", [this](config::Section& s) {
      s.path("library_dir", library_dir, "directory of the path library (created if missing)");
      s.path("default_task", default_task,
             "task file whose path is added and selected when no path is active (empty: none)");
      s.boolean("teach_with_pedal", teach_with_pedal,
                "record a demonstration while the pedal is held (besides vfctl path record)");
      s.section("fit", "fitting of demonstrations", [this](config::Section& f) {
        f.number("resample_step", fit.resample_step, {.min = 1e-5, .max = 0.05}, "m",
                 "spatial resampling step before fitting");
        f.number("smoothing_length", fit.smoothing_length, {.min = 2e-5, .max = 0.2}, "m",
                 "control-point spacing of the smoothing fit");
        f.number("table_step", fit.table_step, {.min = 1e-5, .max = 0.01}, "m",
                 "arc-length step of the lookup table");
        f.number("min_length", fit.min_length, {.min = 0.0, .max = 10.0}, "m",
                 "shorter demonstrations are refused");
        f.number("max_axis_tangent_cos", fit.max_axis_tangent_cos, {.min = 0.0, .max = 1.0, .min_exclusive = true},
                 "", "|tool axis . tangent| above this is refused (axis parallel to the motion)");
      });
      s.section("recording", "kinesthetic teaching", [this](config::Section& r) {
        r.integer("max_samples", max_samples, {.min = 100, .max = 10'000'000}, "samples",
                  "longest recording accepted");
        r.number("max_lost_fraction", max_lost_fraction, {.min = 0.0, .max = 1.0}, "",
                 "more lost robot states than this fraction refuse the recording");
      });
    });
  }

  // What the start needs of the files named (the same check for --check-config): a
  // library directory it can write (created if missing) and a default task that loads.
  std::vector<config::Issue> check_resources() const {
    std::vector<config::Issue> issues;
    if (const auto problem = config::writable_directory_problem(library_dir)) {
      issues.push_back({"path_server.library_dir", "path library: " + *problem});
    }
    if (!default_task.empty()) {
      try {
        (void)path::load_task(default_task);
      } catch (const std::exception& e) {
        issues.push_back({"path_server.default_task", e.what()});
      }
    }
    return issues;
  }

  path::PathServerOptions options() const {
    return {library_dir, default_task, teach_with_pedal, fit, static_cast<std::size_t>(max_samples), max_lost_fraction};
  }
};

// The RobotState reader, only while a recording runs: at 1 kHz it would otherwise cost
// this process a wake-up and robot-driver a send every tick for nothing (issue 17). The
// main thread creates and deletes it (never a listener thread, inside Fast DDS's
// callbacks); a listener that starts a recording asks for it and waits until robot-driver's
// writer has matched, so the recording starts with the states flowing.
class StateFeed {
 public:
  using Callback = std::function<void(const msg::RobotState&)>;
  StateFeed(dds::Participant& participant, Callback on_state)
      : participant_(participant), on_state_(std::move(on_state)) {}

  // Listener threads. open(): the reader exists and a writer has matched, or `timeout`
  // passed (false: no robot-driver; the recording then finds no states).
  bool open(std::chrono::milliseconds timeout) {
    std::unique_lock lock(m_);
    want_ = true;
    cv_.notify_all();
    return cv_.wait_for(lock, timeout, [&] { return matched_; });
  }
  void close() {
    std::lock_guard lock(m_);
    want_ = false;
    cv_.notify_all();
  }

  // The main thread: carries out open() and close(), waiting at most `timeout` for one.
  void serve(std::chrono::milliseconds timeout) {
    std::unique_lock lock(m_);
    const auto until = std::chrono::steady_clock::now() + timeout;
    // While opening, look every 5 ms for the match.
    while (std::chrono::steady_clock::now() < until) {
      if (want_ && !reader_) {
        lock.unlock();
        auto r = std::make_unique<dds::Reader<msg::RobotState>>(participant_,
                                                                [this](const msg::RobotState& s, const auto&) { on_state_(s); });
        lock.lock();
        reader_ = std::move(r);
      } else if (!want_ && reader_) {
        auto r = std::move(reader_);
        matched_ = false;
        lock.unlock();
        r.reset();
        lock.lock();
      }
      if (reader_ && !matched_ && reader_->matched_writers() > 0) {
        matched_ = true;
        cv_.notify_all();
      }
      const bool opening = reader_ && !matched_;
      cv_.wait_until(lock, opening ? std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(5)) : until,
                     [&] { return want_ != static_cast<bool>(reader_); });
    }
  }

 private:
  dds::Participant& participant_;
  Callback on_state_;
  std::mutex m_;
  std::condition_variable cv_;
  bool want_ = false, matched_ = false;
  std::unique_ptr<dds::Reader<msg::RobotState>> reader_;
};

class PathServer {
 public:
  PathServer(ServiceContext& ctx, const Params& p)
      : ctx_(ctx),
        teach_with_pedal_(p.teach_with_pedal),
        core_(p.options()),
        path_writer_(ctx.participant()),
        index_writer_(ctx.participant()) {
    for (const auto& b : core_.broken()) ctx_.diagnostic(msg::DIAG_WARN, "library_file_broken", b);
    if (const auto r = core_.add_default_task_if_idle()) {
      if (r->ok) ctx_.log().info("{}", r->message);
      else ctx_.diagnostic(msg::DIAG_ERROR, "default_task_failed", r->message);
    }
    publish_active();
    publish_index();
  }

  void on_state(const msg::RobotState& s) {
    core_.add_state(s.seq(), static_cast<double>(s.stamp_ns()) * 1e-9,
                    {s.tip_position()[0], s.tip_position()[1], s.tip_position()[2]},
                    {s.tool_axis()[0], s.tool_axis()[1], s.tool_axis()[2]});
  }

  // The feed of robot states for recordings (created after the server, which it feeds).
  void set_feed(StateFeed* feed) { feed_ = feed; }
  // After a command or pedal, and now and then: the reader only while a recording runs.
  void sync_feed() {
    if (feed_ != nullptr && !core_.recording()) feed_->close();
  }

  void on_pedal(const msg::Pedal& pedal) {
    if (pedal.pressed() && teach_with_pedal_) open_feed();
    const auto r = core_.on_pedal(pedal.pressed());
    sync_feed();
    if (!r) return;
    if (r->ok) ctx_.log().info("{}", r->message);
    else ctx_.diagnostic(msg::DIAG_WARN, "path_pedal_refused", r->message);
  }

  // The responder's listener thread: carries out one path command, answers it.
  dds::CommandResponder::Answer on_command(const msg::SessionCommand& c) {
    const auto command = dds::library_command_from_msg(c);
    if (!command) return {false, "not a path command"};  // the responder passes only path kinds
    if (c.kind() == msg::COMMAND_PATH_RECORD_START) open_feed();
    const auto r = core_.handle(*command);
    sync_feed();
    if (!r.ok) ctx_.diagnostic(msg::DIAG_WARN, "path_command_refused", r.message);
    if (r.active_changed) publish_active();
    publish_index();
    if (r.ok) ctx_.log().info("{}", r.message);
    return {r.ok, r.message};
  }

  std::string status() const { return core_.status(); }

 private:
  // Before a recording may start: the states flowing (or 2 s without robot-driver).
  void open_feed() {
    if (feed_ == nullptr || core_.recording()) return;
    if (!feed_->open(std::chrono::seconds(2))) {
      ctx_.diagnostic(msg::DIAG_WARN, "no_robot_state", "no RobotState writer within 2 s: the recording sees no states");
    }
  }

  void publish_active() {
    msg::Path m;
    std::string error;
    if (!dds::active_path_to_msg(core_.active(), m, error)) {
      ctx_.diagnostic(msg::DIAG_ERROR, "active_path_unreadable", error);
    }
    path_writer_.write(m);
  }

  void publish_index() {
    msg::PathLibraryIndex idx;
    dds::index_to_msg(core_.index(), idx);
    index_writer_.write(idx);
  }

  ServiceContext& ctx_;
  const bool teach_with_pedal_;
  StateFeed* feed_ = nullptr;
  path::PathServerCore core_;
  dds::Writer<msg::Path> path_writer_;
  dds::Writer<msg::PathLibraryIndex> index_writer_;
};

void run(ServiceContext& ctx, Params& p) {
  std::unique_ptr<PathServer> server;
  try {
    server = std::make_unique<PathServer>(ctx, p);
  } catch (const path::PathError& e) {
    throw config::ConfigError("path_server.library_dir", {{"path_server.library_dir", e.what()}});
  }
  auto& states = ctx.counter("robot_states_received");
  auto& commands = ctx.counter("commands_received");
  StateFeed feed(ctx.participant(), [&](const msg::RobotState& s) {
    states.fetch_add(1, std::memory_order_relaxed);
    server->on_state(s);
  });
  server->set_feed(&feed);
  dds::Reader<msg::Pedal> pedal_reader(ctx.participant(),
                                       [&](const msg::Pedal& m, const auto&) { server->on_pedal(m); });
  dds::CommandResponder command_responder(
      ctx.participant(), "path-server",
      {msg::COMMAND_PATH_RECORD_START, msg::COMMAND_PATH_RECORD_STOP, msg::COMMAND_PATH_SELECT,
       msg::COMMAND_PATH_DELETE, msg::COMMAND_PATH_IMPORT},
      [&](const msg::SessionCommand& c) -> std::optional<dds::CommandResponder::Answer> {
        commands.fetch_add(1);
        return server->on_command(c);
      },
      [&](const msg::SessionCommand&, const std::string& why) { ctx.diagnostic(msg::DIAG_WARN, "command_refused", why); });
  ctx.ready(server->status());
  while (ctx.wait_for_stop(std::chrono::nanoseconds(0))) {
    feed.serve(std::chrono::milliseconds(250));
    server->sync_feed();  // a recording may also end by itself (its longest length)
    ctx.set_state(msg::PROCESS_RUNNING, server->status());
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("path-server", argc, argv, avf::run);
}
