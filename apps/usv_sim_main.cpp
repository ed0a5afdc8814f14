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
#include "io/io.hpp"

namespace {

using usv::Params;
using usv::ParamError;
namespace io = usv::io;

namespace cli = usv::cli;

constexpr std::array<cli::Flag, 5> kFlags = {{
    {"csv", "FILE|-", "one row per recorded sample (row k: t_k = k dt)"},
    {"every", "N", "record samples k = 0, N, 2N, ... (default 1)"},
    {"summary", "FILE|-", "one JSON object of run metrics"},
    {"sweep", "K=A:B:N", "N runs with K from A to B inclusive; CSV summary rows to stdout"},
    {"threads", "N", "sweep worker threads (default: all cores)"},
}};

void print_help() {
  std::cout << "usage: usv-sim [--<key> <value> ...] [--config FILE.json] [--csv FILE|-]\n"
               "               [--every N] [--summary FILE|-] [--sweep KEY=START:STOP:COUNT]\n"
               "               [--threads N]\n\n"
               "Simulates the quantized ESO/DSC heading controller on the Norrbin ship model.\n\n"
               "Output:\n"
            << cli::flags_help(kFlags) << "\nParameters (also accepted as keys of --config FILE.json):\n"
            << cli::params_help();
}

int fail_usage(const std::vector<ParamError>& errors) { return cli::report_usage_errors("usv-sim", errors); }

struct Sweep {
  const usv::ParamSpec* spec = nullptr;
  double start = 0, stop = 0;
  long long count = 0;
  double value(long long i) const {
    return count == 1 ? start : start + (stop - start) * static_cast<double>(i) / (count - 1);
  }
};

std::optional<ParamError> parse_sweep(const std::string& text, Sweep& sw) {
  const auto eq = text.find('=');
  const auto c1 = text.find(':', eq == std::string::npos ? 0 : eq);
  const auto c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
  if (eq == std::string::npos || c1 == std::string::npos || c2 == std::string::npos) {
    return ParamError{"sweep", "--sweep takes KEY=START:STOP:COUNT, e.g. chi=0:0.01:64"};
  }
  const std::string key = text.substr(0, eq);
  sw.spec = usv::find_param(key);
  if (sw.spec == nullptr || sw.spec->type != usv::ParamType::kReal) {
    return ParamError{"sweep", "--sweep: '" + key + "' is not a numeric parameter"};
  }
  Params probe;
  if (auto e = usv::set_param_from_text(probe, key, text.substr(eq + 1, c1 - eq - 1))) return e;
  sw.start = sw.spec->get(probe);
  if (auto e = usv::set_param_from_text(probe, key, text.substr(c1 + 1, c2 - c1 - 1))) return e;
  sw.stop = sw.spec->get(probe);
  if (!cli::parse_whole(text.substr(c2 + 1), 1, 100000, sw.count)) {
    return ParamError{"sweep", "--sweep: COUNT must be a whole number from 1 to 100000"};
  }
  return std::nullopt;
}

// Runs every point of the sweep on `threads` workers and prints one CSV row a run.
int run_sweep(const Params& base, const Sweep& sw, unsigned threads) {
  std::vector<Params> runs(static_cast<std::size_t>(sw.count), base);
  std::vector<ParamError> errors;
  for (long long i = 0; i < sw.count; ++i) {
    sw.spec->set(runs[i], sw.value(i));
    for (auto& e : usv::validate(runs[i])) {
      errors.push_back({e.key, "sweep run " + std::to_string(i) + ": " + e.message});
    }
  }
  if (!errors.empty()) return fail_usage(errors);

  std::vector<usv::RunResult> results(runs.size());
  std::atomic<long long> next{0}, done{0};
  const bool progress = isatty(STDERR_FILENO) != 0;
  std::mutex progress_mutex;
  auto worker = [&] {
    for (long long i; (i = next.fetch_add(1)) < sw.count;) {
      results[i] = usv::run(runs[i]);
      const long long d = ++done;
      if (progress) {
        std::lock_guard lock(progress_mutex);
        const int width = 40, filled = static_cast<int>(width * d / sw.count);
        std::fprintf(stderr, "\r[%s%s] %lld/%lld", std::string(filled, '#').c_str(),
                     std::string(width - filled, ' ').c_str(), d, sw.count);
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (progress) std::fprintf(stderr, "\n");

  std::string out = std::string(sw.spec->key) +
                    ",steps,executions_tau,executions_q_tau,messages_q_psi,messages_q_r,"
                    "messages_q_tau,rms_heading_error,max_abs_heading_error,diverged,reason,"
                    "bits_fixed_q_psi,bits_fixed_q_r,bits_fixed_q_tau,bits_delta_q_psi,bits_delta_q_r,"
                    "bits_delta_q_tau,bits_per_s_fixed,bits_per_s_delta\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = results[i];
    const auto& m = r.metrics;
    out += usv::format_number(sw.spec->get(runs[i])) + ',' + std::to_string(r.steps) + ',' +
           std::to_string(m.executions_tau) + ',' + std::to_string(m.executions_q_tau) + ',' +
           std::to_string(m.q_psi.messages) + ',' + std::to_string(m.q_r.messages) + ',' +
           std::to_string(m.q_tau.messages) + ',' + usv::format_number(m.rms_heading_error) + ',' +
           usv::format_number(m.max_abs_heading_error) + ',' +
           (r.status == usv::RunStatus::kDiverged ? "true" : "false") + ",\"" + r.divergence_reason + "\"";
    const long long fixed = m.q_psi.bits_fixed + m.q_r.bits_fixed + m.q_tau.bits_fixed;
    const long long delta = m.q_psi.bits_delta + m.q_r.bits_delta + m.q_tau.bits_delta;
    for (long long v : {m.q_psi.bits_fixed, m.q_r.bits_fixed, m.q_tau.bits_fixed, m.q_psi.bits_delta,
                        m.q_r.bits_delta, m.q_tau.bits_delta}) {
      out += ',' + std::to_string(v);
    }
    const double seconds = m.duration_s > 0 ? m.duration_s : 1.0;
    out += ',' + usv::format_number(static_cast<double>(fixed) / seconds) + ',' +
           usv::format_number(static_cast<double>(delta) / seconds) + '\n';
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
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
  std::string csv_path, summary_path, sweep_text;
  long long every = 1, threads = std::max(1u, std::thread::hardware_concurrency());
  for (const auto& [name, value] : args.other) {
    if (name == "csv") csv_path = value;
    if (name == "summary") summary_path = value;
    if (name == "sweep") sweep_text = value;
    if (name == "every" && !cli::parse_whole(value, 1, 1'000'000'000, every)) {
      args.errors.push_back({"every", "--every must be a whole number of at least 1"});
    }
    if (name == "threads" && !cli::parse_whole(value, 1, 256, threads)) {
      args.errors.push_back({"threads", "--threads must be a whole number from 1 to 256"});
    }
  }
  Sweep sweep;
  if (!sweep_text.empty()) {
    if (auto e = parse_sweep(sweep_text, sweep)) args.errors.push_back(*e);
    if (!csv_path.empty() || !summary_path.empty()) {
      args.errors.push_back({"sweep", "--sweep writes its own CSV to stdout; drop --csv/--summary"});
    }
  }
  if (!args.errors.empty()) return fail_usage(args.errors);
  if (!sweep_text.empty()) return run_sweep(args.params, sweep, static_cast<unsigned>(threads));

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
  if (!csv_path.empty()) buffer = io::csv_header();
  const usv::RunResult result = usv::run(args.params, [&](const usv::Sample& s) {
    if (csv_path.empty() || s.k % every != 0) return;
    io::append_csv_row(buffer, s, args.params);
    if (buffer.size() > (1u << 20)) {
      csv.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    }
  });
  if (!csv_path.empty()) {
    csv.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    csv.stream().flush();
  }
  if (!summary_path.empty()) {
    summary.stream() << io::summary_to_json(args.params, result).dump(2) << "\n";
  }
  if (result.status == usv::RunStatus::kDiverged) {
    std::cerr << "usv-sim: the run diverged: " << result.divergence_reason << "\n";
    return 3;
  }
  return 0;
}
