// A zip archive of named files, made in memory (libarchive): the class's
// experiments as one download.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace usv::server {

struct ArchiveFile {
  std::string name, content;
};
// The zip of `files`, or empty with the reason in `error`.
std::string zip_of(const std::vector<ArchiveFile>& files, std::string& error);

}  // namespace usv::server
