// usv-sim: runs the quantized heading loop headless and writes CSV samples,
// a JSON summary, or a parameter sweep.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include "apps/cli.hpp"
#include "io/experiment.hpp"
#include "io/io.hpp"
#include "sim/sweep.hpp"

namespace {

using usv::Params;
using usv::ParamError;
namespace io = usv::io;

namespace cli = usv::cli;

constexpr std::array<cli::Flag, 8> kFlags = {{
    {"shard", "I/N", "with --sweep: only the I-th of N equal slices of its runs, I from 0 to N-1\n"
                     "(slice 0 prints the header); the slices in order, concatenated, are the sweep"},
    {"experiment", "FILE", "replay an experiment file (docs/EXPERIMENTS.md): its parameters, then\n"
                           "its timeline at the samples it records, to its end; --csv and --summary\n"
                           "as for a run (rows of every run of it, t restarting at each reset)"},
    {"csv", "FILE|-", "one row per recorded sample (row k: t_k = k dt)"},
    {"compare", "K=V[,K=V...]",
     "run a comparison loop beside the main one: these keys changed, every other\n"
     "shared (e.g. chi=0); adds cmp_ columns to --csv and to --sweep rows and a\n"
     "\"compare\" object to --summary"},
    {"every", "N", "record samples k = 0, N, 2N, ... (default 1)"},
    {"summary", "FILE|-", "one JSON object of run metrics"},
    {"sweep", "K=A:B:N[:log]", "N runs with K from A to B inclusive (log: spaced by ratio); CSV summary\n"
                               "rows to stdout. Given twice, a grid over both keys (the first outermost)"},
    {"threads", "N", "sweep worker threads (default: all cores)"},
}};

void print_help() {
  std::cout << "usage: usv-sim [--<key> <value> ...] [--config FILE.json] [--csv FILE|-]\n"
               "               [--every N] [--summary FILE|-] [--sweep KEY=START:STOP:COUNT[:log]]...\n"
               "               [--threads N] [--compare KEY=VALUE[,KEY=VALUE...]]\n\n"
               "Simulates the quantized ESO/DSC heading controller on the Norrbin ship model.\n\n"
               "Output:\n"
            << cli::flags_help(kFlags) << "\nParameters (also accepted as keys of --config FILE.json):\n"
            << cli::params_help();
}

int fail_usage(const std::vector<ParamError>& errors) { return cli::report_usage_errors("usv-sim", errors); }

// One --sweep axis: KEY=START:STOP:COUNT, optionally :log (or :linear).
std::optional<ParamError> parse_sweep(const std::string& text, usv::SweepAxis& axis) {
  const auto bad = ParamError{"sweep", "--sweep takes KEY=START:STOP:COUNT[:log], e.g. chi=0:0.01:64 or chi=0.0005:0.05:16:log"};
  const auto eq = text.find('=');
  if (eq == std::string::npos) return bad;
  std::vector<std::string> parts;
  for (std::size_t begin = eq + 1;;) {
    const auto colon = text.find(':', begin);
    parts.push_back(text.substr(begin, colon == std::string::npos ? std::string::npos : colon - begin));
    if (colon == std::string::npos) break;
    begin = colon + 1;
  }
  if (parts.size() < 3 || parts.size() > 4) return bad;
  const std::string key = text.substr(0, eq);
  axis.spec = usv::find_param(key);
  if (axis.spec == nullptr || axis.spec->type != usv::ParamType::kReal) {
    return ParamError{"sweep", "--sweep: '" + key + "' is not a numeric parameter"};
  }
  Params probe;
  if (auto e = usv::set_param_from_text(probe, key, parts[0])) return e;
  axis.start = axis.spec->get(probe);
  if (auto e = usv::set_param_from_text(probe, key, parts[1])) return e;
  axis.stop = axis.spec->get(probe);
  if (!cli::parse_whole(parts[2], 1, usv::kMaxSweepRuns, axis.count)) {
    return ParamError{"sweep", "--sweep: COUNT must be a whole number from 1 to " + std::to_string(usv::kMaxSweepRuns)};
  }
  if (parts.size() == 4) {
    if (parts[3] != "log" && parts[3] != "linear") return ParamError{"sweep", "--sweep: the spacing is log or linear, not '" + parts[3] + "'"};
    axis.spacing = parts[3] == "log" ? usv::Spacing::kLog : usv::Spacing::kLinear;
  }
  if (auto e = usv::check_axis(axis)) return ParamError{"sweep", "--sweep: " + e->message};
  return std::nullopt;
}

// Runs every point of the sweep (one axis, or a grid over two, the first
// outermost) on `threads` workers and prints one CSV row a run (with the
// comparison's metrics after the main loop's when there is one).
int run_sweep(const Params& base, const std::vector<usv::SweepAxis>& axes, const std::optional<usv::Overrides>& compare,
              unsigned threads, long long shard, long long shards) {
  std::vector<Params> runs;
  if (auto errors = usv::sweep_params(base, axes, compare, runs); !errors.empty()) return fail_usage(errors);
  // The link's columns by the whole sweep's runs, not a shard's: every shard
  // prints the same columns.
  const bool with_link = usv::runs_have_link(runs, compare);
  // This shard's slice: runs [shard n / shards, (shard + 1) n / shards).
  const long long all = static_cast<long long>(runs.size());
  runs = std::vector<Params>(runs.begin() + shard * all / shards, runs.begin() + (shard + 1) * all / shards);
  const long long count = static_cast<long long>(runs.size());
  std::vector<usv::ComparedResult> results(runs.size());
  std::atomic<long long> next{0}, done{0};
  const bool progress = isatty(STDERR_FILENO) != 0;
  std::mutex progress_mutex;
  auto worker = [&] {
    for (long long i; (i = next.fetch_add(1)) < count;) {
      results[i] = *usv::run_sweep_point(runs[i], compare, [] { return true; });
      const long long d = ++done;
      if (progress) {
        std::lock_guard lock(progress_mutex);
        const int width = 40, filled = static_cast<int>(width * d / count);
        std::fprintf(stderr, "\r[%s%s] %lld/%lld", std::string(filled, '#').c_str(),
                     std::string(width - filled, ' ').c_str(), d, count);
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (progress) std::fprintf(stderr, "\n");

  std::vector<std::string_view> keys;
  for (const auto& a : axes) keys.push_back(a.spec->key);
  std::string out = shard == 0 ? io::sweep_header(keys, compare.has_value(), with_link) : std::string();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    io::append_sweep_csv_row(out, io::sweep_row(usv::axis_values(axes, runs[i]), results[i].main,
                                                compare ? &results[i].comparison : nullptr, with_link));
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
}

// Whether an experiment's loops have a link that is not ideal at its start
// or after any of its changes (a lesson may switch one on midway).
bool experiment_has_link(const usv::Experiment& x) {
  Params p = x.params;
  if (usv::runs_have_link(std::span(&p, 1), x.compare)) return true;
  for (const usv::ExperimentEvent& e : x.events) {
    if (e.kind == usv::EventKind::kParams) p = usv::with_values(p, e.params);
    const bool cmp = e.kind == usv::EventKind::kCompareSet || e.kind == usv::EventKind::kCompareChange;
    if (usv::link_active(p) || (cmp && usv::link_active(e.overrides.apply(p)))) return true;
  }
  return false;
}

// An output stream to a file or to stdout for "-".
class Output {
 public:
  bool open(const std::string& path) {
    if (path == "-") return true;
    file_.open(path, std::ios::binary | std::ios::trunc);
    return static_cast<bool>(file_);
  }
  std::ostream& stream() { return file_.is_open() ? static_cast<std::ostream&>(file_) : std::cout; }

 private:
  std::ofstream file_;
};

}  // namespace

int main(int argc, char** argv) {
  cli::Parsed args = cli::parse(argc, argv, kFlags);
  if (args.help) {
    print_help();
    return 0;
  }
  std::string csv_path, summary_path;
  std::vector<std::string> sweep_texts;
  long long shard = 0, shards = 1;
  std::optional<usv::Overrides> compare;
  std::string experiment_path;
  long long every = 1, threads = std::max(1u, std::thread::hardware_concurrency());
  for (const auto& [name, value] : args.other) {
    if (name == "csv") csv_path = value;
    if (name == "summary") summary_path = value;
    if (name == "sweep") sweep_texts.push_back(value);
    if (name == "experiment") experiment_path = value;
    if (name == "shard") {
      const auto slash = value.find('/');
      if (slash == std::string::npos || !cli::parse_whole(value.substr(slash + 1), 1, 1000000, shards) ||
          !cli::parse_whole(value.substr(0, slash), 0, shards - 1, shard)) {
        args.errors.push_back({"shard", "--shard takes I/N with 0 <= I < N, like 0/4"});
        shard = 0;
        shards = 1;
      }
    }
    if (name == "compare") {
      compare.emplace();
      cli::parse_overrides(name, value, *compare, args.errors);
    }
    if (name == "every" && !cli::parse_whole(value, 1, 1'000'000'000, every)) {
      args.errors.push_back({"every", "--every must be a whole number of at least 1"});
    }
    if (name == "threads" && !cli::parse_whole(value, 1, 256, threads)) {
      args.errors.push_back({"threads", "--threads must be a whole number from 1 to 256"});
    }
  }
  std::vector<usv::SweepAxis> axes;
  for (const std::string& text : sweep_texts) {
    usv::SweepAxis axis;
    if (auto e = parse_sweep(text, axis)) args.errors.push_back(*e);
    axes.push_back(axis);
  }
  if (shards > 1 && sweep_texts.empty()) args.errors.push_back({"shard", "--shard slices a --sweep"});
  if (!sweep_texts.empty()) {
    // The axes' count is known before they parse; the rest needs them parsed.
    const auto problem = usv::check_sweep(axes, usv::kMaxSweepRuns);
    if (problem == usv::SweepProblem::kAxisCount) {
      args.errors.push_back({"sweep", "--sweep is given once (one key) or twice (a grid)"});
    } else if (problem && args.errors.empty()) {
      args.errors.push_back({"sweep", problem == usv::SweepProblem::kSameKey
                                          ? std::string("a grid needs two different keys")
                                          : "the grid has more than " + std::to_string(usv::kMaxSweepRuns) + " runs"});
    }
    if (!csv_path.empty() || !summary_path.empty()) {
      args.errors.push_back({"sweep", "--sweep writes its own CSV to stdout; drop --csv/--summary"});
    }
  }
  if (compare && args.errors.empty() && sweep_texts.empty()) {
    for (auto& e : usv::validate_comparison(args.params, *compare)) args.errors.push_back(e);
  }
  usv::Experiment experiment;
  if (!experiment_path.empty() && args.errors.empty()) {
    if (!axes.empty() || compare) args.errors.push_back({"experiment", "--experiment replays a file: drop --sweep and --compare"});
    if (args.params != Params{}) {
      args.errors.push_back({"experiment", "--experiment starts from the file's parameters: give them there, not as flags"});
    }
    if (io::json j; cli::read_json_file("experiment", experiment_path, j, args.errors)) {
      for (auto& e : io::experiment_from_json(j, experiment)) {
        args.errors.push_back({e.key, "--experiment " + experiment_path + ": " + e.message});
      }
    }
  }
  if (!args.errors.empty()) return fail_usage(args.errors);
  if (!axes.empty()) return run_sweep(args.params, axes, compare, static_cast<unsigned>(threads), shard, shards);

  // Without an output flag, the summary goes to stdout.
  if (csv_path.empty() && summary_path.empty()) summary_path = "-";
  if (csv_path == "-" && summary_path == "-") {
    return fail_usage({{"summary", "--csv - and --summary - cannot both use stdout"}});
  }
  Output csv, summary;
  if (!csv_path.empty() && !csv.open(csv_path)) {
    return fail_usage({{"csv", "cannot write --csv " + csv_path}});
  }
  if (!summary_path.empty() && !summary.open(summary_path)) {
    return fail_usage({{"summary", "cannot write --summary " + summary_path}});
  }

  std::string buffer;
  // The receivers' columns when either loop's link is not ideal at some
  // point of the run.
  const bool with_link = !experiment_path.empty() ? experiment_has_link(experiment)
                                                  : usv::runs_have_link(std::span(&args.params, 1), compare);
  if (!csv_path.empty()) buffer = io::csv_header(compare.has_value(), with_link);
  auto flush_if_large = [&] {
    if (buffer.size() > (1u << 20)) {
      csv.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    }
  };
  const bool rows = !csv_path.empty();
  usv::RunResult result;
  std::optional<usv::RunResult> compared;
  Params summary_params = args.params;
  int segments = 0;
  if (!experiment_path.empty()) {
    // The CSV has comparison columns when the experiment ever holds a comparison.
    bool any_cmp = experiment.compare.has_value();
    for (const auto& e : experiment.events) any_cmp = any_cmp || e.kind == usv::EventKind::kCompareSet;
    if (rows) buffer = io::csv_header(any_cmp, with_link);
    long long n = 0;
    const usv::ReplayResult r = usv::replay(experiment, [&](const usv::Sample& s, const usv::Sample* c, int, const Params& p,
                                                             const Params* cp) {
      summary_params = p;
      if (!rows || n++ % every != 0) return;
      if (any_cmp) {
        io::append_csv_row(buffer, s, p, c, cp != nullptr ? *cp : p, with_link);
      } else {
        io::append_csv_row(buffer, s, p, with_link);
      }
      flush_if_large();
    });
    result = r.main;
    compared = r.comparison;
    segments = r.segments;
  } else if (compare) {
    const Params cmp_params = compare->apply(args.params);
    const usv::ComparedResult r =
        usv::run(args.params, *compare, [&](const usv::Sample& s, const usv::Sample* c) {
          if (!rows || s.k % every != 0) return;
          io::append_csv_row(buffer, s, args.params, c, cmp_params, with_link);
          flush_if_large();
        });
    result = r.main;
    compared = r.comparison;
  } else {
    result = usv::run(args.params, [&](const usv::Sample& s) {
      if (!rows || s.k % every != 0) return;
      io::append_csv_row(buffer, s, args.params, with_link);
      flush_if_large();
    });
  }
  if (rows) {
    csv.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    csv.stream().flush();
  }
  if (!summary_path.empty()) {
    io::json j = io::summary_to_json(summary_params, result);
    if (compared && compare) j["compare"] = io::comparison_summary_to_json(args.params, *compare, *compared);
    if (segments > 0) j["runs"] = segments;  // an experiment: the runs of it (resets + 1); the rest is the last run's
    summary.stream() << j.dump(2) << "\n";
  }
  if (compared && compared->status == usv::RunStatus::kDiverged) {
    std::cerr << "usv-sim: the comparison diverged (the main loop went on): " << compared->divergence_reason << "\n";
  }
  if (result.status == usv::RunStatus::kDiverged) {
    std::cerr << "usv-sim: the run diverged: " << result.divergence_reason << "\n";
    return 3;
  }
  return 0;
}
