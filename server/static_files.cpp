#include "server/static_files.hpp"

#include <array>

namespace usv::server {
namespace {

struct Type {
  std::string_view extension, content_type;
};
constexpr std::array kTypes = {
    Type{".html", "text/html; charset=utf-8"}, Type{".js", "text/javascript; charset=utf-8"},
    Type{".mjs", "text/javascript; charset=utf-8"},
    Type{".css", "text/css; charset=utf-8"},   Type{".woff2", "font/woff2"},
    Type{".woff", "font/woff"},                Type{".ttf", "font/ttf"},
};

// The list. A rule serves the files directly in `folder` (no deeper) whose
// name ends in one of the rule's extensions, or exactly `name` when given.
struct Rule {
  std::string_view folder;
  std::string_view name;  // empty: any name with an allowed extension
  std::array<std::string_view, 3> extensions;
  bool library;
};
constexpr std::array kRules = {
    Rule{"", "", {".html", ".js", ".css"}, false},  // the dashboard itself
    Rule{"node_modules/uplot/dist/", "uPlot.iife.min.js", {".js"}, true},
    Rule{"node_modules/uplot/dist/", "uPlot.min.css", {".css"}, true},
    Rule{"node_modules/katex/dist/", "katex.min.js", {".js"}, true},
    Rule{"node_modules/qrcode-generator/dist/", "qrcode.mjs", {".mjs"}, true},  // the class page's QR code
    Rule{"node_modules/katex/dist/", "katex.min.css", {".css"}, true},
    Rule{"node_modules/katex/dist/fonts/", "", {".woff2", ".woff", ".ttf"}, true},
};

bool ends_with(std::string_view s, std::string_view end) {
  return s.size() >= end.size() && s.substr(s.size() - end.size()) == end;
}

// Every segment a plain name: not empty, not starting with '.', no '\' or NUL.
bool plain_path(std::string_view p) {
  if (p.empty() || p.find('\\') != std::string_view::npos || p.find('\0') != std::string_view::npos) return false;
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t slash = p.find('/', start);
    const std::string_view segment = p.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
    if (segment.empty() || segment.front() == '.') return false;
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return true;
}

}  // namespace

std::optional<StaticFile> served_file(std::string_view request_path) {
  if (request_path.empty() || request_path.front() != '/') return std::nullopt;
  std::string_view p = request_path.substr(1);
  if (p.empty()) p = "index.html";
  if (!plain_path(p)) return std::nullopt;
  for (const Rule& r : kRules) {
    if (p.substr(0, r.folder.size()) != r.folder) continue;
    const std::string_view name = p.substr(r.folder.size());
    if (name.find('/') != std::string_view::npos) continue;
    if (!r.name.empty() && name != r.name) continue;
    for (std::string_view ext : r.extensions) {
      if (ext.empty() || !ends_with(name, ext)) continue;
      for (const Type& t : kTypes) {
        if (t.extension == ext) return StaticFile{std::string(p), std::string(t.content_type), r.library};
      }
    }
  }
  return std::nullopt;
}

std::string_view cache_control(const StaticFile& f) {
  // The dashboard's files: always revalidated, so that a new checkout shows
  // at the next reload. A library's: an hour (its version is pinned by the
  // lock file, and an upgrade restarts the server anyway).
  return f.library ? "public, max-age=3600" : "no-cache";
}

}  // namespace usv::server
