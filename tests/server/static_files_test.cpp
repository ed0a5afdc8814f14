// What the server serves under web/: the dashboard's files and its runtime
// libraries' files from one list, 404 for everything else, and the headers
// every answer carries.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/static_files.hpp"
#include "server_test_util.hpp"

namespace usv::server {
namespace {

using testing::TestServer;

// A web folder with a file of every kind: served ones and ones that must not be.
class WebFolder {
 public:
  WebFolder() : root_(std::filesystem::temp_directory_path() / ("usv-web-" + std::to_string(::getpid()))) {
    for (const char* f : {"index.html", "app.js", "style.css", "package.json", "package-lock.json", ".env",
                          "node_modules/uplot/dist/uPlot.iife.min.js", "node_modules/uplot/dist/uPlot.min.css",
                          "node_modules/uplot/dist/uPlot.esm.js", "node_modules/uplot/package.json",
                          "node_modules/katex/dist/katex.min.js", "node_modules/katex/dist/katex.min.css",
                          "node_modules/katex/dist/fonts/KaTeX_Main-Regular.woff2",
                          "node_modules/katex/dist/fonts/KaTeX_Main-Regular.ttf", "node_modules/katex/dist/README.md",
                          "node_modules/playwright-core/index.js", "node_modules/.package-lock.json",
                          "node_modules/qrcode-generator/dist/qrcode.mjs", "node_modules/qrcode-generator/dist/qrcode.js",
                          "tests/dashboard.test.mjs", "sub/app.js"}) {
      const auto p = root_ / f;
      std::filesystem::create_directories(p.parent_path());
      std::ofstream(p) << "content of " << f;
    }
  }
  ~WebFolder() { std::filesystem::remove_all(root_); }
  std::string path() const { return root_.string(); }

 private:
  std::filesystem::path root_;
};

// A server on such a folder.
class StaticFilesHttpTest : public ::testing::Test {
 protected:
  static ServerOptions options(const WebFolder& web) {
    ServerOptions o = testing::test_options();
    o.web_dir = web.path();
    return o;
  }
  WebFolder web;
  TestServer s{options(web)};
};

TEST(StaticFilesTest, TheListServesTheDashboardAndItsLibrariesOnly) {
  for (const char* p : {"/", "/index.html", "/app.js", "/style.css", "/node_modules/uplot/dist/uPlot.iife.min.js",
                        "/node_modules/katex/dist/katex.min.css", "/node_modules/katex/dist/fonts/KaTeX_Size1-Regular.woff",
                        "/class.html", "/node_modules/qrcode-generator/dist/qrcode.mjs"}) {
    EXPECT_TRUE(served_file(p).has_value()) << p;
  }
  for (const char* p : {"", "index.html", "/package.json", "/package-lock.json", "/.env", "/node_modules/uplot/package.json",
                        "/node_modules/uplot/dist/uPlot.esm.js", "/node_modules/playwright-core/index.js",
                        "/node_modules/katex/dist/README.md", "/node_modules/katex/dist/fonts/../katex.min.js",
                        "/node_modules/katex/dist/fonts/x.woff2/", "/node_modules//katex/dist/katex.min.js",
                        "/tests/dashboard.test.mjs", "/node_modules/qrcode-generator/dist/qrcode.js", "/app.mjs", "/sub/app.js", "/./app.js", "/..", "/a\\b.js", "/.hidden.js"}) {
    EXPECT_FALSE(served_file(p).has_value()) << p;
  }
  EXPECT_EQ(served_file("/")->relative_path, "index.html");
  EXPECT_EQ(served_file("/app.js")->content_type, "text/javascript; charset=utf-8");
  EXPECT_FALSE(served_file("/app.js")->library);
  EXPECT_EQ(served_file("/node_modules/qrcode-generator/dist/qrcode.mjs")->content_type, "text/javascript; charset=utf-8");
  EXPECT_TRUE(served_file("/node_modules/katex/dist/fonts/KaTeX_Main-Regular.woff2")->library);
}

TEST_F(StaticFilesHttpTest, EachKindIsServedOrAnswered404) {
  auto c = s.client();
  for (const char* p : {"/", "/app.js", "/style.css", "/node_modules/uplot/dist/uPlot.iife.min.js",
                        "/node_modules/uplot/dist/uPlot.min.css", "/node_modules/katex/dist/katex.min.js",
                        "/node_modules/katex/dist/katex.min.css", "/node_modules/katex/dist/fonts/KaTeX_Main-Regular.woff2",
                        "/node_modules/katex/dist/fonts/KaTeX_Main-Regular.ttf", "/node_modules/qrcode-generator/dist/qrcode.mjs"}) {
    auto r = c.Get(p);
    ASSERT_TRUE(r) << p;
    EXPECT_EQ(r->status, 200) << p;
    EXPECT_EQ(r->body.rfind("content of ", 0), 0u) << p;
  }
  for (const char* p : {"/package.json", "/package-lock.json", "/.env", "/node_modules/uplot/package.json",
                        "/node_modules/uplot/dist/uPlot.esm.js", "/node_modules/playwright-core/index.js",
                        "/node_modules/.package-lock.json", "/node_modules/katex/dist/README.md",
                        "/tests/dashboard.test.mjs", "/node_modules/qrcode-generator/dist/qrcode.js", "/app.mjs", "/sub/app.js", "/missing.js", "/node_modules/uplot/dist/../package.json"}) {
    auto r = c.Get(p);
    ASSERT_TRUE(r) << p;
    EXPECT_EQ(r->status, 404) << p;
    EXPECT_EQ(r->body.find("content of"), std::string::npos) << p;
  }
  auto page = c.Get("/");
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(page->get_header_value("Cache-Control"), "no-cache");
  EXPECT_EQ(c.Get("/node_modules/katex/dist/katex.min.js")->get_header_value("Cache-Control"), "public, max-age=3600");
  EXPECT_EQ(c.Get("/node_modules/katex/dist/fonts/KaTeX_Main-Regular.woff2")->get_header_value("Content-Type"), "font/woff2");
}

TEST_F(StaticFilesHttpTest, EveryAnswerCarriesTheSecurityHeadersAndApiAnswersAreNotStored) {
  auto c = s.client();
  for (const char* p : {"/", "/api/health", "/api/schema", "/api/nothing", "/package.json"}) {
    auto r = c.Get(p);
    ASSERT_TRUE(r) << p;
    const std::string csp = r->get_header_value("Content-Security-Policy");
    EXPECT_NE(csp.find("script-src 'self'"), std::string::npos) << p << ": " << csp;
    EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos) << p;
    EXPECT_NE(csp.find("frame-ancestors 'self'"), std::string::npos) << p;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff") << p;
    EXPECT_EQ(r->get_header_value("Referrer-Policy"), "no-referrer") << p;
  }
  for (const char* p : {"/api/health", "/api/schema", "/api/sessions"}) {
    EXPECT_EQ(c.Get(p)->get_header_value("Cache-Control"), "no-store") << p;
  }
  auto created = c.Post("/api/sessions", "{}", "application/json");
  ASSERT_TRUE(created);
  EXPECT_EQ(created->get_header_value("Cache-Control"), "no-store");
}

}  // namespace
}  // namespace usv::server
