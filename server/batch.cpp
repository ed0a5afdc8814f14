#include "server/batch.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>

#include "io/io.hpp"
#include "server/ids.hpp"

namespace usv::server {

using SteadyClock = std::chrono::steady_clock;

const char* job_status_name(JobStatus s) {
  switch (s) {
    case JobStatus::kQueued: return "queued";
    case JobStatus::kRunning: return "running";
    case JobStatus::kDone: return "done";
    case JobStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

struct BatchRunner::Job {
  std::string id, token, client;
  std::vector<Params> runs;
  std::vector<std::vector<double>> values;
  std::optional<Overrides> comparison;
  std::vector<std::string> columns;
  bool with_link = false;  // the rows carry the link's columns
  nlohmann::json axes;
  JobStatus status = JobStatus::kQueued;
  long long next = 0;  // the next run to hand out
  long long done = 0;
  std::vector<nlohmann::json> rows;  // null until the run is done
  std::atomic<bool> cancelled{false};  // read by the workers without the lock
  std::uint64_t version = 0;
  SteadyClock::time_point finished_at{};
  bool active() const { return status == JobStatus::kQueued || status == JobStatus::kRunning; }
};

BatchRunner::BatchRunner(BatchOptions options) : options_(options) {
  const unsigned n = options_.workers > 0 ? options_.workers : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < n; ++i) workers_.emplace_back([this] { work(); });
}

BatchRunner::~BatchRunner() { stop(); }

void BatchRunner::stop() {
  {
    std::lock_guard lock(m_);
    if (stopping_) return;
    stopping_ = true;
    stop_flag_ = true;
  }
  work_cv_.notify_all();
  change_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

Outcome<SubmittedJob> BatchRunner::submit(std::vector<Params> runs, std::vector<std::vector<double>> values,
                                 std::optional<Overrides> comparison, std::vector<std::string> columns,
                                 bool with_link, nlohmann::json axes, const std::string& client) {
  const long long total = static_cast<long long>(runs.size());
  std::lock_guard lock(m_);
  if (stopping_) return Error::of(ErrorKind::kBusy, "The server is stopping.");
  drop_old_locked(SteadyClock::now());
  const std::size_t mine = static_cast<std::size_t>(
      std::count_if(queue_.begin(), queue_.end(), [&](const auto& j) { return j->client == client; }));
  if (mine >= options_.max_jobs_per_client) {
    return Error::of(ErrorKind::kClientLimit,
                     "You already have " + std::to_string(mine) +
                         " sweeps queued or running (the most a client may have): wait for one or cancel it.");
  }
  if (queue_.size() >= options_.max_jobs) {
    return Error::of(ErrorKind::kBusy, "The server already runs its maximum of " + std::to_string(options_.max_jobs) +
                                           " sweeps; try again when one has finished.");
  }
  auto job = std::make_shared<Job>();
  do {
    job->id = random_id(options_.id_prefix);
  } while (jobs_.count(job->id) != 0);
  job->token = random_hex(16);
  job->client = client;
  job->runs = std::move(runs);
  job->values = std::move(values);
  job->comparison = std::move(comparison);
  job->columns = std::move(columns);
  job->with_link = with_link;
  job->axes = std::move(axes);
  job->rows.assign(job->runs.size(), nullptr);
  if (total == 0) job->status = JobStatus::kDone;
  jobs_[job->id] = job;
  if (job->active()) queue_.push_back(job);
  work_cv_.notify_all();
  return SubmittedJob{job->id, job->token};
}

std::optional<Error> BatchRunner::cancel(const std::string& id, const std::string& token) {
  std::lock_guard lock(m_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return Error::of(ErrorKind::kNotFound, "No sweep with id '" + id + "'.");
  Job& job = *it->second;
  if (!same_token(token, job.token)) {
    return Error::of(token.empty() ? ErrorKind::kUnauthorized : ErrorKind::kForbidden,
                     "Cancelling needs the token that the sweep's submission answered.");
  }
  if (job.active()) {
    job.status = JobStatus::kCancelled;
    job.cancelled = true;
    job.finished_at = SteadyClock::now();
    ++job.version;
    std::erase(queue_, it->second);
    change_cv_.notify_all();
  }
  return std::nullopt;
}

std::optional<SweepJobView> BatchRunner::view(const std::string& id, long long rows_from) const {
  std::lock_guard lock(m_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  const Job& job = *it->second;
  SweepJobView v;
  v.id = job.id;
  v.status = job.status;
  v.total = static_cast<long long>(job.runs.size());
  v.done = job.done;
  v.columns = job.columns;
  v.axes = job.axes;
  v.version = job.version;
  v.rows_from = std::max<long long>(0, rows_from);
  for (long long i = v.rows_from; i < v.total && !job.rows[static_cast<std::size_t>(i)].is_null(); ++i) {
    v.rows.push_back(job.rows[static_cast<std::size_t>(i)]);
  }
  return v;
}

void BatchRunner::wait_change(const std::string& id, std::uint64_t seen, SteadyClock::time_point deadline) const {
  std::unique_lock lock(m_);
  change_cv_.wait_until(lock, deadline, [&] {
    auto it = jobs_.find(id);
    return stopping_ || it == jobs_.end() || it->second->version != seen;
  });
}

std::size_t BatchRunner::active_jobs() const {
  std::lock_guard lock(m_);
  return queue_.size();
}

void BatchRunner::drop_old_locked(SteadyClock::time_point now) {
  std::vector<std::shared_ptr<Job>> finished;
  for (const auto& [id, job] : jobs_) {
    if (!job->active()) finished.push_back(job);
  }
  std::sort(finished.begin(), finished.end(), [](const auto& a, const auto& b) { return a->finished_at < b->finished_at; });
  for (std::size_t i = 0; i < finished.size(); ++i) {
    const bool too_many = finished.size() - i > options_.max_finished;
    if (too_many || now - finished[i]->finished_at > options_.keep_finished) jobs_.erase(finished[i]->id);
  }
}

void BatchRunner::work() {
  // The lowest nice value: beside a busy thread of normal priority this one
  // gets about 1.5% of the core (the kernel's weights 15 against 1024), so the
  // live sessions hardly notice it, yet it never starves outright and so
  // always notices a cancel or a stop. (SCHED_IDLE could starve it for as long
  // as the cores stay busy, and lowering one's priority needs no privilege
  // while raising it again would.)
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
  std::unique_lock lock(m_);
  while (true) {
    work_cv_.wait(lock, [&] {
      return stopping_ || std::any_of(queue_.begin(), queue_.end(), [](const auto& j) {
               return j->next < static_cast<long long>(j->runs.size());
             });
    });
    if (stopping_) return;
    std::shared_ptr<Job> job;
    for (const auto& j : queue_) {
      if (j->next < static_cast<long long>(j->runs.size())) {
        job = j;
        break;
      }
    }
    const long long i = job->next++;
    if (job->status == JobStatus::kQueued) {
      job->status = JobStatus::kRunning;
      ++job->version;
    }
    const Params params = job->runs[static_cast<std::size_t>(i)];
    const std::optional<Overrides> comparison = job->comparison;
    lock.unlock();
    const auto r = run_sweep_point(params, comparison, [&] { return !stop_flag_.load() && !job->cancelled.load(); });
    lock.lock();
    if (!r || job->status != JobStatus::kRunning) continue;  // cancelled or stopping meanwhile
    job->rows[static_cast<std::size_t>(i)] =
        io::sweep_row(job->values[static_cast<std::size_t>(i)], r->main, comparison ? &r->comparison : nullptr,
                      job->with_link);
    ++job->done;
    ++job->version;
    if (job->done == static_cast<long long>(job->runs.size())) {
      job->status = JobStatus::kDone;
      job->finished_at = SteadyClock::now();
      std::erase(queue_, job);
    }
    change_cv_.notify_all();
  }
}

}  // namespace usv::server
