// PNG encoding and decoding with libpng.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/scene.hpp"

namespace usv::render {

// zlib level 1: a 640x480 frame encodes in about 1.8 ms, against about 3.4 ms at
// the default level 6, for files about 60% larger (docs/BENCHMARKS.md).
constexpr int kPngFastLevel = 1;

std::vector<std::uint8_t> encode_png(const Image& image, int zlib_level = kPngFastLevel);
// False with a reason if `bytes` is not a PNG libpng can read.
bool decode_png(const std::vector<std::uint8_t>& bytes, Image& out, std::string& error);

}  // namespace usv::render
