// The comparison lane (docs/MODEL.md, section 13): a second, complete closed
// loop beside the main one, whose parameters are the main loop's with a few
// overrides, advanced by the same samples k.
#pragma once

#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "sim/params.hpp"
#include "sim/simulation.hpp"

namespace usv {

// What the comparison's columns are called wherever they sit beside the main
// loop's: cmp_psi beside psi, in the CSV, the stream and the schema.
inline constexpr std::string_view kComparisonPrefix = "cmp_";

// One parameter the comparison sets to its own value.
using Override = ParamValue;

// True for the keys both loops share and the comparison cannot override:
// the sample period and the run length (the two loops step the same samples).
bool shared_with_comparison(const ParamSpec& spec);

// The comparison's overrides, kept in table order.
class Overrides {
 public:
  // The default comparison: chi = 0, the same ship without quantization.
  static Overrides unquantized();

  // Sets `key` to `value` (replacing an earlier override of it). An unknown or
  // shared key is refused and nothing changes. Ranges are validate()'s.
  std::optional<ParamError> set(std::string_view key, double value);
  void erase(std::string_view key);
  std::span<const Override> items() const { return items_; }
  bool empty() const { return items_.empty(); }
  bool operator==(const Overrides&) const = default;

  // The main loop's parameters with the overrides applied, rows that set other
  // keys (chi) first, so that a per-channel override given beside chi wins.
  Params apply(const Params& main) const;

  // The overrides that turn apply(main) back into `main`: every overridden
  // key, and every key it sets, at main's value. For a swap of the two loops.
  Overrides inverse(const Params& main) const;

 private:
  std::vector<Override> items_;
};

// Every problem with the comparison's parameters apply(main), each message
// saying that it is the comparison's. Empty when the comparison can run.
std::vector<ParamError> validate_comparison(const Params& main, const Overrides& o);

// The main loop and, optionally, its comparison, in lockstep: both are at the
// same sample k until the comparison diverges (it then stops alone, with its
// last finite sample), and neither steps once the main loop has diverged.
class Lockstep {
 public:
  // Preconditions: validate(main) and, with a comparison, validate_comparison()
  // are empty. Both loops start at sample 0 from their own parameters.
  explicit Lockstep(const Params& main, const std::optional<Overrides>& comparison = std::nullopt);

  void step();

  // Applies the live keys of `main` to the main loop, and of `main` with the
  // overrides to the comparison, between the same two samples.
  void apply_live(const Params& main);

  // Starts or replaces the comparison. At sample 0 it is a new run of the
  // main loop's parameters in force with the overrides; later, a copy of the
  // main loop at this sample (its state, history and metrics) to which
  // `requested` with the overrides is applied live, so that the two part
  // from here on. Keys that are not live take effect at the next reset.
  void set_comparison(const Overrides& o, const Params& requested);
  // Changes the overrides of the running comparison live; keys that are not
  // live take effect at the next reset. Precondition: has_comparison().
  void change_comparison(const Overrides& o, const Params& requested);
  void clear_comparison();

  // The comparison becomes the main loop and the main loop the comparison:
  // `requested` becomes requested-with-overrides and the overrides their
  // inverse. Precondition: has_comparison() and the comparison is running.
  void swap(Params& requested);

  const Simulation& main() const { return main_; }
  bool has_comparison() const { return cmp_.has_value(); }
  const Simulation* comparison() const { return cmp_ ? &*cmp_ : nullptr; }
  const Overrides* overrides() const { return cmp_ ? &overrides_ : nullptr; }
  // The sample at which the comparison was set (0 when from the start).
  long long comparison_from_k() const { return cmp_from_k_; }

  // Both loops' whole state, the overrides and where the comparison was set,
  // exact to the bit (sim/snapshot.hpp): a restore continues the same runs.
  // restore() answers nullopt for bytes that are not such a snapshot of this
  // build (or name a key it does not know).
  std::vector<std::uint8_t> snapshot() const;
  static std::optional<Lockstep> restore(const std::vector<std::uint8_t>& bytes);

 private:
  Lockstep(Simulation main, std::optional<Simulation> cmp, Overrides o, long long from_k)
      : main_(std::move(main)), cmp_(std::move(cmp)), overrides_(std::move(o)), cmp_from_k_(from_k) {}
  Simulation main_;
  std::optional<Simulation> cmp_;
  Overrides overrides_;
  long long cmp_from_k_ = 0;
};

// Steps `run` to the end of the main loop's duration (or until it diverges),
// asking keep_going() every 1024 samples; false if it stopped early. The
// loops' samples and metrics are those of the batch runs below.
template <class KeepGoing>
bool run_to_end(Lockstep& run, KeepGoing&& keep_going) {
  const Simulation& main = run.main();
  while (main.sample().k < main.total_steps() && main.status() == RunStatus::kRunning) {
    run.step();
    if ((main.sample().k & 1023) == 0 && !keep_going()) return false;
  }
  return true;
}

// The outcome of a batch run with a comparison.
struct ComparedResult {
  RunResult main, comparison;
};

// Runs samples k = 0 .. round(duration/dt) of both loops, calling
// on_sample(const Sample& main, const Sample* cmp) for each, cmp null once
// the comparison has diverged; stops early if the main loop diverges.
template <class OnSample>
ComparedResult run(const Params& params, const Overrides& o, OnSample&& on_sample) {
  Lockstep run(params, o);
  auto cmp_running = [&] { return run.comparison()->status() == RunStatus::kRunning; };
  on_sample(run.main().sample(), &run.comparison()->sample());
  while (run.main().sample().k < run.main().total_steps() && run.main().status() == RunStatus::kRunning) {
    run.step();
    if (run.main().status() == RunStatus::kRunning) {
      on_sample(run.main().sample(), cmp_running() ? &run.comparison()->sample() : nullptr);
    }
  }
  return {run_result(run.main()), run_result(*run.comparison())};
}

}  // namespace usv
