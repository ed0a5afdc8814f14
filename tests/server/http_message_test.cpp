// The transport's HTTP/1.1 parsing and writing (server/http_message.hpp),
// and the transport itself over real loopback sockets.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <thread>

#include "server/http_message.hpp"
#include "server/http_transport.hpp"

namespace usv::server::http {
namespace {

using State = ParseResult::State;

ParseResult parse(std::string_view in, Request& r, ParseLimits limits = {}) { return parse_request(in, limits, r); }

TEST(HttpMessageTest, AWholeRequestWithQueryHeadersAndBody) {
  Request r;
  const std::string in = "PATCH /api/a%20b/params?rate=30&x=a+b%21&flag HTTP/1.1\r\nHost: t\r\nContent-Length: 5\r\n"
                         "X-Forwarded-For: 1.2.3.4\r\n\r\nhelloNEXT";
  const ParseResult p = parse(in, r);
  ASSERT_EQ(p.state, State::kDone) << p.error;
  EXPECT_EQ(p.consumed, in.size() - 4);
  EXPECT_EQ(r.method, "PATCH");
  EXPECT_EQ(r.path, "/api/a b/params");
  EXPECT_EQ(r.get_param_value("rate"), "30");
  EXPECT_EQ(r.get_param_value("x"), "a b!");
  EXPECT_TRUE(r.has_param("flag"));
  EXPECT_FALSE(r.has_param("nope"));
  EXPECT_EQ(r.get_header_value("x-forwarded-for"), "1.2.3.4");
  EXPECT_EQ(r.get_header_value("HOST"), "t");
  EXPECT_EQ(r.body, "hello");
  EXPECT_TRUE(r.keep_alive());
}

TEST(HttpMessageTest, IncompleteUntilTheHeadAndTheWholeBodyAreThere) {
  const std::string in = "POST /x HTTP/1.1\r\nContent-Length: 4\r\nExpect: 100-continue\r\n\r\nab";
  for (std::size_t n = 0; n < in.size(); ++n) {
    Request r;
    EXPECT_EQ(parse(std::string_view(in).substr(0, n), r).state, State::kIncomplete) << n;
  }
  Request r;
  EXPECT_TRUE(parse(in, r).expects_continue);
  EXPECT_EQ(parse(in + "cd", r).state, State::kDone);
  EXPECT_EQ(r.body, "abcd");
}

TEST(HttpMessageTest, BareLineFeedsAndHttp10) {
  Request r;
  ASSERT_EQ(parse("GET /api/health HTTP/1.0\nConnection: keep-alive\n\n", r).state, State::kDone);
  EXPECT_TRUE(r.keep_alive());
  ASSERT_EQ(parse("GET / HTTP/1.0\r\n\r\n", r).state, State::kDone);
  EXPECT_FALSE(r.keep_alive());
  ASSERT_EQ(parse("GET / HTTP/1.1\r\nConnection: Close\r\n\r\n", r).state, State::kDone);
  EXPECT_FALSE(r.keep_alive());
}

TEST(HttpMessageTest, BadRequestsAreRefusedWithTheirStatus) {
  const std::pair<std::string, int> cases[] = {
      {"GET /\r\n\r\n", 400},
      {"GET / HTTP/1.1 extra\r\n\r\n", 400},
      {"GET / HTTP/2.0\r\n\r\n", 505},
      {"GET / FOO/1.1\r\n\r\n", 400},
      {"G(T / HTTP/1.1\r\n\r\n", 400},
      {"GET http://x/ HTTP/1.1\r\n\r\n", 400},
      {"GET /%zz HTTP/1.1\r\n\r\n", 400},
      {"GET /a%00b HTTP/1.1\r\n\r\n", 400},
      {"GET /?a=%4 HTTP/1.1\r\n\r\n", 400},
      {"GET / HTTP/1.1\r\nNo colon\r\n\r\n", 400},
      {"GET / HTTP/1.1\r\nA: b\r\n folded\r\n\r\n", 400},
      {"GET / HTTP/1.1\r\nA: b\x01\r\n\r\n", 400},
      {"POST / HTTP/1.1\r\nContent-Length: -1\r\n\r\n", 400},
      {"POST / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\nab", 400},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 501},
      {"POST / HTTP/1.1\r\nContent-Length: 16385\r\n\r\n", 413},
      {"GET / HTTP/1.1\r\nA: " + std::string(17000, 'a') + "\r\n\r\n", 431},
      {"GET / HTTP/1.1\r\nA: " + std::string(17000, 'a'), 431},  // no end of head in sight
  };
  for (const auto& [in, status] : cases) {
    Request r;
    const ParseResult p = parse(in, r);
    EXPECT_EQ(p.state, State::kError) << in.substr(0, 60);
    EXPECT_EQ(p.error_status, status) << in.substr(0, 60);
    EXPECT_FALSE(p.error.empty());
  }
}

TEST(HttpMessageTest, AnswersAreWrittenWithLengthOrChunks) {
  Response res;
  res.status = 404;
  res.set_content("{}", "application/json");
  res.set_header("content-type", "text/plain");  // replaces, whatever the case
  EXPECT_EQ(write_response(res, true, false),
            "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: 2\r\nConnection: keep-alive\r\n\r\n{}");
  EXPECT_EQ(write_response(res, false, true),
            "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: 2\r\nConnection: close\r\n\r\n");
  Response streamed;
  streamed.take_over = [](int) {};
  EXPECT_NE(write_response(streamed, false, false).find("Transfer-Encoding: chunked\r\n"), std::string::npos);
  EXPECT_EQ(chunk("hello, world"), "c\r\nhello, world\r\n");
  EXPECT_EQ(chunk(""), "0\r\n\r\n");
}

// A transport on a free loopback port with two routes.
class TransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    TransportOptions o;
    o.workers = 2;
    o.read_timeout = std::chrono::milliseconds(300);
    o.default_headers = {{"X-Test", "1"}};
    t = std::make_unique<Transport>(o);
    t->route("GET", "/echo/(\\w+)", [](const Request& req, Response& res) { res.set_content(req.matches[1], "text/plain"); });
    t->route("POST", "/len", [](const Request& req, Response& res) { res.set_content(std::to_string(req.body.size()), "text/plain"); });
    std::string error;
    port = t->bind("127.0.0.1", 0, error);
    ASSERT_GT(port, 0) << error;
    thread = std::thread([this] { t->listen(); });
    while (!t->is_running()) std::this_thread::yield();
  }
  void TearDown() override {
    t->stop();
    thread.join();
  }
  int connect_fd() const {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    timeval tv{3, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    return fd;
  }
  static void send_text(int fd, std::string_view s) { ASSERT_EQ(::send(fd, s.data(), s.size(), 0), static_cast<ssize_t>(s.size())); }
  // Everything the server sends until it closes (or 3 s pass).
  static std::string read_all(int fd) {
    std::string out;
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    return out;
  }
  static int count(const std::string& s, std::string_view what) {
    int n = 0;
    for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
    return n;
  }

  std::unique_ptr<Transport> t;
  int port = 0;
  std::thread thread;
};

TEST_F(TransportTest, PipelinedRequestsAreAnsweredInOrder) {
  const int fd = connect_fd();
  send_text(fd, "GET /echo/one HTTP/1.1\r\n\r\nGET /echo/two HTTP/1.1\r\n\r\nGET /echo/three HTTP/1.1\r\nConnection: close\r\n\r\n");
  const std::string all = read_all(fd);
  ::close(fd);
  const auto one = all.find("\r\n\r\none"), two = all.find("\r\n\r\ntwo"), three = all.find("\r\n\r\nthree");
  ASSERT_NE(three, std::string::npos) << all;
  EXPECT_LT(one, two);
  EXPECT_LT(two, three);
  EXPECT_EQ(count(all, "X-Test: 1\r\n"), 3);
}

TEST_F(TransportTest, ContinueIsSentBeforeTheBodyAndHalfCloseStillGetsTheAnswer) {
  const int fd = connect_fd();
  send_text(fd, "POST /len HTTP/1.1\r\nContent-Length: 3\r\nExpect: 100-continue\r\n\r\n");
  char buf[64] = {};
  const ssize_t n = ::recv(fd, buf, sizeof buf - 1, 0);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0))), "HTTP/1.1 100 Continue\r\n\r\n");
  send_text(fd, "abc");
  ::shutdown(fd, SHUT_WR);
  const std::string all = read_all(fd);
  ::close(fd);
  EXPECT_EQ(all.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << all;
  // The body, whole; the connection then closes (read_all returned). Whether
  // the answer says "close" or "keep-alive" depends on whether the FIN came
  // in before the body was parsed, which the test does not control.
  EXPECT_EQ(all.substr(all.size() - 5), "\r\n\r\n3") << all;
}

TEST_F(TransportTest, ARequestThatStallsIsAnswered408AndClosed) {
  const int fd = connect_fd();
  send_text(fd, "GET /echo/slow HTTP/1.1\r\nHost");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string all = read_all(fd);
  const auto waited = std::chrono::steady_clock::now() - t0;
  ::close(fd);
  EXPECT_EQ(all.rfind("HTTP/1.1 408", 0), 0u) << all;
  EXPECT_LT(waited, std::chrono::seconds(2));
}

TEST_F(TransportTest, NoRouteIs404AndGarbageIs400) {
  int fd = connect_fd();
  send_text(fd, "DELETE /echo/x HTTP/1.1\r\nConnection: close\r\n\r\n");
  std::string all = read_all(fd);
  ::close(fd);
  EXPECT_EQ(all.rfind("HTTP/1.1 404", 0), 0u) << all;
  fd = connect_fd();
  send_text(fd, "\x16\x03\x01 not http\r\n\r\n");
  all = read_all(fd);
  ::close(fd);
  EXPECT_EQ(all.rfind("HTTP/1.1 400", 0), 0u) << all;
  EXPECT_NE(all.find("Connection: close"), std::string::npos);
}

}  // namespace
}  // namespace usv::server::http
