#include "sim/sweep.hpp"

#include "sim/link.hpp"

#include <cmath>
#include <string>

namespace usv {

double SweepAxis::value(long long i) const {
  if (count <= 1) return start;
  const double n = static_cast<double>(count - 1);
  if (spacing == Spacing::kLinear) return start + (stop - start) * static_cast<double>(i) / n;
  if (i <= 0) return start;
  if (i >= count - 1) return stop;
  return std::exp(std::log(start) + (std::log(stop) - std::log(start)) * (static_cast<double>(i) / n));
}

std::optional<ParamError> check_axis(const SweepAxis& a) {
  if (a.spec == nullptr || a.spec->type != ParamType::kReal) {
    return ParamError{a.spec ? std::string(a.spec->key) : "", "A sweep's key must be a numeric parameter."};
  }
  const std::string key(a.spec->key);
  if (!std::isfinite(a.start) || !std::isfinite(a.stop)) {
    return ParamError{key, "The sweep of " + key + " needs finite start and stop values."};
  }
  if (a.count < 1 || a.count > kMaxSweepRuns) {
    return ParamError{key, "The sweep of " + key + " needs a count from 1 to " + std::to_string(kMaxSweepRuns) + "."};
  }
  if (a.spacing == Spacing::kLog && !(a.start > 0 && a.stop > 0)) {
    return ParamError{key, "A logarithmic sweep of " + key + " needs start and stop above 0."};
  }
  return std::nullopt;
}

long long sweep_runs(std::span<const SweepAxis> axes) {
  long long n = 1;
  for (const SweepAxis& a : axes) n *= a.count;
  return n;
}

std::optional<SweepProblem> check_sweep(std::span<const SweepAxis> axes, long long max_runs) {
  if (axes.empty() || axes.size() > 2) return SweepProblem::kAxisCount;
  if (axes.size() == 2 && axes[0].spec == axes[1].spec) return SweepProblem::kSameKey;
  if (sweep_runs(axes) > max_runs) return SweepProblem::kTooManyRuns;
  return std::nullopt;
}

std::vector<double> axis_values(std::span<const SweepAxis> axes, const Params& run) {
  std::vector<double> v;
  for (const SweepAxis& a : axes) v.push_back(a.spec->get(run));
  return v;
}

std::optional<ComparedResult> run_sweep_point(const Params& run, const std::optional<Overrides>& comparison,
                                              const std::function<bool()>& keep_going) {
  Lockstep loops(run, comparison);
  if (!run_to_end(loops, keep_going)) return std::nullopt;
  return ComparedResult{run_result(loops.main()), comparison ? run_result(*loops.comparison()) : RunResult{}};
}

std::vector<ParamError> sweep_params(const Params& base, std::span<const SweepAxis> axes,
                                     const std::optional<Overrides>& comparison, std::vector<Params>& out) {
  out.clear();
  std::vector<ParamError> errors;
  const long long inner = axes.size() > 1 ? axes[1].count : 1;
  const long long runs = sweep_runs(axes);
  out.reserve(static_cast<std::size_t>(runs));
  for (long long n = 0; n < runs; ++n) {
    const long long idx[2] = {n / inner, n % inner};
    std::vector<ParamValue> values;
    for (std::size_t a = 0; a < axes.size(); ++a) values.push_back({axes[a].spec, axes[a].value(idx[a])});
    const Params p = with_values(base, values);
    auto problems = validate(p);
    if (problems.empty() && comparison) problems = validate_comparison(p, *comparison);
    for (auto& e : problems) errors.push_back({e.key, "sweep run " + std::to_string(n) + ": " + e.message});
    if (errors.size() > 20) break;  // enough to say what is wrong
    out.push_back(p);
  }
  return errors;
}

bool runs_have_link(std::span<const Params> runs, const std::optional<Overrides>& comparison) {
  for (const Params& p : runs) {
    if (link_active(p) || (comparison && link_active(comparison->apply(p)))) return true;
  }
  return false;
}

}  // namespace usv
