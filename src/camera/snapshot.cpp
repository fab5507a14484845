#include "armlab/camera/snapshot.hpp"

#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "armlab/camera/camera_config.hpp"
#include "armlab/core/config.hpp"

namespace armlab::camera {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json pose_to_json(const Transform& T) {
  const Eigen::Quaterniond q(T.linear());
  const Vec3 t = T.translation();
  return json{{"translation_m", {t.x(), t.y(), t.z()}},
              {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

Result<Transform> pose_from_json(const json& j, const std::string& where) {
  const auto& t = j.at("translation_m");
  const auto& q = j.at("quaternion_wxyz");
  if (!t.is_array() || t.size() != 3 || !q.is_array() || q.size() != 4) {
    return make_error(where +
                      ": a pose needs translation_m [x, y, z] and quaternion_wxyz [w, x, y, z]");
  }
  Eigen::Quaterniond quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                          q[3].get<double>());
  if (quat.norm() < 1e-9)
    return make_error(where + ": quaternion_wxyz is zero; it must be a rotation");
  return make_transform(quat.normalized().toRotationMatrix(),
                        Vec3(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()));
}

Status write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out)
    return make_error("cannot write " + path.string() +
                      " (check the directory's permissions and free space)");
  return {};
}

}  // namespace

bool is_snapshot_dir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kSnapshotColourFile, ec) &&
         fs::is_regular_file(dir / kSnapshotIntrinsicsFile, ec);
}

Status write_snapshot(const fs::path& dir, const Snapshot& s) {
  const Frame& f = s.frame;
  if (!f.matches(f.intrinsics)) {
    return make_error("write_snapshot: the frame's images (" + std::to_string(f.color_bgr.cols) +
                      "x" + std::to_string(f.color_bgr.rows) + ") do not match its intrinsics (" +
                      std::to_string(f.intrinsics.width_px) + "x" +
                      std::to_string(f.intrinsics.height_px) +
                      ") or are not CV_8UC3 colour / CV_16UC1 depth");
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return make_error("cannot create " + dir.string() + ": " + ec.message());

  const fs::path colour = dir / kSnapshotColourFile;
  const fs::path depth = dir / kSnapshotDepthFile;
  if (!cv::imwrite(colour.string(), f.color_bgr))
    return make_error("cannot write " + colour.string());
  if (!cv::imwrite(depth.string(), f.depth_mm)) return make_error("cannot write " + depth.string());

  std::ostringstream y;
  y << std::setprecision(17);
  y << "# Intrinsics of color.png and depth.png (pinhole and lens, pixel centres at integer "
       "coordinates).\n"
    << "width: " << f.intrinsics.width_px << "\n"
    << "height: " << f.intrinsics.height_px << "\n"
    << "fx: " << f.intrinsics.fx_px << "\n"
    << "fy: " << f.intrinsics.fy_px << "\n"
    << "cx: " << f.intrinsics.cx_px << "\n"
    << "cy: " << f.intrinsics.cy_px << "\n"
    << "distortion: {k1: " << f.intrinsics.distortion.k1 << ", k2: " << f.intrinsics.distortion.k2
    << ", p1: " << f.intrinsics.distortion.p1 << ", p2: " << f.intrinsics.distortion.p2
    << ", k3: " << f.intrinsics.distortion.k3 << "}   # Brown-Conrady, OpenCV's order\n"
    << "depth_unit: " << kDepthUnitM << "   # m per count of depth.png\n"
    << "time_ns: " << f.time.count() << "\n"
    << "sequence: " << f.sequence << "\n";
  if (auto st = write_text(dir / kSnapshotIntrinsicsFile, y.str()); !st) return st;

  if (!s.arm_joints_rad.empty()) {
    std::ostringstream jy;
    jy << std::setprecision(17) << "# The arm's measured joint angles when the frame was taken.\n"
       << "joints_rad: [";
    for (std::size_t i = 0; i < s.arm_joints_rad.size(); ++i)
      jy << (i ? ", " : "") << s.arm_joints_rad[i];
    jy << "]\n";
    if (auto st = write_text(dir / kSnapshotJointsFile, jy.str()); !st) return st;
  }

  json blocks = json::array();
  for (const auto& b : s.truth.blocks) {
    json jb = pose_to_json(b.T_world_block);
    jb["name"] = b.name;
    jb["colour"] = b.colour;
    jb["size_m"] = b.size_m;
    blocks.push_back(std::move(jb));
  }
  const json truth{
      {"scene", s.truth.scene},
      {"seed", s.truth.seed},
      {"frame", "world: board surface, z up; camera: optical frame (x right, y down, z forward)"},
      {"T_world_camera", pose_to_json(s.truth.T_world_camera)},
      {"blocks", std::move(blocks)}};
  std::ostringstream j;
  j << std::setprecision(17) << truth.dump(2) << "\n";
  return write_text(dir / kSnapshotTruthFile, j.str());
}

Result<Snapshot> read_snapshot(const fs::path& dir) {
  Snapshot s;
  const fs::path intr_path = dir / kSnapshotIntrinsicsFile;
  {
    config::Diagnostics diag;
    auto doc = config::Document::load_file(intr_path, diag);
    config::Map m = doc.root();
    Intrinsics& in = s.frame.intrinsics;
    in.width_px = static_cast<int>(m.required("width").integer_in(1, 16384));
    in.height_px = static_cast<int>(m.required("height").integer_in(1, 16384));
    in.fx_px = m.required("fx").number_in(Quantity::kDimensionless, 1.0, 1e5);
    in.fy_px = m.required("fy").number_in(Quantity::kDimensionless, 1.0, 1e5);
    in.cx_px = m.required("cx").number();
    in.cy_px = m.required("cy").number();
    if (auto v = m.optional("distortion")) in.distortion = read_distortion(v->map());
    const double unit = m.number_or("depth_unit", Quantity::kLength, kDepthUnitM);
    if (std::abs(unit - kDepthUnitM) > 1e-12) {
      m.required("depth_unit").error("depth_unit must be 0.001 m (depth.png in millimetres)");
    }
    s.frame.time = TimePoint{m.required("time_ns").integer()};
    s.frame.sequence =
        static_cast<std::uint64_t>(m.number_or("sequence", Quantity::kDimensionless, 0.0));
    m.finish();
    if (!diag.empty()) {
      std::string msg;
      for (const auto& d : diag.items()) msg += (msg.empty() ? "" : "; ") + d.str();
      return make_error(msg);
    }
  }

  const fs::path colour = dir / kSnapshotColourFile;
  s.frame.color_bgr = cv::imread(colour.string(), cv::IMREAD_COLOR);
  if (s.frame.color_bgr.empty())
    return make_error("cannot read " + colour.string() + " as a colour image");
  const fs::path depth = dir / kSnapshotDepthFile;
  if (fs::exists(depth)) {
    s.frame.depth_mm = cv::imread(depth.string(), cv::IMREAD_UNCHANGED);
    if (s.frame.depth_mm.empty() || s.frame.depth_mm.type() != CV_16UC1) {
      return make_error(depth.string() + " is not a 16-bit single-channel PNG (depth in mm)");
    }
  } else {
    s.frame.depth_mm = cv::Mat::zeros(s.frame.color_bgr.size(), CV_16UC1);
  }
  if (!s.frame.matches(s.frame.intrinsics)) {
    return make_error(dir.string() + ": the images are " + std::to_string(s.frame.color_bgr.cols) +
                      "x" + std::to_string(s.frame.color_bgr.rows) + " but intrinsics.yaml says " +
                      std::to_string(s.frame.intrinsics.width_px) + "x" +
                      std::to_string(s.frame.intrinsics.height_px) + "; fix one of them");
  }

  const fs::path joints_path = dir / kSnapshotJointsFile;
  if (fs::exists(joints_path)) {
    config::Diagnostics diag;
    auto doc = config::Document::load_file(joints_path, diag);
    config::Map m = doc.root();
    s.arm_joints_rad = m.required("joints_rad").numbers(Quantity::kAngle);
    m.finish();
    if (!diag.empty()) {
      std::string msg;
      for (const auto& d : diag.items()) msg += (msg.empty() ? "" : "; ") + d.str();
      return make_error(msg);
    }
  }

  const fs::path truth_path = dir / kSnapshotTruthFile;
  if (fs::exists(truth_path)) {
    std::ifstream in(truth_path);
    try {
      const json j = json::parse(in);
      s.truth.scene = j.value("scene", "");
      s.truth.seed = j.value("seed", std::uint64_t{0});
      auto cam = pose_from_json(j.at("T_world_camera"), truth_path.string() + ": T_world_camera");
      if (!cam) return cam.error();
      s.truth.T_world_camera = *cam;
      int index = 0;
      for (const auto& jb : j.at("blocks")) {
        const std::string where = truth_path.string() + ": blocks[" + std::to_string(index++) + "]";
        auto pose = pose_from_json(jb, where);
        if (!pose) return pose.error();
        s.truth.blocks.push_back(BlockTruth{jb.value("name", ""), jb.value("colour", ""),
                                            jb.at("size_m").get<double>(), *pose});
      }
    } catch (const json::exception& e) {
      return make_error(truth_path.string() + ": " + e.what() +
                        " (rewrite it with armlabd sim snapshot)");
    }
  }
  return s;
}

}  // namespace armlab::camera
