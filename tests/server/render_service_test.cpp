// The server's render thread with the real OSMesa renderer.
#include "server/render_service.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "render/png.hpp"

namespace usv::server {
namespace {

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

TEST(RenderServiceTest, BadSizeIsAnErrorNotACrash) {
  RenderService service;
  std::string error;
  EXPECT_TRUE(service.frame_png(render::Scene{}, 10, 10, error).empty());
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace usv::server
