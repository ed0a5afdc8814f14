// Parameter sweeps: a run for every value of one key, or for every pair of
// values of two keys (a grid), spaced linearly or logarithmically. The runs'
// parameters are made and checked here; running them is the caller's (the
// CLI's threads, the server's batch workers).
#pragma once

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

// Every run's parameters, the first axis outermost: `base` with each axis's
// value set (a row that sets other keys, chi, first). Each run is validated,
// with `comparison` its comparison too; problems name the run. Precondition:
// one or two axes, each check_axis()-clean, at most kMaxSweepRuns runs.
std::vector<ParamError> sweep_params(const Params& base, std::span<const SweepAxis> axes,
                                     const std::optional<Overrides>& comparison, std::vector<Params>& out);

}  // namespace usv
