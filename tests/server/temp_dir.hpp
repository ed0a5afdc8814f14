// A fresh directory under /tmp for a test's state, removed at the end.
#pragma once

#include <stdlib.h>

#include <filesystem>
#include <string>

namespace usv::server::testing {

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/usv-test-state-XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string path(const std::string& sub = "") const { return sub.empty() ? path_ : path_ + "/" + sub; }

 private:
  std::string path_;
};

}  // namespace usv::server::testing
