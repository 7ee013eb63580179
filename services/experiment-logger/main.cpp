// experiment-logger: records every topic of the system (topics.hpp kAll) into one SQLite
// database per session, drives sessions and trials from SessionCommand, publishes the
// latched SessionState and computes the trial metrics when a trial ends (issue 7).
// A thin shell around avf::logger::SessionLogger (common/logger): the DDS listeners only
// flatten a sample into a Row (avf/dds/msg_rows.hpp) and push it onto the logger's
// bounded queue; commands are handed to the main thread, which calls the core
// (avf/logger/session_control.hpp) and answers with a CommandReply.
// docs/logger.md describes the database, the batching and the restart behaviour.
#include <deque>
#include <optional>

#include "avf/core/resource_check.hpp"
#include "avf/dds/log_reader.hpp"
#include "avf/dds/msg_rows.hpp"
#include "avf/dds/command_responder.hpp"
#include "avf/dds/service.hpp"
#include "avf/dds/session_msg.hpp"
#include "avf/logger/session_control.hpp"
#include "avf/logger/trial_reference.hpp"

namespace avf {
namespace {

namespace fdds = eprosima::fastdds::dds;

struct Params {
  std::filesystem::path database_dir = "../var/sessions";
  std::filesystem::path tasks_dir = "tasks";
  std::int64_t queue_capacity = 200'000;
  std::int64_t batch_rows = 2'000;
  double batch_period_s = 0.1;
  std::int64_t control_history_depth = 1'000;
  bool auto_open_session = true;
  std::string reference = "path_topic";
  logger::MetricsOptions metrics;

  void declare(config::Section& top) {
    top.section("logger", "experiment-logger", [this](config::Section& s) {
      s.path("database_dir", database_dir,
             "directory of the session databases and of current_session.json (created if missing)");
      s.path("tasks_dir", tasks_dir, "directory of the task files task1.json .. task3.json (targets, drawing plane)");
      s.integer("queue_capacity", queue_capacity, {.min = 1000, .max = 10'000'000}, "rows",
                "rows the listener-to-writer queue holds; a full queue drops rows and counts them");
      s.integer("batch_rows", batch_rows, {.min = 1, .max = 1'000'000}, "rows",
                "a batch is committed as soon as this many rows wait");
      s.number("batch_period_s", batch_period_s, {.min = 0.001, .max = 10.0}, "s",
               "a batch is committed at least this often");
      s.integer("control_history_depth", control_history_depth, {.min = 1, .max = 100'000}, "samples",
                "reader history depth on the control topics (their profile keeps 1): absorbs listener stalls");
      s.boolean("auto_open_session", auto_open_session,
                "a trial start without an open session opens one with a generated id");
      s.section("metrics", "trial metrics (docs/logger.md)", [this](config::Section& m) {
        m.string("reference", reference,
                 "reference path: the Path topic's (task file if none received) or always the task file's",
                 {"path_topic", "task_file"});
        m.number("mark_capture_radius", metrics.mark_capture_radius, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "m",
                 "a press within this of a target centre (in the plane) is a mark");
        m.number("mark_window_s", metrics.mark_window_s, {.min = 0.0, .max = 10.0, .min_exclusive = true}, "s",
                 "mark position: mean tip position over this first part of the contact");
        m.number("contact_debounce_s", metrics.contact_debounce_s, {.min = 0.0, .max = 1.0}, "s",
                 "contact breaks shorter than this do not end a contact episode");
        m.number("mark_press_force", metrics.mark_press_force, {.min = 0.0, .max = 50.0}, "N",
                 "a contact episode is a mark once its contact force reaches this (0: every contact)");
      });
      s.require(batch_rows <= queue_capacity, "batch_rows", "must not exceed queue_capacity (" +
                                                               std::to_string(queue_capacity) + ")");
    });
  }

  // The session directory must be writable (created if missing). The task files are
  // not checked here: the logger records without them, and reads them again at each
  // trial's metrics (a file fixed later is used then).
  std::vector<config::Issue> check_resources() const {
    std::vector<config::Issue> issues;
    if (const auto problem = config::writable_directory_problem(database_dir)) {
      issues.push_back({"logger.database_dir", "session directory: " + *problem});
    }
    return issues;
  }

  logger::LoggerOptions options(ServiceContext& ctx) const {
    logger::LoggerOptions o;
    o.database_dir = database_dir;
    o.queue_capacity = static_cast<std::size_t>(queue_capacity);
    o.batch_rows = static_cast<std::size_t>(batch_rows);
    o.batch_period_s = batch_period_s;
    o.auto_open_session = auto_open_session;
    o.metrics = metrics;
    o.warn = [&ctx](const std::string& code, const std::string& message) { ctx.diagnostic(msg::DIAG_WARN, code, message); };
    return o;
  }
};

std::unique_ptr<logger::SessionLogger> open_core(ServiceContext& ctx, const Params& p) try {
  return std::make_unique<logger::SessionLogger>(p.options(ctx), dds::all_schemas());
} catch (const std::invalid_argument& e) {
  throw config::ConfigError("logger", {{"logger", e.what()}});
} catch (const std::runtime_error& e) {
  throw config::ConfigError("logger.database_dir", {{"logger.database_dir", e.what()}});
}

class ExperimentLogger {
 public:
  ExperimentLogger(ServiceContext& ctx, const Params& p)
      : ctx_(ctx), core_(open_core(ctx, p)),
        references_(p.tasks_dir, logger::reference_source_from_string(p.reference)),
        state_writer_(ctx.participant()),
        responder_(
            ctx.participant(), "experiment-logger",
            {msg::COMMAND_SESSION_START, msg::COMMAND_SESSION_STOP, msg::COMMAND_TRIAL_START, msg::COMMAND_TRIAL_STOP},
            [this](const msg::SessionCommand& c) { return on_command(c); },
            [this](const msg::SessionCommand&, const std::string& why) {
              ctx_.diagnostic(msg::DIAG_WARN, "command_refused", why);
            },
            {.answer_unowned = true}) {
    if (!core_->resume_note().empty()) ctx_.diagnostic(msg::DIAG_WARN, "logger_resumed", core_->resume_note());
    publish_state();
  }

  // DDS listener threads: a writer matched or lost (a publisher's outage, docs/logger.md),
  // or one that offers less durability than the reader asks (not recorded: say so).
  void on_writer(std::uint32_t table, std::uint64_t writer, bool matched, bool incompatible) {
    if (!incompatible) {
      core_->writer_event(table, writer, matched);
      return;
    }
    const auto& t = core_->tables()[table];
    ctx_.diagnostic(msg::DIAG_WARN, "logger_qos_incompatible",
                    "a writer of " + t.topic + " offers a QoS the logger's reader cannot match (QoS policy id " +
                    std::to_string(writer) + (writer == 2 ? ": durability, the logger asks TRANSIENT_LOCAL" : "") +
                    "): its samples are not recorded in table " + t.name +
                    "; publish with the shipped profiles file configs/qos/avf_qos.xml");
  }
  // Topics with a seq ask for the writers' history (a restart loses less; the sequence
  // numbers drop what the database already holds).
  bool durable(std::uint32_t table) const { return core_->tables()[table].seq_column >= 0; }

  // DDS listener threads: every sample becomes a row of its topic's table.
  template <class T>
  void on_sample(std::uint32_t table, const T& sample, const fdds::SampleInfo& info) {
    core_->push(dds::to_row(sample, table, core_->tables()[table].columns.size(), info));
    if constexpr (std::is_same_v<T, msg::RobotState>) fault_.observe(sample.mode() == msg::ROBOT_MODE_FAULT, sample.seq());
    if constexpr (std::is_same_v<T, msg::Path>) {
      std::lock_guard lock(path_mutex_);
      path_msg_ = sample;
    }
  }

  // Main thread: commands, status, counters.
  void poll() {
    std::deque<Pending> pending;
    {
      std::lock_guard lock(commands_mutex_);
      pending.swap(commands_);
    }
    for (const auto& c : pending) handle(c);
    if (std::uint64_t tick = 0; fault_.take_entry(tick)) {
      if (const auto r = logger::abort_trial_for_fault(*core_, tick, reference())) {
        ctx_.diagnostic(r->ok ? msg::DIAG_WARN : msg::DIAG_ERROR, "trial_aborted", r->message);
        publish_state();
      }
    }
    for (const auto& [name, value] : logger::counters(core_->stats(), core_->tables(), core_->current_trial())) {
      ctx_.counter(name).store(static_cast<std::int64_t>(value), std::memory_order_relaxed);
    }
    ctx_.counter("commands").store(commands_handled_, std::memory_order_relaxed);
  }

  std::string status() const { return logger::status_line(core_->status(), core_->stats()); }

  // The responder's listener thread: a session or trial command, carried out by poll().
  std::optional<dds::CommandResponder::Answer> on_command(const msg::SessionCommand& sample) {
    auto c = dds::logger_command_from_msg(sample);
    if (!c) return dds::CommandResponder::Answer{false, "not a session or trial command"};
    std::lock_guard lock(commands_mutex_);
    commands_.push_back({sample.command_id(), std::move(*c)});
    return std::nullopt;
  }

 private:
  struct Pending {
    std::uint64_t command_id;
    logger::LoggerCommand command;
  };

  // The metrics reference of a trial stop: the Path topic's path, or the task file's.
  logger::ReferenceProvider reference() {
    return [this](int task, std::string& why) {
      std::optional<logger::TopicPath> topic;
      {
        std::lock_guard lock(path_mutex_);
        if (path_msg_) topic = dds::topic_path_from_msg(*path_msg_);
      }
      return references_.resolve(task, topic ? &*topic : nullptr, why);
    };
  }

  void handle(const Pending& c) {
    const auto r = logger::apply(*core_, c.command, reference(), &fault_);
    ++commands_handled_;
    if (r.ok) ctx_.log().info("{}", r.message);
    else ctx_.diagnostic(msg::DIAG_WARN, "logger_command_refused", r.message);
    publish_state();
    responder_.reply(c.command_id, r.ok, r.message);
  }

  void publish_state() {
    dds::session_state_to_msg(core_->status(), state_msg_);
    state_writer_.write(state_msg_);
  }

  ServiceContext& ctx_;
  std::unique_ptr<logger::SessionLogger> core_;
  logger::TrialReferences references_;  // main thread only
  logger::RobotFaultWatch fault_;        // RobotState.mode: a trial in FAULT is aborted
  dds::Writer<msg::SessionState> state_writer_;
  std::mutex commands_mutex_;
  std::deque<Pending> commands_;
  // Answers session and trial commands, and refuses what no service owns. Last: its
  // listener uses the queue above.
  dds::CommandResponder responder_;
  std::int64_t commands_handled_ = 0;  // main thread only
  msg::SessionState state_msg_;
  std::mutex path_mutex_;
  std::optional<msg::Path> path_msg_;
};

void run(ServiceContext& ctx, Params& p) {
  ExperimentLogger logger(ctx, p);
  std::vector<std::shared_ptr<void>> readers;
  std::uint32_t table = 0;
  for (const auto& t : topics::kAll) {
    dds::with_topic_type(t.name, [&]<class T>() {
      readers.push_back(std::make_shared<dds::LogReader<T>>(
          ctx.participant(), static_cast<std::int32_t>(p.control_history_depth),
          [&logger, table](const T& sample, const fdds::SampleInfo& info) { logger.on_sample(table, sample, info); },
          [&logger, table](std::uint64_t writer, typename dds::LogReader<T>::WriterChange c) {
            logger.on_writer(table, writer, c == dds::LogReader<T>::WriterChange::kMatched,
                             c == dds::LogReader<T>::WriterChange::kIncompatible);
          },
          logger.durable(table)));
    });
    ++table;
  }
  logger.poll();
  ctx.ready(logger.status());
  while (ctx.wait_for_stop(std::chrono::milliseconds(50))) {
    logger.poll();
    ctx.set_state(msg::PROCESS_RUNNING, logger.status());
  }
  readers.clear();  // no listener runs while the core commits the rest and stops
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("experiment-logger", argc, argv, avf::run);
}
