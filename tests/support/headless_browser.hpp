#pragma once
// Headless Chromium driven over the Chrome DevTools Protocol, for tests of the live page: load a
// URL, evaluate JavaScript, wait for a condition, take a screenshot, and see what the page logged.
// One synchronous websocket to the page target; every read has a deadline, so a dead or stuck
// browser fails the test with a message instead of hanging it.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace armlab::testing {

class HeadlessBrowser {
 public:
  // Starts chromium ($CHROMIUM, else "chromium" on PATH) in its own process group with a fresh
  // profile in `profile_dir` (its output goes to profile_dir/chromium.log), connects to its
  // about:blank page, enables the Page and Runtime domains and sets the page's viewport to
  // width x height. Throws std::runtime_error within 15 s if any step fails.
  explicit HeadlessBrowser(const std::filesystem::path& profile_dir, int width = 1400,
                           int height = 1000);
  // Browser.close, then SIGKILL for whatever is left of the process group; never hangs.
  ~HeadlessBrowser();
  HeadlessBrowser(const HeadlessBrowser&) = delete;
  HeadlessBrowser& operator=(const HeadlessBrowser&) = delete;

  // Loads `url` and waits for its load event; throws if it fails to load or takes longer.
  void navigate(const std::string& url, std::chrono::seconds timeout = std::chrono::seconds(30));
  // The value of a JavaScript expression (promises awaited), or null when it is undefined or has
  // no JSON form (NaN, a function); throws with the exception's text when it throws.
  nlohmann::json evaluate(const std::string& expression);
  // Evaluates `expression` every 100 ms until it is truthy (as in JavaScript); false when
  // `timeout` passes first. An exception in the expression is thrown, not waited out.
  bool wait_for(const std::string& expression, std::chrono::milliseconds timeout);
  // Writes the page's viewport as a PNG.
  void screenshot(const std::filesystem::path& png);

  // console.error calls and uncaught exceptions seen so far, as text.
  std::vector<std::string> errors() const;
  // Every console message seen so far, as "type: text", for diagnostics.
  std::vector<std::string> console() const;

 private:
  struct Connection;

  nlohmann::json command(const std::string& method, nlohmann::json params,
                         std::chrono::steady_clock::time_point deadline);
  nlohmann::json command(const std::string& method,
                         nlohmann::json params = nlohmann::json::object());
  nlohmann::json read_message(std::chrono::steady_clock::time_point deadline,
                              const std::string& awaited);
  void record_event(const nlohmann::json& message);
  std::string failure(const std::string& what) const;
  // Marks the connection unusable (Beast ends a websocket whose read fails) and throws.
  [[noreturn]] void fail(const std::string& what);

  std::filesystem::path log_path_;
  pid_t pid_ = -1;
  std::unique_ptr<Connection> connection_;
  std::string broken_;  // why the connection can no longer be used, once it cannot
  int next_id_ = 1;
  int loads_ = 0;  // Page.loadEventFired seen
  std::vector<std::string> errors_;
  std::vector<std::string> console_;
};

}  // namespace armlab::testing
