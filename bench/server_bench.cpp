// What one stream event costs the server, piece by piece: the batch copied
// out of the session (under its lock), the nlohmann-json document built from
// it, that document written as text, and both as the stream hub does them
// (the document of the previous event reused). Arg 1: with a comparison. A session is stepped for one
// second first, so the batch is the default stream's (30 events/s, 250
// samples/s: 9 rows of every streamed column).
//
//   build/bin/usv-server-bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "server/session.hpp"
#include "server/stream_limits.hpp"
#include "server/views.hpp"

namespace {

using namespace usv;
using namespace usv::server;

struct Fixture {
  explicit Fixture(bool compare)
      : session("0123456789abcdef", "token", "bench", Params{}, Clock::now(),
                compare ? std::optional<Overrides>(Overrides::unquantized()) : std::nullopt) {
    session.advance(Clock::now() + std::chrono::seconds(1), 2000);
    rows = static_cast<std::size_t>((kDefaultSamplesPerSecond + kDefaultEventRate - 1) / kDefaultEventRate);
    cursor = session.stream_batch(-1, 1).last_k - static_cast<long long>(rows) * 4;
  }
  Session session;
  std::size_t rows;
  long long cursor;
};

void BM_StreamBatch(benchmark::State& state) {
  Fixture f(state.range(0) != 0);
  for (auto _ : state) benchmark::DoNotOptimize(f.session.stream_batch(f.cursor, f.rows));
}

void BM_StreamEventJson(benchmark::State& state) {
  Fixture f(state.range(0) != 0);
  const StreamBatch b = f.session.stream_batch(f.cursor, f.rows);
  for (auto _ : state) benchmark::DoNotOptimize(stream_event_json(f.session.id(), f.session.label(), b));
}

void BM_StreamEventDump(benchmark::State& state) {
  Fixture f(state.range(0) != 0);
  const json j = stream_event_json(f.session.id(), f.session.label(), f.session.stream_batch(f.cursor, f.rows));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = j.dump(-1, ' ', false, json::error_handler_t::replace);
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

// What a stream hub sends: the same text, written over the document of the
// stream's previous event (StreamEventWriter) instead of a fresh one.
void BM_StreamEventWriter(benchmark::State& state) {
  Fixture f(state.range(0) != 0);
  const StreamBatch b = f.session.stream_batch(f.cursor, f.rows);
  StreamEventWriter w;
  for (auto _ : state) {
    std::string text;  // every event's own, as the hub's shared events have it
    benchmark::DoNotOptimize(w.write(text, f.session.id(), f.session.label(), b).data());
  }
}

}  // namespace

BENCHMARK(BM_StreamBatch)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamEventJson)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamEventDump)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamEventWriter)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
