// ns per simulated sample: the library (metrics on) against a minimal
// hand-written scalar loop of the same equations, built into this binary;
// and a session's two loops in lockstep (a comparison lane) against one.
//
//   build/bin/usv-bench --benchmark_filter=Sample --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

#include "sim/comparison.hpp"
#include "sim/simulation.hpp"

namespace {

// A result kept from the optimizer, by value: Benchmark 1.9 (Debian 13)
// deprecates DoNotOptimize on a const reference, which an accessor gives.
void keep(double v) { benchmark::DoNotOptimize(v); }

// The same sampled-data loop as sim/ (plant, quantizers, DSC filter, ESO,
// control law, and the auxiliary design on true states), written out once in
// scalars with no metrics and no Sample record. Returns psi at the end.
double hand_loop(const usv::Params& p, long long steps) {
  const double K = p.K, T = p.T, a = p.a;
  const double c1 = p.c1, c2 = p.c2, vs = p.varsigma, eps = p.epsilon, h = p.dt;
  const double a1 = -1 / T, a2 = -a / T, b = K / T;
  // One step per channel, as the library quantizes them.
  auto Q = [](double s, double chi) { return chi > 0 ? chi * std::floor(s / chi + 0.5) : s; };
  const double chi_psi = p.chi_psi, chi_r = p.chi_r, chi_tau = p.chi_tau;
  double psi = p.psi0, r = p.r0;
  double al = 0, z1 = 0, z2 = 0, z3 = 0;   // quantized design
  double ab = 0, w1 = 0, w2 = 0, w3 = 0;   // auxiliary design
  {
    const double x1d = 0, x1dd = 0.5;
    al = -c1 * (Q(psi, chi_psi) - x1d) + x1dd;
    ab = -c1 * (psi - x1d) + x1dd;
  }
  for (long long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * h;
    const double x1d = 5 * std::sin(t / 10), x1dd = 0.5 * std::cos(t / 10);
    const double qp = Q(psi, chi_psi), qr = Q(r, chi_r);
    const double xb = -c1 * (qp - x1d) + x1dd;
    const double tau = (-z3 + (xb - al) / vs - c2 * (qr - al)) / b;
    const double u = Q(tau, chi_tau);
    const double xbb = -c1 * (psi - x1d) + x1dd;
    const double taub = (-w3 + (xbb - ab) / vs - c2 * (r - ab)) / b;
    // RK4 over the 10 states; all inputs held.
    double x[10] = {psi, r, al, z1, z2, z3, ab, w1, w2, w3};
    double k1[10], k2[10], k3[10], k4[10], y[10];
    auto f = [&](const double* s, double* d) {
      d[0] = s[1];
      d[1] = a1 * s[1] + a2 * s[1] * s[1] * s[1] + b * u;
      d[2] = (xb - s[2]) / vs;
      double e = qp - s[3];
      d[3] = s[4] + 3 * e / eps;
      d[4] = s[5] + b * tau + 3 * e / (eps * eps);
      d[5] = e / (eps * eps * eps);
      d[6] = (xbb - s[6]) / vs;
      e = psi - s[7];
      d[7] = s[8] + 3 * e / eps;
      d[8] = s[9] + b * taub + 3 * e / (eps * eps);
      d[9] = e / (eps * eps * eps);
    };
    f(x, k1);
    for (int i = 0; i < 10; ++i) y[i] = x[i] + h / 2 * k1[i];
    f(y, k2);
    for (int i = 0; i < 10; ++i) y[i] = x[i] + h / 2 * k2[i];
    f(y, k3);
    for (int i = 0; i < 10; ++i) y[i] = x[i] + h * k3[i];
    f(y, k4);
    for (int i = 0; i < 10; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    psi = x[0], r = x[1], al = x[2], z1 = x[3], z2 = x[4], z3 = x[5];
    ab = x[6], w1 = x[7], w2 = x[8], w3 = x[9];
  }
  return psi;
}

constexpr long long kSamples = 100'000;  // paper scenario 1: 100 s at dt = 0.001

void BM_SampleHandLoop(benchmark::State& state) {
  usv::Params p;  // paper scenario 1
  for (auto _ : state) {
    benchmark::DoNotOptimize(p);  // keep the compiler from folding the whole run
    benchmark::DoNotOptimize(hand_loop(p, kSamples));
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kSamples),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_SampleLibrary(benchmark::State& state) {
  const usv::Params p;  // paper scenario 1, metrics always on
  for (auto _ : state) {
    auto sim = std::make_unique<usv::Simulation>(p);  // on the heap, as the server holds it
    for (long long k = 0; k < kSamples; ++k) sim->step();
    keep(sim->sample().psi);
    benchmark::DoNotOptimize(sim->metrics().executions_q_tau);
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kSamples),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The library with every link feature on, on every channel (docs/MODEL.md,
// section 14): delay, jitter, bursty loss and a budget that binds on Q(tau).
// The goal: at most 1.3x BM_SampleLibrary.
void BM_SampleLibraryLink(benchmark::State& state) {
  usv::Params p;
  p.delay = p.delay_psi = p.delay_r = p.delay_tau = 2;
  p.jitter = p.jitter_psi = p.jitter_r = p.jitter_tau = 2;
  p.loss = p.loss_psi = p.loss_r = p.loss_tau = 0.05;
  p.burst = p.burst_psi = p.burst_r = p.burst_tau = 3;
  p.budget = p.budget_psi = p.budget_r = p.budget_tau = 15000;
  for (auto _ : state) {
    auto sim = std::make_unique<usv::Simulation>(p);
    for (long long k = 0; k < kSamples; ++k) sim->step();
    keep(sim->sample().psi);
    benchmark::DoNotOptimize(sim->metrics().link_channels[2].not_sent_budget);
  }
  if (usv::Simulation(p).status() != usv::RunStatus::kRunning) state.SkipWithError("the link's setting diverged");
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kSamples),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The main loop and the default comparison (chi = 0) in lockstep, as a
// session with a comparison steps them: ns per sample of the pair.
void BM_SampleLockstep(benchmark::State& state) {
  const usv::Params p;
  const usv::Overrides o = usv::Overrides::unquantized();
  for (auto _ : state) {
    auto run = std::make_unique<usv::Lockstep>(p, o);
    for (long long k = 0; k < kSamples; ++k) run->step();
    keep(run->main().sample().psi);
    keep(run->comparison()->sample().psi);
    benchmark::DoNotOptimize(run->comparison()->metrics().executions_q_tau);
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kSamples),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// A loop's snapshot and its restore (sim/snapshot.hpp), the unit of a
// journal's periodic save: time of each, and the bytes.
void BM_SnapshotAndRestore(benchmark::State& state) {
  usv::Simulation sim{usv::Params{}};
  for (long long k = 0; k < 20000; ++k) sim.step();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::vector<std::uint8_t> snap = sim.snapshot();
    bytes = snap.size();
    auto restored = usv::Simulation::restore(snap);
    keep(restored->sample().psi);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

BENCHMARK(BM_SampleHandLoop)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SnapshotAndRestore)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SampleLibrary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleLibraryLink)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleLockstep)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
