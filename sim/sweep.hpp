// Parameter sweeps: a run for every value of one key, or for every pair of
// values of two keys (a grid), spaced linearly or logarithmically. The runs'
// parameters are made and checked here; running them is the caller's (the
// CLI's threads, the server's batch workers).
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "sim/comparison.hpp"
#include "sim/params.hpp"

namespace usv {

enum class Spacing { kLinear, kLog };

struct SweepAxis {
  const ParamSpec* spec = nullptr;  // a real-valued row
  double start = 0, stop = 0;       // both included
  long long count = 1;
  Spacing spacing = Spacing::kLinear;

  // The i-th value: start + (stop - start) i / (count - 1), or, logarithmic,
  // start (stop / start)^(i / (count - 1)), exactly start and stop at its ends.
  double value(long long i) const;
};

// The most runs one sweep may hold.
inline constexpr long long kMaxSweepRuns = 100000;

// A problem with the axis itself (a key that is not numeric, a count below 1,
// logarithmic spacing without positive ends, non-finite ends); nullopt if none.
std::optional<ParamError> check_axis(const SweepAxis& axis);

// The number of runs of one or two axes (their product).
long long sweep_runs(std::span<const SweepAxis> axes);

// The rules of a sweep as a whole (each front end words them its own way):
// one or two axes, a grid's two of different keys, at most `max_runs` runs.
// Reads only the axes' keys and counts (a key may be null: not parsed).
enum class SweepProblem { kAxisCount, kSameKey, kTooManyRuns };
std::optional<SweepProblem> check_sweep(std::span<const SweepAxis> axes, long long max_runs);

// The axes' values of one run, in axis order (a sweep row's first cells).
std::vector<double> axis_values(std::span<const SweepAxis> axes, const Params& run);

// One run of a sweep, the one executor of usv-sim's threads and the
// server's batch workers: the main loop and, with `comparison`, its
// comparison, stepped to the end (sim/comparison.hpp, run_to_end); nullopt
// when keep_going(), asked every 1024 samples, said to stop.
std::optional<ComparedResult> run_sweep_point(const Params& run, const std::optional<Overrides>& comparison,
                                              const std::function<bool()>& keep_going);

// Whether some run, or its comparison, has a link that is not ideal
// (docs/MODEL.md, section 14): then a sweep's rows and a run's CSV carry the
// link's columns.
bool runs_have_link(std::span<const Params> runs, const std::optional<Overrides>& comparison);

// Every run's parameters, the first axis outermost: `base` with each axis's
// value set (a row that sets other keys, chi, first). Each run is validated,
// with `comparison` its comparison too; problems name the run. Precondition:
// one or two axes, each check_axis()-clean, at most kMaxSweepRuns runs.
std::vector<ParamError> sweep_params(const Params& base, std::span<const SweepAxis> axes,
                                     const std::optional<Overrides>& comparison, std::vector<Params>& out);

}  // namespace usv
