// The command protocol over real DDS in one process: a responder answers what its
// service owns once, refuses what it does not handle with the reason, answers a repeat
// with its first reply without acting again, and the session owner refuses what no
// service owns (issue 15, item 3).
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>

#include "avf/dds/command_responder.hpp"

namespace avf::dds {
namespace {

using namespace std::chrono_literals;

// One participant per side, on a domain of this test process's own.
struct Link {
  static int domain() { return 30 + static_cast<int>(::getpid() % 9); }  // 30-38 (tests/README.md)
  static ParticipantOptions options(const char* name) {
    ParticipantOptions o;
    o.domain_id = domain();
    o.name = name;
    o.profiles_file = AVF_QOS_FILE;
    return o;
  }
  Participant service{options("responder-test-service")};
  Participant console{options("responder-test-console")};
  std::mutex m;
  std::condition_variable cv;
  std::multimap<std::uint64_t, msg::CommandReply> replies;
  Reader<msg::CommandReply> reader{console, [this](const msg::CommandReply& r, const auto&) {
                                     std::lock_guard lock(m);
                                     replies.emplace(r.command_id(), r);
                                     cv.notify_all();
                                   }};
  Writer<msg::SessionCommand> writer{console};

  // Sends `c` until `count` replies to it arrived (or 5 s passed); returns them.
  std::vector<msg::CommandReply> send(const msg::SessionCommand& c, std::size_t count = 1) {
    const auto end = std::chrono::steady_clock::now() + 5s;
    while (writer.matched_readers() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
    std::unique_lock lock(m);
    while (replies.count(c.command_id()) < count && std::chrono::steady_clock::now() < end) {
      lock.unlock();
      writer.write(c);
      lock.lock();
      cv.wait_for(lock, 200ms, [&] { return replies.count(c.command_id()) >= count; });
    }
    std::vector<msg::CommandReply> out;
    for (auto [a, b] = replies.equal_range(c.command_id()); a != b; ++a) out.push_back(a->second);
    return out;
  }
};

msg::SessionCommand command(std::uint64_t id, msg::CommandKind kind, const char* target = "") {
  msg::SessionCommand c;
  c.command_id(id);
  c.kind(kind);
  c.target(target);
  return c;
}

TEST(CommandResponder, AnswersItsOwnKindOnceAndARepeatWithTheSameReply) {
  Link link;
  int acted = 0;
  CommandResponder r(link.service, "fixture-controller", {msg::COMMAND_FIXTURE_ENABLE},
                     [&](const msg::SessionCommand&) -> std::optional<CommandResponder::Answer> {
                       ++acted;
                       return CommandResponder::Answer{true, "fixture on"};
                     });
  const auto c = command(11, msg::COMMAND_FIXTURE_ENABLE);
  auto got = link.send(c);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].ok());
  EXPECT_EQ(got[0].message().to_string(), "fixture on");
  EXPECT_EQ(got[0].responder().to_string(), "fixture-controller");
  got = link.send(c, 2);  // the sender repeats it: answered again, carried out once
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1].message().to_string(), "fixture on");
  EXPECT_EQ(acted, 1);
  EXPECT_GE(r.repeats(), 1u);
}

TEST(CommandResponder, AKindAddressedToItThatItDoesNotHandleIsRefusedWithTheOwner) {
  Link link;
  CommandResponder r(link.service, "fixture-controller", {msg::COMMAND_FIXTURE_ENABLE},
                     [](const msg::SessionCommand&) { return std::optional<CommandResponder::Answer>(); });
  const auto got = link.send(command(12, msg::COMMAND_TRIAL_STOP, "fixture-controller"));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].ok());
  EXPECT_EQ(got[0].message().to_string(),
            "fixture-controller does not handle command trial-stop (experiment-logger does)");
}

TEST(CommandResponder, TheSessionOwnerRefusesAnUnknownKindAndAnUnknownTarget) {
  Link link;
  CommandResponder logger(link.service, "experiment-logger", {msg::COMMAND_TRIAL_STOP},
                          [](const msg::SessionCommand&) { return std::optional<CommandResponder::Answer>(); },
                          {}, {.answer_unowned = true});
  auto got = link.send(command(13, static_cast<msg::CommandKind>(99)));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].ok());
  EXPECT_EQ(got[0].message().to_string(), "unknown command kind 99: no service handles it");
  got = link.send(command(14, msg::COMMAND_FIXTURE_ENABLE, "fixture-contoller"));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].message().to_string(), "no service named 'fixture-contoller' answers commands");
}

TEST(CommandResponder, ALaterAnswerIsSentOnceAndRepeatsWhilePendingAreSilent) {
  Link link;
  std::uint64_t pending = 0;
  CommandResponder r(link.service, "intent-estimator", {msg::COMMAND_EMG_CALIBRATE_REST},
                     [&](const msg::SessionCommand& c) -> std::optional<CommandResponder::Answer> {
                       pending = c.command_id();
                       return std::nullopt;
                     });
  const auto c = command(15, msg::COMMAND_EMG_CALIBRATE_REST);
  link.writer.write(c);
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (pending == 0 && std::chrono::steady_clock::now() < end) {
    link.writer.write(c);
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(pending, 15u);
  {
    std::lock_guard lock(link.m);
    EXPECT_EQ(link.replies.count(15), 0u);  // nothing while it is being carried out
  }
  r.reply(15, true, "rest recorded");
  r.reply(15, false, "a second answer is not sent");
  const auto got = link.send(c);
  ASSERT_GE(got.size(), 1u);
  for (const auto& g : got) EXPECT_EQ(g.message().to_string(), "rest recorded");
}

TEST(ReplyCache, ForgetsTheOldestBeyondItsCapacity) {
  ReplyCache cache(2);
  msg::CommandReply r;
  EXPECT_EQ(cache.begin(1, &r), ReplyCache::Seen::kNew);
  EXPECT_EQ(cache.begin(1, &r), ReplyCache::Seen::kPending);
  r.command_id(1);
  r.message("one");
  EXPECT_TRUE(cache.answer(r));
  EXPECT_FALSE(cache.answer(r));
  msg::CommandReply earlier;
  EXPECT_EQ(cache.begin(1, &earlier), ReplyCache::Seen::kAnswered);
  EXPECT_EQ(earlier.message().to_string(), "one");
  cache.begin(2, nullptr);
  cache.begin(3, nullptr);
  EXPECT_EQ(cache.begin(1, nullptr), ReplyCache::Seen::kNew);  // forgotten
}

}  // namespace
}  // namespace avf::dds
