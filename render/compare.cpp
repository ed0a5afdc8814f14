#include "render/compare.hpp"

#include <algorithm>
#include <cstdlib>

namespace usv::render {

CompareResult compare_images(const Image& expected, const Image& actual, int tolerance) {
  CompareResult r;
  r.same_size = expected.width == actual.width && expected.height == actual.height &&
                expected.rgba.size() == actual.rgba.size();
  if (!r.same_size) return r;
  r.diff.width = actual.width;
  r.diff.height = actual.height;
  r.diff.rgba.resize(actual.rgba.size());
  for (std::size_t p = 0; p < actual.rgba.size(); p += 4) {
    int worst = 0;
    for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(int(expected.rgba[p + c]) - int(actual.rgba[p + c])));
    r.max_channel_diff = std::max(r.max_channel_diff, worst);
    std::uint8_t* d = &r.diff.rgba[p];
    if (worst > tolerance) {
      ++r.differing_pixels;
      d[0] = 255, d[1] = 0, d[2] = 255, d[3] = 255;  // magenta
    } else {
      for (int c = 0; c < 3; ++c) d[c] = static_cast<std::uint8_t>(actual.rgba[p + c] / 4);
      d[3] = 255;
    }
  }
  return r;
}

}  // namespace usv::render
