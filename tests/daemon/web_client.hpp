#pragma once
// The daemon's web endpoint as the end-to-end tests reach it: one HTTP/1.1 exchange by hand, and
// the port a daemon started with --web 127.0.0.1:0 logged.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <utility>

namespace armlab::testing {

// One HTTP/1.1 exchange on a fresh connection to 127.0.0.1:port: the status and the body.
inline std::pair<int, std::string> http(unsigned port, const std::string& method,
                                        const std::string& path, const std::string& body = "") {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return {0, ""};
  }
  const timeval t{15, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &t, sizeof t);
  std::string req = method + " " + path + " HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n";
  if (method == "POST") {
    req +=
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  }
  req += "\r\n" + body;
  (void)::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
  std::string in;
  char buf[8192];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) in.append(buf, static_cast<size_t>(n));
  ::close(fd);
  const std::size_t head = in.find("\r\n\r\n");
  if (in.size() < 12 || head == std::string::npos) return {0, in};
  return {std::stoi(in.substr(9, 3)), in.substr(head + 4)};
}

// A reply's JSON object, or an empty one when the body is none (a daemon that died answers
// nothing): the expectation on it then fails, naming the request, where a parse would throw.
inline nlohmann::json json_of(const std::string& body) {
  nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  return j.is_object() ? j : nlohmann::json::object();
}

// The port in a daemon's log (Daemon::log()).
inline unsigned web_port(const std::string& log) {
  std::smatch m;
  static const std::regex re(R"(web: http://127\.0\.0\.1:(\d+)/)");
  return std::regex_search(log, m, re) ? static_cast<unsigned>(std::stoul(m[1])) : 0;
}

}  // namespace armlab::testing
