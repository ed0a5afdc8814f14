// usv-snapshot: runs the simulation headless and renders the ship at chosen
// sim times with OSMesa, for golden-image regression.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "render/compare.hpp"
#include "render/png.hpp"
#include "render/renderer.hpp"
#include "apps/cli.hpp"
#include "io/experiment.hpp"
#include "io/io.hpp"
#include "scene/scene_builder.hpp"

namespace {

namespace fs = std::filesystem;
namespace io = usv::io;
using usv::ParamError;

namespace cli = usv::cli;

constexpr std::array<cli::Flag, 11> kFlags = {{
    {"experiment", "FILE", "replay an experiment file (as usv-sim --experiment) and render it at the\n"
                           "--at times (the first time its runs reach each), with its comparison as a ghost"},
    {"ghost", "K=V[,K=V...]", "run a comparison beside the ship (as usv-sim --compare, e.g. chi=0)\n"
                               "and draw it as a translucent ghost hull with its rudder"},
    {"at", "T1,T2,...", "sim times to render (the sample k = round(T/dt) of each)"},
    {"scene", "FILE", "render one given state instead of a run, to DIR/scene.png: a JSON\n"
                      "object with psi, psi_d, rudder, rudder_command, rudder_limit, r (deg,\n"
                      "deg/s) and trail (headings, oldest first); a missing key keeps the\n"
                      "default (0; the rudder limit: the default range)"},
    {"size", "WxH", "image size, 16..4096 a side (default 640x480)"},
    {"out", "DIR", "where frames go (default snapshot-out)"},
    {"compare", "DIR", "compare with DIR's golden frames: exit 0 if every frame matches,\n"
                       "1 otherwise; OUT gets each failing frame and a -diff.png"},
    {"tolerance", "N", "largest per-channel difference that still matches (default 2)"},
    {"max-diff-pixels", "M", "pixels allowed beyond the tolerance (default 0)"},
    {"update", "", "with --compare: rewrite the golden set instead"},
    {"renderer", "NAME", "osmesa or egl (default: the first of those this build has that starts)"},
}};

void print_help() {
  std::cout << "usage: usv-snapshot [--<key> <value> ...] [--config FILE.json] --at T1,T2,...\n"
               "                    [--size WxH] [--out DIR]\n"
               "       usv-snapshot --scene SCENE.json [--size WxH] [--out DIR]\n"
               "                    [--compare GOLDEN_DIR [--tolerance N] [--max-diff-pixels M] [--update]]\n\n"
               "Renders the ship at each sim time T to DIR/t_T.png and writes DIR/manifest.json\n"
               "(parameters, times, renderer strings).\n"
            << cli::flags_help(kFlags) << "\nParameters:\n"
            << cli::params_help();
}

int fail_usage(const std::vector<ParamError>& errors) { return cli::report_usage_errors("usv-snapshot", errors); }

bool write_file(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(out);
}

bool read_bytes(const fs::path& path, std::vector<std::uint8_t>& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

std::string frame_name(double t) { return "t_" + usv::format_number(t) + ".png"; }

}  // namespace

int main(int argc, char** argv) {
  cli::Parsed args = cli::parse(argc, argv, kFlags);
  if (args.help) {
    print_help();
    return 0;
  }
  std::vector<double> times;
  std::string scene_path, experiment_path;
  std::optional<usv::Overrides> ghost;
  long long width = 640, height = 480, tolerance = 2, max_diff = 0;
  std::string out_dir = "snapshot-out", golden_dir;
  bool update = false;
  std::string backend;  // --renderer
  for (const auto& [name, value] : args.other) {
    if (name == "at") {
      std::size_t pos = 0;
      while (pos <= value.size()) {
        const std::size_t comma = std::min(value.find(',', pos), value.size());
        usv::Params probe;
        const std::string item = value.substr(pos, comma - pos);
        if (auto e = usv::set_param_from_text(probe, "duration", item)) {
          args.errors.push_back({"at", "--at takes sim times in seconds, like 0,5,50; '" + item + "' is not one"});
        } else if (probe.duration < 0 || !std::isfinite(probe.duration)) {
          args.errors.push_back({"at", "--at times must be finite and >= 0"});
        } else {
          times.push_back(probe.duration);
        }
        pos = comma + 1;
      }
    } else if (name == "experiment") {
      experiment_path = value;
    } else if (name == "ghost") {
      ghost.emplace();
      cli::parse_overrides(name, value, *ghost, args.errors);
    } else if (name == "scene") {
      scene_path = value;
    } else if (name == "size") {
      const auto x = value.find('x');
      if (x == std::string::npos || !cli::parse_whole(value.substr(0, x), 16, 4096, width) ||
          !cli::parse_whole(value.substr(x + 1), 16, 4096, height)) {
        args.errors.push_back({"size", "--size takes WxH with 16..4096 a side, like 640x480"});
      }
    } else if (name == "out") {
      out_dir = value;
    } else if (name == "compare") {
      golden_dir = value;
    } else if (name == "tolerance" && !cli::parse_whole(value, 0, 255, tolerance)) {
      args.errors.push_back({"tolerance", "--tolerance takes 0..255"});
    } else if (name == "max-diff-pixels" && !cli::parse_whole(value, 0, 1LL << 30, max_diff)) {
      args.errors.push_back({"max-diff-pixels", "--max-diff-pixels takes a whole number >= 0"});
    } else if (name == "update") {
      update = true;
    } else if (name == "renderer") {
      if (value != "osmesa" && value != "egl") args.errors.push_back({"renderer", "--renderer takes osmesa or egl, not '" + value + "'"});
      backend = value;
    }
  }
  if (!scene_path.empty() && !times.empty()) args.errors.push_back({"scene", "--scene and --at do not go together"});
  if (ghost && !scene_path.empty()) args.errors.push_back({"ghost", "--ghost runs a comparison: give the ghost in the --scene file instead"});
  usv::Experiment experiment;
  if (!experiment_path.empty() && args.errors.empty()) {
    if (ghost || !scene_path.empty()) args.errors.push_back({"experiment", "--experiment goes without --ghost and --scene"});
    if (args.params != usv::Params{}) args.errors.push_back({"experiment", "--experiment starts from the file's parameters"});
    if (io::json j; cli::read_json_file("experiment", experiment_path, j, args.errors)) {
      for (auto& e : io::experiment_from_json(j, experiment)) {
        args.errors.push_back({e.key, "--experiment " + experiment_path + ": " + e.message});
      }
    }
  }
  if (ghost && args.errors.empty()) {
    for (auto& e : usv::validate_comparison(args.params, *ghost)) args.errors.push_back(e);
  }
  if (times.empty() && scene_path.empty() && args.errors.empty()) {
    args.errors.push_back({"at", "--at is required, like --at 0,5,50 (or --scene FILE)"});
  }
  struct Frame {
    std::string name;
    double t;
    usv::render::Scene scene;
  };
  std::vector<Frame> frames;
  if (!scene_path.empty() && args.errors.empty()) {
    usv::render::Scene given;
    if (io::json scene; cli::read_json_file("scene", scene_path, scene, args.errors)) {
      for (auto& e : io::scene_from_json(scene, given)) {
        args.errors.push_back({e.key, "--scene " + scene_path + ": " + e.message});
      }
    }
    frames.push_back({"scene.png", 0, given});
  }
  if (update && golden_dir.empty()) args.errors.push_back({"update", "--update goes with --compare DIR"});
  if (!args.errors.empty()) return fail_usage(args.errors);

  usv::render::pin_default_driver();  // before any thread exists
  std::string error;
  auto renderer = usv::render::make_renderer(backend, error);
  if (!renderer) {
    std::cerr << "usv-snapshot: " << error << "\n";
    return 1;
  }

  // Simulate up to the last time, keeping the sample at each requested one.
  const usv::Params& p = args.params;
  if (!experiment_path.empty()) {
    // Each --at time is taken the first time a run of the experiment reaches its sample.
    std::map<double, bool> pending;
    for (double t : times) pending[t] = true;
    int last_segment = -1;
    std::optional<usv::scene::HeadingTrail> trail;
    usv::replay(experiment, [&](const usv::Sample& s, const usv::Sample* c, int segment, const usv::Params& sp, const usv::Params*) {
      if (segment != last_segment) {
        trail.emplace(sp.dt);
        last_segment = segment;
      }
      trail->add(s);
      for (auto& [t, open] : pending) {
        if (!open || std::llround(t / sp.dt) != s.k) continue;
        open = false;
        usv::render::Scene scene = usv::scene::make_scene(s, sp, trail->points());
        if (c != nullptr) usv::scene::add_ghost(scene, *c);
        frames.push_back({frame_name(t), t, scene});
      }
    });
    for (const auto& [t, open] : pending) {
      if (open) {
        std::cerr << "usv-snapshot: the experiment never reaches t = " << t << " s\n";
        return 3;
      }
    }
    std::sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) { return a.t < b.t; });
  } else if (scene_path.empty()) {
    std::map<long long, std::vector<double>> wanted;  // k -> times asking for it
    for (double t : times) wanted[std::llround(t / p.dt)].push_back(t);
    usv::scene::HeadingTrail trail(p.dt);
    usv::Lockstep run(p, ghost);
    const usv::Simulation& sim = run.main();
    const long long last_k = wanted.rbegin()->first;
    for (;;) {
      const usv::Sample& s = sim.sample();
      trail.add(s);
      if (auto it = wanted.find(s.k); it != wanted.end()) {
        for (double t : it->second) {
          usv::render::Scene scene = usv::scene::make_scene(s, p, trail.points());
          // A comparison that diverged is drawn at its last finite sample.
          if (run.has_comparison()) usv::scene::add_ghost(scene, run.comparison()->sample());
          frames.push_back({frame_name(t), t, scene});
        }
      }
      if (s.k >= last_k) break;
      run.step();
      if (sim.status() == usv::RunStatus::kDiverged) {
        std::cerr << "usv-snapshot: the run diverged before t = " << times.back() << ": "
                  << sim.divergence_reason() << "\n";
        return 3;
      }
    }
    std::sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) { return a.t < b.t; });
  }

  const fs::path target = update ? fs::path(golden_dir) : fs::path(out_dir);
  std::error_code ec;
  fs::create_directories(target, ec);
  if (ec) {
    std::cerr << "usv-snapshot: cannot create " << target << ": " << ec.message() << "\n";
    return 1;
  }
  const bool comparing = !golden_dir.empty() && !update;
  int failures = 0;
  io::json manifest = {{"params", io::params_to_json(experiment_path.empty() ? p : experiment.params)},
                       {"size", {width, height}},
                       {"backend", renderer->backend()},
                       {"gl_renderer", renderer->gl_renderer()},
                       {"gl_version", renderer->gl_version()},
                       {"frames", io::json::array()}};
  if (ghost) manifest["ghost"] = io::overrides_to_json(*ghost);
  for (const Frame& f : frames) {
    usv::render::Image img;
    if (!renderer->render(f.scene, static_cast<int>(width), static_cast<int>(height), img, error)) {
      std::cerr << "usv-snapshot: rendering t = " << f.t << " failed: " << error << "\n";
      return 1;
    }
    const std::vector<std::uint8_t> png = usv::render::encode_png(img);
    const std::string& name = f.name;
    io::json entry = {{"t", f.t}, {"file", name}, {"psi", f.scene.psi_deg},
                      {"psi_d", f.scene.psi_d_deg}, {"rudder", f.scene.rudder_deg}};
    if (f.scene.ghost) entry["ghost"] = {{"psi", f.scene.ghost_psi_deg}, {"rudder", f.scene.ghost_rudder_deg}};
    manifest["frames"].push_back(entry);
    if (!comparing) {
      if (!write_file(target / name, png)) {
        std::cerr << "usv-snapshot: cannot write " << (target / name) << "\n";
        return 1;
      }
      continue;
    }
    std::vector<std::uint8_t> golden_bytes;
    usv::render::Image golden;
    std::string why;
    if (!read_bytes(fs::path(golden_dir) / name, golden_bytes)) {
      why = "no golden frame " + (fs::path(golden_dir) / name).string();
    } else if (!usv::render::decode_png(golden_bytes, golden, error)) {
      why = "golden frame " + name + ": " + error;
    } else {
      const auto r = usv::render::compare_images(golden, img, static_cast<int>(tolerance));
      if (!r.same_size) {
        why = "size " + std::to_string(img.width) + "x" + std::to_string(img.height) + " differs from the golden " +
              std::to_string(golden.width) + "x" + std::to_string(golden.height);
      } else if (r.differing_pixels > max_diff) {
        why = std::to_string(r.differing_pixels) + " pixels differ by more than " + std::to_string(tolerance) +
              " (largest " + std::to_string(r.max_channel_diff) + ")";
        write_file(target / (name.substr(0, name.size() - 4) + "-diff.png"), usv::render::encode_png(r.diff));
      } else {
        std::cout << "match    " << name << " (" << r.differing_pixels << " pixels beyond tolerance)\n";
        continue;
      }
    }
    ++failures;
    write_file(target / name, png);
    std::cout << "MISMATCH " << name << ": " << why << "\n";
  }
  std::ofstream(target / "manifest.json") << manifest.dump(2) << "\n";
  if (comparing) {
    std::cout << (failures == 0 ? "all frames match" : std::to_string(failures) + " frame(s) differ; see " + out_dir)
              << " (renderer: " << renderer->gl_renderer() << ")\n";
    return failures == 0 ? 0 : 1;
  }
  std::cout << "wrote " << frames.size() << " frame(s) and manifest.json to " << target.string() << "\n";
  return 0;
}
