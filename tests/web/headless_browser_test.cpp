// The DevTools client the live page's tests drive headless Chromium with, against pages written to
// a temporary folder: values read back, console errors and exceptions collected, waits that end
// both ways, WebGL2 drawn without a GPU, a screenshot of the window's size, no process left after
// it, and failures (a browser missing, quitting or killed) that end in an error, not a hang.

#include "support/headless_browser.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/temp_dir.hpp"

namespace armlab::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class HeadlessBrowserTest : public ::testing::Test {
 protected:
  // Writes `body` as an HTML page and returns its file:// URL.
  std::string page(const std::string& name, const std::string& body) {
    const auto file = dir_.path / name;
    std::ofstream(file) << "<!doctype html><html><head><meta charset=\"utf-8\"></head><body>"
                        << body << "</body></html>\n";
    return "file://" + file.string();
  }
  std::filesystem::path profile() const { return dir_.path / "profile"; }

  TempDir dir_{"headless_browser_test"};
};

bool any_contains(const std::vector<std::string>& texts, const std::string& part) {
  return std::any_of(texts.begin(), texts.end(),
                     [&](const std::string& t) { return t.find(part) != std::string::npos; });
}

std::string joined(const std::vector<std::string>& texts) {
  std::string all;
  for (const auto& t : texts) all += "\n  " + t;
  return all;
}

// The processes whose command line mentions `part` (this test's profile folder), from /proc.
std::vector<int> processes_mentioning(const std::string& part) {
  std::vector<int> pids;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline", std::ios::binary);
    const std::string cmdline((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    if (cmdline.find(part) != std::string::npos) pids.push_back(std::stoi(name));
  }
  return pids;
}

TEST_F(HeadlessBrowserTest, EvaluateReturnsWhatThePageSet) {
  HeadlessBrowser browser(profile());
  browser.navigate(
      page("value.html", "<script>window.answer = {joint: 3, name: 'wrist'};</script>"));
  EXPECT_EQ(browser.evaluate("window.answer"), (nlohmann::json{{"joint", 3}, {"name", "wrist"}}));
  EXPECT_EQ(browser.evaluate("document.title = 'armlab'; document.title"), "armlab");
  EXPECT_EQ(browser.evaluate("new Promise(r => setTimeout(() => r(7), 50))"), 7);
  EXPECT_TRUE(browser.evaluate("undefined").is_null());
  EXPECT_TRUE(browser.errors().empty()) << joined(browser.errors());
}

TEST_F(HeadlessBrowserTest, ErrorsHoldConsoleErrorsAndUncaughtExceptions) {
  HeadlessBrowser browser(profile());
  browser.navigate(page("errors.html", R"(<script>
    console.log('arm homed');
    console.error('servo', 4, 'not answering');
    throw new Error('gripper jammed');
  </script>)"));
  const auto errors = browser.errors();
  EXPECT_EQ(errors.size(), 2u) << joined(errors);
  EXPECT_TRUE(any_contains(errors, "servo 4 not answering")) << joined(errors);
  EXPECT_TRUE(any_contains(errors, "gripper jammed")) << joined(errors);
  EXPECT_FALSE(any_contains(errors, "arm homed")) << joined(errors);
  EXPECT_TRUE(any_contains(browser.console(), "log: arm homed")) << joined(browser.console());
}

TEST_F(HeadlessBrowserTest, WaitForSeesALateValueAndGivesUpOnANeverTrueOne) {
  HeadlessBrowser browser(profile());
  browser.navigate(
      page("late.html", "<script>setTimeout(() => window.ready = 'yes', 300);</script>"));
  EXPECT_TRUE(browser.wait_for("window.ready", 5s));
  EXPECT_EQ(browser.evaluate("window.ready"), "yes");

  const auto start = Clock::now();
  EXPECT_FALSE(browser.wait_for("window.never === true", 500ms));
  const auto waited = Clock::now() - start;
  EXPECT_GE(waited, 500ms);
  // Not much more: an evaluate begun before the deadline may end after it (on a loaded machine, two
  // test runs side by side beside a build, one took 1.5 s), but then it gives up.
  EXPECT_LT(waited, 4s);
}

TEST_F(HeadlessBrowserTest, WebGL2ClearsToRedWithoutAGpu) {
  HeadlessBrowser browser(profile());
  browser.navigate(page("webgl.html", R"(<canvas id="c" width="64" height="64"></canvas><script>
    const gl = document.getElementById('c').getContext('webgl2');
    if (gl) {
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      window.renderer = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : 'unknown';
      gl.clearColor(1, 0, 0, 1);
      gl.clear(gl.COLOR_BUFFER_BIT);
      const pixel = new Uint8Array(4);
      gl.readPixels(32, 32, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      window.pixel = Array.from(pixel);
    } else {
      window.pixel = 'no webgl2 context';
    }
  </script>)"));
  EXPECT_EQ(browser.evaluate("window.pixel"), (nlohmann::json{255, 0, 0, 255}))
      << "renderer: " << browser.evaluate("window.renderer") << joined(browser.console());
}

TEST_F(HeadlessBrowserTest, ScreenshotIsAPngOfTheWindowSize) {
  HeadlessBrowser browser(profile(), 800, 600);
  browser.navigate(page("plain.html", "<div style='height:3000px;background:#336'></div>"));
  const auto png = dir_.path / "shot.png";
  browser.screenshot(png);
  std::ifstream in(png, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GE(bytes.size(), 33u);  // signature, then the IHDR chunk
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
  const auto big_endian = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  EXPECT_EQ(big_endian(16), 800u);
  EXPECT_EQ(big_endian(20), 600u);
}

TEST_F(HeadlessBrowserTest, EvaluateThrowsWithTheExceptionsMessage) {
  HeadlessBrowser browser(profile());
  const auto message_of = [&](const std::string& expression) -> std::string {
    try {
      browser.evaluate(expression);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no exception)";
  };
  EXPECT_NE(
      message_of("(() => { throw new Error('servo 3 overheated'); })()").find("servo 3 overheated"),
      std::string::npos);
  EXPECT_NE(message_of("Promise.reject(new Error('too late'))").find("too late"),
            std::string::npos);
  EXPECT_NE(message_of("no_such_variable").find("no_such_variable is not defined"),
            std::string::npos);
  EXPECT_EQ(browser.evaluate("1 + 1"), 2);  // still usable after
}

TEST_F(HeadlessBrowserTest, NavigateThrowsForAMissingPage) {
  HeadlessBrowser browser(profile());
  EXPECT_THROW(browser.navigate("file://" + (dir_.path / "missing.html").string()),
               std::runtime_error);
}

TEST_F(HeadlessBrowserTest, ClosingLeavesNoChromiumProcessBehind) {
  const auto start = Clock::now();
  {
    HeadlessBrowser browser(profile());
    browser.navigate(page("blank.html", ""));
    ASSERT_FALSE(processes_mentioning(profile().string()).empty());
  }
  EXPECT_TRUE(processes_mentioning(profile().string()).empty());
  EXPECT_LT(Clock::now() - start, 10s);
}

TEST_F(HeadlessBrowserTest, ADeadBrowserFailsTheCallInsteadOfHangingIt) {
  HeadlessBrowser browser(profile());
  const auto pids = processes_mentioning(profile().string());
  ASSERT_FALSE(pids.empty());
  for (const int pid : pids) ::kill(pid, SIGKILL);
  const auto start = Clock::now();
  try {
    browser.evaluate("1");
    ADD_FAILURE() << "evaluate answered with chromium killed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lost chromium"), std::string::npos) << e.what();
  }
  EXPECT_LT(Clock::now() - start, 5s);
}

// CHROMIUM set to `value` for one scope.
class ChromiumVariable {
 public:
  explicit ChromiumVariable(const char* value) {
    if (const char* previous = std::getenv("CHROMIUM")) previous_ = previous;
    ::setenv("CHROMIUM", value, 1);
  }
  ~ChromiumVariable() {
    if (previous_) {
      ::setenv("CHROMIUM", previous_->c_str(), 1);
    } else {
      ::unsetenv("CHROMIUM");
    }
  }
  ChromiumVariable(const ChromiumVariable&) = delete;
  ChromiumVariable& operator=(const ChromiumVariable&) = delete;

 private:
  std::optional<std::string> previous_;
};

std::string start_error(const std::filesystem::path& profile) {
  try {
    HeadlessBrowser browser(profile);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(it started)";
}

TEST_F(HeadlessBrowserTest, AMissingBinaryIsReportedClearly) {
  const ChromiumVariable chromium("/nonexistent/chromium");
  const std::string message = start_error(profile());
  EXPECT_NE(message.find("/nonexistent/chromium not found"), std::string::npos) << message;
}

TEST_F(HeadlessBrowserTest, ABrowserThatQuitsAtOnceIsReportedWithItsStatus) {
  const ChromiumVariable chromium("false");
  const std::string message = start_error(profile());
  EXPECT_NE(message.find("exited with status 1"), std::string::npos) << message;
  EXPECT_NE(message.find((profile() / "chromium.log").string()), std::string::npos) << message;
}

}  // namespace
}  // namespace armlab::testing
