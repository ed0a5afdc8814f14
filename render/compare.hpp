// Golden-image comparison: per-channel tolerance and a budget of differing pixels.
#pragma once

#include "render/scene.hpp"

namespace usv::render {

struct CompareResult {
  bool same_size = false;
  long differing_pixels = 0;  // pixels with any channel off by more than the tolerance
  int max_channel_diff = 0;
  Image diff;                 // the actual image dimmed, differing pixels in magenta
};

CompareResult compare_images(const Image& expected, const Image& actual, int tolerance);

}  // namespace usv::render
