// The page in a real browser (issue 13): `armlabd run` on the simulated cell serves it, headless
// Chromium opens it, and the test reads what the page shows and clicks its buttons: the camera
// image updates with the overlays drawn from data, the 3D view draws the board and the arm, the
// joint readouts move during a move, a click on the image moves the tool, an uploaded task with an
// error is refused with its line, a shipped task started from the page ends with its score shown,
// and the page's e-stop puts the controller in e-stop within one control period. It saves a
// screenshot (build/artifacts/page.png; the README shows one).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "support/headless_browser.hpp"
#include "web_client.hpp"

namespace {

using armlab::testing::Daemon;
using armlab::testing::HeadlessBrowser;
using armlab::testing::TempDir;
using nlohmann::json;
using namespace std::chrono_literals;

// The text of the joints table's cell (row: joint, column: 1 measured).
std::string joint_cell(int row, int column) {
  return "document.querySelector('#joints tbody').rows[" + std::to_string(row) + "].cells[" +
         std::to_string(column) + "].textContent";
}

// Pixels of the 3D view's canvas, copied through a 2D canvas: how many differ from the background,
// and how many are the measured arm's orange.
constexpr const char* kArmPixels = R"((() => {
  const c = document.querySelector('#arm3d canvas');
  const t = document.createElement('canvas');
  t.width = c.width; t.height = c.height;
  const g = t.getContext('2d');
  g.drawImage(c, 0, 0);
  const d = g.getImageData(0, 0, t.width, t.height).data;
  let lit = 0, orange = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - 13) + Math.abs(d[i + 1] - 17) + Math.abs(d[i + 2] - 23) > 40) ++lit;
    if (d[i] > 170 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 110) ++orange;
  }
  return {lit, orange, total: d.length / 4};
})())";

TEST(ArmlabdPage, ThePageShowsTheCellDrivesTheArmRunsATaskAndItsEStopStopsTheArm) {
  TempDir dir("armlab_page");
  const std::filesystem::path config = armlab::testing::copied_config(dir.path);
  armlab::testing::allow_20_missed_replies(config);  // (Chromium renders without a GPU beside it)
  Daemon daemon(dir.path, {"--config", config.string(), "--web", "127.0.0.1:0"});
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  const unsigned port = armlab::testing::web_port(daemon.log());
  ASSERT_NE(port, 0u) << daemon.log();
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/";

  HeadlessBrowser browser(dir.path / "chromium", 1400, 1300);
  browser.navigate(url);
  const auto trace = [&] {
    std::string out = "\nconsole:\n";
    for (const auto& line : browser.console()) out += "  " + line + "\n";
    return out + "daemon:\n" + daemon.log();
  };

  // The camera: frames keep coming, each with the overlays' data.
  ASSERT_TRUE(browser.wait_for("armlab.frames >= 1", 30s)) << trace();
  const int first = browser.evaluate("armlab.view.sequence").get<int>();
  ASSERT_TRUE(browser.wait_for(
      "armlab.frames >= 4 && armlab.view.sequence > " + std::to_string(first), 30s))
      << trace();
  EXPECT_EQ(browser.evaluate("armlab.frameSize").get<std::vector<int>>(),
            (std::vector<int>{640, 480}));
  ASSERT_TRUE(browser.wait_for("armlab.view.calibration && armlab.view.blocks.length > 0", 30s))
      << trace();
  EXPECT_GE(browser.evaluate("armlab.view.tags.length").get<int>(), 3);
  EXPECT_NE(browser.evaluate("document.getElementById('camera-info').textContent")
                .get<std::string>()
                .find("calibrated from"),
            std::string::npos);

  // The 3D view: the board and the arm drawn.
  ASSERT_TRUE(browser.wait_for("armlab.rendered > 2", 30s)) << trace();
  const json pixels = browser.evaluate(kArmPixels);
  EXPECT_GT(pixels["lit"].get<double>(), 0.1 * pixels["total"].get<double>()) << pixels;
  EXPECT_GT(pixels["orange"].get<int>(), 300) << pixels;

  // The joints: the shoulder's readout moves through many values while the arm goes home.
  ASSERT_TRUE(browser.wait_for("armlab.states > 5", 10s)) << trace();
  browser.evaluate("document.getElementById('home').click()");
  const int seen = browser
                       .evaluate(
                           "new Promise((done) => { const seen = new Set(); const id = "
                           "setInterval(() => seen.add(" +
                           joint_cell(1, 1) +
                           "), 100); setTimeout(() => { clearInterval(id); "
                           "done(seen.size); }, 3000); })")
                       .get<int>();
  EXPECT_GE(seen, 5) << "the shoulder's readout showed " << seen << " values in 3 s" << trace();
  ASSERT_TRUE(browser.wait_for("!armlab.last.status.moving", 20s)) << trace();
  EXPECT_NE(browser.evaluate("document.getElementById('reply').textContent")
                .get<std::string>()
                .find("pose: ok"),
            std::string::npos);

  // Click-to-move: the image's centre is on the board; the tool goes above that point.
  const double waist_before = browser.evaluate("armlab.last.joints[0].measured_deg").get<double>();
  browser.evaluate(
      "(() => { const o = document.getElementById('overlay'); const r = o.getBoundingClientRect();"
      " o.dispatchEvent(new MouseEvent('click', {clientX: r.left + 0.3 * r.width,"
      " clientY: r.top + 0.5 * r.height, bubbles: true})); })()");
  ASSERT_TRUE(
      browser.wait_for("document.getElementById('reply').textContent.startsWith('move_to')", 10s))
      << trace();
  EXPECT_EQ(browser.evaluate("document.getElementById('reply').textContent").get<std::string>(),
            "move_to: ok")
      << trace();
  // (A point left of the base turns the waist.)
  EXPECT_TRUE(browser.wait_for(
      "Math.abs(armlab.last.joints[0].measured_deg - (" + std::to_string(waist_before) + ")) > 5",
      20s))
      << "the waist stayed at " << browser.evaluate("armlab.last.joints[0].measured_deg");
  ASSERT_TRUE(browser.wait_for("!armlab.last.status.moving", 20s)) << trace();

  // An uploaded task with an unknown colour: refused with its line and column, nothing started.
  browser.evaluate(
      "document.getElementById('task-name').value = 'bad';"
      "document.getElementById('task-yaml').value = 'name: bad\\nsteps:\\n  - pick: {colour: "
      "mauve}\\n';"
      "document.getElementById('task-check').click()");
  ASSERT_TRUE(browser.wait_for("document.querySelectorAll('#task-errors li').length > 0", 10s))
      << trace();
  EXPECT_NE(browser.evaluate("document.querySelector('#task-errors li').textContent")
                .get<std::string>()
                .find("line 3"),
            std::string::npos)
      << browser.evaluate("document.getElementById('task-errors').textContent");
  EXPECT_TRUE(std::filesystem::exists(dir.path / "state" / "uploads" / "bad.yaml") ||
              daemon.log().find("uploads/bad.yaml") != std::string::npos)
      << "an upload with errors is kept, so nothing typed is lost";

  // A shipped task from the page, followed to its score.
  ASSERT_TRUE(browser.wait_for("document.getElementById('task-select').options.length >= 5", 10s))
      << trace();
  browser.evaluate(
      "document.getElementById('task-select').value = 'pick_n_stack';"
      "document.getElementById('task-select').dispatchEvent(new Event('change'));"
      "document.getElementById('task-start').click()");
  ASSERT_TRUE(browser.wait_for(
      "document.getElementById('task-state').textContent.includes('running')", 30s))
      << browser.evaluate("document.getElementById('reply').textContent") << trace();
  ASSERT_TRUE(browser.wait_for(
      "!document.getElementById('task-state').textContent.includes('running')", 300s))
      << trace();
  EXPECT_EQ(
      browser.evaluate("document.getElementById('task-state').textContent").get<std::string>(),
      "pick_n_stack: done")
      << trace();
  const std::string score =
      browser.evaluate("document.getElementById('task-score').textContent").get<std::string>();
  EXPECT_EQ(score.rfind("score ", 0), 0u) << score;
  const json result = browser.evaluate("armlab.last.task.result.score");
  EXPECT_EQ(score, "score " + result["points"].dump() + " of " + result["max_points"].dump() +
                       (result["success"].get<bool>() ? " (event met)" : ""));
  EXPECT_TRUE(result["success"].get<bool>()) << result;

  const std::filesystem::path artifacts(ARMLAB_ARTIFACTS_DIR);
  std::filesystem::create_directories(artifacts);
  browser.screenshot(artifacts / "page.png");
  EXPECT_GT(std::filesystem::file_size(artifacts / "page.png"), 50'000u);

  // The e-stop button: the controller in e-stop, taken by the tick begun when it came or the next.
  browser.evaluate("document.getElementById('estop').click()");
  ASSERT_TRUE(
      browser.wait_for("document.getElementById('safety').textContent.startsWith('e-stop')", 5s))
      << trace();
  const auto [code, body] = armlab::testing::http(port, "GET", "/api/state");
  ASSERT_EQ(code, 200) << body;
  EXPECT_EQ(armlab::testing::json_of(body).value("safety", ""), "e-stop") << body;
  ASSERT_TRUE(browser.wait_for("armlab.last.page_estop !== null", 5s)) << trace();
  const json estop = browser.evaluate("armlab.last.page_estop");
  EXPECT_GE(estop["periods"].get<double>(), 0.0) << estop;
  EXPECT_LE(estop["periods"].get<double>(), 1.0) << estop;

  EXPECT_TRUE(browser.errors().empty()) << browser.errors().front() << trace();
}

}  // namespace
