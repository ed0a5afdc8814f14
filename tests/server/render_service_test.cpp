// The server's render thread with the real OSMesa renderer.
#include "server/render_service.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

#include "render/png.hpp"

namespace usv::server {
namespace {

// As in the server (server/main.cpp): llvmpipe rasterizes on the render
// thread. Mesa's own worker threads are not instrumented for ThreadSanitizer.
const bool kOneThreadRaster = [] { return setenv("LP_NUM_THREADS", "0", 0) == 0; }();

TEST(RenderServiceTest, ConcurrentCallersAllGetTheSameValidPng) {
  RenderService service;
  std::string why;
  ASSERT_TRUE(service.ok(why)) << why;
  EXPECT_NE(service.gl_renderer().find("llvmpipe"), std::string::npos);
  render::Scene scene;
  scene.psi_deg = 42;
  scene.rudder_deg = 10;
  std::vector<std::vector<std::uint8_t>> pngs(10);
  std::vector<std::thread> callers;
  for (std::size_t i = 0; i < pngs.size(); ++i) {
    callers.emplace_back([&, i] {
      std::string error;
      pngs[i] = service.frame_png(scene, 320, 240, error);
    });
  }
  for (auto& t : callers) t.join();
  for (const auto& png : pngs) {
    ASSERT_FALSE(png.empty());
    EXPECT_EQ(png, pngs[0]);  // one context, one scene: the same bytes
  }
  render::Image img;
  std::string error;
  ASSERT_TRUE(render::decode_png(pngs[0], img, error)) << error;
  EXPECT_EQ(img.width, 320);
  EXPECT_EQ(img.height, 240);
}

// A frame counts against the limit until it is answered, encoding included:
// with room for one, a burst gets one picture and "busy" for the rest, and
// every caller is answered.
TEST(RenderServiceTest, BeyondTheLimitCallersAreToldBusyAndNoneHangs) {
  RenderService service(1, /*max_queued=*/1, /*encoders=*/1);
  std::vector<std::vector<std::uint8_t>> pngs(8);
  std::vector<std::string> errors(pngs.size());
  std::vector<std::thread> callers;
  for (std::size_t i = 0; i < pngs.size(); ++i) {
    callers.emplace_back([&, i] { pngs[i] = service.frame_png(render::Scene{}, 1024, 1024, errors[i]); });
  }
  for (auto& t : callers) t.join();
  std::size_t served = 0, busy = 0;
  for (std::size_t i = 0; i < pngs.size(); ++i) {
    if (!pngs[i].empty()) {
      ++served;
      EXPECT_TRUE(errors[i].empty());
    } else {
      ++busy;
      EXPECT_NE(errors[i].find("busy"), std::string::npos) << errors[i];
    }
  }
  EXPECT_GE(served, 1u);
  EXPECT_GE(busy, 1u);  // 8 callers at once against room for 1, each frame some ms long
  std::string error;
  EXPECT_FALSE(service.frame_png(render::Scene{}, 64, 64, error).empty()) << error;  // and it recovers
}

TEST(RenderServiceTest, BadSizeIsAnErrorNotACrash) {
  RenderService service;
  std::string error;
  EXPECT_TRUE(service.frame_png(render::Scene{}, 10, 10, error).empty());
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace usv::server
