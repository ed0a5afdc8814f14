// The stream hub over HTTP: followers of one session share one encoding a
// tick; a client that stops reading is skipped, then dropped, and never
// delays another stream; a client that half-closes after its request still
// gets the answer; behind a proxy, ids and clients; a polled stream (a
// sweep's progress) on the hub alone.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/http_message.hpp"
#include "server/stream_hub.hpp"
#include "tests/server/server_test_util.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;
using namespace usv::server::testing;
using nlohmann::json;

json health(const TestServer& s) {
  auto r = s.client().Get("/api/health");
  return r && r->status == 200 ? json::parse(r->body) : json();
}

// A loopback socket to the server, connected, or -1.
int connect_to(const TestServer& s, int rcvbuf = 0) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(s.port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const std::string& text) {
  return ::send(fd, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size());
}

TEST(StreamHubTest, FollowersOfOneSessionShareOneEncodingATick) {
  ServerOptions o = test_options();
  o.max_streams = 24;
  TestServer s(o);
  const Created a = create_session(s);
  const json before = health(s);
  std::vector<std::unique_ptr<SseReader>> followers;
  for (int i = 0; i < 12; ++i) followers.push_back(std::make_unique<SseReader>(s, "/api/sessions/" + a.id + "/stream"));
  std::this_thread::sleep_for(2000ms);  // two real seconds of events: the rate is what this tests
  const json after = health(s);
  const auto sent = after["events"]["sent"].get<long long>() - before["events"]["sent"].get<long long>();
  const auto encoded = after["events"]["encoded"].get<long long>() - before["events"]["encoded"].get<long long>();
  // 12 followers at 30 events/s for about 2 s: some 700 events sent; one
  // encoding a tick (and each follower's own first) is some 70.
  EXPECT_GT(sent, 12 * 30);
  EXPECT_LT(encoded * 5, sent) << "sent " << sent << ", encoded " << encoded;
  // And what they were sent is one run: the same rows at the same k.
  const auto e0 = followers[0]->events(), e1 = followers[11]->events();
  ASSERT_GT(e0.size(), 10u);
  ASSERT_GT(e1.size(), 10u);
  std::map<long long, double> psi;
  for (const auto& e : e0) {
    const json& k = e.data["samples"]["k"];
    for (std::size_t i = 0; i < k.size(); ++i) psi[k[i].get<long long>()] = e.data["samples"]["psi"][i];
  }
  int same = 0;
  for (const auto& e : e1) {
    const json& k = e.data["samples"]["k"];
    for (std::size_t i = 0; i < k.size(); ++i) {
      if (auto it = psi.find(k[i]); it != psi.end()) {
        EXPECT_EQ(it->second, e.data["samples"]["psi"][i].get<double>());
        ++same;
      }
    }
  }
  EXPECT_GT(same, 50);
}

TEST(StreamHubTest, AClientThatStopsReadingIsDroppedAndNeverDelaysAnother) {
  TestServer s;
  const Created slow = create_session(s), fine = create_session(s);
  // A reader with a small receive buffer that never reads (rows of every
  // sample, so its socket fills in about a second).
  const int fd = connect_to(s, 4096);
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(send_all(fd, "GET /api/sessions/" + slow.id + "/stream?samples_per_s=2000 HTTP/1.1\r\nHost: t\r\n\r\n"));
  SseReader reader(s, "/api/sessions/" + fine.id + "/stream");
  ASSERT_TRUE(reader.wait_for([](const json&) { return true; }, 5s));
  const bool dropped = eventually([&] {
    const json h = health(s);
    return h["events"]["dropped_slow"].get<long long>() >= 1 && h["streams"].get<long long>() == 1;
  }, 15000ms);
  EXPECT_TRUE(dropped) << health(s).dump();
  EXPECT_GE(health(s)["events"]["skipped"].get<long long>(), 1);
  // The other stream's events kept their pace throughout.
  const auto events = reader.events();
  ASSERT_GT(events.size(), 60u);
  double worst_ms = 0;
  for (std::size_t i = 1; i < events.size(); ++i) {
    worst_ms = std::max(worst_ms, std::chrono::duration<double, std::milli>(events[i].at - events[i - 1].at).count());
  }
  EXPECT_LT(worst_ms, 500.0);
  ::close(fd);
}

TEST(HalfCloseTest, AClientThatHalfClosesAfterItsRequestGetsTheAnswer) {
  TestServer s;
  for (int i = 0; i < 5; ++i) {
    const int fd = connect_to(s);
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(send_all(fd, "GET /api/health HTTP/1.1\r\nHost: t\r\n\r\n"));
    ::shutdown(fd, SHUT_WR);  // as `nc -N` does
    std::string answer;
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) answer.append(buf, static_cast<std::size_t>(n));
    ::close(fd);
    EXPECT_EQ(answer.rfind("HTTP/1.1 200", 0), 0u) << "try " << i << ": " << answer;
    EXPECT_NE(answer.find("\"status\":\"ok\""), std::string::npos);
  }
}

// Behind a proxy (deploy/): ids carry the server's id, and the per-client
// sweep limit counts the proxy's X-Forwarded-For client, not the proxy.
TEST(ProxyTest, IdsCarryTheServerIdAndClientsAreForwardedOnesBehindTheProxy) {
  ServerOptions o = test_options();
  o.server_id = 171;  // ab
  o.proxy = "127.0.0.1";
  o.batch.workers = 1;
  o.batch.max_jobs = 4;
  o.batch.max_jobs_per_client = 1;
  TestServer s(o);
  const Created a = create_session(s);
  EXPECT_EQ(a.id.size(), 16u);
  EXPECT_EQ(a.id.rfind("ab", 0), 0u) << a.id;
  EXPECT_EQ(health(s)["server_id"], 171);
  const std::string job = R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 400}]})";
  auto post = [&](const char* client) {
    auto r = s.client().Post("/api/sweeps", {{"X-Forwarded-For", std::string("192.0.2.9, ") + client}}, job,
                             "application/json");
    return r ? std::make_pair(r->status, json::parse(r->body)) : std::make_pair(0, json());
  };
  const auto first = post("10.0.0.1");
  ASSERT_EQ(first.first, 202);
  EXPECT_EQ(first.second["id"].get<std::string>().rfind("ab", 0), 0u);
  EXPECT_EQ(post("10.0.0.1").first, 429);  // the same device again
  const auto other = post("10.0.0.2");     // another device behind the same proxy
  EXPECT_EQ(other.first, 202);
  for (const auto& j : {first.second, other.second}) {
    s.client().Delete("/api/sweeps/" + j["id"].get<std::string>(), bearer(j["token"]));
  }
}

}  // namespace
}  // namespace usv::server

namespace usv::server {
namespace {

// Everything the other end of `fd` writes until it closes (at most 2 s a read).
std::string read_to_end(int fd) {
  timeval timeout{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  return out;
}

// A polled stream (a sweep's progress) straight on the hub: each event the
// poll makes as one chunk, none when it has nothing, and the chunked answer
// ended cleanly after the last event or when its subject is gone.
TEST(StreamHubPolledTest, WritesEachPolledEventAndEndsAfterTheLast) {
  StreamHub hub(1);
  int pair[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, pair), 0);
  int calls = 0;  // the hub's thread alone calls the poll
  std::atomic<bool> ended{false};
  hub.add_polled(pair[0], 5ms, [&calls]() -> Poll {
    switch (++calls) {
      case 1: return {.text = "data: 1\n\n", .last = false, .gone = false};
      case 2: return {};  // nothing new
      default: return {.text = "data: 2\n\n", .last = true, .gone = false};
    }
  }, [&] { ended = true; });
  EXPECT_EQ(read_to_end(pair[1]), http::chunk("data: 1\n\n") + http::chunk("data: 2\n\n") + http::chunk(""));
  ::close(pair[1]);
  hub.stop();
  EXPECT_EQ(calls, 3);
  EXPECT_TRUE(ended);
}

TEST(StreamHubPolledTest, AGoneSubjectEndsTheAnswer) {
  StreamHub hub(1);
  int pair[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, pair), 0);
  hub.add_polled(pair[0], 5ms, [] { return Poll{.text = "", .last = false, .gone = true}; }, [] {});
  EXPECT_EQ(read_to_end(pair[1]), http::chunk(""));
  ::close(pair[1]);
}

}  // namespace
}  // namespace usv::server
