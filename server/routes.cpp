// The HTTP routes: each parses its request (server/requests.hpp), calls one
// operation of the service (server/service.hpp) and renders what it gives
// (server/views.hpp). The one table from an error's kind to a status is here.
#include "server/routes.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "server/requests.hpp"
#include "server/route_util.hpp"
#include "server/static_files.hpp"
#include "server/stream_limits.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using http::Request;
using http::Response;

constexpr auto kSweepEventPeriod = std::chrono::milliseconds(100);  // a sweep's progress: an event at most this often

// A whole-number query parameter in [lo, hi], or `fallback` when absent.
Outcome<int> query_int(const Request& req, const char* name, int lo, int hi, int fallback) {
  if (!req.has_param(name)) return fallback;
  const std::string v = req.get_param_value(name);
  try {
    std::size_t used = 0;
    const long n = std::stol(v, &used);
    if (used == v.size() && n >= lo && n <= hi) return static_cast<int>(n);
  } catch (...) {
  }
  return Error::invalid(std::string(name) + " must be a whole number from " + std::to_string(lo) + " to " +
                            std::to_string(hi) + ".",
                        name);
}

// The sample a reconnecting client already has: its Last-Event-ID (what
// EventSource sends by itself), or the query's last_event_id (for a client
// that opens a new stream); -1 when neither is given.
Outcome<long long> last_event_id(const Request& req) {
  const bool header = req.has_header("Last-Event-ID");
  if (!header && !req.has_param("last_event_id")) return -1LL;
  const std::string v = header ? req.get_header_value("Last-Event-ID") : req.get_param_value("last_event_id");
  long long k = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), k);
  if (ec == std::errc() && end == v.data() + v.size() && k >= -1) return k;
  return Error::invalid("Last-Event-ID (or last_event_id) must be the id of an event of this stream: a sample index, "
                        "a whole number from -1.",
                        "last_event_id");
}

void start_event_stream(Response& res) {
  res.set_header("Content-Type", "text/event-stream");
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
}

const std::string& id_of(const Request& req) { return req.matches[1]; }

class Routes {
 public:
  Routes(http::Transport& http, const RouteContext& c) : http_(http), c_(c) {}
  void sessions();
  void comparison();
  void batch();
  void streams();
  void files();

 private:
  Service& service() { return c_.service; }
  // A change of the session in the path: its token checked first (a
  // stranger learns nothing from a bad body), then `then` with the session's
  // handle and the body.
  template <class Then>
  void changing(const Request& req, Response& res, bool allow_empty, Then then) {
    auto a = service().authorize(id_of(req), bearer(req), Clock::now());
    if (!a) return send_error(res, a.error());
    with_body(req, res, allow_empty, [&](const json& body) { then(*a, body); });
  }
  // The same for a change without a body.
  template <class Then>
  void changing(const Request& req, Response& res, Then then) {
    auto a = service().authorize(id_of(req), bearer(req), Clock::now());
    if (!a) return send_error(res, a.error());
    then(*a);
  }
  std::string client_of(const Request& req) const { return client_address(req, c_.proxy); }

  http::Transport& http_;
  RouteContext c_;
};

namespace {

// The journal's part of /api/health: where it is, how large (and its bound),
// what it holds, its latest failure; null without a state directory.
json journal_json(const Health& h) {
  if (!h.journal) return nullptr;
  const JournalStats& j = *h.journal;
  return {{"dir", j.dir}, {"bytes", j.bytes}, {"max_bytes", j.max_bytes}, {"sessions", j.sessions},
          {"changes", j.events}, {"restored", h.restored},
          {"last_error", j.last_error.empty() ? json(nullptr) : json(j.last_error)}};
}

}  // namespace

void Routes::sessions() {
  http_.route("GET", "/api/health", [this](const Request&, Response& res) {
    const Health h = service().health(Clock::now());
    const StreamHub::Counters c = c_.hub.counters();
    send_json(res, 200, {{"status", "ok"}, {"sessions", h.sessions}, {"streams", h.streams}, {"uptime_s", h.uptime_s},
                         {"server_id", h.server_id < 0 ? json(nullptr) : json(h.server_id)},
                         {"events", {{"sent", c.events_sent}, {"encoded", c.events_encoded},
                                     {"skipped", c.events_skipped}, {"dropped_slow", c.dropped_slow}}},
                         {"journal", journal_json(h)}});
  });
  http_.route("GET", "/api/schema",
              [schema = schema_json(service().options().defaults, service().options().batch).dump()](
                  const Request&, Response& res) { res.set_content(schema, "application/json"); });
  http_.route("POST", "/api/sessions", [this](const Request& req, Response& res) {
    with_body(req, res, true, [&](const json& body) {
      auto request = parse_new_session(body, service().options().defaults);
      if (!request) return send_error(res, request.error());
      answer(res, service().create_session(std::move(*request), Clock::now()), 201, [](const auto& s) {
        json a = detail_json(s->view());
        a["token"] = s->token();  // only the creator ever sees it
        a["stream"] = "/api/sessions/" + s->id() + "/stream";
        return a;
      });
    });
  });
  http_.route("GET", "/api/sessions", [this](const Request&, Response& res) {
    json list = json::array();
    for (const auto& s : service().sessions()) list.push_back(summary_json(s->view()));
    send_json(res, 200, {{"sessions", list}});
  });
  http_.route("GET", R"(/api/sessions/([0-9a-f]+))", [this](const Request& req, Response& res) {
    answer(res, service().session(id_of(req)), 200, [](const auto& s) {
      s->touch(Clock::now());
      return detail_json(s->view());
    });
  });
  http_.route("GET", R"(/api/sessions/([0-9a-f]+)/experiment)", [this](const Request& req, Response& res) {
    const auto x = service().experiment(id_of(req));
    if (!x) return send_error(res, x.error());
    res.set_header("Content-Disposition", "attachment; filename=\"usv-experiment-" + id_of(req) + ".json\"");
    res.set_content(io::experiment_to_json(*x).dump(1), "application/json");
  });
  http_.route("GET", "/api/lessons", [this](const Request&, Response& res) {
    json list = json::array();
    for (const auto& [id, x] : service().lessons()) list.push_back({{"id", id}, {"title", x.title}, {"description", x.description}});
    send_json(res, 200, {{"lessons", list}});
  });
  http_.route("GET", R"(/api/lessons/([a-z0-9-]+))", [this](const Request& req, Response& res) {
    answer(res, service().lesson(id_of(req)), 200, [](const Experiment& x) { return io::experiment_to_json(x); });
  });
  http_.route("DELETE", R"(/api/sessions/([0-9a-f]+))", [this](const Request& req, Response& res) {
    changing(req, res, [&](const Authorized& a) {
      const auto done = service().delete_session(a);
      if (!done) return send_error(res, done.error());
      res.status = 204;
    });
  });
  http_.route("PATCH", R"(/api/sessions/([0-9a-f]+)/params)", [this](const Request& req, Response& res) {
    changing(req, res, false, [&](const Authorized& a, const json& body) {
      answer(res, service().patch_params(a, params_edit(body)), 200, state_json);
    });
  });
  http_.route("POST", R"(/api/sessions/([0-9a-f]+)/control)", [this](const Request& req, Response& res) {
    changing(req, res, false, [&](const Authorized& a, const json& body) {
      auto request = parse_control(body);
      if (!request) return send_error(res, request.error());
      answer(res, service().control(a, *request, Clock::now()), 200, state_json);
    });
  });
  http_.route("POST", R"(/api/sessions/([0-9a-f]+)/notes)", [this](const Request& req, Response& res) {
    changing(req, res, false, [&](const Authorized& a, const json& body) {
      auto request = parse_note(body);
      if (!request) return send_error(res, request.error());
      answer(res, service().add_note(a, *request, Clock::now()), 200, state_json);
    });
  });
  http_.route("GET", R"(/api/sessions/([0-9a-f]+)/frame\.png)", [this](const Request& req, Response& res) {
    const auto s = service().session(id_of(req));
    if (!s) return send_error(res, s.error());
    const auto w = query_int(req, "width", 16, 2048, 640);
    if (!w) return send_error(res, w.error());
    const auto h = query_int(req, "height", 16, 2048, 480);
    if (!h) return send_error(res, h.error());
    const auto png = service().frame(**s, *w, *h, Clock::now());
    if (!png) return send_error(res, png.error());
    res.set_content(std::string(png->begin(), png->end()), "image/png");
  });
}

// The comparison lane: PUT sets (or replaces) it, with the overrides in the
// body (an empty body: the default, chi = 0); PATCH changes some of its
// overrides (null removes one); DELETE removes it; swap exchanges it with
// the main loop.
void Routes::comparison() {
  static const std::string kPath = R"(/api/sessions/([0-9a-f]+)/comparison)";
  http_.route("PUT", kPath, [this](const Request& req, Response& res) {
    changing(req, res, true, [&](const Authorized& a, const json& body) {
      const auto o = parse_comparison(body, req.body.empty());
      if (!o) return send_error(res, o.error());
      answer(res, service().set_comparison(a, *o), 200, state_json);
    });
  });
  http_.route("PATCH", kPath, [this](const Request& req, Response& res) {
    changing(req, res, false, [&](const Authorized& a, const json& body) {
      answer(res, service().edit_comparison(a, overrides_edit(body)), 200, state_json);
    });
  });
  http_.route("DELETE", kPath, [this](const Request& req, Response& res) {
    changing(req, res, [&](const Authorized& a) {
      const auto done = service().clear_comparison(a);
      if (!done) return send_error(res, done.error());
      res.status = 204;
    });
  });
  http_.route("POST", kPath + "/swap", [this](const Request& req, Response& res) {
    changing(req, res, [&](const Authorized& a) { answer(res, service().swap_comparison(a), 200, state_json); });
  });
}

// POST /api/runs (one complete run, answered at once) and /api/sweeps (a job
// for the batch workers, with progress over SSE).
void Routes::batch() {
  http_.route("POST", "/api/runs", [this](const Request& req, Response& res) {
    with_body(req, res, true, [&](const json& body) {
      const auto request = parse_run(body, service().options());
      if (!request) return send_error(res, request.error());
      answer(res, service().run(*request), 200, [](const json& a) { return a; });
    });
  });
  http_.route("POST", "/api/sweeps", [this](const Request& req, Response& res) {
    with_body(req, res, false, [&](const json& body) {
      const auto request = parse_sweep(body, service().options());
      if (!request) return send_error(res, request.error());
      answer(res, service().submit_sweep(*request, client_of(req)), 202, [this](const SubmittedJob& job) {
        json a = sweep_json(*service().sweep(job.id));
        a["token"] = job.token;
        a["events"] = "/api/sweeps/" + job.id + "/events";
        return a;
      });
    });
  });
  http_.route("GET", R"(/api/sweeps/([0-9a-f]+))", [this](const Request& req, Response& res) {
    const auto v = service().sweep(id_of(req));
    if (!v) return send_error(res, v.error());
    if (req.has_param("format") && req.get_param_value("format") == "csv") {
      std::string csv;
      for (const std::string& c : v->columns) csv.append(csv.empty() ? "" : ",").append(c);
      csv += '\n';
      for (const json& row : v->rows) io::append_sweep_csv_row(csv, row);
      return res.set_content(csv, "text/csv");
    }
    send_json(res, 200, sweep_json(*v));
  });
  http_.route("DELETE", R"(/api/sweeps/([0-9a-f]+))", [this](const Request& req, Response& res) {
    answer(res, service().cancel_sweep(id_of(req), bearer(req)), 200, sweep_json);
  });
}

void Routes::streams() {
  http_.route("GET", R"(/api/sessions/([0-9a-f]+)/stream)", [this](const Request& req, Response& res) {
    auto s = service().session(id_of(req));
    if (!s) return send_error(res, s.error());
    const auto rate = query_int(req, "rate", 1, kMaxEventRate, kDefaultEventRate);
    if (!rate) return send_error(res, rate.error());
    const auto samples_per_s = query_int(req, "samples_per_s", 1, kMaxSamplesPerSecond, kDefaultSamplesPerSecond);
    if (!samples_per_s) return send_error(res, samples_per_s.error());
    const auto after_k = last_event_id(req);
    if (!after_k) return send_error(res, after_k.error());
    auto place = service().open_session_stream(std::move(*s));
    if (!place) return send_error(res, place.error());
    const auto period = std::chrono::nanoseconds(1'000'000'000 / *rate);
    const auto max_rows = static_cast<std::size_t>(std::max(1, (*samples_per_s + *rate - 1) / *rate));
    start_event_stream(res);
    // The head is out: the hub owns the socket from here on.
    res.take_over = [this, p = *place, period, max_rows, k = *after_k](int fd) {
      c_.hub.add(fd, p.session, period, max_rows, [held = p.place]() mutable { held.reset(); }, k);
    };
  });
  http_.route("GET", R"(/api/sweeps/([0-9a-f]+)/events)", [this](const Request& req, Response& res) {
    auto place = service().open_sweep_stream(id_of(req));
    if (!place) return send_error(res, place.error());
    start_event_stream(res);
    // One event per change, at most every 100 ms: the runs done and the
    // rows finished since the last; the answer ends after the job's end.
    PollFunction poll = [svc = &service(), id = id_of(req), sent = 0LL, seen = ~std::uint64_t{0}]() mutable -> Poll {
      const auto v = svc->sweep(id, sent);
      if (!v) return {.text = "", .last = false, .gone = true};
      if (v->version == seen) return {};
      seen = v->version;
      sent += static_cast<long long>(v->rows.size());
      const bool finished = v->status == JobStatus::kDone || v->status == JobStatus::kCancelled;
      return {.text = "data: " + sweep_json(*v).dump() + "\n\n", .last = finished, .gone = false};
    };
    res.take_over = [this, poll = std::move(poll), held = place->place](int fd) mutable {
      c_.hub.add_polled(fd, kSweepEventPeriod, std::move(poll), [held]() mutable { held.reset(); });
    };
  });
}

// The dashboard's files from static_files' list (registered last: every
// other GET route comes first); 404 for everything else.
void Routes::files() {
  http_.route("GET", R"(/.*)", [this](const Request& req, Response& res) {
    const std::optional<StaticFile> f = served_file(req.path);
    std::ifstream in;
    std::error_code ec;
    if (const auto path = std::filesystem::path(c_.web_dir) / (f ? f->relative_path : "");
        f && std::filesystem::is_regular_file(path, ec)) {
      in.open(path, std::ios::binary);
    }
    if (!f || !in.is_open()) return send_error(res, Error::of(ErrorKind::kNotFound, "No such resource."));
    std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    res.set_header("Cache-Control", std::string(cache_control(*f)));
    res.set_content(std::move(body), f->content_type);
  });
}

}  // namespace

std::shared_ptr<const void> add_routes(http::Transport& http, const RouteContext& context) {
  auto routes = std::make_shared<Routes>(http, context);
  http.set_error_renderer([](Response& res, int status, const std::string& message) {
    json body = {{"error", message}};
    send_json(res, status, body);
  });
  // Every API answer is the state of a moment: never stored by a cache.
  http.set_after([](const Request& req, Response& res) {
    if (req.path.rfind("/api/", 0) == 0 && !res.has_header("Cache-Control")) res.set_header("Cache-Control", "no-store");
  });
  routes->sessions();
  routes->comparison();
  routes->batch();
  routes->streams();
  add_class_routes(http, context);
  if (!context.web_dir.empty()) routes->files();
  return routes;
}

}  // namespace usv::server
