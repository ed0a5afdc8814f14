// The service without HTTP, on a clock of the test's own (no pacer thread,
// no sleep): every operation's result, and each kind of error with what it
// leaves unchanged.
#include "server/service.hpp"

#include <gtest/gtest.h>

#include "io/io.hpp"
#include "server/requests.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

class ServiceTest : public ::testing::Test {
 protected:
  static ServiceOptions options() {
    ServiceOptions o;
    o.pace = false;
    o.max_sessions = 2;
    o.max_streams = 1;
    o.batch.workers = 1;
    return o;
  }
  std::shared_ptr<Session> create(const json& body = json::object()) {
    auto request = parse_new_session(body, service.options().defaults);
    EXPECT_TRUE(request);
    auto s = service.create_session(std::move(*request), t0);
    EXPECT_TRUE(s);
    return *s;
  }
  // The owner's handle of `s` (its own token).
  Authorized owner(const std::shared_ptr<Session>& s) {
    auto a = service.authorize(s->id(), s->token(), t0);
    EXPECT_TRUE(a);
    return *a;
  }
  Service service{options()};
  const Clock::time_point t0 = Clock::now();
};

TEST_F(ServiceTest, ASessionAdvancesOnlyWithTheInjectedClock) {
  auto s = create();
  service.manager().tick(t0);
  const long long k0 = s->view().sample.k;
  service.manager().tick(t0 + 500ms);  // 500 samples at dt = 1 ms, 1x
  EXPECT_EQ(s->view().sample.k - k0, 500);
  service.manager().tick(t0 + 500ms);
  EXPECT_EQ(s->view().sample.k - k0, 500);  // no time passed, no step
}

TEST_F(ServiceTest, ChangesNeedTheSessionsOwnToken) {
  auto s = create();
  const auto none = service.authorize(s->id(), "", t0);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().kind, ErrorKind::kUnauthorized);
  const auto wrong = service.authorize(s->id(), std::string(s->token().size(), '0'), t0);
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().kind, ErrorKind::kForbidden);
  const auto missing = service.authorize("0123456789abcdef", s->token(), t0);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::kNotFound);
  const auto a = service.authorize(s->id(), s->token(), t0);
  ASSERT_TRUE(a);
  EXPECT_EQ(&a->session(), s.get());
  const auto ok = service.patch_params(*a, params_edit({{"c1", 2.0}}));
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->requested.c1, 2.0);
}

TEST_F(ServiceTest, ABadParameterIsInvalidWithItsKeyAndChangesNothing) {
  auto s = create();
  const auto before = s->view().params_version;
  const auto r = service.patch_params(owner(s), params_edit({{"chi", -1.0}}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalid);
  ASSERT_FALSE(r.error().params.empty());  // chi and the channels it sets
  EXPECT_EQ(r.error().params[0].key, "chi");
  EXPECT_EQ(s->view().params_version, before);
}

TEST_F(ServiceTest, TheComparisonsConflictsAndItsLifecycle) {
  auto s = create();
  const Authorized a = owner(s);
  const auto swap = service.swap_comparison(a);
  ASSERT_FALSE(swap);
  EXPECT_EQ(swap.error().kind, ErrorKind::kConflict);
  const auto edit = service.edit_comparison(a, overrides_edit({{"chi", 0.0}}));
  ASSERT_FALSE(edit);
  EXPECT_EQ(edit.error().kind, ErrorKind::kConflict);
  const auto clear = service.clear_comparison(a);
  ASSERT_FALSE(clear);
  EXPECT_EQ(clear.error().kind, ErrorKind::kNotFound);
  ASSERT_TRUE(service.set_comparison(a, *parse_comparison(json::object(), true)));
  ASSERT_TRUE(service.swap_comparison(a));
  EXPECT_TRUE(service.clear_comparison(a));
}

TEST_F(ServiceTest, BeyondItsLimitsTheServiceIsBusy) {
  auto a = create();
  create();
  auto request = parse_new_session(json::object(), service.options().defaults);
  const auto third = service.create_session(std::move(*request), t0);
  ASSERT_FALSE(third);
  EXPECT_EQ(third.error().kind, ErrorKind::kBusy);
  EXPECT_EQ(service.sessions().size(), 2u);

  auto first = service.open_session_stream(a);
  ASSERT_TRUE(first);
  EXPECT_EQ(service.health(t0).streams, 1u);
  const auto second = service.open_session_stream(a);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, ErrorKind::kBusy);
  first = Error::of(ErrorKind::kInvalid, "");  // the place is released with its last copy
  EXPECT_EQ(service.health(t0).streams, 0u);
  EXPECT_TRUE(service.open_session_stream(a));
}

TEST_F(ServiceTest, ControlStepsAPausedSessionAndRefusesABadTimeScale) {
  auto s = create();
  const Authorized a = owner(s);
  ASSERT_TRUE(service.control(a, {Action::kPause, std::nullopt}, t0));
  const long long k = s->view().sample.k;
  const auto stepped = service.control(a, {Action::kStep, std::nullopt}, t0 + 1s);
  ASSERT_TRUE(stepped);
  EXPECT_EQ(stepped->sample.k, k + 1);
  const auto bad = service.control(a, {Action::kNone, 1000.0}, t0 + 1s);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().kind, ErrorKind::kInvalid);
  EXPECT_EQ(bad.error().key, "time_scale");
  EXPECT_EQ(s->view().time_scale, kDefaultTimeScale);
}

TEST_F(ServiceTest, DeletedSessionsAreGone) {
  auto s = create();
  ASSERT_TRUE(service.delete_session(owner(s)));
  EXPECT_TRUE(s->channel().closed());
  const auto again = service.session(s->id());
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().kind, ErrorKind::kNotFound);
}

TEST_F(ServiceTest, ACompleteRunAnswersItsSummaryAndTrajectory) {
  auto request = parse_run({{"duration", 2.0}, {"points", 5}, {"columns", {"psi"}}}, service.options());
  ASSERT_TRUE(request);
  const auto a = service.run(*request);
  ASSERT_TRUE(a);
  EXPECT_EQ((*a)["samples"], 2001);
  EXPECT_GE((*a)["trajectory"]["psi"].size(), 2u);  // at most `points` points a column
  EXPECT_LE((*a)["trajectory"]["psi"].size(), 5u);
  EXPECT_FALSE((*a)["trajectory"].contains("tau"));  // only the columns asked for
  EXPECT_EQ((*a)["summary"]["steps"], 2000);
}

TEST_F(ServiceTest, RequestRulesAreCheckedBeforeTheService) {
  ServiceOptions o = options();
  o.max_batch_samples = 1000;
  const auto long_run = parse_run({{"duration", 2.0}}, o);
  ASSERT_FALSE(long_run);
  EXPECT_EQ(long_run.error().key, "duration");
  const json same_key = {{"axes", {{{"key", "chi"}, {"start", 0}, {"stop", 0.01}, {"count", 2}},
                                   {{"key", "chi"}, {"start", 0}, {"stop", 0.02}, {"count", 2}}}}};
  const auto grid = parse_sweep(same_key, o);
  ASSERT_FALSE(grid);
  EXPECT_EQ(grid.error().message, "axes: a grid needs two different keys.");
  const auto control = parse_control({{"action", "fly"}});
  ASSERT_FALSE(control);
  EXPECT_EQ(control.error().key, "action");
  const auto beside = parse_new_session({{"experiment", json::object()}, {"chi", 0.1}}, o.defaults);
  ASSERT_FALSE(beside);
  EXPECT_EQ(beside.error().key, "chi");
}

TEST_F(ServiceTest, ASweepRunsToItsEndAndOnlyItsTokenCancelsIt) {
  const json body = {{"duration", 1.0}, {"axes", {{{"key", "chi"}, {"start", 0}, {"stop", 0.01}, {"count", 3}}}}};
  const auto request = parse_sweep(body, service.options());
  ASSERT_TRUE(request);
  const auto job = service.submit_sweep(*request, "client");
  ASSERT_TRUE(job);
  const auto stranger = service.cancel_sweep(job->id, "");
  ASSERT_FALSE(stranger);
  EXPECT_EQ(stranger.error().kind, ErrorKind::kUnauthorized);
  const auto wrong = service.cancel_sweep(job->id, "nope");
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().kind, ErrorKind::kForbidden);
  // The worker finishes it; wait on its change signal, not on a clock.
  std::uint64_t seen = 0;
  for (int i = 0; i < 200; ++i) {
    const auto v = service.sweep(job->id);
    ASSERT_TRUE(v);
    if (v->status == JobStatus::kDone) break;
    seen = v->version;
    service.batch().wait_change(job->id, seen, Clock::now() + 100ms);
  }
  const auto done = service.sweep(job->id);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->status, JobStatus::kDone);
  EXPECT_EQ(done->rows.size(), 3u);
  EXPECT_EQ(done->rows[2][0], 0.01);  // the swept value beside each row
}

// A note typed into a live run: on the session at once (every stream reads
// it there), in its experiment at its sample, and pausing when asked.
TEST_F(ServiceTest, ANoteTypedIntoARunIsShownRecordedAndMayPause) {
  auto s = create();
  service.manager().tick(t0 + 250ms);
  const std::string hostile = "<img src=x onerror=alert(1)> & \"quotes\"";
  const auto r = service.add_note(owner(s), {hostile, "Watch the rudder.", false}, t0 + 250ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->note.title, hostile);  // as text, whatever it holds
  EXPECT_EQ(r->note.k, 250);
  EXPECT_EQ(r->status, SessionStatus::kRunning);
  const StreamBatch b = s->stream_batch(-1, 10);
  EXPECT_EQ(b.note.text, "Watch the rudder.");
  const auto paused = service.add_note(owner(s), {"Stop here", "", true}, t0 + 250ms);
  ASSERT_TRUE(paused);
  EXPECT_EQ(paused->status, SessionStatus::kPaused);
  EXPECT_EQ(paused->note.index, 1);
  const auto x = service.experiment(s->id());
  ASSERT_TRUE(x);
  ASSERT_EQ(x->events.size(), 2u);  // the two notes (the second pauses where it is)
  EXPECT_EQ(x->events[0].kind, EventKind::kNote);
  EXPECT_EQ(x->events[0].title, hostile);
  EXPECT_EQ(x->events[0].k, 250);
  EXPECT_TRUE(x->events[1].pause);
  // Only the owner may; a bad note changes nothing.
  EXPECT_FALSE(service.authorize(s->id(), "", t0));
  for (const json& bad : {json{{"text", "no title"}}, json{{"title", ""}}, json{{"title", 5}},
                          json{{"title", std::string(kMaxNoteTitle + 1, 'a')}}, json{{"title", "t"}, {"pause", "yes"}},
                          json{{"title", "t"}, {"color", "red"}}}) {
    const auto parsed = parse_note(bad);
    ASSERT_FALSE(parsed) << bad.dump();
    EXPECT_EQ(parsed.error().kind, ErrorKind::kInvalid);
  }
  EXPECT_EQ(service.experiment(s->id())->events.size(), 2u);
}

}  // namespace
}  // namespace usv::server
