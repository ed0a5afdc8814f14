// The stream writer reuses one document from event to event and writes the
// samples straight as text; what it sends must be what a fresh
// stream_event_json dumped would be: the same id line, the same keys in the
// same order, every number the same double to the bit (the samples' text is
// std::to_chars's shortest, not nlohmann's), whatever the events before it
// held (a comparison that came and went, a divergence, skipped samples,
// fewer or more rows).
#include <gtest/gtest.h>

#include "io/io.hpp"
#include "server/session.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;

// The event as SSE: its id (the stream position of its last row, or where
// the cursor stands when it has none: Session::stream_batch, whose positions
// across resets JournalTest checks), then its JSON.
std::string fresh(const Session& s, const StreamBatch& b) {
  const long long id = b.last_k;
  return "id: " + std::to_string(id) + "\ndata: " +
         stream_event_json(s.id(), s.label(), b).dump(-1, ' ', false, json::error_handler_t::replace) + "\n\n";
}

TEST(StreamEventWriterTest, ReusingItsDocumentSendsWhatAFreshBuildWould) {
  const Clock::time_point t0 = Clock::time_point() + 1000s;
  Session s("00112233aabbccdd", "tok", "a label", Params{}, t0);
  StreamEventWriter w;
  long long cursor = -1;
  int checked = 0;
  auto check = [&](std::size_t rows, const char* what) {
    const StreamBatch b = s.stream_batch(cursor, rows);
    std::string sent = "what the buffer held before";
    w.write(sent, s.id(), s.label(), b);
    const std::string expected = fresh(s, b);
    const std::size_t data = expected.find("data: ") + 6;
    ASSERT_EQ(sent.substr(0, data), expected.substr(0, data)) << what;  // the id line
    ASSERT_TRUE(sent.ends_with("}\n\n")) << what;
    const json got = json::parse(sent.substr(data)), want = json::parse(expected.substr(data));
    EXPECT_EQ(got, want) << what;
    EXPECT_EQ(got.dump(), want.dump()) << what;  // the same keys, in the same order, every number printed the same
    EXPECT_EQ(std::vector<std::string>(got["samples"].size(), ""), std::vector<std::string>(want["samples"].size(), "")) << what;
    cursor = b.last_k;
    ++checked;
  };
  auto at = t0;
  auto step = [&](std::chrono::milliseconds d) { s.advance(at += d, 1000000); };

  step(100ms);
  check(9, "first event");
  step(33ms);
  check(9, "same shape");
  step(33ms);
  check(1, "fewer rows");
  step(200ms);
  check(50, "more rows");
  ASSERT_TRUE(s.set_comparison(Overrides::unquantized()).empty());
  step(33ms);
  check(9, "a comparison appears");
  step(33ms);
  check(9, "comparison again");
  ASSERT_TRUE(s.clear_comparison());
  step(33ms);
  check(9, "the comparison is gone: its columns and object too");
  cursor = 0;
  step(5000ms);  // the ring holds 4096 samples: a cursor at 0 has missed some
  check(9, "skipped samples");
  step(33ms);
  check(9, "no skip again");
  ASSERT_TRUE(s.patch_params([](Params& p) { return io::apply_json({{"delay", 2}, {"loss", 0.05}, {"link_seed", 7}}, p); }).empty());
  step(100ms);
  ASSERT_TRUE(s.stream_batch(cursor, 9).link);
  ASSERT_TRUE(s.view().metrics.link);
  check(9, "the link on: the receivers' columns, the link's metrics");
  ASSERT_TRUE(s.patch_params([](Params& p) {
                 p.dt = 0.01;  // unstable for the paper's gains, on reset
                 return std::vector<ParamError>{};
               }).empty());
  ASSERT_FALSE(s.control(Action::kReset, std::nullopt, at));
  for (int i = 0; i < 200 && s.view().status != SessionStatus::kDiverged; ++i) step(100ms);
  ASSERT_EQ(s.view().status, SessionStatus::kDiverged);
  check(9, "diverged, with a reason");
  ASSERT_TRUE(s.patch_params([](Params& p) {
                 p.dt = 0.001;
                 return std::vector<ParamError>{};
               }).empty());
  ASSERT_FALSE(s.control(Action::kReset, std::nullopt, at));
  step(33ms);
  check(9, "running again: the reason is gone");
  check(9, "nothing new");
  EXPECT_EQ(checked, 13);
}

}  // namespace
}  // namespace usv::server
