// usv-server: runs the quantized heading loop in real time for every browser
// page and streams its state as Server-Sent Events.
#include <malloc.h>
#include <signal.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "apps/cli.hpp"
#include "scene/scene_builder.hpp"
#include "server/http_server.hpp"
#include "server/render_service.hpp"

namespace {

namespace cli = usv::cli;

using usv::server::ServerOptions;

// One of usv-server's own flags, the one place that names it: its help, and
// for a whole number its range and where it goes in the options (its
// default is the options' own, shown by --help).
struct ServerFlag {
  cli::Flag flag;
  long long lo = 0, hi = -1;  // a whole number in [lo, hi]; hi < lo: text
  void (*set)(ServerOptions&, long long) = nullptr;
  long long (*get)(const ServerOptions&) = nullptr;
};

const ServerFlag kServerFlags[] = {
    {{"host", "ADDR", "address to listen on (default 127.0.0.1)"}},
    {{"port", "N", "0 for any free port"}, 0, 65535,
     [](ServerOptions& o, long long n) { o.port = static_cast<int>(n); }, [](const ServerOptions& o) -> long long { return o.port; }},
    {{"web", "DIR", "the dashboard's folder (default " USV_DEFAULT_WEB_DIR ")"}},
    {{"lessons", "DIR", "the lessons' experiment files (default " USV_DEFAULT_LESSONS_DIR ")"}},
    {{"max-sessions", "N", "live sessions at once"}, 1, 10000,
     [](ServerOptions& o, long long n) { o.max_sessions = static_cast<std::size_t>(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.max_sessions); }},
    {{"max-streams", "N", "streams served at once"}, 1, 4000,
     [](ServerOptions& o, long long n) { o.max_streams = static_cast<std::size_t>(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.max_streams); }},
    {{"idle-timeout", "S", "seconds before an unused session is reclaimed"}, 1, 86400,
     [](ServerOptions& o, long long n) { o.idle_timeout = std::chrono::seconds(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.idle_timeout.count()); }},
    {{"server-id", "N", "the first two hex digits of every session and sweep id, for a proxy to route by (deploy/)"}, 0,
     255, [](ServerOptions& o, long long n) { o.server_id = static_cast<int>(n); }, nullptr},
    {{"proxy", "ADDR", "the reverse proxy's address: its X-Forwarded-For names the client for per-client limits"}},
    {{"renderer", "NAME", "how frames are drawn: osmesa or egl (default: the first of those this build has that starts)"}},
    {{"state-dir", "DIR", "where the journal keeps the sessions across restarts, or none (default: $STATE_DIRECTORY, else "
                          "$XDG_STATE_HOME/usv-heading-lab, else ~/.local/state/usv-heading-lab)"}},
    {{"state-max-mb", "N", "the journal's bound in MiB: beyond it, changes are refused (503) and the runs go on"}, 1, 1048576,
     [](ServerOptions& o, long long n) { o.state_max_bytes = n << 20; },
     [](const ServerOptions& o) -> long long { return o.state_max_bytes >> 20; }},
    {{"max-classes", "N", "classes at once"}, 1, 1000,
     [](ServerOptions& o, long long n) { o.classes.max_classes = static_cast<std::size_t>(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.classes.max_classes); }},
    {{"join-burst", "N", "join attempts one client may make at once (a wrong code counts 10)"}, 1, 1000000,
     [](ServerOptions& o, long long n) { o.classes.join_burst = static_cast<double>(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.classes.join_burst); }},
    {{"join-rate", "N", "join attempts a second one client may make after its burst"}, 1, 1000000,
     [](ServerOptions& o, long long n) { o.classes.join_per_s = static_cast<double>(n); },
     [](const ServerOptions& o) { return static_cast<long long>(o.classes.join_per_s); }},
};

// The state directory when --state-dir is not given: systemd's
// StateDirectory=, else the XDG state home's, else none (empty) when even
// HOME is unset.
std::string default_state_dir() {
  for (const char* var : {"STATE_DIRECTORY", "XDG_STATE_HOME", "HOME"}) {
    const char* v = std::getenv(var);
    if (v == nullptr || *v == '\0') continue;
    std::string dir = v;
    if (std::string(var) == "STATE_DIRECTORY") return dir.substr(0, dir.find(':'));  // the first, if several
    return dir + (std::string(var) == "HOME" ? "/.local/state" : "") + "/usv-heading-lab";
  }
  return "";
}

// The flags as the parser and --help take them, the help of a whole-number
// flag with its range and default.
const std::vector<cli::Flag>& flags() {
  static const std::vector<std::string> helps = [] {
    std::vector<std::string> h;
    const ServerOptions defaults;
    for (const ServerFlag& f : kServerFlags) {
      std::string text(f.flag.help);
      if (f.hi >= f.lo) {
        text = std::to_string(f.lo) + ".." + std::to_string(f.hi) + ": " + text;
        if (f.get) text += " (default " + std::to_string(f.get(defaults)) + ")";
      }
      h.push_back(std::move(text));
    }
    return h;
  }();
  static const std::vector<cli::Flag> out = [] {
    std::vector<cli::Flag> v;
    for (std::size_t i = 0; i < std::size(kServerFlags); ++i) v.push_back({kServerFlags[i].flag.name, kServerFlags[i].flag.value, helps[i]});
    return v;
  }();
  return out;
}

void print_help() {
  std::cout << "usage: usv-server [--host 127.0.0.1] [--port 8080] [--web DIR] [--lessons DIR] [--max-sessions N]\n"
               "                  [--max-streams N] [--idle-timeout S] [--server-id N] [--proxy ADDR] [--renderer osmesa|egl]\n"
               "                  [--state-dir DIR|none] [--state-max-mb N] [--max-classes N] [--join-burst N]\n"
               "                  [--join-rate N]\n"
               "                  [--<key> <value> ...] [--config FILE.json]\n\n"
               "Serves the dashboard and the API under /api; runs until SIGINT/SIGTERM.\n"
            << cli::flags_help(flags())
            << "\nParameters (the defaults of every new session; also keys of --config FILE.json):\n"
            << cli::params_help();
}

}  // namespace

int main(int argc, char** argv) {
  // Two malloc arenas, not glibc's eight a core: when every connection was
  // a thread, an arena each let the resident size creep up by half a
  // kilobyte a connection over 10,000 connect/disconnect cycles (flat with
  // two), while 1,000 streams ran no slower (docs/BENCHMARKS.md). Kept with
  // the transport's few threads. Before any thread exists.
  mallopt(M_ARENA_MAX, 2);
  const cli::Parsed args = cli::parse(argc, argv, flags());
  if (args.help) {
    print_help();
    return 0;
  }
  usv::server::ServerOptions options;
  options.state_dir = default_state_dir();
  options.web_dir = USV_DEFAULT_WEB_DIR;
  options.lessons_dir = USV_DEFAULT_LESSONS_DIR;
  options.defaults = args.params;
  std::vector<usv::ParamError> errors = args.errors;
  std::string renderer_backend;
  for (const auto& [name, value] : args.other) {
    const ServerFlag& f = *std::find_if(std::begin(kServerFlags), std::end(kServerFlags),
                                        [&](const ServerFlag& row) { return row.flag.name == name; });
    if (f.hi >= f.lo) {
      long long n = 0;
      if (!cli::parse_whole(value, f.lo, f.hi, n)) {
        errors.push_back({name, "--" + name + " takes a whole number from " + std::to_string(f.lo) + " to " +
                                    std::to_string(f.hi) + ", not '" + value + "'"});
      } else {
        f.set(options, n);
      }
    } else if (name == "host") {
      options.host = value;
    } else if (name == "lessons") {
      options.lessons_dir = value;
    } else if (name == "web") {
      options.web_dir = value;
    } else if (name == "proxy") {
      options.proxy = value;
    } else if (name == "state-dir") {
      if (value.empty()) errors.push_back({"state-dir", "--state-dir takes a directory, or none"});
      options.state_dir = value == "none" ? "" : value;
    } else if (name == "renderer") {
      if (value != "osmesa" && value != "egl") errors.push_back({"renderer", "--renderer takes osmesa or egl, not '" + value + "'"});
      renderer_backend = value;
    }
  }
  if (!errors.empty()) return cli::report_usage_errors("usv-server", errors, "not started");

  // Signals go to one waiting thread, never to a worker mid-request.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);
  // A file-size limit (ulimit -f) makes the journal's writes fail like a
  // full disk: refused changes, not a killed server.
  signal(SIGXFSZ, SIG_IGN);

  // Frames are drawn on one render thread that owns the OSMesa context and
  // encoded on the cores beside it. llvmpipe rasterizes on that thread
  // (LP_NUM_THREADS=0, unless the caller chose): its own rasterizer threads
  // only take the cores from the encoders (docs/BENCHMARKS.md). Set here,
  // before any thread exists, because setenv is not thread-safe.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
  usv::render::pin_default_driver();
  usv::server::RenderService renderer(1, 32, 0, renderer_backend);
  if (std::string why; renderer.ok(why)) {
    options.frame = [&renderer](const usv::server::FrameRequest& f, std::string& error) {
      usv::render::Scene scene = usv::scene::make_scene(f.sample, f.params, f.trail_psi);
      if (f.ghost) usv::scene::add_ghost(scene, *f.ghost);
      return renderer.frame_png(scene, f.width_px, f.height_px, error);
    };
  } else {
    std::cerr << "usv-server: frames are off: " << why << "\n";
  }

  usv::server::HttpServer server(options);
  const usv::server::Service& service = server.service();
  if (!service.journal_error().empty()) {
    std::cerr << "usv-server: not started: " << service.journal_error() << "\n";
    return 1;
  }
  for (const std::string& note : service.restored().notes) std::cerr << "usv-server: journal: " << note << "\n";
  std::string error;
  const int port = server.bind(error);
  if (port < 0) {
    std::cerr << "usv-server: " << error << "\n";
    return 1;
  }
  std::cout << "usv-server: serving http://" << options.host << ":" << port << "/ (dashboard from "
            << options.web_dir << "; frames: " << (options.frame ? renderer.backend() + ", " + renderer.gl_renderer() : "off")
            << ")" << std::endl;
  if (options.state_dir.empty()) {
    std::cout << "usv-server: no state directory: the sessions end with the server" << std::endl;
  } else {
    std::cout << "usv-server: journal in " << options.state_dir << ": restored " << service.restored().sessions
              << " sessions and "
              << service.restored().classes << " classes in " << static_cast<long long>(service.restored().seconds * 1000 + 0.5) << " ms" << std::endl;
  }
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    std::cout << "usv-server: " << (sig == SIGINT ? "SIGINT" : "SIGTERM") << ", stopping" << std::endl;
    server.stop();
  });
  server.listen();
  server.stop();
  // listen() also returns on its own errors: make sure the waiter ends.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  return 0;
}
