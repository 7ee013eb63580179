// path-server: kinesthetic teaching, the path library on disk, and the latched active
// path (paper Sec. II-A; issue 6). A thin shell around avf::path::{Recorder, Library,
// Path::fit}: recording runs in the robot-state listener, fitting and file I/O in the
// command listener (never in a control loop: no 1 kHz loop lives here).
#include <unistd.h>

#include <fstream>

#include "avf/dds/path_msg.hpp"
#include "avf/path/library.hpp"
#include "avf/path/recorder.hpp"
#include "avf/path/tasks.hpp"
#include "avf/service.hpp"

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
};

class PathServer {
 public:
  PathServer(ServiceContext& ctx, Params& p)
      : ctx_(ctx),
        p_(p),
        library_(p.library_dir),
        recorder_({static_cast<std::size_t>(p.max_samples), p.max_lost_fraction, 50}),
        path_writer_(ctx.participant()),
        index_writer_(ctx.participant()),
        reply_writer_(ctx.participant()) {
    for (const auto& b : library_.broken()) ctx_.diagnostic(msg::DIAG_WARN, "library_file_broken", b);
    if (library_.active().id.empty() && !p_.default_task.empty()) add_default_task();
    publish_active();
    publish_index();
  }

  void on_state(const msg::RobotState& s) {
    std::lock_guard lock(mutex_);
    if (!recorder_.recording()) return;
    recorder_.add(s.seq(), static_cast<double>(s.stamp_ns()) * 1e-9,
                  {s.tip_position()[0], s.tip_position()[1], s.tip_position()[2]},
                  {s.tool_axis()[0], s.tool_axis()[1], s.tool_axis()[2]});
  }

  void on_pedal(const msg::Pedal& pedal) {
    if (!p_.teach_with_pedal) return;
    bool recording;
    {
      std::lock_guard lock(mutex_);
      recording = recorder_.recording();
    }
    if (pedal.pressed() && !recording) start_recording("pedal demonstration");
    if (!pedal.pressed() && recording) stop_recording();
  }

  void on_command(const msg::SessionCommand& c) {
    std::string message;
    bool ok = true;
    try {
      switch (c.kind()) {
        case msg::COMMAND_PATH_RECORD_START:
          message = start_recording(c.text().size() == 0 ? "demonstration" : c.text().to_string());
          break;
        case msg::COMMAND_PATH_RECORD_STOP: message = stop_recording(); break;
        case msg::COMMAND_PATH_SELECT: message = select(c.text().to_string()); break;
        case msg::COMMAND_PATH_DELETE: {
          std::lock_guard lock(mutex_);
          library_.remove(c.text().to_string());
          message = "deleted " + c.text().to_string();
          break;
        }
        case msg::COMMAND_PATH_IMPORT: message = import(c.text().to_string()); break;
        default: return;  // not ours
      }
    } catch (const std::exception& e) {
      ok = false;
      message = e.what();
      ctx_.diagnostic(msg::DIAG_WARN, "path_command_refused", message);
    }
    publish_index();
    msg::CommandReply r;
    r.stamp_ns(wall_clock_ns());
    r.command_id(c.command_id());
    r.responder("path-server");
    r.ok(ok);
    r.message(message.substr(0, 511));
    reply_writer_.write(r);
    if (ok) ctx_.log().info("{}", message);
  }

  std::string status() {
    std::lock_guard lock(mutex_);
    if (recorder_.recording()) return "recording '" + recorder_.name() + "', " + std::to_string(recorder_.size()) + " samples";
    const auto a = library_.active();
    return a.id.empty() ? "no active path" : "active " + a.id + " v" + std::to_string(a.version);
  }

 private:
  std::string start_recording(const std::string& name) {
    std::lock_guard lock(mutex_);
    if (recorder_.recording()) throw path::PathError("already recording '" + recorder_.name() + "'");
    recorder_.start(name);
    return "recording '" + name + "'";
  }

  std::string stop_recording() {
    path::Recorder::Result r;
    {
      std::lock_guard lock(mutex_);
      if (!recorder_.recording()) throw path::PathError("not recording");
      r = recorder_.stop();  // throws with the reason (gaps, nothing recorded, too long)
    }
    const auto fitted = path::Path::fit(r.demonstration, p_.fit);  // throws with the reason
    const nlohmann::json fit{{"resample_step", p_.fit.resample_step},
                             {"smoothing_length", p_.fit.smoothing_length},
                             {"table_step", p_.fit.table_step},
                             {"lost_states", r.lost}};
    std::lock_guard lock(mutex_);
    const auto id = library_.add(fitted, r.name, &r.demonstration, fit);
    return "recorded " + id + ": " + std::to_string(r.demonstration.size()) + " samples, " +
           std::to_string(fitted.length()) + " m (select it with vfctl path select " + id + ")";
  }

  std::string select(const std::string& id) {
    {
      std::lock_guard lock(mutex_);
      if (!id.empty()) library_.load(id);  // refuses a missing or unreadable path first
      library_.select(id);
    }
    publish_active();
    return id.empty() ? "no active path" : "selected " + id + " v" + std::to_string(library_.active().version);
  }

  std::string import(const std::string& text) {
    const auto tmp = std::filesystem::temp_directory_path() / ("avf-import-" + std::to_string(::getpid()) + ".json");
    {
      std::ofstream out(tmp);
      out << text;
    }
    std::string id;
    try {
      std::lock_guard lock(mutex_);
      id = library_.import_file(tmp);
    } catch (...) {
      std::filesystem::remove(tmp);
      throw;
    }
    std::filesystem::remove(tmp);
    return "imported " + id;
  }

  void add_default_task() {
    try {
      const auto task = path::load_task(p_.default_task);
      const auto id = library_.add(task.path, task.curve_name, &task.demonstration,
                                   {{"task_file", p_.default_task.string()}});
      library_.select(id);
      ctx_.log().info("no active path: added and selected {} from {}", id, p_.default_task.string());
    } catch (const std::exception& e) {
      ctx_.diagnostic(msg::DIAG_ERROR, "default_task_failed", e.what());
    }
  }

  void publish_active() {
    std::lock_guard lock(mutex_);
    const auto a = library_.active();
    msg::Path m;
    m.stamp_ns(wall_clock_ns());
    m.version(a.version);
    if (!a.id.empty()) {
      try {
        const auto p = library_.load(a.id);
        dds::path_to_msg(p, m);
        m.path_id(a.id);
        m.name(library_.record(a.id).name.substr(0, 127));
      } catch (const std::exception& e) {
        ctx_.diagnostic(msg::DIAG_ERROR, "active_path_unreadable", e.what());
        m = msg::Path();
        m.version(a.version);
      }
    }
    path_writer_.write(m);
  }

  void publish_index() {
    std::lock_guard lock(mutex_);
    msg::PathLibraryIndex idx;
    idx.stamp_ns(wall_clock_ns());
    idx.active_id(library_.active().id);
    idx.active_version(library_.active().version);
    idx.recording(recorder_.recording());
    for (const auto& r : library_.list()) {
      if (idx.entries().size() >= 256) break;
      msg::PathEntry e;
      e.path_id(r.id);
      e.name(r.name.substr(0, 127));
      e.created(r.created);
      e.length(r.length);
      e.has_demonstration(r.has_demonstration);
      idx.entries().push_back(e);
    }
    index_writer_.write(idx);
  }

  ServiceContext& ctx_;
  Params& p_;
  std::mutex mutex_;
  path::Library library_;
  path::Recorder recorder_;
  dds::Writer<msg::Path> path_writer_;
  dds::Writer<msg::PathLibraryIndex> index_writer_;
  dds::Writer<msg::CommandReply> reply_writer_;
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
  dds::Reader<msg::RobotState> state_reader(ctx.participant(), [&](const msg::RobotState& s, const auto&) {
    states.fetch_add(1, std::memory_order_relaxed);
    server->on_state(s);
  });
  dds::Reader<msg::Pedal> pedal_reader(ctx.participant(),
                                       [&](const msg::Pedal& m, const auto&) { server->on_pedal(m); });
  dds::Reader<msg::SessionCommand> command_reader(ctx.participant(), [&](const msg::SessionCommand& c, const auto&) {
    commands.fetch_add(1);
    server->on_command(c);
  });
  ctx.ready(server->status());
  while (ctx.wait_for_stop(std::chrono::milliseconds(250))) ctx.set_state(msg::PROCESS_RUNNING, server->status());
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("path-server", argc, argv, avf::run);
}
