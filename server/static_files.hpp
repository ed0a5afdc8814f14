// The files under web/ that the server serves, from one list: the
// dashboard's own (the top level of web/) and the files of its runtime
// libraries that the page loads (uPlot, KaTeX and KaTeX's fonts). Anything
// else under web/ (package.json, the lock file, devDependencies such as
// playwright-core, dot files) is not served.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace usv::server {

struct StaticFile {
  std::string relative_path;  // under the web folder
  std::string content_type;
  // A library's file (pinned by web/package-lock.json) may be cached for a
  // while; the dashboard's own files change with every checkout.
  bool library = false;
};

// The file a request path names, if the list serves it ("/" is index.html);
// nullopt for anything else, and for any path with an empty, "." or ".."
// segment, a backslash or a NUL.
std::optional<StaticFile> served_file(std::string_view request_path);

// The Cache-Control value for a served file.
std::string_view cache_control(const StaticFile& f);

}  // namespace usv::server
