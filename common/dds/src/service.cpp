#include "avf/dds/service.hpp"
#include "avf/dds/ports.hpp"

#include <pthread.h>
#include <signal.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <iterator>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace avf {

namespace {

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

// The context the signal thread stops; set while a service runs.
std::atomic<ServiceContext*> g_context{nullptr};

void print_usage(const std::string& name) {
  std::cout << "usage: avf-" << name << " --config FILE [--domain N]\n"
            << "       avf-" << name << " --check-config --config FILE\n"
            << "       avf-" << name << " --print-config-schema\n\n"
            << "  --config FILE           JSON configuration (docs/configuration.md)\n"
            << "  --domain N              DDS domain, overrides dds.domain_id and AVF_DOMAIN_ID\n"
            << "  --check-config          check the configuration and what it names (QoS profiles,\n"
            << "                          files, the robot model) as the start does, and exit\n"
            << "  --print-config-schema   print every configuration key as a markdown table\n"
            << "  --help                  this text\n\n"
            << "Environment: AVF_DOMAIN_ID overrides dds.domain_id; FASTDDS_DEFAULT_PROFILES_FILE\n"
            << "names the QoS profiles when dds.profiles_file is empty; AVF_SECURITY_DIR switches DDS\n"
            << "Security on with that directory (dds.security).\n"
            << "Exit codes: 0 stopped cleanly, 1 runtime failure, 2 bad command line or configuration.\n";
}

std::optional<std::int64_t> parse_domain(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (errno != 0 || end == text.c_str() || *end != '\0' || v < 0 || v > 232) return std::nullopt;
  return v;
}

// The checks of what the dds.* keys name (the QoS profiles file and its profiles), with
// the key each problem is about.
std::vector<config::Issue> check_common_resources(const CommonParams& common) {
  std::vector<config::Issue> issues;
  for (dds::ProfileProblem& p : dds::check_profiles(common.profiles_file, common.participant_profile))
    issues.push_back({p.participant_profile ? "dds.participant_profile" : "dds.profiles_file", std::move(p.text)});
  for (std::string& p : dds::check_security(security_options(common)))
    issues.push_back({"dds.security", std::move(p)});
  const dds::ParticipantOptions po = participant_options("", common);
  for (std::string& p : dds::check_discovery(po))
    issues.push_back({po.discovery_server.empty() ? "dds.peers" : "dds.discovery_server", std::move(p)});
  return issues;
}

}  // namespace

void CommonParams::declare(config::Section& top) {
  top.section("dds", "DDS participant", [this](config::Section& s) {
    s.integer("domain_id", domain_id, {.min = 0, .max = 232}, "",
              "DDS domain; AVF_DOMAIN_ID or --domain override it");
    s.path("profiles_file", profiles_file,
           "QoS profiles XML; empty: the file named by FASTDDS_DEFAULT_PROFILES_FILE");
    s.string("participant_profile", participant_profile, "participant profile name in the XML");
    s.string("peers", peers,
             "hosts to discover by unicast where multicast does not reach: comma-separated IPv4 addresses "
             "(docs/running.md, Several hosts); empty: multicast");
    s.string("discovery_server", discovery_server,
             "instead of multicast, the discovery servers IP:PORT;IP:PORT (the i-th run as `fastdds discovery -i i`); "
             "not with dds.security");
    s.section("security", "DDS Security (docs/security.md): authentication, access control, encryption",
              [this](config::Section& sec) {
                sec.boolean("enabled", security_enabled,
                            "on: join only with this identity's certificate and permissions, and talk only to "
                            "participants of the same lab CA; AVF_SECURITY_DIR also switches it on");
                sec.path("dir", security_dir,
                         "the lab's security directory (deploy/security/make-lab-pki.sh); AVF_SECURITY_DIR "
                         "overrides it");
                sec.string("identity", security_identity,
                           "the identity: a sub-directory of dir with cert.pem, key.pem, permissions.p7s; "
                           "empty: the service's name");
              });
  });
  top.section("log", "logging", [this](config::Section& s) {
    s.string("level", log_level, "log level",
             {"trace", "debug", "info", "warn", "error", "critical", "off"});
  });
  top.section("heartbeat", "liveness", [this](config::Section& s) {
    s.number("period_s", heartbeat_period_s, {.min = 0.05, .max = 10.0}, "s",
             "heartbeat period (the systemd watchdog is fed at the same rate)");
  });
}

dds::SecurityOptions security_options(const CommonParams& common) {
  return {.enabled = common.security_enabled, .dir = common.security_dir, .identity = common.security_identity};
}

dds::ParticipantOptions participant_options(const std::string& name, const CommonParams& common) {
  dds::ParticipantOptions po;
  po.domain_id = static_cast<int>(common.domain_id);
  po.name = name;
  po.profiles_file = common.profiles_file;
  po.participant_profile = common.participant_profile;
  po.peers = dds::parse_peers(common.peers);
  po.discovery_server = common.discovery_server;
  po.security = security_options(common);
  return po;
}

ServiceContext::ServiceContext(std::string name, const CommonParams& common)
    : name_(std::move(name)),
      heartbeat_period_(std::chrono::nanoseconds(
          static_cast<std::int64_t>(common.heartbeat_period_s * 1e9))),
      started_ns_(monotonic_ns()) {
  log_ = spdlog::get(name_);
  if (!log_) {
    log_ = spdlog::stderr_color_mt(name_);
  }
  log_->set_level(spdlog::level::from_str(common.log_level));
  log_->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");

  dds::ParticipantOptions po = participant_options(name_, common);
  if (po.security.enabled) {
    // A refused peer is a program with a certificate that is not the lab's (or none that
    // could be checked) trying to join: worth a warning (one per participant: Fast DDS
    // authenticates each once); the lab's own peers are routine.
    po.on_peer_authentication = [this](bool authorized, const std::string& who) {
      if (authorized) {
        log_->debug("DDS Security: authenticated participant {}", who);
      } else {
        log_->warn("DDS Security: refused participant {} (its certificate is not of this lab's CA, or invalid)", who);
      }
    };
  }
  // The participants this one is matched with now (with DDS Security: authenticated), in
  // the heartbeat: how an operator sees that a secured lab's mesh is complete (a pair whose
  // handshake stalled shows as one peer missing on both sides, docs/security.md).
  std::atomic<std::int64_t>* peers = &counter("dds_peers");
  po.on_peers_changed = [peers](std::size_t n) { peers->store(static_cast<std::int64_t>(n), std::memory_order_relaxed); };
  if (const std::string warning = dds::ephemeral_port_warning(po.domain_id, dds::domain_ports(po.domain_id));
      !warning.empty())
    log_->warn("{}", warning);
  participant_ = std::make_unique<dds::Participant>(po);
  heartbeat_writer_ = std::make_unique<dds::Writer<msg::Heartbeat>>(*participant_);
  diagnostic_writer_ = std::make_unique<dds::Writer<msg::Diagnostic>>(*participant_);

  heartbeat_.name(name_);
  heartbeat_.host(host_name());
  heartbeat_.pid(static_cast<std::uint32_t>(getpid()));
  diagnostic_msg_.source(name_);
  g_context.store(this);
  heartbeat_thread_ = std::thread([this] { heartbeat_loop(); });
  if (po.security.enabled)
    log_->info("joined DDS domain {} with DDS Security as '{}' ({})", po.domain_id, po.security.identity,
               po.security.dir.string());
  else
    log_->info("joined DDS domain {}", po.domain_id);
}

ServiceContext::~ServiceContext() {
  request_stop();
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
  g_context.store(nullptr);
  diagnostic_writer_.reset();
  heartbeat_writer_.reset();
  participant_.reset();
}

void ServiceContext::ready(const std::string& status, msg::ProcessState state) {
  set_state(state, status);
  sd_notify(0, "READY=1");
  publish_heartbeat();
  log_->info("ready: {}", status);
}

void ServiceContext::set_state(msg::ProcessState state, const std::string& status) {
  std::lock_guard lock(state_mutex_);
  state_ = state;
  status_ = status;
}

std::atomic<std::int64_t>& ServiceContext::counter(const std::string& name) {
  std::lock_guard lock(counters_mutex_);
  for (auto& [n, v] : counters_) {
    if (n == name) return v;
  }
  if (counters_.size() >= 32) throw std::logic_error("more than 32 heartbeat counters");
  counters_.emplace_back(std::piecewise_construct, std::forward_as_tuple(name),
                         std::forward_as_tuple(0));
  return counters_.back().second;
}

bool ServiceContext::wait_for_stop(std::chrono::nanoseconds timeout) {
  alive();
  std::unique_lock lock(stop_mutex_);
  stop_cv_.wait_for(lock, timeout, [this] { return stop_.load(); });
  return !stop_.load();
}

void ServiceContext::request_stop() {
  {
    std::lock_guard lock(stop_mutex_);
    stop_.store(true);
  }
  stop_cv_.notify_all();
}

void ServiceContext::diagnostic(msg::DiagnosticLevel level, const std::string& code,
                                const std::string& message) {
  switch (level) {
    case msg::DIAG_INFO: log_->info("{}: {}", code, message); break;
    case msg::DIAG_WARN: log_->warn("{}: {}", code, message); break;
    default: log_->error("{}: {}", code, message); break;
  }
  std::lock_guard lock(diagnostic_mutex_);
  diagnostic_msg_.stamp_ns(wall_clock_ns());
  diagnostic_msg_.level(level);
  diagnostic_msg_.code(code.substr(0, 48));
  diagnostic_msg_.message(message.substr(0, 256));
  diagnostic_writer_->write(diagnostic_msg_);
}

void ServiceContext::publish_heartbeat() {
  {
    std::lock_guard lock(state_mutex_);
    heartbeat_.state(stop_.load() ? msg::PROCESS_STOPPING : state_);
    heartbeat_.status(status_.substr(0, 128));
  }
  heartbeat_.stamp_ns(wall_clock_ns());
  heartbeat_.uptime_ms(static_cast<std::uint64_t>((monotonic_ns() - started_ns_) / 1'000'000));
  if (auto* loop = loop_.load()) {
    const auto s = loop->take_window();
    heartbeat_.loop_rate_hz(s.rate_hz());
    heartbeat_.loop_ticks(s.ticks);
    heartbeat_.loop_overruns(s.overruns);
    heartbeat_.loop_late_max_us(s.window_late_max_ns / 1e3);
    heartbeat_.loop_late_mean_us(s.window_late_mean_ns / 1e3);
  }
  {
    std::lock_guard lock(counters_mutex_);
    auto& out = heartbeat_.counters();
    out.resize(counters_.size());
    std::size_t i = 0;
    for (auto& [n, v] : counters_) {
      out[i].name(n.substr(0, 32));
      out[i].value(v.load(std::memory_order_relaxed));
      ++i;
    }
  }
  heartbeat_writer_->write(heartbeat_);
}

void ServiceContext::heartbeat_loop() {
  std::unique_lock lock(stop_mutex_);
  while (!stop_.load()) {
    lock.unlock();
    publish_heartbeat();
    // Feed the watchdog only if the main loop showed life since the last beat.
    if (alive_.exchange(false)) sd_notify(0, "WATCHDOG=1");
    lock.lock();
    stop_cv_.wait_for(lock, heartbeat_period_, [this] { return stop_.load(); });
  }
  lock.unlock();
  publish_heartbeat();  // one last beat saying STOPPING
  sd_notify(0, "STOPPING=1");
}

namespace detail {

int run_service(const std::string& name, int argc, char** argv,
                const std::function<void(config::Section&)>& declare, const ResourceCheck& check_resources,
                const std::function<void(ServiceContext&)>& body) {
  // Block the stop signals in every thread (DDS starts its own); one thread waits for them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  std::filesystem::path config_file;
  std::optional<std::int64_t> domain_override;
  bool check_only = false;
  CommonParams common;
  auto declare_all = [&](config::Section& top) {
    common.declare(top);
    declare(top);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      print_usage(name);
      return 0;
    } else if (a == "--print-config-schema") {
      std::cout << config::docs_to_markdown(config::document(declare_all));
      return 0;
    } else if (a == "--check-config") {
      check_only = true;
    } else if (a == "--config" && i + 1 < argc) {
      config_file = argv[++i];
    } else if (a == "--domain" && i + 1 < argc) {
      domain_override = parse_domain(argv[++i]);
      if (!domain_override) {
        std::cerr << "avf-" << name << ": --domain takes an integer in [0, 232]\n";
        return 2;
      }
    } else {
      std::cerr << "avf-" << name << ": unknown argument '" << a << "' (see --help)\n";
      return 2;
    }
  }
  if (config_file.empty()) {
    std::cerr << "avf-" << name << ": --config FILE is required (see --help)\n";
    return 2;
  }
  try {
    const auto json = config::read_json_file(config_file);
    config::bind_or_throw(json, std::filesystem::absolute(config_file).parent_path(),
                          config_file.string(), declare_all);
  } catch (const config::ConfigError& e) {
    std::cerr << "avf-" << name << ": " << e.what() << "\n";
    return 2;
  }
  if (const char* env = std::getenv("AVF_DOMAIN_ID"); env != nullptr && *env != '\0') {
    auto d = parse_domain(env);
    if (!d) {
      std::cerr << "avf-" << name << ": AVF_DOMAIN_ID='" << env << "' is not an integer in [0, 232]\n";
      return 2;
    }
    common.domain_id = *d;
  }
  if (domain_override) common.domain_id = *domain_override;
  if (const char* env = std::getenv("AVF_SECURITY_DIR"); env != nullptr && *env != '\0') {
    common.security_enabled = true;
    common.security_dir = env;
  }
  if (common.security_identity.empty()) common.security_identity = name;
  // What the configuration names, for the check and the start alike (one place, so the two
  // refuse the same files with the same message).
  try {
    std::vector<config::Issue> issues = check_common_resources(common);
    if (check_resources) {
      std::vector<config::Issue> more = check_resources();
      issues.insert(issues.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
    }
    if (!issues.empty()) throw config::ConfigError(config_file.string(), std::move(issues));
  } catch (const config::ConfigError& e) {
    std::cerr << "avf-" << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "avf-" << name << ": fatal while checking the configuration: " << e.what() << "\n";
    return 1;
  }
  if (check_only) {
    std::cout << config_file.string() << ": configuration is valid\n";
    return 0;
  }

  std::thread signal_thread([stop_signals] {
    int sig = 0;
    sigwait(&stop_signals, &sig);
    if (auto* ctx = g_context.load()) {
      ctx->log().info("received {}, stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
      ctx->request_stop();
    } else {
      std::_Exit(0);  // stopped before the context existed: nothing to clean up
    }
  });
  signal_thread.detach();

  try {
    ServiceContext ctx(name, common);
    body(ctx);
    ctx.log().info("stopped");
  } catch (const config::ConfigError& e) {
    std::cerr << "avf-" << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "avf-" << name << ": fatal: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace detail
}  // namespace avf
