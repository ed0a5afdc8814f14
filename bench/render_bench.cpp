// Frame cost of the OSMesa renderer and the PNG encoder, after warm-up.
//
//   GALLIUM_DRIVER=llvmpipe build/bin/usv-render-bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "render/png.hpp"
#include "render/renderer.hpp"

namespace {

using usv::render::Image;
using usv::render::Scene;

usv::render::Renderer& renderer() {
  static auto r = [] {
    setenv("GALLIUM_DRIVER", "llvmpipe", 0);
    std::string error;
    auto made = usv::render::make_renderer("", error);
    if (!made) std::abort();
    return made;
  }();
  return *r;
}

Scene scene(int i) {
  Scene s;
  s.psi_deg = 3.0 * i;  // a new heading every frame: nothing is cached
  s.psi_d_deg = s.psi_deg + 4;
  s.rudder_deg = 20;
  s.rudder_command_deg = 20;
  s.r_deg_s = 3;
  for (int k = 0; k < 20; ++k) s.trail_psi_deg.push_back(s.psi_deg - 0.2 * k);
  return s;
}

void BM_Render(benchmark::State& state) {
  Image img;
  std::string error;
  int i = 0;
  renderer().render(scene(0), 640, 480, img, error);  // warm-up: shader compile, FBO
  for (auto _ : state) {
    renderer().render(scene(++i), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), img, error);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}

void BM_EncodePng(benchmark::State& state) {
  Image img;
  std::string error;
  renderer().render(scene(1), 640, 480, img, error);
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto png = usv::render::encode_png(img, static_cast<int>(state.range(0)));
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_bytes"] = static_cast<double>(bytes);
}

void BM_RenderAndEncode640x480(benchmark::State& state) {
  Image img;
  std::string error;
  int i = 0;
  renderer().render(scene(0), 640, 480, img, error);
  for (auto _ : state) {
    renderer().render(scene(++i), 640, 480, img, error);
    auto png = usv::render::encode_png(img);
    benchmark::DoNotOptimize(png.data());
  }
}

BENCHMARK(BM_Render)->Args({640, 480})->Args({256, 256})->Args({1024, 1024})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng)->Arg(1)->Arg(6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderAndEncode640x480)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
