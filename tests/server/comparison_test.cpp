// The comparison lane in a live session, driven by hand with an injected
// clock: what a session streams of its comparison is, bit for bit, the run of
// the combined parameters, with live changes between the same samples.
#include <gtest/gtest.h>

#include <cstring>

#include "io/io.hpp"
#include "server/session_manager.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;

struct ComparisonSessionTest : ::testing::Test {
  ManagerOptions options() const {
    ManagerOptions o;
    o.max_sessions = 4;
    return o;
  }
  const Clock::time_point t0 = Clock::time_point() + 1000s;
};

Overrides overrides(std::initializer_list<std::pair<std::string_view, double>> kv) {
  Overrides o;
  for (const auto& [k, v] : kv) EXPECT_FALSE(o.set(k, v).has_value()) << k;
  return o;
}

bool same_row(const StreamRow& a, const StreamRow& b) { return std::memcmp(a.data(), b.data(), sizeof a) == 0; }

// The comparison's rows the session streamed, from its first sample on.
StreamBatch everything(const Session& s) { return s.stream_batch(-1, kRingCapacity); }

TEST_F(ComparisonSessionTest, TheStreamedComparisonIsTheCombinedRunWithALiveChangeAtAKnownSample) {
  SessionManager m(options());
  const Overrides o = overrides({{"chi", 0.0}, {"epsilon", 0.02}});
  auto s = m.create(Params{}, "", t0, o);
  m.tick(t0 + 1234ms);  // dt = 1 ms: sample 1234
  ASSERT_EQ(s->view().sample.k, 1234);
  // A live change of a key the comparison does not override (c1) and of one it does (epsilon).
  ASSERT_TRUE(s->patch_params([](Params& p) {
                 p.c1 = 2.5;
                 p.epsilon = 0.005;
                 return std::vector<ParamError>{};
               }).empty());
  m.tick(t0 + 3000ms);
  const StreamBatch b = everything(*s);
  ASSERT_EQ(b.ks.size(), 3001u);
  ASSERT_EQ(b.cmp_rows.size(), b.ks.size());

  Params changed;
  changed.c1 = 2.5;
  changed.epsilon = 0.005;
  Simulation main(Params{}), cmp(o.apply(Params{}));
  for (std::size_t i = 0; i < b.ks.size(); ++i) {
    ASSERT_EQ(main.sample().k, b.ks[i]);
    ASSERT_TRUE(same_row(b.rows[i], stream_row(main.sample(), main.params()))) << "main, k = " << b.ks[i];
    ASSERT_TRUE(b.cmp_has[i]);
    ASSERT_TRUE(same_row(b.cmp_rows[i], stream_row(cmp.sample(), cmp.params()))) << "comparison, k = " << b.ks[i];
    if (b.ks[i] == 1234) {  // applied between samples 1234 and 1235
      main.apply_live(changed);
      cmp.apply_live(o.apply(changed));
    }
    main.step();
    cmp.step();
  }
  const SessionView v = s->view();
  ASSERT_TRUE(v.comparison.has_value());
  EXPECT_EQ(v.cmp_in_force.epsilon, 0.02);  // its override holds
  EXPECT_EQ(v.cmp_in_force.c1, 2.5);        // the shared change reached it
  EXPECT_EQ(v.comparison->metrics.executions_q_tau, cmp.metrics().executions_q_tau);
}

TEST_F(ComparisonSessionTest, PauseStepAndResetMoveBothLoopsTogether) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0, Overrides::unquantized());
  m.tick(t0 + 100ms);
  ASSERT_FALSE(s->control(Action::kPause, std::nullopt, t0 + 100ms));
  m.tick(t0 + 500ms);
  ASSERT_EQ(s->view().sample.k, 100);
  ASSERT_FALSE(s->control(Action::kStep, std::nullopt, t0 + 500ms));
  SessionView v = s->view();
  EXPECT_EQ(v.sample.k, 101);
  EXPECT_EQ(v.cmp_sample.k, 101);
  ASSERT_FALSE(s->control(Action::kReset, std::nullopt, t0 + 600ms));
  v = s->view();
  EXPECT_EQ(v.sample.k, 0);
  EXPECT_EQ(v.cmp_sample.k, 0);
  ASSERT_TRUE(v.comparison.has_value());
  EXPECT_EQ(v.comparison->overrides, Overrides::unquantized());
  const StreamBatch b = everything(*s);
  ASSERT_EQ(b.ks.size(), 1u);
  EXPECT_TRUE(b.cmp_has[0]);
}

TEST_F(ComparisonSessionTest, SetMidRunItSharesTheHistoryAndPartsFromThere) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0);
  m.tick(t0 + 500ms);
  EXPECT_TRUE(everything(*s).cmp_rows.empty());  // no comparison, no columns
  ASSERT_TRUE(s->set_comparison(overrides({{"chi_psi", 0.0}, {"chi_r", 0.0}})).empty());
  m.tick(t0 + 1500ms);
  const StreamBatch b = everything(*s);
  ASSERT_EQ(b.ks.size(), 1501u);
  for (std::size_t i = 0; i <= 500; ++i) ASSERT_TRUE(same_row(b.rows[i], b.cmp_rows[i])) << b.ks[i];
  EXPECT_FALSE(same_row(b.rows.back(), b.cmp_rows.back()));
  EXPECT_EQ(s->view().comparison->from_k, 500);
}

TEST_F(ComparisonSessionTest, TheComparisonDivergesAloneAndSaysSo) {
  SessionManager m(options());
  Params p;
  p.dt = 0.005;
  auto s = m.create(p, "", t0, overrides({{"epsilon", 0.005}}));
  const auto version = s->channel().change_version();
  m.tick(t0 + 3s);
  const SessionView v = s->view();
  EXPECT_EQ(v.status, SessionStatus::kRunning);
  EXPECT_EQ(v.sample.k, 600);
  ASSERT_TRUE(v.comparison.has_value());
  EXPECT_EQ(v.comparison->status, RunStatus::kDiverged);
  EXPECT_FALSE(v.comparison->reason.empty());
  EXPECT_GT(s->channel().change_version(), version);
  const StreamBatch b = everything(*s);
  EXPECT_TRUE(b.cmp_has.front());
  EXPECT_FALSE(b.cmp_has.back());  // no row after it diverged: null in the stream
  const json event = stream_event_json(v.id, v.label, b);
  EXPECT_TRUE(event["samples"]["cmp_psi"].back().is_null());
  EXPECT_EQ(event["comparison"]["status"], "diverged");
  {
    const auto refused = s->swap_comparison();
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->kind, ErrorKind::kConflict);
  }
}

TEST_F(ComparisonSessionTest, BadOverridesAndMainChangesTheComparisonCannotRunWithChangeNothing) {
  SessionManager m(options());
  auto s = m.create(Params{}, "", t0, overrides({{"epsilon", 0.003}}));
  const auto before = s->view();
  // A main change that would leave the comparison with epsilon < dt.
  const auto errors = s->patch_params([](Params& p) {
    p.dt = 0.005;
    return std::vector<ParamError>{};
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].key, "epsilon");
  EXPECT_NE(errors[0].message.find("comparison"), std::string::npos);
  EXPECT_EQ(s->view().requested, before.requested);
  EXPECT_FALSE(s->set_comparison(overrides({{"c1", 100.0}})).empty());
  EXPECT_EQ(s->view().comparison->overrides, before.comparison->overrides);
  const auto edit = s->edit_comparison([](Overrides& o) {
    o.set("varsigma", 0.0001);
    return std::vector<ParamError>{};
  });
  ASSERT_TRUE(edit.has_value());
  EXPECT_FALSE(edit->empty());
  EXPECT_EQ(s->view().comparison->overrides, before.comparison->overrides);
  EXPECT_EQ(s->view().params_version, before.params_version);
}

TEST_F(ComparisonSessionTest, SwapExchangesTheLoopsAndTheirHistories) {
  SessionManager m(options());
  const Overrides o = overrides({{"chi", 0.0}});
  auto s = m.create(Params{}, "", t0, o);
  m.tick(t0 + 700ms);
  const StreamBatch before = everything(*s);
  ASSERT_FALSE(s->swap_comparison());
  const StreamBatch after = everything(*s);
  ASSERT_EQ(after.ks, before.ks);
  for (std::size_t i = 0; i < after.ks.size(); ++i) {
    ASSERT_TRUE(same_row(after.rows[i], before.cmp_rows[i]));
    ASSERT_TRUE(same_row(after.cmp_rows[i], before.rows[i]));
  }
  const SessionView v = s->view();
  EXPECT_EQ(v.requested.chi_psi, 0.0);
  EXPECT_EQ(v.cmp_in_force.chi_psi, 0.002);
  ASSERT_TRUE(s->clear_comparison());
  EXPECT_FALSE(s->clear_comparison());
  EXPECT_FALSE(s->view().comparison.has_value());
  EXPECT_FALSE(s->edit_comparison([](Overrides&) { return std::vector<ParamError>{}; }).has_value());
}

}  // namespace
}  // namespace usv::server
