// experiment-logger: records every topic (issue 7: SQLite sessions, trials, metrics).
// Here: the I/O skeleton: a reader on every topic of the system counting samples, and
// the latched session state.
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  std::filesystem::path database_dir = "sessions";
  void declare(config::Section& top) {
    top.section("logger", "experiment-logger", [this](config::Section& s) {
      s.path("database_dir", database_dir, "directory of the session databases");
    });
  }
};

void run(ServiceContext& ctx, Params&) {
  dds::Writer<msg::SessionState> session_writer(ctx.participant());
  std::vector<std::shared_ptr<void>> readers;
  std::vector<std::atomic<std::int64_t>*> counts;
  for (const auto& t : topics::kAll) {
    auto& count = ctx.counter(std::string(t.name.substr(t.name.rfind('/') + 1)));
    dds::with_topic_type(t.name, [&]<class T>() {
      readers.push_back(std::make_shared<dds::Reader<T>>(
          ctx.participant(),
          [&count](const T&, const auto&) { count.fetch_add(1, std::memory_order_relaxed); }));
    });
  }
  msg::SessionState session;
  session.stamp_ns(wall_clock_ns());
  session_writer.write(session);
  ctx.ready("recording: no session");
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("experiment-logger", argc, argv, avf::run);
}
