// What a stream client may ask for: events a second and samples a second.
#pragma once

namespace usv::server {

inline constexpr int kDefaultEventRate = 30, kMaxEventRate = 60;
inline constexpr int kDefaultSamplesPerSecond = 250, kMaxSamplesPerSecond = 2000;

}  // namespace usv::server
