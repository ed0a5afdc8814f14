// usv-server: runs the quantized heading loop in real time for every browser
// page and streams its state as Server-Sent Events.
#include <signal.h>

#include <cstring>
#include <iostream>
#include <string>
#include <thread>

#include "server/http_server.hpp"
#include "server/render_service.hpp"
#include "tools/scene_adapter.hpp"

namespace {

void usage() {
  std::cout << "usage: usv-server [--host 127.0.0.1] [--port 8080] [--web DIR]\n"
               "                  [--max-sessions N] [--max-streams N] [--idle-timeout S]\n"
               "Serves the dashboard from DIR and the API under /api; runs until SIGINT/SIGTERM.\n";
}

bool parse_size(const char* text, long lo, long hi, long& out) {
  char* end = nullptr;
  out = std::strtol(text, &end, 10);
  return end != text && *end == '\0' && out >= lo && out <= hi;
}

}  // namespace

int main(int argc, char** argv) {
  usv::server::ServerOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "usv-server: " << a << " needs a value (see --help)\n";
      return 2;
    }
    const char* v = argv[++i];
    long n = 0;
    if (a == "--host") {
      options.host = v;
    } else if (a == "--web") {
      options.web_dir = v;
    } else if (a == "--port" && parse_size(v, 0, 65535, n)) {
      options.port = static_cast<int>(n);
    } else if (a == "--max-sessions" && parse_size(v, 1, 10000, n)) {
      options.max_sessions = static_cast<std::size_t>(n);
    } else if (a == "--max-streams" && parse_size(v, 1, 4000, n)) {
      options.max_streams = static_cast<std::size_t>(n);
    } else if (a == "--idle-timeout" && parse_size(v, 1, 86400, n)) {
      options.idle_timeout = std::chrono::seconds(n);
    } else {
      std::cerr << "usv-server: bad flag or value: " << a << " " << v << " (see --help)\n";
      return 2;
    }
  }

  // Signals go to one waiting thread, never to a worker mid-request.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  // Frames are drawn on one render thread that owns the OSMesa context and
  // encoded on the cores beside it. llvmpipe rasterizes on that thread
  // (LP_NUM_THREADS=0, unless the caller chose): its own rasterizer threads
  // only take the cores from the encoders (docs/BENCHMARKS.md). Set here,
  // before any thread exists, because setenv is not thread-safe.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
  usv::server::RenderService renderer(1);
  if (std::string why; renderer.ok(why)) {
    options.frame = [&renderer](const usv::server::FrameRequest& f, std::string& error) {
      return renderer.frame_png(usv::make_scene(f.sample, f.params, f.trail_psi), f.width_px, f.height_px, error);
    };
  } else {
    std::cerr << "usv-server: frames are off: " << why << "\n";
  }

  usv::server::HttpServer server(options);
  std::string error;
  const int port = server.bind(error);
  if (port < 0) {
    std::cerr << "usv-server: " << error << "\n";
    return 1;
  }
  std::cout << "usv-server: serving http://" << options.host << ":" << port << "/" << std::endl;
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
