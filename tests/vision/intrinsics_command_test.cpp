// `armlabd calibrate intrinsics DIR` as people run it: rendered checkerboard pictures give a
// camera.yaml that armlabd reads back, with the per-picture table and the RMS error printed; a
// folder that cannot give a calibration exits 65 naming the file and the reason.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "armlab/camera/camera_config.hpp"
#include "intrinsics_fixture.hpp"
#include "support/command.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {

using testing::TempFolder;

armlab::testing::CommandRun calibrate(const std::string& args) {
  return armlab::testing::run_command(std::string(ARMLABD_PATH) + " calibrate intrinsics " + args +
                                      " --config " + armlab::testing::source_path("config"));
}

TEST(CalibrateIntrinsicsCommand, WritesACameraYamlArmlabdReadsWithTheRmsError) {
  const camera::CameraConfig camera =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  const TempFolder dir("calibrate_command");
  dir.write(testing::render_checkerboards(camera, CheckerboardOptions{}));
  const auto out = dir.path / "lens.yaml";
  const auto r = calibrate(dir.path.string() + " --square '25 mm' --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("view_11.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("640x480 from 12 pictures"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("RMS reprojection error"), std::string::npos) << r.output;
  const camera::CameraConfig back = camera::load_camera_config(out);
  EXPECT_EQ(back.model, camera.model);
  EXPECT_NEAR(back.intrinsics.fx_px, camera.intrinsics.fx_px, 0.005 * camera.intrinsics.fx_px);
  EXPECT_NEAR(back.intrinsics.cx_px, camera.intrinsics.cx_px, 2.0);
  std::ifstream text(out);
  const std::string whole((std::istreambuf_iterator<char>(text)), {});
  EXPECT_EQ(whole.rfind("# Calibrated by armlabd calibrate intrinsics from 12", 0), 0u) << whole;
}

TEST(CalibrateIntrinsicsCommand, AFolderThatCannotCalibrateExits65WithTheReason) {
  const TempFolder dir("calibrate_command_empty");
  const auto empty = calibrate(dir.path.string());
  EXPECT_EQ(empty.exit_code, 65) << empty.output;
  EXPECT_NE(empty.output.find("holds no images"), std::string::npos) << empty.output;
  std::ofstream(dir.path / "broken.png") << "not a png";
  const auto corrupt = calibrate(dir.path.string());
  EXPECT_EQ(corrupt.exit_code, 65) << corrupt.output;
  EXPECT_NE(corrupt.output.find("broken.png: cannot be read as an image"), std::string::npos)
      << corrupt.output;
  const auto usage = calibrate(dir.path.string() + " --square 'ten'");
  EXPECT_EQ(usage.exit_code, 64) << usage.output;
}

}  // namespace
}  // namespace armlab::vision
