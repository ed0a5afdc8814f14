// Batch sweeps for the server: jobs of many complete runs, done by a bounded
// pool of worker threads that run at the lowest CPU priority (nice 19), so
// that the live sessions' pacer and streams are not the ones that wait.
// Limits: jobs per server and per client, runs per job. Finished jobs keep
// their rows for a while, then are dropped.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/outcome.hpp"
#include "sim/comparison.hpp"
#include "sim/sweep.hpp"

namespace usv::server {

struct BatchOptions {
  unsigned workers = 0;              // 0: one a core
  std::size_t max_jobs = 4;          // queued or running, per server
  std::size_t max_jobs_per_client = 2;
  long long max_runs_per_job = 10000;
  std::chrono::seconds keep_finished{600};
  std::size_t max_finished = 16;     // the oldest finished job goes first beyond this
  std::string id_prefix;             // of every job id: the server's id (random_id)
};

enum class JobStatus { kQueued, kRunning, kDone, kCancelled };
const char* job_status_name(JobStatus s);

// What a sweep job is, as its answers show it.
struct SweepJobView {
  std::string id;
  JobStatus status = JobStatus::kQueued;
  long long total = 0, done = 0;
  std::vector<std::string> columns;  // io::sweep_columns
  nlohmann::json axes;               // as requested
  // Rows of the runs done, in run order from `rows_from`: the longest run of
  // finished rows from there (rows finish nearly in order).
  long long rows_from = 0;
  std::vector<nlohmann::json> rows;
  std::uint64_t version = 0;  // bumps on every finished run and status change
};

struct SubmittedJob {
  std::string id;
  std::string token;  // for cancelling, given to the submitter only
};

class BatchRunner {
 public:
  explicit BatchRunner(BatchOptions options);
  ~BatchRunner();
  BatchRunner(const BatchRunner&) = delete;
  BatchRunner& operator=(const BatchRunner&) = delete;

  // A job of `runs` (their swept values beside each, for the rows); refused
  // beyond the client's jobs (a client limit) or the server's (busy).
  // `columns` are the rows' (io::sweep_columns), `with_link` whether they
  // were made with the link's. Precondition: at most max_runs_per_job runs
  // (the request's rule, checked once, in server/requests.cpp).
  Outcome<SubmittedJob> submit(std::vector<Params> runs, std::vector<std::vector<double>> values,
                      std::optional<Overrides> comparison, std::vector<std::string> columns, bool with_link,
                      nlohmann::json axes, const std::string& client);
  // Stops a queued or running job (the runs done keep their rows), if
  // `token` is the job's: not found, unauthorized (no token) or forbidden
  // (another one) otherwise.
  std::optional<Error> cancel(const std::string& id, const std::string& token);
  // The job, with its rows from `rows_from` on; nullopt if unknown (or dropped).
  std::optional<SweepJobView> view(const std::string& id, long long rows_from = 0) const;
  // Blocks until the job's version differs from `seen` or `deadline`.
  void wait_change(const std::string& id, std::uint64_t seen, std::chrono::steady_clock::time_point deadline) const;
  // Ends the workers (their runs in progress finish first).
  void stop();
  std::size_t active_jobs() const;
  long long max_runs_per_job() const { return options_.max_runs_per_job; }

 private:
  struct Job;
  void work();
  void drop_old_locked(std::chrono::steady_clock::time_point now);

  const BatchOptions options_;
  mutable std::mutex m_;
  mutable std::condition_variable work_cv_, change_cv_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::vector<std::shared_ptr<Job>> queue_;  // active jobs, oldest first
  bool stopping_ = false;
  std::atomic<bool> stop_flag_{false};  // stopping_, for the runs in progress
  std::vector<std::thread> workers_;
};

}  // namespace usv::server
