// `armlabd detect DIR` and `armlabd eval vision` as people run them: a snapshot the simulator
// wrote, read back and detected with every block's error against its truth.json; folders that are
// not snapshots refused with the file and the reason.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "support/command.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {
namespace fs = std::filesystem;
using armlab::testing::CommandRun;

// stdout and stderr together; the JSON forms print nothing on stderr when they succeed.
CommandRun armlabd(const std::string& args) {
  return armlab::testing::run_command(std::string(ARMLABD_PATH) + " " + args + " --config " +
                                      armlab::testing::source_path("config"));
}

class DetectCommand : public ::testing::Test {
 protected:
  fs::path dir =
      fs::temp_directory_path() / ("armlab_detect_test_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override {
    fs::remove_all(dir);
    const CommandRun shot =
        armlabd("sim snapshot --scene pick_n_stack --seed 3 --out " + dir.string());
    ASSERT_EQ(shot.exit_code, 0) << shot.output;
  }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(DetectCommand, PrintsEveryBlockWithItsErrorAgainstTheTruth) {
  const CommandRun r = armlabd("detect " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibrated from 4 tags"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("missed"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("false positive"), std::string::npos) << r.output;
  const CommandRun j = armlabd("detect --json " + dir.string());
  ASSERT_EQ(j.exit_code, 0) << j.output;
  const auto out = nlohmann::json::parse(j.output);
  std::ifstream truth_file(dir / "truth.json");
  const auto truth = nlohmann::json::parse(truth_file);
  // pick_n_stack puts its blocks apart on the board: every one is seen, each with its error.
  ASSERT_EQ(out["blocks"].size(), truth["blocks"].size()) << j.output;
  for (const auto& b : out["blocks"]) {
    ASSERT_TRUE(b.contains("position_error_mm")) << b.dump();
    EXPECT_LT(b["position_error_mm"].get<double>(), 3.0) << b.dump();
    EXPECT_TRUE(b["colour_right"].get<bool>()) << b.dump();
  }
}

TEST_F(DetectCommand, AMissingOrCorruptImageIsRefusedWithTheFile) {
  fs::remove(dir / "color.png");
  CommandRun r = armlabd("detect " + dir.string());
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find("color.png"), std::string::npos) << r.output;
  {
    std::ofstream bad(dir / "color.png", std::ios::binary);
    bad << "\x89PNG\r\n\x1a\n this is not the rest of a PNG";
  }
  r = armlabd("detect " + dir.string());
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find("color.png"), std::string::npos) << r.output;
  {
    std::ofstream bad(dir / "depth.png", std::ios::binary);
    bad << "not a png";
  }
  cv::imwrite((dir / "color.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)));
  r = armlabd("detect " + dir.string());
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find("depth.png"), std::string::npos) << r.output;
}

TEST_F(DetectCommand, AnImageOfTheWrongSizeIsRefusedWithBothSizes) {
  cv::imwrite((dir / "color.png").string(), cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)));
  const CommandRun r = armlabd("detect " + dir.string());
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find("320x240"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("640x480"), std::string::npos) << r.output;
}

TEST(EvalVisionCommand, JsonHasTheFiguresTheIssueAsksFor) {
  const CommandRun r = armlabd("eval vision --scenes 3 --seed 11 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto out = nlohmann::json::parse(r.output);
  EXPECT_EQ(out["scenes"], 3);
  for (const char* key : {"truth", "detected", "detection_rate", "false_positives",
                          "colour_accuracy", "size_accuracy", "level_accuracy", "confusion"}) {
    EXPECT_TRUE(out["blocks"].contains(key)) << key;
  }
  EXPECT_GT(out["blocks"]["truth"].get<int>(), 9);
  EXPECT_TRUE(out["blocks"]["position_error_mm"].contains("p95"));
  EXPECT_TRUE(out["blocks"]["yaw_error_deg"].contains("max"));
  EXPECT_TRUE(out["calibration"]["camera_position_error_mm"].contains("median"));
  EXPECT_TRUE(out["calibration"]["tag_error_mm"].contains("max"));
  EXPECT_TRUE(out["time_ms_per_frame"].contains("p95"));
  // The same seeds give the same figures (time aside).
  const auto again =
      nlohmann::json::parse(armlabd("eval vision --scenes 3 --seed 11 --json").output);
  EXPECT_EQ(again["blocks"], out["blocks"]);
}

}  // namespace
}  // namespace armlab::vision
