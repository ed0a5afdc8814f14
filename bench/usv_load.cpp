// usv-load: a bounded load program for usv-server. It starts the server as a
// child process on a free loopback port, then measures, in phases:
//   1. churn:  N cycles of create session / open stream / first event / close / delete,
//              with the server's threads and resident memory before and after;
//   2. frames: F connected clients asking for a 640x480 frame at the same instant, in rounds;
//   3. load:   C concurrent streaming clients, each on its own session at 30 events/s,
//              plus a /api/health poller and parameter-change probes, for S seconds;
//   4. stop:   SIGTERM with all C streams open, and the time to a clean exit.
// Every loop is bounded in count and time; all traffic stays on 127.0.0.1.
//
// With --followers, the load phase's clients all stream one session (a class
// watching the teacher's run) and the probes change that session. With
// --slow-readers N, N more streams are opened with a small receive buffer
// and never read: the server should drop them and the others not notice.
//
// With --class N, the load phase is a class: a teacher makes one, N
// students join it by code (each from an address of its own, as behind the
// proxy of a school; the server trusts 127.0.0.1 as that proxy) and stream
// their own sessions, the teacher's view is fetched twice a second as its
// page does, and every 10 s the teacher sends a note and pushes a setting.
//
// With --compare, every session of the load phase holds a comparison lane
// (the default, chi = 0): two loops stepped and streamed a session. With
// --sweep-runs N, a batch sweep of N runs (chi from 0 to 0.05, 100 s each)
// is submitted as the load window opens, and its progress is reported.
//
//   build/bin/usv-load --server build/bin/usv-server --clients 200 --seconds 20 --churn 1000
#include <signal.h>
#include <spawn.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <curl/curl.h>
#include <nlohmann/json.hpp>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "sim/experiment.hpp"

#include <httplib.h>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
using namespace usv;  // the replay check: experiments, samples

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// "12, 15, 9" (whole milliseconds), or "none".
std::string ms_list(const std::vector<double>& v) {
  std::string out;
  for (const double x : v) out.append(out.empty() ? "" : ", ").append(std::to_string(static_cast<long long>(x + 0.5)));
  return out.empty() ? "none" : out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * (v.size() - 1) + 0.5));
  return v[i];
}

struct ProcStats {
  double cpu_s = 0;  // user + system
  long rss_kb = 0;
  long threads = 0;
};

// This program's own CPU seconds (every thread), to say what the load costs.
double self_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

ProcStats proc_stats(pid_t pid) {
  ProcStats s;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_kb = std::stol(line.substr(6));
    if (line.rfind("Threads:", 0) == 0) s.threads = std::stol(line.substr(8));
  }
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close = all.rfind(')');
  if (close != std::string::npos) {
    std::istringstream rest(all.substr(close + 2));
    std::string field;
    unsigned long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14) utime = std::stoul(field);
      if (i == 15) stime = std::stoul(field);
    }
    s.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  return s;
}

// Reads the number after the first (or the last) "key": in a JSON text
// without parsing it all. The server writes keys in sorted order, so the
// event's own "t" is the last "t" (after the "samples" object's "t" column)
// and near the end, and "params_version" comes before the samples.
bool find_number(std::string_view text, std::string_view key, double& out, bool last) {
  char k[64];
  const int n = std::snprintf(k, sizeof k, "\"%.*s\":", static_cast<int>(key.size()), key.data());
  const std::string_view needle(k, static_cast<std::size_t>(n));
  const auto pos = last ? text.rfind(needle) : text.find(needle);
  if (pos == std::string_view::npos) return false;
  std::from_chars(text.data() + pos + static_cast<std::size_t>(n), text.data() + text.size(), out);
  return true;
}

struct Options {
  std::string server = "build/bin/usv-server";
  int clients = 200;
  double seconds = 20;
  int churn = 1000;
  int probes = 100;
  int frame_clients = 10;
  int frame_requests = 30;  // per frame client
  bool check = false;  // test mode: exit 1 unless the run behaved (no timing asserts)
  bool compare = false;  // the load phase's sessions each hold a comparison
  int sweep_runs = 0;     // a batch sweep of this many runs during the load window
  int client_threads = 2;  // threads the streaming clients share
  bool followers = false;  // every client streams one session
  int slow_readers = 0;    // streams opened and never read
  std::string state_dir = "none";  // the server's journal (--state-dir)
  // > 0: at this many seconds into the load window, the server is killed
  // (SIGKILL) and started again on the same port and state directory; the
  // streams reconnect with Last-Event-ID, and --check checks the restore.
  double restart_at = 0;
  int class_size = 0;  // > 0: the load phase is a class of this many students (--class)
};

struct Server {
  pid_t pid = -1;
  int port = -1;
};

Server start_server(const Options& o, int port = 0) {
  int out[2];
  if (pipe(out) != 0) return {};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, out[0]);
  // Room above the load for streams whose clients just left: a closed stream
  // holds its slot until the server notices (within ~50 ms).
  const std::string streams = std::to_string(o.clients + o.slow_readers + 100),
                    sessions = std::to_string(o.clients + o.slow_readers + 50);
  std::vector<std::string> args = {o.server, "--host", "127.0.0.1", "--port", std::to_string(port),
                                   "--max-streams", streams, "--max-sessions", sessions, "--state-dir", o.state_dir};
  if (o.class_size > 0) args.insert(args.end(), {"--proxy", "127.0.0.1"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  Server s;
  if (posix_spawn(&s.pid, o.server.c_str(), &fa, nullptr, argv.data(), environ) != 0) s.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  close(out[1]);
  // The server prints "usv-server: serving http://127.0.0.1:PORT/".
  std::string line;
  char c;
  while (s.pid > 0 && read(out[0], &c, 1) == 1 && c != '\n') line += c;
  close(out[0]);
  const auto url = line.find("http://");
  const auto colon = url == std::string::npos ? url : line.find(':', url + 7);
  if (colon != std::string::npos) s.port = std::atoi(line.c_str() + colon + 1);
  return s;
}

struct Session {
  std::string id, token;
};

Session create(httplib::Client& c, bool compare = false, bool coarse = false) {
  json body = json::object();
  if (compare) body["compare"] = {{"chi", 0}};
  if (coarse) {  // 100 samples a second, so that the stream carries every one (and filters that suit that step)
    body["dt"] = 0.01;
    body["varsigma"] = 0.05;
    body["epsilon"] = 0.05;
  }
  auto r = c.Post("/api/sessions", body.dump(), "application/json");
  if (!r || r->status != 201) return {};
  const json j = json::parse(r->body);
  return {j["id"], j["token"]};
}

// --class: the class, made by its teacher.
struct ClassRun {
  std::string id, token, code;
};

ClassRun make_class(httplib::Client& c) {
  auto r = c.Post("/api/classes", json{{"title", "usv-load class"}, {"mode", "free"}}.dump(), "application/json");
  if (!r || r->status != 201) return {};
  const json j = json::parse(r->body);
  return {j["id"], j["token"], j["code"]};
}

// Student `i` joins by the code from an address of its own (10.x.y.z behind
// the trusted proxy); `ms` gets the join's round trip.
Session join_class(httplib::Client& c, const ClassRun& cls, int i, std::vector<double>& ms) {
  const std::string from = "10." + std::to_string((i >> 16) & 255) + "." + std::to_string((i >> 8) & 255) + "." + std::to_string(i & 255);
  const auto t0 = Clock::now();
  auto r = c.Post("/api/join", {{"X-Forwarded-For", from}}, json{{"code", cls.code}, {"name", "student " + std::to_string(i)}}.dump(),
                  "application/json");
  if (!r || r->status != 201) return {};
  ms.push_back(ms_since(t0));
  const json j = json::parse(r->body);
  return {j["id"], j["token"]};
}

// One streaming client: records its event arrival times and sim times, and
// notices when a target params_version shows up.
struct Client {
  Session session;
  std::vector<double> gaps_ms;
  double first_t = -1, last_t = -1;
  Clock::time_point first_at, last_at, prev;
  long events = 0;
  std::atomic<int> target_version{0};
  std::atomic<int> seen_version{0};
  std::atomic<long long> probe_start_ns{0};
  std::vector<double> probe_ms;
  std::atomic<bool> connected{false};
  std::atomic<bool> saw_comparison{false};  // an event carried the comparison's columns
  std::atomic<bool> saw_note{false};        // --class: an event carried the teacher's first note
  std::string buffer;  // bytes not yet split into events
  std::mutex* probe_mutex = nullptr;
  // With --restart-at: every row's stream position is checked to follow the
  // one before (nothing missing, nothing twice, across the restart too), and
  // `keep_rows` clients keep their rows' psi and tau for the replay check.
  bool track = false, keep_rows = false;
  std::string last_id;  // the newest event's id, for Last-Event-ID
  long long last_k = -1, holes = 0, repeats = 0;
  bool first_event = true;  // a stream's first event brings the history before it, thinned
  std::vector<std::tuple<long long, double, double>> rows;
  std::atomic<long long> restart_ns{0};  // when the server came back
  double resume_ms = -1;                 // the first new row after that
  std::atomic<int> reconnects{0};

  // The stream's bytes as they arrive: one "data:" frame per event.
  void on_bytes(const char* data, std::size_t len) {
    buffer.append(data, len);
    std::size_t begin = 0;
    for (std::size_t end; (end = buffer.find("\n\n", begin)) != std::string::npos; begin = end + 2) {
      const std::string_view frame(buffer.data() + begin, end - begin);
      if (frame.find("data: ") == std::string_view::npos) continue;
      on_event(frame);
    }
    buffer.erase(0, begin);
  }

  void track_event(std::string_view frame, Clock::time_point now) {
    const auto id_at = frame.find("id: ");
    if (id_at != std::string_view::npos) last_id = std::string(frame.substr(id_at + 4, frame.find('\n', id_at) - id_at - 4));
    const auto data = frame.find("data: ");
    const json ev = json::parse(frame.substr(data + 6), nullptr, false);
    if (ev.is_discarded() || !ev.contains("samples") || !ev["samples"].contains("k")) return;
    const json& s = ev["samples"];
    for (std::size_t i = 0; i < s["k"].size(); ++i) {
      const long long k = s["k"][i].get<long long>();
      if (last_k >= 0 && k <= last_k) ++repeats;
      if (last_k >= 0 && k > last_k + 1 && !first_event) {
        holes += k - last_k - 1;
      }
      last_k = std::max(last_k, k);
      if (keep_rows) rows.emplace_back(k, s["psi"][i].get<double>(), s["tau"][i].get<double>());
    }
    first_event = false;
    const long long back = restart_ns.load();
    if (back > 0 && resume_ms < 0 && !s["k"].empty()) {
      resume_ms = (std::chrono::duration<double, std::nano>(now.time_since_epoch()).count() - static_cast<double>(back)) / 1e6;
    }
  }

  void on_event(std::string_view frame) {
    const auto now = Clock::now();
    connected = true;
    if (track) track_event(frame, now);
    if (events < 3 && !saw_comparison && frame.find("\"cmp_psi\":[") != std::string_view::npos) saw_comparison = true;
    if (!saw_note && frame.find("\"title\":\"note 1\"") != std::string_view::npos) saw_note = true;
    double t = 0, version = 0;
    find_number(frame, "t", t, true);
    find_number(frame, "params_version", version, false);
    seen_version = static_cast<int>(version);
    if (events++ > 0) gaps_ms.push_back(std::chrono::duration<double, std::milli>(now - prev).count());
    prev = now;
    if (first_t < 0) {
      first_t = t;
      first_at = now;
    }
    last_t = t;
    last_at = now;
    const int target = target_version.load();
    if (target > 0 && version >= target) {
      const long long start = probe_start_ns.load();
      const double latency = (std::chrono::duration<double, std::nano>(now.time_since_epoch()).count() -
                              static_cast<double>(start)) / 1e6;
      std::lock_guard lock(*probe_mutex);
      probe_ms.push_back(latency);
      target_version = 0;
    }
  }
};

std::size_t on_curl_bytes(char* data, std::size_t size, std::size_t n, void* user) {
  static_cast<Client*>(user)->on_bytes(data, size * n);
  return size * n;
}

// The streaming clients, every one on one thread of libcurl's multi
// interface (`threads` of them share the clients out), so that the load
// costs the machine little beside the server it measures: a thread per
// client, as a blocking client needs, spent as much CPU as the server did.
class StreamClients {
 public:
  // reconnect: a stream that ends is opened again (every 200 ms until the
  // server answers) with the Last-Event-ID of its newest event.
  StreamClients(int port, const std::vector<Client*>& clients, int threads, bool reconnect = false) : reconnect_(reconnect) {
    for (int t = 0; t < threads; ++t) {
      std::vector<Client*> mine;
      for (std::size_t i = static_cast<std::size_t>(t); i < clients.size(); i += static_cast<std::size_t>(threads)) {
        mine.push_back(clients[i]);
      }
      threads_.emplace_back([this, port, mine] { run(port, mine); });
    }
  }
  ~StreamClients() { stop(); }
  void stop() {
    stop_ = true;
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  // One thread's clients, driven by socket events (curl_multi_socket_action
  // over epoll): a wake-up touches only the streams that have bytes.
  struct Loop {
    int epoll_fd = -1;
    long timeout_ms = -1;
    CURLM* multi = nullptr;
  };
  static int on_socket(CURL*, curl_socket_t fd, int what, void* user, void*) {
    auto* loop = static_cast<Loop*>(user);
    epoll_event ev{};
    ev.data.fd = fd;
    if (what == CURL_POLL_REMOVE) {
      epoll_ctl(loop->epoll_fd, EPOLL_CTL_DEL, fd, nullptr);
      return 0;
    }
    ev.events = (what & CURL_POLL_IN ? EPOLLIN : 0u) | (what & CURL_POLL_OUT ? EPOLLOUT : 0u);
    if (epoll_ctl(loop->epoll_fd, EPOLL_CTL_MOD, fd, &ev) != 0) epoll_ctl(loop->epoll_fd, EPOLL_CTL_ADD, fd, &ev);
    return 0;
  }
  static int on_timer(CURLM*, long timeout_ms, void* user) {
    static_cast<Loop*>(user)->timeout_ms = timeout_ms;
    return 0;
  }

  void run(int port, const std::vector<Client*>& clients) {
    Loop loop;
    loop.epoll_fd = epoll_create1(EPOLL_CLOEXEC);
    loop.multi = curl_multi_init();
    curl_multi_setopt(loop.multi, CURLMOPT_SOCKETFUNCTION, on_socket);
    curl_multi_setopt(loop.multi, CURLMOPT_SOCKETDATA, &loop);
    curl_multi_setopt(loop.multi, CURLMOPT_TIMERFUNCTION, on_timer);
    curl_multi_setopt(loop.multi, CURLMOPT_TIMERDATA, &loop);
    std::vector<CURL*> easies;
    for (Client* c : clients) {
      CURL* e = curl_easy_init();
      // Checking every sample (--restart-at): events of up to 200 rows, 10 a
      // second, so that no event is thinned unless its stream stalls for 2 s
      // (a stall of a busy machine is not what the check is about).
      const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/api/sessions/" + c->session.id + "/stream" +
                              (reconnect_ ? "?rate=10&samples_per_s=2000" : "");
      curl_easy_setopt(e, CURLOPT_URL, url.c_str());
      curl_easy_setopt(e, CURLOPT_WRITEFUNCTION, on_curl_bytes);
      curl_easy_setopt(e, CURLOPT_WRITEDATA, c);
      curl_easy_setopt(e, CURLOPT_TCP_NODELAY, 1L);
      curl_easy_setopt(e, CURLOPT_NOSIGNAL, 1L);
      curl_multi_add_handle(loop.multi, e);
      easies.push_back(e);
    }
    int running = 0;
    curl_multi_socket_action(loop.multi, CURL_SOCKET_TIMEOUT, 0, &running);
    epoll_event events[256];
    std::vector<std::pair<CURL*, Clock::time_point>> again;  // ended streams, and when to open them again
    std::vector<curl_slist*> headers(easies.size(), nullptr);
    while (!stop_.load()) {
      if (reconnect_) {
        int left = 0;
        while (CURLMsg* m = curl_multi_info_read(loop.multi, &left)) {
          if (m->msg == CURLMSG_DONE) again.emplace_back(m->easy_handle, Clock::now() + std::chrono::milliseconds(200));
        }
        for (auto it = again.begin(); it != again.end();) {
          if (Clock::now() < it->second) {
            ++it;
            continue;
          }
          const std::size_t i = static_cast<std::size_t>(std::find(easies.begin(), easies.end(), it->first) - easies.begin());
          Client* c = clients[i];
          curl_multi_remove_handle(loop.multi, it->first);
          curl_slist_free_all(headers[i]);
          headers[i] = c->last_id.empty() ? nullptr : curl_slist_append(nullptr, ("Last-Event-ID: " + c->last_id).c_str());
          curl_easy_setopt(it->first, CURLOPT_HTTPHEADER, headers[i]);
          c->buffer.clear();
          ++c->reconnects;
          curl_multi_add_handle(loop.multi, it->first);
          it = again.erase(it);
        }
      }
      const int wait = loop.timeout_ms < 0 || loop.timeout_ms > 50 ? 50 : static_cast<int>(loop.timeout_ms);
      const int n = epoll_wait(loop.epoll_fd, events, 256, wait);
      if (n <= 0) {
        curl_multi_socket_action(loop.multi, CURL_SOCKET_TIMEOUT, 0, &running);
        continue;
      }
      for (int i = 0; i < n; ++i) {
        const int flags = (events[i].events & EPOLLIN ? CURL_CSELECT_IN : 0) | (events[i].events & EPOLLOUT ? CURL_CSELECT_OUT : 0) |
                          (events[i].events & (EPOLLERR | EPOLLHUP) ? CURL_CSELECT_ERR : 0);
        curl_multi_socket_action(loop.multi, events[i].data.fd, flags, &running);
      }
      // With many clients, let a few milliseconds of events gather before
      // the next wake-up: a wake-up an event made the load program cost
      // half a core at 1,000 clients. Arrival times are then read to within
      // kBatch (every gap it measures can be off by that much).
      if (clients.size() >= kBatchFrom) std::this_thread::sleep_for(kBatch);
    }
    for (CURL* e : easies) {
      curl_multi_remove_handle(loop.multi, e);
      curl_easy_cleanup(e);
    }
    for (curl_slist* h : headers) curl_slist_free_all(h);
    curl_multi_cleanup(loop.multi);
    close(loop.epoll_fd);
  }

  static constexpr std::size_t kBatchFrom = 100;  // clients a thread
  static constexpr auto kBatch = std::chrono::milliseconds(2);
  const bool reconnect_ = false;
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

// --restart-at: the clients whose rows are replayed and compared.
constexpr std::size_t kReplayChecked = 5;

// A change sent during the window, and what it was answered (0: nothing, the
// server was down).
struct Change {
  std::size_t client;
  double chi;
  bool own_token;
  int status;
};

// Every 20 ms, a chi of its own to the next session, one in four with a
// token that is not the session's; until the window ends.
std::vector<Change> make_changes(int port, const std::vector<std::unique_ptr<Client>>& clients, Clock::time_point start,
                                 double seconds) {
  std::vector<Change> out;
  httplib::Client c("127.0.0.1", port);
  c.set_connection_timeout(0, 300000);
  c.set_read_timeout(2, 0);
  for (std::size_t n = 0; ms_since(start) < seconds * 1000 - 500; ++n) {
    Change ch{n % clients.size(), 0.001 + 1e-6 * static_cast<double>(n), n % 4 != 3, 0};
    const Session& s = clients[ch.client]->session;
    const std::string token = ch.own_token ? s.token : std::string(s.token.size(), '0');
    auto r = c.Patch("/api/sessions/" + s.id + "/params", {{"Authorization", "Bearer " + token}}, json{{"chi", ch.chi}}.dump(),
                     "application/json");
    ch.status = r ? r->status : 0;
    out.push_back(ch);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return out;
}

// After a restart: every stream resumed within 2 s with the next sample,
// nothing missing or twice; every change answered 200 is in its session's
// timeline and none refused; and the first clients' rows are, bit for bit,
// a headless replay of their session's experiment.
bool check_restore(int port, const std::vector<std::unique_ptr<Client>>& clients, const std::vector<Change>& changes) {
  bool ok = true;
  std::vector<double> resume;
  long long holes = 0, repeats = 0, never = 0;
  for (const auto& cl : clients) {
    if (cl->resume_ms < 0) ++never;
    else resume.push_back(cl->resume_ms);
    holes += cl->holes;
    repeats += cl->repeats;
  }
  std::printf("  resumed after the restart: %zu of %zu streams; first new row p50 %.0f  p99 %.0f  max %.0f ms after it (target < 2000); "
              "%lld samples missing, %lld twice\n",
              resume.size(), clients.size(), percentile(resume, 50), percentile(resume, 99), percentile(resume, 100), holes, repeats);
  if (never > 0 || percentile(resume, 100) > 2000 || holes > 0 || repeats > 0) ok = false;
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(5, 0);
  std::vector<std::vector<double>> timeline(clients.size());
  std::vector<char> fetched(clients.size(), 0);
  std::vector<Experiment> experiments(clients.size());
  for (std::size_t i = 0; i < clients.size(); ++i) {
    auto r = c.Get("/api/sessions/" + clients[i]->session.id + "/experiment");
    if (!r || r->status != 200 || io::experiment_from_text(r->body, experiments[i])) continue;
    fetched[i] = 1;
    for (const ExperimentEvent& e : experiments[i].events) {
      for (const ParamValue& v : e.params) {
        if (v.spec->key == "chi") timeline[i].push_back(v.value);
      }
    }
  }
  long long answered = 0, kept = 0, refused = 0, refused_kept = 0, unanswered = 0;
  for (const Change& ch : changes) {
    if (!fetched[ch.client]) continue;
    const auto& t = timeline[ch.client];
    const bool in = std::find(t.begin(), t.end(), ch.chi) != t.end();
    if (ch.status == 200) ++answered, kept += in ? 1 : 0;
    else if (ch.status == 0) ++unanswered;
    else ++refused, refused_kept += in ? 1 : 0;
  }
  const long long missing_sessions = static_cast<long long>(std::count(fetched.begin(), fetched.end(), 0));
  std::printf("  changes: %lld answered 200, %lld of them in the restored timelines; %lld refused, %lld of them there; "
              "%lld unanswered (the server was down); %lld sessions missing after the restart\n",
              answered, kept, refused, refused_kept, unanswered, missing_sessions);
  if (kept != answered || refused_kept > 0 || missing_sessions > 0 || answered == 0 || refused == 0) ok = false;
  long long compared = 0, differ = 0;
  for (std::size_t i = 0; i < clients.size() && i < kReplayChecked; ++i) {
    if (!fetched[i]) continue;
    std::map<long long, std::pair<double, double>> replayed;
    replay(experiments[i], [&](const Sample& s, const Sample*, int, const Params&, const Params*) {
      replayed[s.k] = {s.psi, s.tau};
    });
    for (const auto& [k, psi, tau] : clients[i]->rows) {
      auto it = replayed.find(k);
      if (it == replayed.end()) continue;
      ++compared;
      if (std::memcmp(&it->second.first, &psi, sizeof psi) != 0 || std::memcmp(&it->second.second, &tau, sizeof tau) != 0) ++differ;
    }
  }
  std::printf("  replay: %lld streamed rows of %zu sessions against a headless replay of their experiments: %lld differ\n",
              compared, std::min(clients.size(), kReplayChecked), differ);
  if (compared == 0 || differ > 0) ok = false;
  return ok;
}

int run(const Options& o) {
  Server srv = start_server(o);
  if (srv.pid <= 0 || srv.port <= 0) {
    std::cerr << "usv-load: could not start " << o.server << "\n";
    return 2;
  }
  std::printf("server pid %d on 127.0.0.1:%d\n", srv.pid, srv.port);
  bool ok = true;
  httplib::Client control("127.0.0.1", srv.port);
  control.set_read_timeout(5, 0);

  // Phase 1: connect/disconnect churn.
  auto churn_cycles = [&](int n) {
    int failures = 0;
    for (int i = 0; i < n; ++i) {
      const Session s = create(control);
      if (s.id.empty()) {
        std::fprintf(stderr, "churn %d: create failed\n", i);
        ++failures;
        continue;
      }
      httplib::Client c("127.0.0.1", srv.port);
      c.set_read_timeout(5, 0);
      bool got = false;
      auto res = c.Get("/api/sessions/" + s.id + "/stream", [&](const char* data, std::size_t len) {
        got = std::string(data, len).find("data: ") != std::string::npos;
        return !got;  // close after the first event
      });
      if (!got) {
        std::fprintf(stderr, "churn %d: no first event (%s)\n", i,
                     res ? std::to_string(res->status).c_str() : httplib::to_string(res.error()).c_str());
        ++failures;
      }
      control.Delete("/api/sessions/" + s.id, {{"Authorization", "Bearer " + s.token}});
    }
    return failures;
  };
  if (o.churn > 0) {
    const int warm = std::min(300, o.churn);  // every worker thread has its malloc arena after this
    churn_cycles(warm);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // let closed streams' workers return
    const ProcStats before = proc_stats(srv.pid);
    const auto t0 = Clock::now();
    // In tenths, with the resident size after each: growth that levels off
    // is the allocator's pools filling; growth that keeps its slope, a leak.
    int failures = 0;
    std::string curve;
    for (int tenth = 0; tenth < 10; ++tenth) {
      failures += churn_cycles(o.churn * (tenth + 1) / 10 - o.churn * tenth / 10);
      curve += (curve.empty() ? "" : " ") + std::to_string(proc_stats(srv.pid).rss_kb / 1024);
    }
    const double took = ms_since(t0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const ProcStats after = proc_stats(srv.pid);
    std::printf("churn: %d cycles in %.0f ms, %d failed; threads %ld -> %ld; RSS %ld -> %ld KB (MB after each tenth: %s)\n",
                o.churn, took, failures, before.threads, after.threads, before.rss_kb, after.rss_kb, curve.c_str());
    if (failures > 0 || after.threads > before.threads) ok = false;
  }

  // Phase 2: frame clients asking for 640x480 frames at once, back to back.
  if (o.frame_clients > 0) {
    std::vector<Session> sessions;
    for (int i = 0; i < o.frame_clients; ++i) sessions.push_back(create(control));
    std::vector<std::vector<double>> lat(static_cast<std::size_t>(o.frame_clients));
    // Rounds: all F clients ask at the same instant, each waits for its
    // frame, then the next round starts together. They wait on a condition
    // variable, not by polling, so the waiting costs the server no CPU.
    std::atomic<int> bad{0};
    std::mutex round_mutex;
    std::condition_variable round_cv;
    int arrived = 0, round = -1;
    std::vector<std::thread> askers;
    for (int i = 0; i < o.frame_clients; ++i) {
      askers.emplace_back([&, i] {
        httplib::Client c("127.0.0.1", srv.port);
        c.set_read_timeout(10, 0);
        c.set_tcp_nodelay(true);
        const std::string path = "/api/sessions/" + sessions[static_cast<std::size_t>(i)].id + "/frame.png";
        c.Get(path + "?width=64&height=64");  // connect with one untimed request
        for (int n = 0; n < o.frame_requests; ++n) {
          {
            std::unique_lock lock(round_mutex);
            ++arrived;
            round_cv.notify_all();
            round_cv.wait_for(lock, std::chrono::seconds(10), [&] { return round >= n; });
          }
          const auto t0 = Clock::now();
          auto r = c.Get(path + "?width=640&height=480");
          if (r && r->status == 200 && r->body.size() > 8 && r->body.compare(1, 3, "PNG") == 0) {
            lat[static_cast<std::size_t>(i)].push_back(ms_since(t0));
          } else {
            ++bad;
          }
        }
      });
    }
    for (int n = 0; n < o.frame_requests; ++n) {
      std::unique_lock lock(round_mutex);
      round_cv.wait_for(lock, std::chrono::seconds(10), [&] { return arrived >= (n + 1) * o.frame_clients; });
      round = n;  // every client is waiting: go
      round_cv.notify_all();
    }
    for (auto& t : askers) t.join();
    std::vector<double> all;
    for (auto& l : lat) all.insert(all.end(), l.begin(), l.end());
    std::printf("frames: %d clients asking at once, %d rounds, 640x480: p50 %.1f  p99 %.1f  max %.1f ms, %d failed (target p50 < 20)\n",
                o.frame_clients, o.frame_requests, percentile(all, 50), percentile(all, 99), percentile(all, 100),
                bad.load());
    if (bad.load() > 0) ok = false;
    for (const Session& s : sessions) control.Delete("/api/sessions/" + s.id, {{"Authorization", "Bearer " + s.token}});
  }

  // Phase 3: C streaming clients, each on its own session (or, with
  // --followers, all of them on one: a class watching the teacher's run).
  const ProcStats bare = proc_stats(srv.pid);
  std::vector<std::unique_ptr<Client>> clients;
  const Session teacher = o.followers ? create(control, o.compare) : Session{};
  const ClassRun cls = o.class_size > 0 ? make_class(control) : ClassRun{};
  if (o.class_size > 0 && cls.id.empty()) {
    std::cerr << "usv-load: the class was refused\n";
    ok = false;
  }
  std::vector<double> join_ms;
  int joined = 0;
  // The session a new stream watches: the teacher's, a student's own in the
  // class, or a new one of its own.
  const bool restarting = o.restart_at > 0;
  auto session_to_watch = [&] {
    if (o.class_size > 0) return join_class(control, cls, joined++, join_ms);
    return o.followers ? teacher : create(control, o.compare, restarting);
  };
  for (int i = 0; i < o.clients; ++i) {
    auto cl = std::make_unique<Client>();
    cl->session = session_to_watch();
    if (cl->session.id.empty()) {
      std::cerr << "usv-load: session " << i << " was refused\n";
      ok = false;
      break;
    }
    clients.push_back(std::move(cl));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const ProcStats with_sessions = proc_stats(srv.pid);
  std::atomic<bool> stop{false};
  std::mutex probe_mutex;
  std::vector<Client*> streaming;
  for (auto& cl : clients) {
    cl->probe_mutex = &probe_mutex;
    cl->track = restarting;
    cl->keep_rows = restarting && streaming.size() < kReplayChecked;
    streaming.push_back(cl.get());
  }
  StreamClients stream_clients(srv.port, streaming, o.client_threads, restarting);
  const auto connect_deadline = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < connect_deadline &&
         !std::all_of(clients.begin(), clients.end(), [](const auto& c) { return c->connected.load(); })) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const long connected = std::count_if(clients.begin(), clients.end(), [](const auto& c) { return c->connected.load(); });
  const ProcStats with_streams = proc_stats(srv.pid);
  const long n_sessions = o.followers ? 1 : o.clients;
  std::printf("load: %ld/%d streams connected%s\n", connected, o.clients, o.followers ? ", all following one session" : "");
  std::printf("  memory: RSS %ld KB bare, %ld KB with %ld sessions (%.0f KB each), %ld KB with %d streams (%.0f KB each)\n",
              bare.rss_kb, with_sessions.rss_kb, n_sessions,
              static_cast<double>(with_sessions.rss_kb - bare.rss_kb) / static_cast<double>(n_sessions),
              with_streams.rss_kb, o.clients,
              static_cast<double>(with_streams.rss_kb - with_sessions.rss_kb) / std::max(1, o.clients));
  // Readers that stop reading: each opens a stream with a small receive
  // buffer and never reads it. The server must skip, then drop them, and
  // the others must not notice.
  std::vector<int> slow_fds;
  for (int i = 0; i < o.slow_readers; ++i) {
    const Session s = session_to_watch();
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    const int rcvbuf = 4096;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(srv.port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    // Every sample (2000 a second): big events, so that its socket fills within a second.
    const std::string req = "GET /api/sessions/" + s.id + "/stream?samples_per_s=2000 HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
        send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
      slow_fds.push_back(fd);
    } else {
      close(fd);
      ok = false;
    }
  }
  if (connected != o.clients) ok = false;
  // Measure a steady window: forget what came before it.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::string sweep_id;
  if (o.sweep_runs > 0) {
    const json body = {{"axes", json::array({{{"key", "chi"}, {"start", 0}, {"stop", 0.05}, {"count", o.sweep_runs}}})}};
    auto r = control.Post("/api/sweeps", body.dump(), "application/json");
    if (r && r->status == 202) {
      sweep_id = json::parse(r->body)["id"];
    } else {
      std::printf("sweep: refused (%s)\n", r ? r->body.c_str() : "no answer");
      ok = false;
    }
  }
  const ProcStats start = proc_stats(srv.pid);
  const double self_start = self_cpu_s();
  const auto window_start = Clock::now();
  // With --restart-at: changes all through the window (one in four with a
  // wrong token: refused), and the kill and restart.
  std::vector<Change> changes;
  std::thread changer, restarter;
  if (restarting) {
    changer = std::thread([&] { changes = make_changes(srv.port, clients, window_start, o.seconds); });
    restarter = std::thread([&] {
      while (ms_since(window_start) < o.restart_at * 1000) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      kill(srv.pid, SIGKILL);  // our own child, by pid
      waitpid(srv.pid, nullptr, 0);
      const Server back = start_server(o, srv.port);
      const long long ns = static_cast<long long>(std::chrono::duration<double, std::nano>(Clock::now().time_since_epoch()).count());
      std::printf("restart: killed pid %d (SIGKILL) at %.1f s; pid %d serves again after %.0f ms\n", srv.pid, o.restart_at,
                  back.pid, ms_since(window_start) - o.restart_at * 1000);
      srv.pid = back.pid;
      for (auto& cl : clients) cl->restart_ns = ns;
    });
  }

  // --class: the teacher's view twice a second (its round trip, and the time
  // between two views received: what the teacher's page sees as its update),
  // and every 10 s a note and a pushed setting (their round trips).
  std::vector<double> view_ms, view_every_ms, note_ms, push_ms;
  std::size_t view_tiles = 0;
  std::thread teacher_view, teacher_changes;
  if (o.class_size > 0) {
    teacher_view = std::thread([&] {
      httplib::Client t("127.0.0.1", srv.port);
      t.set_read_timeout(5, 0);
      Clock::time_point last{};
      for (auto next = Clock::now(); ms_since(window_start) < o.seconds * 1000; next += std::chrono::milliseconds(500)) {
        std::this_thread::sleep_until(next);
        const auto t0 = Clock::now();
        auto r = t.Get("/api/classes/" + cls.id, {{"Authorization", "Bearer " + cls.token}});
        if (!r || r->status != 200) continue;
        const auto now = Clock::now();
        view_ms.push_back(std::chrono::duration<double, std::milli>(now - t0).count());
        if (last != Clock::time_point{}) view_every_ms.push_back(std::chrono::duration<double, std::milli>(now - last).count());
        last = now;
        view_tiles = json::parse(r->body)["students"].size();
      }
    });
    teacher_changes = std::thread([&] {
      httplib::Client t("127.0.0.1", srv.port);
      t.set_read_timeout(10, 0);
      const httplib::Headers auth = {{"Authorization", "Bearer " + cls.token}};
      for (int n = 1; n * 10000 < o.seconds * 1000; ++n) {
        while (ms_since(window_start) < n * 10000.0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        auto t0 = Clock::now();
        auto r = t.Post("/api/classes/" + cls.id + "/notes", auth, json{{"title", "note " + std::to_string(n)}}.dump(), "application/json");
        if (r && r->status == 200) note_ms.push_back(ms_since(t0));
        t0 = Clock::now();
        r = t.Patch("/api/classes/" + cls.id + "/params", auth, json{{"c1", n % 2 == 1 ? 1.6 : 1.5}}.dump(), "application/json");
        if (r && r->status == 200) push_ms.push_back(ms_since(t0));
      }
    });
  }

  std::vector<double> health_ms;
  std::thread health([&] {
    httplib::Client h("127.0.0.1", srv.port);
    h.set_read_timeout(5, 0);
    while (!stop.load() && ms_since(window_start) < o.seconds * 1000) {
      const auto t0 = Clock::now();
      auto r = h.Get("/api/health");
      if (r && r->status == 200) health_ms.push_back(ms_since(t0));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  // Parameter-change probes, spread over the window, each on another session.
  int probes_sent = 0;
  std::vector<double> answer_ms;  // PATCH round trips
  httplib::Client probe("127.0.0.1", srv.port);
  probe.set_read_timeout(5, 0);
  const double probe_every_ms = o.seconds * 1000 / (o.probes + 1);
  for (int p = 0; p < o.probes && !clients.empty(); ++p) {
    while (ms_since(window_start) < (p + 1) * probe_every_ms) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    Client& cl = *clients[static_cast<std::size_t>(p) % clients.size()];
    if (cl.target_version.load() != 0) continue;  // a probe still in flight there
    const double chi = (p % 2 == 0) ? 0.01 : 0.002;
    // This program is the session's only writer: the change will be version seen + 1.
    // The stream may carry it before the PATCH answer arrives, so arm the probe first.
    cl.probe_start_ns = static_cast<long long>(std::chrono::duration<double, std::nano>(Clock::now().time_since_epoch()).count());
    cl.target_version = cl.seen_version.load() + 1;
    const auto asked = Clock::now();
    auto r = probe.Patch("/api/sessions/" + cl.session.id + "/params",
                         {{"Authorization", "Bearer " + cl.session.token}},
                         json{{"chi", chi}}.dump(), "application/json");
    if (r && r->status == 200) {
      answer_ms.push_back(ms_since(asked));
      ++probes_sent;
    } else {
      cl.target_version = 0;
    }
  }
  while (ms_since(window_start) < o.seconds * 1000) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  health.join();
  if (teacher_view.joinable()) teacher_view.join();
  if (teacher_changes.joinable()) teacher_changes.join();
  if (restarting) {
    changer.join();
    restarter.join();
    stream_clients.stop();  // the rows are theirs until then
    if (!check_restore(srv.port, clients, changes)) ok = false;
  }
  const double window_s = ms_since(window_start) / 1000;
  if (!sweep_id.empty()) {
    auto r = control.Get("/api/sweeps/" + sweep_id);
    if (r && r->status == 200) {
      const json j = json::parse(r->body);
      std::printf("sweep: %lld of %d runs done in the %.1f s window (%s)\n", j["done"].get<long long>(), o.sweep_runs,
                  window_s, j["status"].get<std::string>().c_str());
      if (j["done"].get<long long>() == 0) ok = false;
    }
  }
  const ProcStats end = proc_stats(srv.pid);
  const double self_cpu = (self_cpu_s() - self_start) / window_s;
  json health_end;
  if (auto r = control.Get("/api/health"); r && r->status == 200) health_end = json::parse(r->body);

  std::vector<double> gaps, probe_lat, rtf;
  for (auto& cl : clients) {
    std::lock_guard lock(probe_mutex);
    gaps.insert(gaps.end(), cl->gaps_ms.begin(), cl->gaps_ms.end());
    probe_lat.insert(probe_lat.end(), cl->probe_ms.begin(), cl->probe_ms.end());
    const double wall = std::chrono::duration<double>(cl->last_at - cl->first_at).count();
    if (wall > 0) rtf.push_back((cl->last_t - cl->first_t) / wall);
  }
  const double cpu = (end.cpu_s - start.cpu_s) / window_s;
  std::printf("load: %d clients for %.1f s\n", o.clients, window_s);
  std::printf("  event gap ms: p50 %.1f  p99 %.1f  max %.1f  (%zu gaps; target p99 < 70)\n",
              percentile(gaps, 50), percentile(gaps, 99), percentile(gaps, 100), gaps.size());
  std::printf("  health ms:    p50 %.2f  p99 %.2f  max %.2f  (%zu requests; target p99 < 50)\n",
              percentile(health_ms, 50), percentile(health_ms, 99), percentile(health_ms, 100), health_ms.size());
  std::printf("  param change -> stream ms: p50 %.1f  p99 %.1f  max %.1f  (%zu of %d probes; target p99 < 50)\n",
              percentile(probe_lat, 50), percentile(probe_lat, 99), percentile(probe_lat, 100), probe_lat.size(),
              probes_sent);
  std::printf("  PATCH answered ms: p50 %.1f  p99 %.1f  max %.1f  (target p99 < 50)\n", percentile(answer_ms, 50),
              percentile(answer_ms, 99), percentile(answer_ms, 100));
  if (health_end.contains("events")) {
    const json& ev = health_end["events"];
    std::printf("  server events since start: %lld sent, %lld encoded, %lld skipped, %lld streams dropped as slow; %lld streams open\n",
                ev["sent"].get<long long>(), ev["encoded"].get<long long>(), ev["skipped"].get<long long>(),
                ev["dropped_slow"].get<long long>(), health_end["streams"].get<long long>());
    if (o.slow_readers > 0) {
      std::printf("  slow readers: %d opened, %lld dropped (target: all, while the others keep their pace)\n",
                  o.slow_readers, ev["dropped_slow"].get<long long>());
      if (ev["dropped_slow"].get<long long>() < o.slow_readers) ok = false;
    }
  }
  if (o.class_size > 0) {
    std::printf("  class: %zu students joined: join ms p50 %.1f  p99 %.1f  max %.1f (target p99 < 200)\n", join_ms.size(),
                percentile(join_ms, 50), percentile(join_ms, 99), percentile(join_ms, 100));
    std::printf("  teacher view (%zu tiles): answered ms p50 %.1f  p99 %.1f; received every ms p50 %.0f  p99 %.0f  max %.0f "
                "(%zu views; target p99 < 1000)\n",
                view_tiles, percentile(view_ms, 50), percentile(view_ms, 99), percentile(view_every_ms, 50),
                percentile(view_every_ms, 99), percentile(view_every_ms, 100), view_ms.size());
    std::printf("  a note to every student answered in ms: %s; a pushed setting: %s\n", ms_list(note_ms).c_str(),
                ms_list(push_ms).c_str());
    const long noted = std::count_if(clients.begin(), clients.end(), [](const auto& c) { return c->saw_note.load(); });
    std::printf("  students whose stream carried the teacher's first note: %ld of %d\n", noted, o.class_size);
    if (static_cast<int>(join_ms.size()) != o.class_size || view_tiles != static_cast<std::size_t>(o.class_size) || view_ms.empty() ||
        (o.seconds > 10 && (note_ms.empty() || push_ms.empty() || noted != o.class_size))) {
      ok = false;
    }
  }
  std::printf("  real-time factor over the run: min %.3f  median %.3f  max %.3f\n", percentile(rtf, 0),
              percentile(rtf, 50), percentile(rtf, 100));
  std::printf("  server CPU %.0f%% of one core (%.2f%% per session); RSS %ld KB (%.0f KB per session); threads %ld\n",
              cpu * 100, cpu * 100 / std::max(1, o.clients), end.rss_kb,
              static_cast<double>(end.rss_kb) / std::max(1, o.clients), end.threads);
  std::printf("  load program CPU %.0f%% of one core (its clients, poller and probes)\n", self_cpu * 100);
  if (o.compare) {
    long comparing = 0;
    for (auto& cl : clients) comparing += cl->saw_comparison ? 1 : 0;
    std::printf("  streams that carried a comparison: %ld of %d\n", comparing, o.clients);
    if (comparing != o.clients) ok = false;
  }
  if (gaps.empty() || health_ms.empty() || (o.probes > 0 && probe_lat.empty())) ok = false;
  // A session fell out of real time (with --restart-at the outage is a pause
  // of each run: check_restore checks what comes after it instead).
  if (!rtf.empty() && percentile(rtf, 0) < 0.9 && o.restart_at <= 0) ok = false;

  // Phase 4: SIGTERM with every stream open.
  const auto t_term = Clock::now();
  kill(srv.pid, SIGTERM);
  int status = 0;
  pid_t done = 0;
  while ((done = waitpid(srv.pid, &status, WNOHANG)) == 0 && ms_since(t_term) < 10000) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const double exit_ms = ms_since(t_term);
  if (done == 0) {
    kill(srv.pid, SIGKILL);  // our own child, by pid
    waitpid(srv.pid, &status, 0);
  }
  const bool clean = done == srv.pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  std::printf("stop: SIGTERM with %ld streams open -> exit %s in %.0f ms (target < 500)\n", connected,
              clean ? "0" : "NOT CLEAN", exit_ms);
  if (!clean) ok = false;
  stop = true;
  stream_clients.stop();
  for (int fd : slow_fds) close(fd);
  if (o.check) std::printf("%s\n", ok ? "usv-load: behaved" : "usv-load: FAILED");
  return o.check && !ok ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](double lo, double hi) {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      const double v = std::stod(argv[++i]);
      if (!(v >= lo && v <= hi)) throw std::invalid_argument(a + " is out of range");
      return v;
    };
    try {
      if (a == "--server" && i + 1 < argc) o.server = argv[++i];
      else if (a == "--clients") o.clients = static_cast<int>(value(1, 1000));
      else if (a == "--seconds") o.seconds = value(1, 600);
      else if (a == "--churn") o.churn = static_cast<int>(value(0, 100000));
      else if (a == "--probes") o.probes = static_cast<int>(value(0, 10000));
      else if (a == "--frame-clients") o.frame_clients = static_cast<int>(value(0, 100));
      else if (a == "--frame-requests") o.frame_requests = static_cast<int>(value(1, 10000));
      else if (a == "--check") o.check = true;
      else if (a == "--compare") o.compare = true;
      else if (a == "--sweep-runs") o.sweep_runs = static_cast<int>(value(0, 100000));
      else if (a == "--client-threads") o.client_threads = static_cast<int>(value(1, 64));
      else if (a == "--followers") o.followers = true;
      else if (a == "--slow-readers") o.slow_readers = static_cast<int>(value(0, 1000));
      else if (a == "--state-dir" && i + 1 < argc) o.state_dir = argv[++i];
      else if (a == "--restart-at") o.restart_at = value(1, 600);
      else if (a == "--class") o.class_size = static_cast<int>(value(1, 1000));
      else throw std::invalid_argument("unknown flag " + a);
    } catch (const std::exception& e) {
      std::cerr << "usv-load: " << e.what()
                << "\nusage: usv-load [--server PATH] [--clients N] [--seconds S] [--churn N] [--probes N]\n"
                   "                [--frame-clients N] [--frame-requests N] [--compare] [--sweep-runs N]\n"
                   "                [--followers] [--slow-readers N] [--client-threads N] [--check]\n"
                   "                [--state-dir DIR] [--restart-at S] [--class N]\n";
      return 2;
    }
  }
  if (o.class_size > 0) o.clients = o.class_size;  // a stream a student
  if (o.class_size > 0 && (o.followers || o.restart_at > 0)) {
    std::cerr << "usv-load: --class is a load of its own, without --followers or --restart-at\n";
    return 2;
  }
  if (o.restart_at > 0 && o.restart_at >= o.seconds - 2) {
    std::cerr << "usv-load: --restart-at must leave 2 s of the window after it (--seconds)\n";
    return 2;
  }
  // A restart needs a journal: a fresh one of its own unless one is given.
  std::string own_dir;
  if (o.restart_at > 0 && o.state_dir == "none") {
    char tmpl[] = "/tmp/usv-load-state-XXXXXX";
    if (mkdtemp(tmpl) == nullptr) return 2;
    o.state_dir = own_dir = tmpl;
  }
  signal(SIGPIPE, SIG_IGN);
  curl_global_init(CURL_GLOBAL_DEFAULT);
  const int rc = run(o);
  curl_global_cleanup();
  if (!own_dir.empty()) std::filesystem::remove_all(own_dir);
  return rc;
}
