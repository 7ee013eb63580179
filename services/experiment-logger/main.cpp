// experiment-logger: records every topic of the system (topics.hpp kAll) into one SQLite
// database per session, drives sessions and trials from SessionCommand, publishes the
// latched SessionState and computes the trial metrics when a trial ends (issue 7).
// A thin shell around avf::logger::SessionLogger (common/logger): the DDS listeners only
// flatten a sample into a Row and push it onto the logger's bounded queue; commands are
// handed to the main thread, which calls the core and answers with a CommandReply.
// docs/logger.md describes the database, the batching and the restart behaviour.
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <cmath>
#include <deque>
#include <map>
#include <optional>

#include "avf/dds/path_msg.hpp"
#include "avf/logger/session_logger.hpp"
#include "avf/path/tasks.hpp"
#include "avf/service.hpp"
#include "msg_rows.hpp"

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
};

std::uint64_t writer_id(const fdds::SampleInfo& info) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the writer's GUID
  for (std::size_t i = 0; i < 16; ++i) {
    h ^= info.publication_handle.value[i];
    h *= 1099511628211ull;
  }
  return h >> 1;  // fits an SQLite INTEGER without a sign
}

// A reader like dds::Reader, with the history of the control topics deepened: their
// profile keeps one sample (the controller wants the newest), the logger wants them all.
template <class T>
class LogReader : private fdds::DataReaderListener {
 public:
  using Callback = std::function<void(const T&, const fdds::SampleInfo&)>;
  LogReader(dds::Participant& p, std::int32_t min_depth, Callback cb) : participant_(p), cb_(std::move(cb)) {
    const auto& info = dds::TopicOf<T>::info;
    auto& topic = p.topic(info, new typename dds::TopicOf<T>::pubsub());
    fdds::DataReaderQos qos;
    if (p.subscriber().get_datareader_qos_from_profile(std::string(info.qos), qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError("QoS profile '" + std::string(info.qos) + "' not found for " + std::string(info.name));
    }
    if (info.qos == topics::kQosControl && qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS &&
        qos.history().depth < min_depth) {
      qos.history().depth = min_depth;
      auto& rl = qos.resource_limits();
      if (rl.max_samples > 0 && rl.max_samples < min_depth) rl.max_samples = min_depth;
      if (rl.max_samples_per_instance > 0 && rl.max_samples_per_instance < min_depth) rl.max_samples_per_instance = min_depth;
      // Data sharing reads samples out of the writer's own history, which the control
      // profile keeps at one sample: a listener a few milliseconds late finds them
      // overwritten. Over the transport (UDP loopback with 4 MB socket buffers,
      // configs/qos/avf_qos.xml) every sample is delivered into this reader's deeper
      // history instead; the writer still never waits for it.
      qos.data_sharing().off();
    }
    reader_ = p.subscriber().create_datareader(&topic, qos, this, fdds::StatusMask::data_available());
    if (reader_ == nullptr) throw dds::DdsError("cannot create the logger's reader on " + std::string(info.name));
  }
  ~LogReader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber().delete_datareader(reader_);
  }
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

 private:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) cb_(sample_, info);
    }
  }
  dds::Participant& participant_;
  Callback cb_;
  T sample_;
  fdds::DataReader* reader_ = nullptr;
};

const char* condition_name(msg::TrialCondition c) {
  switch (c) {
    case msg::CONDITION_FREE: return "free";
    case msg::CONDITION_VF: return "vf";
    default: return "none";
  }
}

class ExperimentLogger {
 public:
  ExperimentLogger(ServiceContext& ctx, Params& p) : ctx_(ctx), p_(p), state_writer_(ctx.participant()), reply_writer_(ctx.participant()) {
    std::vector<logger::TableSchema> tables;
    for (const auto& t : topics::kAll) {
      dds::with_topic_type(t.name, [&]<class T>() { tables.push_back(logger_service::schema_of<T>()); });
    }
    logger::LoggerOptions o;
    o.database_dir = p.database_dir;
    o.queue_capacity = static_cast<std::size_t>(p.queue_capacity);
    o.batch_rows = static_cast<std::size_t>(p.batch_rows);
    o.batch_period_s = p.batch_period_s;
    o.auto_open_session = p.auto_open_session;
    o.metrics = p.metrics;
    o.warn = [&ctx](const std::string& code, const std::string& message) { ctx.diagnostic(msg::DIAG_WARN, code, message); };
    try {
      core_ = std::make_unique<logger::SessionLogger>(std::move(o), std::move(tables));
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError("logger", {{"logger", e.what()}});
    } catch (const std::runtime_error& e) {
      throw config::ConfigError("logger.database_dir", {{"logger.database_dir", e.what()}});
    }
    if (!core_->resume_note().empty()) ctx_.diagnostic(msg::DIAG_WARN, "logger_resumed", core_->resume_note());
    publish_state();
  }

  // Called from the DDS listener of T's topic.
  template <class T>
  void on_sample(std::uint32_t table, const T& sample, const fdds::SampleInfo& info) {
    logger::Row row;
    row.table = table;
    row.recv_ns = wall_clock_ns();
    row.writer = writer_id(info);
    row.values.reserve(core_->tables()[table].columns.size());
    logger_service::fill_values(sample, row.values);
    core_->push(std::move(row));
  }

  void on_command(const msg::SessionCommand& c) {
    switch (c.kind()) {
      case msg::COMMAND_SESSION_START: case msg::COMMAND_SESSION_STOP:
      case msg::COMMAND_TRIAL_START: case msg::COMMAND_TRIAL_STOP: break;
      default: return;
    }
    if (c.target().size() != 0 && c.target() != "experiment-logger") return;
    std::lock_guard lock(commands_mutex_);
    commands_.push_back(c);
  }

  void on_path(const msg::Path& m) {
    std::lock_guard lock(path_mutex_);
    path_msg_ = m;
  }

  // Main thread: commands, status, counters.
  void poll() {
    std::deque<msg::SessionCommand> pending;
    {
      std::lock_guard lock(commands_mutex_);
      pending.swap(commands_);
    }
    for (const auto& c : pending) handle(c);
    update_counters();
  }

  std::string status() const {
    const auto s = core_->status();
    const auto st = core_->stats();
    std::string out = s.session_id.empty() ? "no session" : "session " + s.session_id;
    if (s.trial_active) out += ", trial " + std::to_string(s.trial_id) + " (" + s.subject + ", task " + std::to_string(s.task) + ", " + s.condition + ")";
    out += "; " + std::to_string(st.rows_written) + " rows, " + std::to_string(st.total.missing) + " missing";
    return out;
  }

 private:
  void handle(const msg::SessionCommand& c) {
    logger::CommandResult r;
    switch (c.kind()) {
      case msg::COMMAND_SESSION_START: r = core_->start_session(c.text().to_string()); break;
      case msg::COMMAND_SESSION_STOP: r = core_->stop_session(); break;
      case msg::COMMAND_TRIAL_START:
        r = core_->start_trial({c.subject().to_string(), static_cast<int>(c.task()),
                                c.condition() == msg::CONDITION_NONE ? std::string("none") : condition_name(c.condition())});
        break;
      case msg::COMMAND_TRIAL_STOP:
        r = core_->stop_trial(c.text().to_string(), [this](int task, std::string& why) { return reference(task, why); });
        break;
      default: return;
    }
    commands_count_.fetch_add(1);
    if (r.ok) ctx_.log().info("{}", r.message);
    else ctx_.diagnostic(msg::DIAG_WARN, "logger_command_refused", r.message);
    publish_state();
    msg::CommandReply reply;
    reply.stamp_ns(wall_clock_ns());
    reply.command_id(c.command_id());
    reply.responder("experiment-logger");
    reply.ok(r.ok);
    reply.message(r.message.substr(0, 511));
    reply_writer_.write(reply);
  }

  // The task file of `task` (targets, plane), loaded once.
  const path::TaskDefinition* task_definition(int task, std::string& why) {
    if (auto it = tasks_.find(task); it != tasks_.end()) return &it->second;
    const auto file = p_.tasks_dir / ("task" + std::to_string(task) + ".json");
    try {
      return &tasks_.emplace(task, path::load_task(file)).first->second;
    } catch (const std::exception& e) {
      why = e.what();
      return nullptr;
    }
  }

  std::optional<logger::MetricsReference> reference(int task, std::string& why) {
    logger::MetricsReference ref;
    std::string task_why;
    const auto* def = task_definition(task, task_why);
    if (p_.reference == "path_topic") {
      std::lock_guard lock(path_mutex_);
      if (path_msg_ && path_msg_->samples().size() >= 2) {
        try {
          ref.path = dds::path_from_msg(*path_msg_);
          ref.source = "path topic: " + path_msg_->path_id().to_string() + " v" + std::to_string(path_msg_->version());
        } catch (const std::exception& e) {
          why = std::string("path topic unusable: ") + e.what() + "; ";
        }
      }
    }
    if (ref.path.empty()) {
      if (def == nullptr) {
        why += "no Path received and the task file is unusable: " + task_why;
        return std::nullopt;
      }
      ref.path = def->path;
      ref.source = "task file: " + (p_.tasks_dir / ("task" + std::to_string(task) + ".json")).string();
    }
    if (def != nullptr) {
      ref.plane_normal = def->plane.normal;
      if (task == 2 || task == 3) {
        for (const auto& t : def->targets) ref.targets.push_back(t.centre);
      }
    } else {
      ref.plane_normal = logger::fit_plane_normal(ref.path);
      ref.source += " (plane fitted to the path; no targets: " + task_why + ")";
    }
    return ref;
  }

  void publish_state() {
    const auto s = core_->status();
    msg::SessionState m;
    m.stamp_ns(wall_clock_ns());
    m.session_id(s.session_id.substr(0, 64));
    m.trial_active(s.trial_active);
    m.trial_id(s.trial_id);
    m.subject(s.subject.substr(0, 64));
    m.task(static_cast<std::uint32_t>(s.task));
    m.condition(s.condition == "free" ? msg::CONDITION_FREE : s.condition == "vf" ? msg::CONDITION_VF : msg::CONDITION_NONE);
    m.trial_started_ns(s.trial_started_ns);
    state_writer_.write(m);
  }

  void update_counters() {
    const auto st = core_->stats();
    auto set = [this](const char* name, std::uint64_t v) { ctx_.counter(name).store(static_cast<std::int64_t>(v), std::memory_order_relaxed); };
    set("rows_written", st.rows_written);
    set("batches", st.batches);
    set("batch_rows_last", st.last_batch_rows);
    set("batch_rows_max", st.max_batch_rows);
    set("commit_ms_max", static_cast<std::uint64_t>(std::ceil(st.max_commit_ms)));
    set("queue_high_water", st.queue_high_water);
    set("queue_overflow", st.queue_overflow);
    set("commit_errors", st.commit_errors);
    set("discarded_no_session", st.discarded_no_session);
    set("received_total", st.total.received);
    set("missing_total", st.total.missing);
    set("gaps_total", st.total.gaps);
    set("out_of_order_total", st.total.out_of_order);
    set("duplicates_dropped", st.total.duplicates);
    for (std::uint32_t i = 0; i < core_->tables().size() && i < st.per_table.size(); ++i) {
      const auto& name = core_->tables()[i].name;
      if (name == "robot_state" || name == "fixture_command" || name == "fixture_state") {
        set((name + "_received").c_str(), st.per_table[i].received);
        set((name + "_missing").c_str(), st.per_table[i].missing);
      }
    }
    set("trial_id", core_->current_trial());
    set("commands", static_cast<std::uint64_t>(commands_count_.load()));
  }

  ServiceContext& ctx_;
  Params& p_;
  std::unique_ptr<logger::SessionLogger> core_;
  dds::Writer<msg::SessionState> state_writer_;
  dds::Writer<msg::CommandReply> reply_writer_;
  std::mutex commands_mutex_;
  std::deque<msg::SessionCommand> commands_;
  std::atomic<std::int64_t> commands_count_{0};
  std::mutex path_mutex_;
  std::optional<msg::Path> path_msg_;
  std::map<int, path::TaskDefinition> tasks_;
};

void run(ServiceContext& ctx, Params& p) {
  ExperimentLogger logger(ctx, p);
  std::vector<std::shared_ptr<void>> readers;
  std::uint32_t table = 0;
  for (const auto& t : topics::kAll) {
    dds::with_topic_type(t.name, [&]<class T>() {
      readers.push_back(std::make_shared<LogReader<T>>(
          ctx.participant(), static_cast<std::int32_t>(p.control_history_depth),
          [&logger, table](const T& sample, const fdds::SampleInfo& info) {
            logger.on_sample(table, sample, info);
            if constexpr (std::is_same_v<T, msg::SessionCommand>) logger.on_command(sample);
            if constexpr (std::is_same_v<T, msg::Path>) logger.on_path(sample);
          }));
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
