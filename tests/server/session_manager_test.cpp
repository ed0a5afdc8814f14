// The session manager and its sessions, ticked by hand on an injected clock
// (what the pacer thread does on the wall clock): no sleeps, no tolerance
// windows. (http_server_test.cpp keeps the wall-clock end-to-end runs.)
#include <gtest/gtest.h>

#include "io/io.hpp"
#include "server/session_manager.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;

struct SessionManagerTest : ::testing::Test {
  ManagerOptions options() const {
    ManagerOptions o;
    o.max_sessions = 4;
    o.idle_timeout = 300s;
    return o;
  }
  const Clock::time_point t0 = Clock::time_point() + 1000s;  // any fixed origin
};

TEST_F(SessionManagerTest, AdvancesToWhereTheClockSaysAtTheTimeScale) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 100ms);
  EXPECT_EQ(s->view().sample.k, 100);  // dt = 1 ms
  ASSERT_FALSE(s->control(Action::kNone, 10.0, t0 + 100ms));
  m.tick(t0 + 150ms);
  EXPECT_EQ(s->view().sample.k, 600);  // 50 ms at 10x
  EXPECT_EQ(s->view().resyncs, 0);
}

TEST_F(SessionManagerTest, ResyncsAfterAStallInsteadOfBursting) {
  ManagerOptions o = options();
  o.max_steps_per_tick = 50;
  SessionManager m(o);
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 1s);  // 1000 samples due, 50 allowed: 0.95 s behind
  SessionView v = s->view();
  EXPECT_EQ(v.sample.k, 50);
  EXPECT_EQ(v.resyncs, 1);
  EXPECT_EQ(v.lag_s, 0);  // re-anchored: the backlog is dropped
  m.tick(t0 + 1s + 10ms);
  v = s->view();
  EXPECT_EQ(v.sample.k, 60);  // real time again from the new anchor
  EXPECT_EQ(v.resyncs, 1);
  // Behind by less than the resync lag: it catches up over later ticks.
  m.tick(t0 + 1s + 110ms);  // 100 due, 50 allowed: 50 ms behind
  v = s->view();
  EXPECT_EQ(v.sample.k, 110);
  EXPECT_EQ(v.resyncs, 1);
  EXPECT_NEAR(v.lag_s, 0.05, 1e-12);
}

TEST_F(SessionManagerTest, PauseHoldsTheRunAndResumeStartsFromTheResumeTime) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 100ms);
  s->control(Action::kPause, std::nullopt, t0 + 100ms);
  m.tick(t0 + 900ms);
  EXPECT_EQ(s->view().sample.k, 100);
  EXPECT_EQ(s->view().status, SessionStatus::kPaused);
  s->control(Action::kStep, std::nullopt, t0 + 900ms);
  EXPECT_EQ(s->view().sample.k, 101);
  s->control(Action::kResume, std::nullopt, t0 + 1s);
  m.tick(t0 + 1s + 50ms);
  EXPECT_EQ(s->view().sample.k, 151);
}

TEST_F(SessionManagerTest, StreamBatchIsDecimatedEvenlyAndEndsWithTheNewest) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 100ms);  // samples 0..100
  const StreamBatch b = s->stream_batch(-1, 10);
  ASSERT_EQ(b.ks.size(), 10u);
  EXPECT_EQ(b.ks.back(), 100);
  for (std::size_t i = 1; i < b.ks.size(); ++i) EXPECT_EQ(b.ks[i] - b.ks[i - 1], 11);  // ceil(101 / 10)
  EXPECT_EQ(b.last_k, 100);
  EXPECT_EQ(b.skipped, 0);
  EXPECT_TRUE(b.changed);
  // Each row is that sample's streamed columns.
  constexpr std::size_t kT = stream_column("t");
  for (std::size_t i = 0; i < b.ks.size(); ++i) EXPECT_EQ(b.rows[i][kT], static_cast<double>(b.ks[i]) * 0.001);
  // At the newest sample there is nothing new: a heartbeat.
  const StreamBatch again = s->stream_batch(100, 10);
  EXPECT_FALSE(again.changed);
  EXPECT_TRUE(again.ks.empty());
}

TEST_F(SessionManagerTest, ASlowCursorIsToldHowManySamplesItMissed) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 100ms);
  m.tick(t0 + 5s);  // k = 5000; the ring holds the last kRingCapacity
  const StreamBatch b = s->stream_batch(100, 1000);
  const long long first_held = 5000 - static_cast<long long>(kRingCapacity) + 1;
  EXPECT_EQ(b.skipped, first_held - 101);
  EXPECT_EQ(b.ks.back(), 5000);
  EXPECT_GE(b.ks.front(), first_held);
}

TEST_F(SessionManagerTest, OnResetKeysWaitForTheResetAndThenApply) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 100ms);
  const std::uint64_t v0 = s->view().params_version;
  const auto errors = s->patch_params([](Params& p) {
    p.dt = 0.002;  // on reset
    p.c1 = 2;      // live
    return validate(p);
  });
  ASSERT_TRUE(errors.empty());
  SessionView v = s->view();
  EXPECT_EQ(v.params_version, v0 + 1);
  EXPECT_EQ(v.in_force.c1, 2);
  EXPECT_EQ(v.in_force.dt, 0.001);
  EXPECT_EQ(state_json(v)["pending_on_reset"], (json{{"dt", 0.002}}));
  s->control(Action::kReset, std::nullopt, t0 + 200ms);
  v = s->view();
  EXPECT_EQ(v.params_version, v0 + 2);
  EXPECT_EQ(v.in_force.dt, 0.002);
  EXPECT_EQ(v.sample.k, 0);
  EXPECT_TRUE(state_json(v)["pending_on_reset"].empty());
  m.tick(t0 + 300ms);
  EXPECT_EQ(s->view().sample.k, 50);  // 100 ms at the new dt
  // A reset with nothing pending keeps the version.
  s->control(Action::kReset, std::nullopt, t0 + 300ms);
  EXPECT_EQ(s->view().params_version, v0 + 2);
}

TEST_F(SessionManagerTest, ARefusedChangeChangesNothing) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  const SessionView before = s->view();
  const auto errors = s->patch_params([](Params& p) { return io::apply_json(json{{"chi", 5}}, p); });
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors[0].key, "chi");
  const SessionView after = s->view();
  EXPECT_EQ(after.params_version, before.params_version);
  EXPECT_TRUE(after.requested == before.requested);
}

TEST_F(SessionManagerTest, IdleSessionsAreReclaimedUnlessAStreamIsOpen) {
  SessionManager m(options());
  auto idle = m.create(Params{}, "", t0);
  auto watched = m.create(Params{}, "", t0);
  for (auto& s : {idle, watched}) s->control(Action::kPause, std::nullopt, t0);
  m.stream_opened(*watched);
  m.tick(t0 + 299s);
  EXPECT_EQ(m.size(), 2u);
  m.tick(t0 + 301s);
  EXPECT_EQ(m.find(idle->id()), nullptr);
  EXPECT_NE(m.find(watched->id()), nullptr);
  m.stream_closed(*watched, t0 + 302s);  // closing counts as a use
  m.tick(t0 + 303s);
  EXPECT_NE(m.find(watched->id()), nullptr);
  m.tick(t0 + 603s);
  EXPECT_EQ(m.size(), 0u);
}

TEST_F(SessionManagerTest, BeyondMaxSessionsCreateAnswersNothing) {
  SessionManager m(options());
  for (int i = 0; i < 4; ++i) ASSERT_NE(m.create(Params{}, "", t0), nullptr);
  EXPECT_EQ(m.create(Params{}, "", t0), nullptr);
}

}  // namespace
}  // namespace usv::server
