// Routes of the HTTP API, over the server's own transport (server/http_transport.hpp).
#include "server/http_server.hpp"


#include <atomic>
#include <filesystem>
#include <fstream>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "io/trajectory.hpp"
#include "sim/sweep.hpp"
#include "server/http_transport.hpp"
#include "server/pacer.hpp"
#include "server/stream_hub.hpp"
#include "server/static_files.hpp"
#include "server/stream_limits.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

constexpr auto kWaitSlice = std::chrono::milliseconds(50);  // a sweep's event stream notices stop() this fast
constexpr std::size_t kMaxLabel = 80;

void send_json(http::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void send_error(http::Response& res, int status, const std::string& message,
                const std::string& key = "") {
  json body = {{"error", message}};
  if (!key.empty()) body["key"] = key;
  send_json(res, status, body);
}

void send_param_errors(http::Response& res, const std::vector<ParamError>& errors) {
  send_json(res, 400, io::errors_to_json(errors));
}

// A whole-number query parameter in [lo, hi], or `fallback` when absent.
bool query_int(const http::Request& req, const char* name, int lo, int hi, int fallback,
               int& out, std::string& error) {
  out = fallback;
  if (!req.has_param(name)) return true;
  const std::string v = req.get_param_value(name);
  try {
    std::size_t used = 0;
    const long n = std::stol(v, &used);
    if (used == v.size() && n >= lo && n <= hi) {
      out = static_cast<int>(n);
      return true;
    }
  } catch (...) {
  }
  error = std::string(name) + " must be a whole number from " + std::to_string(lo) + " to " +
          std::to_string(hi) + ".";
  return false;
}

// Headers on every answer, for a page that a class opens: scripts, styles,
// fonts and connections only from this server (the page has no inline script
// or style element), no plug-ins, framed only by pages of this server (a
// course site embeds it by a link, or puts it behind its own proxy), no
// content sniffing, and no referrer sent to other sites.
std::vector<std::pair<std::string, std::string>> security_headers() {
  return {{"Content-Security-Policy",
           "default-src 'none'; script-src 'self'; style-src 'self'; font-src 'self'; img-src 'self' data: blob:; "
           "connect-src 'self'; base-uri 'none'; form-action 'self'; frame-ancestors 'self'"},
          {"X-Content-Type-Options", "nosniff"},
          {"Referrer-Policy", "no-referrer"},
          {"X-Frame-Options", "SAMEORIGIN"}};
}

}  // namespace

struct HttpServer::Impl {
  explicit Impl(ServerOptions o)
      : options(with_prefixes(std::move(o))),
        manager(ManagerOptions{.max_sessions = options.max_sessions,
                               .idle_timeout = options.idle_timeout,
                               .id_prefix = options.batch.id_prefix}),
        pacer(manager),
        batch(options.batch),
        http(http::TransportOptions{.workers = options.extra_workers,
                                    .limits = {.max_head = 16 * 1024, .max_body = options.max_body_bytes},
                                    .read_timeout = std::chrono::seconds(5),
                                    .write_timeout = std::chrono::seconds(2),
                                    .keep_alive = std::chrono::seconds(5),
                                    .max_connections = options.max_streams + 4096,
                                    .default_headers = security_headers()}) {}

  static std::string id_prefix(const ServerOptions& o) {
    if (o.server_id < 0) return "";
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02x", o.server_id & 0xff);
    return hex;
  }
  static ServerOptions with_prefixes(ServerOptions o) {
    o.batch.id_prefix = id_prefix(o);
    return o;
  }

  // Who asked: the peer, or behind the configured proxy the last address
  // of X-Forwarded-For (the one the proxy itself saw), so that per-client
  // limits count the class's devices, not the proxy.
  std::string client_of(const http::Request& req) const {
    if (options.proxy.empty() || req.remote_addr != options.proxy) return req.remote_addr;
    const std::string fwd = req.get_header_value("X-Forwarded-For");
    const auto comma = fwd.rfind(',');
    std::string last = comma == std::string::npos ? fwd : fwd.substr(comma + 1);
    last.erase(0, last.find_first_not_of(' '));
    last.erase(last.find_last_not_of(' ') + 1);
    return last.empty() ? req.remote_addr : last;
  }

  ServerOptions options;
  SessionManager manager;
  Pacer pacer;
  BatchRunner batch;
  std::atomic<std::size_t> batch_runs{0};  // POST /api/runs in progress
  StreamHub hub;  // before http: its streams' connections end before the server's threads do
  http::Transport http;
  std::atomic<bool> stopping{false};
  std::atomic<std::size_t> streams{0};
  const Clock::time_point started = Clock::now();

  // The session named in the path, or a 404 answer.
  std::shared_ptr<Session> session_or_404(const http::Request& req, http::Response& res) {
    auto s = manager.find(req.matches[1]);
    if (!s) send_error(res, 404, "No session with id '" + std::string(req.matches[1]) + "'.");
    return s;
  }

  // The session, if the request carries its token; otherwise a 401/403 answer.
  std::shared_ptr<Session> authorized(const http::Request& req, http::Response& res) {
    auto s = session_or_404(req, res);
    if (!s) return nullptr;
    const std::string auth = req.get_header_value("Authorization");
    static const std::string kBearer = "Bearer ";
    if (auth.rfind(kBearer, 0) != 0) {
      send_error(res, 401,
                 "This request changes the session: send 'Authorization: Bearer <token>' with "
                 "the token that POST /api/sessions returned.");
      return nullptr;
    }
    if (!s->token_matches(auth.substr(kBearer.size()))) {
      send_error(res, 403, "The token does not belong to this session.");
      return nullptr;
    }
    s->touch(Clock::now());
    return s;
  }

  // Parses the body as a JSON object; an empty body is {} when allowed.
  bool body_object(const http::Request& req, http::Response& res, bool allow_empty,
                   json& out) {
    if (req.body.empty() && allow_empty) {
      out = json::object();
      return true;
    }
    io::ParsedJson parsed = io::parse_json_object(req.body);
    if (!parsed.error.empty()) {
      send_error(res, 400, parsed.error);
      return false;
    }
    out = std::move(parsed.value);
    return true;
  }

  // The parameters of a request that makes a run (a session, a batch run, a
  // sweep): the server's defaults with the body's table keys, and its
  // comparison ("compare"), both validated; false after answering the error.
  bool request_params(const json& body, std::span<const std::string_view> extra, Params& p,
                    std::optional<Overrides>& compare, http::Response& res);

  // The lessons folder's experiments, by file name without .json, in name
  // order (read at each request: a teacher may add one while it runs).
  std::vector<std::pair<std::string, Experiment>> lessons() const;

  void routes();
  void batch_routes();
  // The dashboard's files from static_files' list (registered last: every
  // other GET route comes first); 404 for everything else.
  void static_route();
  void stream(const http::Request& req, http::Response& res);
};

bool HttpServer::Impl::request_params(const json& body, std::span<const std::string_view> extra, Params& p,
                                    std::optional<Overrides>& compare, http::Response& res) {
  p = options.defaults;
  if (auto errors = io::apply_json(body, p, extra); !errors.empty()) {
    send_param_errors(res, errors);
    return false;
  }
  if (body.contains("compare")) {
    compare.emplace();
    auto errors = io::overrides_from_json(body["compare"], *compare, false);
    if (errors.empty()) errors = validate_comparison(p, *compare);
    if (!errors.empty()) {
      send_param_errors(res, errors);
      return false;
    }
  }
  return true;
}

std::vector<std::pair<std::string, Experiment>> HttpServer::Impl::lessons() const {
  std::vector<std::pair<std::string, Experiment>> out;
  std::error_code ec;
  if (options.lessons_dir.empty() || !std::filesystem::is_directory(options.lessons_dir, ec)) return out;
  for (const auto& entry : std::filesystem::directory_iterator(options.lessons_dir, ec)) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    io::ParsedJson parsed = io::parse_json_object(text);
    Experiment x;
    if (!parsed.error.empty() || !io::experiment_from_json(parsed.value, x).empty()) continue;  // tests check every lesson loads
    out.emplace_back(entry.path().stem().string(), std::move(x));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

// A time scale of an experiment outside what a live session accepts.
std::optional<std::string> time_scale_problem(const Experiment& x) {
  bool any = !time_scale_ok(x.time_scale);
  for (const ExperimentEvent& e : x.events) any = any || (e.kind == EventKind::kTimeScale && !time_scale_ok(e.time_scale));
  if (!any) return std::nullopt;
  return "An experiment's time scales must be from " + format_number(kMinTimeScale) + " to " + format_number(kMaxTimeScale) + ".";
}

// Every run of a batch request stays under the sample cap.
bool within_samples(const Params& p, long long cap, http::Response& res) {
  const long long samples = std::llround(p.duration / p.dt) + 1;
  if (samples <= cap) return true;
  send_error(res, 400, "A batch run may hold at most " + std::to_string(cap) + " samples (duration/dt); this one " +
                           std::to_string(samples) + ".", "duration");
  return false;
}

void HttpServer::Impl::routes() {
  http.route("GET", "/api/health", [this](const http::Request&, http::Response& res) {
    const double up = std::chrono::duration<double>(Clock::now() - started).count();
    const StreamHub::Counters c = hub.counters();
    send_json(res, 200, {{"status", "ok"}, {"sessions", manager.size()}, {"streams", streams.load()},
                         {"uptime_s", up}, {"server_id", options.server_id < 0 ? json(nullptr) : json(options.server_id)},
                         {"events", {{"sent", c.events_sent}, {"encoded", c.events_encoded},
                                     {"skipped", c.events_skipped}, {"dropped_slow", c.dropped_slow}}}});
  });

  http.route("GET", "/api/schema", [schema = schema_json(options.defaults, options.batch).dump()](const http::Request&,
                                                                           http::Response& res) {
    res.set_content(schema, "application/json");
  });

  http.route("POST", "/api/sessions", [this](const http::Request& req, http::Response& res) {
    json body;
    if (!body_object(req, res, true, body)) return;
    std::string label;
    if (body.contains("label")) {
      if (!body["label"].is_string() || body["label"].get_ref<const std::string&>().size() > kMaxLabel) {
        send_error(res, 400, "label must be a string of at most 80 bytes.", "label");
        return;
      }
      label = body["label"];
    }
    std::shared_ptr<Session> s;
    if (body.contains("experiment")) {  // a session that replays an experiment file
      for (const auto& [key, value] : body.items()) {
        if (key != "experiment" && key != "label") {
          return send_error(res, 400, "With an experiment, give '" + key + "' inside it (its params), not beside it.", key);
        }
      }
      Experiment x;
      if (auto errors = io::experiment_from_json(body["experiment"], x); !errors.empty()) return send_param_errors(res, errors);
      if (auto e = time_scale_problem(x)) return send_error(res, 400, *e, "time_scale");
      s = manager.create(x, label, Clock::now());
    } else {
      static constexpr std::string_view kExtra[] = {"label", "compare"};
      Params p;
      std::optional<Overrides> compare;
      if (!request_params(body, kExtra, p, compare, res)) return;
      s = manager.create(p, label, Clock::now(), compare);
    }
    if (!s) {
      send_error(res, 503, "The server already runs its maximum of " +
                               std::to_string(options.max_sessions) +
                               " sessions; delete one or try again later.");
      return;
    }
    json answer = detail_json(s->view());
    answer["token"] = s->token();  // only the creator ever sees it
    answer["stream"] = "/api/sessions/" + s->id() + "/stream";
    send_json(res, 201, answer);
  });

  http.route("GET", "/api/sessions", [this](const http::Request&, http::Response& res) {
    json list = json::array();
    for (const auto& s : manager.list()) list.push_back(summary_json(s->view()));
    send_json(res, 200, {{"sessions", list}});
  });

  http.route("GET", R"(/api/sessions/([0-9a-f]+))", [this](const http::Request& req, http::Response& res) {
    if (auto s = session_or_404(req, res)) {
      s->touch(Clock::now());
      send_json(res, 200, detail_json(s->view()));
    }
  });

  http.route("GET", R"(/api/sessions/([0-9a-f]+)/experiment)", [this](const http::Request& req, http::Response& res) {
    auto s = session_or_404(req, res);
    if (!s) return;
    const auto x = s->experiment();
    if (!x) return send_error(res, 409, "This session's timeline grew beyond " + std::to_string(Session::kMaxTimelineEvents) + " events and was not kept.");
    res.set_header("Content-Disposition", "attachment; filename=\"usv-experiment-" + s->id() + ".json\"");
    res.set_content(io::experiment_to_json(*x).dump(1), "application/json");
  });

  http.route("GET", "/api/lessons", [this](const http::Request&, http::Response& res) {
    json list = json::array();
    for (const auto& [id, x] : lessons()) list.push_back({{"id", id}, {"title", x.title}, {"description", x.description}});
    send_json(res, 200, {{"lessons", list}});
  });

  http.route("GET", R"(/api/lessons/([a-z0-9-]+))", [this](const http::Request& req, http::Response& res) {
    for (const auto& [id, x] : lessons()) {
      if (id == req.matches[1]) return send_json(res, 200, io::experiment_to_json(x));
    }
    send_error(res, 404, "No lesson '" + std::string(req.matches[1]) + "'.");
  });

  http.route("DELETE", R"(/api/sessions/([0-9a-f]+))", [this](const http::Request& req, http::Response& res) {
    if (auto s = authorized(req, res)) {
      manager.remove(s->id());
      res.status = 204;
    }
  });

  http.route("PATCH", R"(/api/sessions/([0-9a-f]+)/params)",
             [this](const http::Request& req, http::Response& res) {
               auto s = authorized(req, res);
               json body;
               if (!s || !body_object(req, res, false, body)) return;
               auto errors = s->patch_params([&body](Params& p) { return io::apply_json(body, p); });
               if (!errors.empty()) return send_param_errors(res, errors);
               send_json(res, 200, state_json(s->view()));
             });

  // The comparison lane: PUT sets (or replaces) it, with the overrides in
  // the body (an empty body: the default, chi = 0); PATCH changes some of
  // its overrides (null removes one); DELETE removes it; swap exchanges it
  // with the main loop.
  http.route("PUT", R"(/api/sessions/([0-9a-f]+)/comparison)",
           [this](const http::Request& req, http::Response& res) {
             auto s = authorized(req, res);
             json body;
             if (!s || !body_object(req, res, true, body)) return;
             Overrides o = req.body.empty() ? Overrides::unquantized() : Overrides{};
             auto errors = io::overrides_from_json(body, o, false);
             if (errors.empty()) errors = s->set_comparison(o);
             if (!errors.empty()) return send_param_errors(res, errors);
             send_json(res, 200, state_json(s->view()));
           });

  http.route("PATCH", R"(/api/sessions/([0-9a-f]+)/comparison)",
             [this](const http::Request& req, http::Response& res) {
               auto s = authorized(req, res);
               json body;
               if (!s || !body_object(req, res, false, body)) return;
               const auto errors =
                   s->edit_comparison([&body](Overrides& o) { return io::overrides_from_json(body, o, true); });
               if (!errors) return send_error(res, 409, "This session has no comparison: PUT one first.");
               if (!errors->empty()) return send_param_errors(res, *errors);
               send_json(res, 200, state_json(s->view()));
             });

  http.route("DELETE", R"(/api/sessions/([0-9a-f]+)/comparison)",
              [this](const http::Request& req, http::Response& res) {
                auto s = authorized(req, res);
                if (!s) return;
                if (!s->clear_comparison()) return send_error(res, 404, "This session has no comparison.");
                res.status = 204;
              });

  http.route("POST", R"(/api/sessions/([0-9a-f]+)/comparison/swap)",
            [this](const http::Request& req, http::Response& res) {
              auto s = authorized(req, res);
              if (!s) return;
              const ControlResult r = s->swap_comparison();
              if (r.http_status != 200) return send_error(res, r.http_status, r.error);
              send_json(res, 200, state_json(s->view()));
            });

  http.route("POST", R"(/api/sessions/([0-9a-f]+)/control)",
            [this](const http::Request& req, http::Response& res) {
              auto s = authorized(req, res);
              json body;
              if (!s || !body_object(req, res, false, body)) return;
              Action action = Action::kNone;
              std::optional<double> time_scale;
              for (const auto& [key, value] : body.items()) {
                if (key == "action") {
                  const auto parsed = value.is_string() ? parse_action(value.get<std::string>()) : std::nullopt;
                  if (!parsed) return send_error(res, 400, "action must be one of pause, resume, reset, step.", key);
                  action = *parsed;
                } else if (key == "time_scale") {
                  if (!value.is_number()) return send_error(res, 400, "time_scale must be a number.", key);
                  time_scale = value.get<double>();
                } else {
                  return send_error(res, 400, "'" + key + "' is not a control field (action, time_scale).", key);
                }
              }
              if (action == Action::kNone && !time_scale) {
                return send_error(res, 400, "Send an action (pause, resume, reset, step) or a time_scale.");
              }
              const ControlResult r = s->control(action, time_scale, Clock::now());
              if (r.http_status != 200) return send_error(res, r.http_status, r.error, r.key);
              send_json(res, 200, state_json(s->view()));
            });

  batch_routes();

  http.route("GET", R"(/api/sessions/([0-9a-f]+)/stream)",
           [this](const http::Request& req, http::Response& res) { stream(req, res); });

  http.route("GET", R"(/api/sessions/([0-9a-f]+)/frame\.png)",
           [this](const http::Request& req, http::Response& res) {
             auto s = session_or_404(req, res);
             if (!s) return;
             if (!options.frame) return send_error(res, 503, "This server was started without a renderer.");
             int w = 0, h = 0;
             std::string error;
             if (!query_int(req, "width", 16, 2048, 640, w, error) ||
                 !query_int(req, "height", 16, 2048, 480, h, error)) {
               return send_error(res, 400, error, req.has_param("width") ? "width" : "height");
             }
             s->touch(Clock::now());
             const FrameRequest frame{s->frame_state(), w, h};
             std::vector<std::uint8_t> png = options.frame(frame, error);
             if (png.empty()) return send_error(res, 503, "No frame: " + error);
             res.set_content(std::string(png.begin(), png.end()), "image/png");
           });
}

// POST /api/runs (one complete run, answered at once) and /api/sweeps (a job
// for the batch workers, with progress over SSE).
void HttpServer::Impl::batch_routes() {
  http.route("POST", "/api/runs", [this](const http::Request& req, http::Response& res) {
    json body;
    if (!body_object(req, res, true, body)) return;
    static constexpr std::string_view kExtra[] = {"compare", "points", "columns"};
    Params p;
    std::optional<Overrides> compare;
    if (!request_params(body, kExtra, p, compare, res) || !within_samples(p, options.max_batch_samples, res)) return;
    long long points = io::kDefaultTrajectoryPoints;
    if (body.contains("points")) {
      const json& v = body["points"];
      if (!v.is_number_integer() || v.get<long long>() < 2 || v.get<long long>() > io::kMaxTrajectoryPoints) {
        return send_error(res, 400, "points must be a whole number from 2 to " + std::to_string(io::kMaxTrajectoryPoints) + ".", "points");
      }
      points = v.get<long long>();
    }
    std::vector<std::size_t> columns;
    if (body.contains("columns")) {
      const json& v = body["columns"];
      if (!v.is_array() || v.empty() || v.size() > kSampleColumns.size()) {
        return send_error(res, 400, "columns must be a non-empty array of sample column names (see GET /api/schema).", "columns");
      }
      for (const json& name : v) {
        std::size_t c = 0;
        while (c < kSampleColumns.size() && !(name.is_string() && kSampleColumns[c].name == name.get<std::string>())) ++c;
        if (c == kSampleColumns.size()) {
          return send_error(res, 400, "'" + name.dump() + "' is not a sample column (see GET /api/schema).", "columns");
        }
        columns.push_back(c);
      }
    } else {
      for (std::size_t c = 1; c < kSampleColumns.size(); ++c) columns.push_back(c);  // every column but t
    }
    if (batch_runs.fetch_add(1) >= options.max_batch_runs) {
      batch_runs.fetch_sub(1);
      return send_error(res, 503, "The server is already answering " + std::to_string(options.max_batch_runs) +
                                      " batch runs; try again in a moment.");
    }
    const long long samples = std::llround(p.duration / p.dt) + 1;
    io::Trajectory main_t(samples, points, columns), cmp_t(samples, points, columns);
    json answer;
    if (compare) {
      const Params cp = compare->apply(p);
      const ComparedResult r = run(p, *compare, [&](const Sample& s, const Sample* c) {
        main_t.add(s, p);
        if (c != nullptr) cmp_t.add(*c, cp);
      });
      answer["summary"] = io::summary_to_json(p, r.main);
      answer["summary"]["compare"] = io::comparison_summary_to_json(p, *compare, r.comparison);
      answer["trajectory"] = main_t.to_json();
      answer["trajectory"].update(cmp_t.to_json(kComparisonPrefix));
    } else {
      const RunResult r = run(p, [&](const Sample& s) { main_t.add(s, p); });
      answer["summary"] = io::summary_to_json(p, r);
      answer["trajectory"] = main_t.to_json();
    }
    batch_runs.fetch_sub(1);
    answer["points"] = points;
    answer["samples"] = samples;
    send_json(res, 200, answer);
  });

  http.route("POST", "/api/sweeps", [this](const http::Request& req, http::Response& res) {
    json body;
    if (!body_object(req, res, false, body)) return;
    static constexpr std::string_view kExtra[] = {"compare", "axes"};
    Params p;
    std::optional<Overrides> compare;
    if (!request_params(body, kExtra, p, compare, res)) return;
    const json axes_json = body.contains("axes") ? body["axes"] : json();
    if (!axes_json.is_array() || axes_json.empty() || axes_json.size() > 2) {
      return send_error(res, 400, "axes must be an array of one or two sweeps like {\"key\": \"chi\", \"start\": 0, "
                                  "\"stop\": 0.05, \"count\": 64, \"spacing\": \"linear\"}.", "axes");
    }
    std::vector<SweepAxis> axes;
    for (const json& a : axes_json) {
      SweepAxis axis;
      if (auto e = io::axis_from_json(a, axis)) return send_error(res, 400, "axes: " + e->message, "axes");
      axes.push_back(axis);
    }
    if (axes.size() == 2 && axes[0].spec == axes[1].spec) return send_error(res, 400, "axes: a grid needs two different keys.", "axes");
    const long long total = sweep_runs(axes);
    if (total > batch.max_runs_per_job()) {
      return send_error(res, 400, "A sweep may hold at most " + std::to_string(batch.max_runs_per_job()) + " runs; this one has " +
                                      std::to_string(total) + ".", "axes");
    }
    std::vector<Params> runs;
    if (auto errors = sweep_params(p, axes, compare, runs); !errors.empty()) return send_param_errors(res, errors);
    for (const Params& r : runs) {
      if (!within_samples(r, options.max_batch_samples, res)) return;
    }
    std::vector<std::vector<double>> values;
    std::vector<std::string_view> keys;
    for (const SweepAxis& a : axes) keys.push_back(a.spec->key);
    for (const Params& r : runs) {
      std::vector<double> v;
      for (const SweepAxis& a : axes) v.push_back(a.spec->get(r));
      values.push_back(std::move(v));
    }
    const SubmitResult sub = batch.submit(std::move(runs), std::move(values), compare, io::sweep_columns(keys, compare.has_value()),
                                          axes_json, client_of(req));
    if (sub.id.empty()) return send_error(res, sub.http_status, sub.error);
    json answer = sweep_json(*batch.view(sub.id));
    answer["token"] = sub.token;
    answer["events"] = "/api/sweeps/" + sub.id + "/events";
    send_json(res, 202, answer);
  });

  http.route("GET", R"(/api/sweeps/([0-9a-f]+))", [this](const http::Request& req, http::Response& res) {
    const auto v = batch.view(req.matches[1]);
    if (!v) return send_error(res, 404, "No sweep with id '" + std::string(req.matches[1]) + "' (finished sweeps are kept for a while).");
    if (req.has_param("format") && req.get_param_value("format") == "csv") {
      std::string csv;
      for (const std::string& c : v->columns) csv.append(csv.empty() ? "" : ",").append(c);
      csv += '\n';
      for (const json& row : v->rows) io::append_sweep_csv_row(csv, row);
      res.set_content(csv, "text/csv");
      return;
    }
    send_json(res, 200, sweep_json(*v));
  });

  http.route("DELETE", R"(/api/sweeps/([0-9a-f]+))", [this](const http::Request& req, http::Response& res) {
    const std::string auth = req.get_header_value("Authorization");
    const std::string token = auth.rfind("Bearer ", 0) == 0 ? auth.substr(7) : "";
    const int status = batch.cancel(req.matches[1], token);
    if (status == 404) return send_error(res, 404, "No sweep with id '" + std::string(req.matches[1]) + "'.");
    if (status == 403) return send_error(res, token.empty() ? 401 : 403, "Cancelling needs 'Authorization: Bearer <token>' with the token POST /api/sweeps returned.");
    send_json(res, 200, sweep_json(*batch.view(req.matches[1])));
  });

  http.route("GET", R"(/api/sweeps/([0-9a-f]+)/events)", [this](const http::Request& req, http::Response& res) {
    const std::string id = req.matches[1];
    if (!batch.view(id)) return send_error(res, 404, "No sweep with id '" + id + "'.");
    if (streams.fetch_add(1) >= options.max_streams) {
      streams.fetch_sub(1);
      return send_error(res, 503, "The server already serves its maximum of " + std::to_string(options.max_streams) + " streams.");
    }
    // Releases the stream's place when the answer is over (or never began).
    std::shared_ptr<void> place(nullptr, [this](void*) { streams.fetch_sub(1); });
    res.set_header("Content-Type", "text/event-stream");
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    res.provider = [this, id, place](const std::function<bool(std::string_view)>& write) {
      // One event per change (at most every 100 ms): the runs done and the rows finished since the last.
      long long sent = 0;  // rows sent so far
      std::uint64_t seen = ~0ull;
      while (!stopping.load()) {
        auto v = batch.view(id, sent);
        if (!v) return;
        const bool finished = v->status == JobStatus::kDone || v->status == JobStatus::kCancelled;
        if (v->version != seen) {
          seen = v->version;
          sent += static_cast<long long>(v->rows.size());
          if (!write("data: " + sweep_json(*v).dump() + "\n\n") || finished) return;
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          continue;
        }
        batch.wait_change(id, seen, Clock::now() + kWaitSlice);
      }
    };
  });
}

void HttpServer::Impl::static_route() {
  http.route("GET", R"(/.*)", [this](const http::Request& req, http::Response& res) {
    const std::optional<StaticFile> f = served_file(req.path);
    std::ifstream in;
    std::error_code ec;
    if (const auto path = std::filesystem::path(options.web_dir) / (f ? f->relative_path : "");
        f && std::filesystem::is_regular_file(path, ec)) {
      in.open(path, std::ios::binary);
    }
    if (!f || !in.is_open()) return send_error(res, 404, "No such resource.");
    std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    res.set_header("Cache-Control", std::string(cache_control(*f)));
    res.set_content(std::move(body), f->content_type);
  });
}

void HttpServer::Impl::stream(const http::Request& req, http::Response& res) {
  auto s = session_or_404(req, res);
  if (!s) return;
  int rate = 0, samples_per_s = 0;
  std::string error;
  if (!query_int(req, "rate", 1, kMaxEventRate, kDefaultEventRate, rate, error)) return send_error(res, 400, error, "rate");
  if (!query_int(req, "samples_per_s", 1, kMaxSamplesPerSecond, kDefaultSamplesPerSecond, samples_per_s, error)) {
    return send_error(res, 400, error, "samples_per_s");
  }
  if (streams.fetch_add(1) >= options.max_streams) {
    streams.fetch_sub(1);
    return send_error(res, 503, "The server already serves its maximum of " +
                                    std::to_string(options.max_streams) +
                                    " streams; close one or try again later.");
  }
  manager.stream_opened(*s);
  const auto period = std::chrono::nanoseconds(1'000'000'000 / rate);
  const auto max_rows = static_cast<std::size_t>(std::max(1, (samples_per_s + rate - 1) / rate));
  // Releases the stream's place when the hub is done with it (or the
  // answer never began).
  std::shared_ptr<void> place(nullptr, [this, s](void*) {
    manager.stream_closed(*s, Clock::now());
    streams.fetch_sub(1);
  });
  res.set_header("Content-Type", "text/event-stream");
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
  // The head is out: the hub owns the socket from here on.
  res.take_over = [this, s, period, max_rows, place](int fd) {
    hub.add(fd, s, period, max_rows, [place]() mutable { place.reset(); });
  };
}

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  Impl& m = *impl_;
  m.http.set_error_renderer([](http::Response& res, int status, const std::string& message) {
    send_error(res, status, message);
  });
  // Every API answer is the state of a moment: never stored by a cache.
  m.http.set_after([](const http::Request& req, http::Response& res) {
    if (req.path.rfind("/api/", 0) == 0 && !res.has_header("Cache-Control")) res.set_header("Cache-Control", "no-store");
  });
  m.routes();
  if (!m.options.web_dir.empty()) m.static_route();
}

HttpServer::~HttpServer() { stop(); }

int HttpServer::bind(std::string& error) {
  Impl& m = *impl_;
  if (!m.options.web_dir.empty() && !std::filesystem::is_directory(m.options.web_dir)) {
    error = "--web " + m.options.web_dir + " is not a folder";
    return -1;
  }
  return m.http.bind(m.options.host, m.options.port, error);
}

void HttpServer::listen() { impl_->http.listen(); }

void HttpServer::stop() {
  Impl& m = *impl_;
  if (m.stopping.exchange(true)) return;
  m.pacer.stop();
  m.batch.stop();
  m.hub.stop();  // every stream's connection thread returns
  m.http.stop();
}

bool HttpServer::is_running() const { return impl_->http.is_running(); }
SessionManager& HttpServer::sessions() { return impl_->manager; }
BatchRunner& HttpServer::batch() { return impl_->batch; }
std::size_t HttpServer::open_streams() const { return impl_->streams.load(); }

}  // namespace usv::server
