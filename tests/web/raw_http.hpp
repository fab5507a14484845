#pragma once
// HTTP by hand for the web server's tests: a raw TCP connection to 127.0.0.1 that sends what a test
// writes (well formed or not) and reads one response back.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <string>

namespace armlab::web {

// One TCP connection to 127.0.0.1:port, speaking raw bytes.
class Connection {
 public:
  explicit Connection(unsigned port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    const timeval t{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &t, sizeof t);
  }
  ~Connection() { ::close(fd_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  bool connected() const { return connected_; }
  bool send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // One response: its head and, by Content-Length, its body.
  std::string response() {
    std::string in;
    char buf[4096];
    std::size_t want = std::string::npos;
    while (in.size() < want) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) break;
      in.append(buf, static_cast<std::size_t>(n));
      const std::size_t head = in.find("\r\n\r\n");
      if (head != std::string::npos && want == std::string::npos) {
        const std::size_t cl = in.find("Content-Length: ");
        const std::size_t length = cl < head ? std::stoul(in.substr(cl + 16)) : 0;
        want = head + 4 + length;
      }
    }
    return in;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

inline std::string get(const std::string& path, const std::string& extra = "") {
  return "GET " + path + " HTTP/1.1\r\nHost: localhost\r\n" + extra + "\r\n";
}
inline std::string post(const std::string& path, const std::string& body,
                        const std::string& headers = "Content-Type: application/json\r\n") {
  return "POST " + path + " HTTP/1.1\r\nHost: localhost\r\n" + headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}
inline int status_of(const std::string& response) {
  return response.size() > 12 ? std::stoi(response.substr(9, 3)) : 0;
}
inline std::string body_of(const std::string& response) {
  const std::size_t head = response.find("\r\n\r\n");
  return head == std::string::npos ? std::string() : response.substr(head + 4);
}

// One request on a fresh connection, and its response (empty when it could not connect).
inline std::string exchange(unsigned port, const std::string& request) {
  Connection c(port);
  if (!c.connected()) return {};
  c.send(request);
  return c.response();
}

}  // namespace armlab::web
