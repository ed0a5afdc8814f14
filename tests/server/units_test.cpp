// Pieces of the server on their own: the sample ring, the batch runner, and
// an experiment's replay against the live session that recorded it.
#include <gtest/gtest.h>

#include "server/batch.hpp"
#include "server/sample_ring.hpp"
#include "server/session.hpp"
#include "sim/experiment.hpp"
#include "sim/simulation.hpp"

#include <cmath>

namespace usv::server {
namespace {

using namespace std::chrono_literals;

StreamRow row_of(double v) {
  StreamRow r{};
  r.fill(v);
  return r;
}

TEST(SampleRing, KeepsTheNewestCapacityRowsByK) {
  SampleRing ring(4);
  EXPECT_TRUE(ring.empty());
  for (long long k = 0; k < 10; ++k) ring.push(k, row_of(static_cast<double>(k)));
  EXPECT_EQ(ring.first_k(), 6);
  EXPECT_EQ(ring.last_k(), 9);
  for (long long k = 6; k <= 9; ++k) EXPECT_EQ(ring.at(k)[0], static_cast<double>(k));
}

// A row is each streamed column's value as the sample table defines it
// (its member, or its derivation), then the receivers', in table order:
// checked on samples of a real run, where every column moves.
TEST(SampleRing, ARowIsEveryStreamedColumnsValueInTableOrder) {
  Params p;
  p.chi = p.chi_psi = p.chi_r = p.chi_tau = 0.01;
  p.loss = 0.1;  // the receivers' columns differ from what was sent
  p.duration = 0.5;
  SampleRing ring(1024);
  long long checked = 0;
  run(p, [&](const Sample& s) {
    ring.push(s.k, s, p);
    const StreamRow& row = ring.at(s.k);
    for (std::size_t c = 0; c < kStreamColumnCount; ++c) {
      const double want = kStreamColumns[c].value(s, p);
      EXPECT_TRUE(row[c] == want || (std::isnan(row[c]) && std::isnan(want))) << kStreamColumns[c].name << " at k " << s.k;
    }
    for (std::size_t c = 0; c < kLinkColumns.size(); ++c) EXPECT_EQ(row[kStreamColumnCount + c], kLinkColumns[c].value(s, p));
    EXPECT_EQ(stream_row(s, p), row);
    ++checked;
  });
  EXPECT_EQ(checked, 501);
}

TEST(SampleRing, AKThatDoesNotFollowStartsOver) {
  SampleRing ring(8);
  for (long long k = 0; k < 5; ++k) ring.push(k, row_of(1));
  ring.push(0, row_of(2));  // a reset
  EXPECT_EQ(ring.first_k(), 0);
  EXPECT_EQ(ring.last_k(), 0);
  EXPECT_EQ(ring.at(0)[0], 2);
  ring.clear();
  EXPECT_TRUE(ring.empty());
}

// A job's rows, waited for on its change signal (no sleep).
SweepJobView wait_done(const BatchRunner& b, const std::string& id) {
  for (int i = 0; i < 400; ++i) {
    const auto v = b.view(id);
    if (!v || v->status == JobStatus::kDone || v->status == JobStatus::kCancelled) return *v;
    b.wait_change(id, v->version, Clock::now() + 50ms);
  }
  return *b.view(id);
}

std::vector<Params> short_runs(int n, double duration = 0.5) {
  std::vector<Params> runs(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    runs[static_cast<std::size_t>(i)].duration = duration;
    runs[static_cast<std::size_t>(i)].chi = 0.001 * (i + 1);
    runs[static_cast<std::size_t>(i)].chi_psi = runs[static_cast<std::size_t>(i)].chi_r =
        runs[static_cast<std::size_t>(i)].chi_tau = 0.001 * (i + 1);
  }
  return runs;
}

std::vector<std::vector<double>> values_of(const std::vector<Params>& runs) {
  std::vector<std::vector<double>> v;
  for (const Params& p : runs) v.push_back({p.chi});
  return v;
}

TEST(BatchRunner, RunsEveryRunOnceInOrderOfItsRows) {
  BatchOptions o;
  o.workers = 2;
  BatchRunner b(o);
  const auto runs = short_runs(5);
  const auto job = b.submit(runs, values_of(runs), std::nullopt, {"chi"}, false, nlohmann::json::array(), "a");
  ASSERT_TRUE(job);
  const SweepJobView v = wait_done(b, job->id);
  EXPECT_EQ(v.status, JobStatus::kDone);
  EXPECT_EQ(v.done, 5);
  ASSERT_EQ(v.rows.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(v.rows[i][0].get<double>(), runs[i].chi);
    EXPECT_EQ(v.rows[i][1], 500);  // steps of a 0.5 s run at dt = 1 ms
  }
  EXPECT_EQ(b.active_jobs(), 0u);
  const auto tail = b.view(job->id, 3);  // rows from the 4th on
  ASSERT_TRUE(tail);
  EXPECT_EQ(tail->rows_from, 3);
  EXPECT_EQ(tail->rows.size(), 2u);
}

TEST(BatchRunner, LimitsPerClientAndServerAndCancelByToken) {
  BatchOptions o;
  o.workers = 1;
  o.max_jobs = 3;
  o.max_jobs_per_client = 2;
  BatchRunner b(o);
  const auto long_runs = short_runs(50, 20.0);
  const auto first = b.submit(long_runs, values_of(long_runs), std::nullopt, {"chi"}, false, {}, "a");
  const auto second = b.submit(long_runs, values_of(long_runs), std::nullopt, {"chi"}, false, {}, "a");
  ASSERT_TRUE(first);
  ASSERT_TRUE(second);
  const auto third = b.submit(long_runs, values_of(long_runs), std::nullopt, {"chi"}, false, {}, "a");
  ASSERT_FALSE(third);
  EXPECT_EQ(third.error().kind, ErrorKind::kClientLimit);
  ASSERT_TRUE(b.submit(long_runs, values_of(long_runs), std::nullopt, {"chi"}, false, {}, "b"));
  const auto full = b.submit(long_runs, values_of(long_runs), std::nullopt, {"chi"}, false, {}, "c");
  ASSERT_FALSE(full);
  EXPECT_EQ(full.error().kind, ErrorKind::kBusy);
  const auto wrong = b.cancel(first->id, second->token);
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->kind, ErrorKind::kForbidden);
  EXPECT_FALSE(b.cancel(first->id, first->token));
  EXPECT_EQ(wait_done(b, first->id).status, JobStatus::kCancelled);
  EXPECT_EQ(b.active_jobs(), 2u);
  const auto unknown = b.cancel("ffffffffffffffff", "x");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->kind, ErrorKind::kNotFound);
  b.stop();  // the runs in progress end at their next check
}

// A session driven by hand, then its recorded experiment replayed
// headless: the same samples at the same k (sim/experiment.hpp).
TEST(ExperimentReplay, ReplaysWhatALiveSessionRecordedSampleForSample) {
  const auto t0 = Clock::now();
  Params p;
  p.duration = 3;
  Session s("0000000000000001", "token", "", p, t0);
  ASSERT_FALSE(s.control(Action::kPause, std::nullopt, t0));
  for (int i = 0; i < 700; ++i) ASSERT_FALSE(s.control(Action::kStep, std::nullopt, t0));
  ASSERT_TRUE(s.patch_params([](Params& q) {
                 q.c1 = 1.3;
                 q.chi_tau = 0.01;
                 return std::vector<ParamError>{};
               }).empty());
  ASSERT_TRUE(s.set_comparison(Overrides::unquantized()).empty());
  for (int i = 0; i < 900; ++i) ASSERT_FALSE(s.control(Action::kStep, std::nullopt, t0));
  const SessionView live = s.view();
  const auto x = s.experiment();
  ASSERT_TRUE(x);
  ASSERT_TRUE(validate_experiment(*x).empty());
  Sample last{};
  Sample last_cmp{};
  bool had_cmp = false;
  const ReplayResult r = replay(*x, [&](const Sample& m, const Sample* c, int, const Params&, const Params*) {
    last = m;
    if (c != nullptr) {
      last_cmp = *c;
      had_cmp = true;
    }
  });
  EXPECT_EQ(last.k, live.sample.k);
  EXPECT_EQ(last.psi, live.sample.psi);  // bit for bit
  EXPECT_EQ(last.tau, live.sample.tau);
  ASSERT_TRUE(had_cmp);
  EXPECT_EQ(last_cmp.psi, live.cmp_sample.psi);
  EXPECT_EQ(r.main.metrics.q_tau.messages, live.metrics.q_tau.messages);
}

}  // namespace
}  // namespace usv::server
