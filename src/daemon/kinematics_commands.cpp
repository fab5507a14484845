// `armlabd fk` and `armlabd ik`: the quick checks people do at the arm. Positions print in mm and
// angles in degrees; --json gives SI units for scripts.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

using kinematics::JointArray;
using kinematics::kNumJoints;
using kinematics::RobotModel;

// Closer to the waist axis than this, the waist angle of an IK solution is ill-defined.
constexpr double kWaistAxisClearance_m = 1e-3;

struct CommonOptions {
  std::string config;
  bool json = false;
};

RobotModel load_model(const CommonOptions& o) {
  return kinematics::load_robot_model(config_dir(o.config) / "rx200.yaml");
}

// Parses a command-line value with optional unit (finite only); reports which argument was wrong.
bool parse_arg(const std::string& name, const std::string& text, Quantity q, double& out) {
  auto r = parse_quantity(text, q);
  if (!r) {
    std::cerr << "armlabd: " << name << ": " << r.error().message << "\n";
    return false;
  }
  out = *r;
  return true;
}

// Like parse_arg, and within [min, max] (SI); the message gives the range in `unit` with `scale`.
bool parse_arg_in(const std::string& name, const std::string& text, Quantity q, double min,
                  double max, const char* range_text, double& out) {
  if (!parse_arg(name, text, q, out)) return false;
  if (out >= min && out <= max) return true;
  std::cerr << "armlabd: " << name << ": " << text << " is outside " << range_text << "\n";
  return false;
}

// The joint angles or position given as positionals. They are taken as CLI11's extras so that a
// negative number CLI11 does not know as one ("-inf", "-.5") reaches the number parser instead of
// being taken for an unknown option; a real option that was mistyped is still refused as one.
bool positional_numbers(const CLI::App& cmd, std::vector<std::string>& out) {
  out = cmd.remaining();
  for (const auto& a : out) {
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::cerr << "armlabd " << cmd.get_name() << ": unknown option " << a << " (see --help)\n";
      return false;
    }
  }
  return true;
}

bool finite(const Transform& T) {
  return T.matrix().allFinite();
}

// "waist 200.0 deg > max 180.0 deg, ..." for every joint outside its limits; empty when none is.
std::string limit_violations(const RobotModel& model, const JointArray& q) {
  std::string out;
  char buf[128];
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const auto& l = model.joints[i].limits;
    if (q[i] >= l.min_rad && q[i] <= l.max_rad) continue;
    const bool below = q[i] < l.min_rad;
    std::snprintf(buf, sizeof buf, "%s%s %.1f deg %s %.1f deg", out.empty() ? "" : ", ",
                  model.joints[i].name.c_str(), rad_to_deg(q[i]), below ? "< min" : "> max",
                  rad_to_deg(below ? l.min_rad : l.max_rad));
    out += buf;
  }
  return out;
}

nlohmann::json pose_json(const Transform& T) {
  const Vec3 p = T.translation();
  const Mat3 R = T.linear();
  return {
      {"position_m", {p.x(), p.y(), p.z()}},
      {"rotation",
       {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}}}};
}

void print_pose(const char* label, const Transform& T) {
  const Vec3 p = T.translation() * 1e3;
  const Vec3 d = T.linear() * Vec3::UnitX();
  const Vec3 ypr = T.linear().eulerAngles(2, 1, 0);
  std::printf(
      "%-14s x %8.2f  y %8.2f  z %8.2f mm   tool axis (%.3f, %.3f, %.3f)   yaw/pitch/roll %.1f "
      "%.1f %.1f deg\n",
      label, p.x(), p.y(), p.z(), d.x(), d.y(), d.z(), rad_to_deg(ypr[0]), rad_to_deg(ypr[1]),
      rad_to_deg(ypr[2]));
}

std::string joints_deg(const JointArray& q) {
  std::string s;
  char buf[32];
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    std::snprintf(buf, sizeof buf, "%s%8.2f", i ? " " : "", rad_to_deg(q[i]));
    s += buf;
  }
  return s;
}

int run_fk(const CommonOptions& o, const std::vector<std::string>& args) {
  if (args.size() != kNumJoints) {
    std::cerr
        << "armlabd fk: give 5 joint angles (waist shoulder elbow wrist_angle wrist_rotate), e.g. "
           "'armlabd fk 0 -0.5 0 90deg 0'; got "
        << args.size() << "\n";
    return kExitUsage;
  }
  JointArray q{};
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    // No joint turns more than a full turn either way (the config's limits are within +-2 pi), and
    // sines of larger angles lose their precision long before they overflow.
    if (!parse_arg_in("joint " + std::to_string(i + 1), args[i], Quantity::kAngle, -2 * kPi,
                      2 * kPi, "[-360, 360] deg (a joint angle, rad or with a unit: 90deg)",
                      q[i])) {
      return kExitUsage;
    }
  }
  const RobotModel model = load_model(o);
  const Transform T_base_tool = kinematics::fk_pox(model, q);
  const Transform T_dh = kinematics::fk_dh(model, q);
  if (!finite(T_base_tool) || !finite(T_dh)) {
    std::cerr << "armlabd fk: the pose for these angles is not finite; check the kinematics in "
                 "rx200.yaml\n";
    return kExitFailure;
  }
  const double disagreement = (T_base_tool.translation() - T_dh.translation()).norm();
  const Transform T_world_tool = model.T_world_base * T_base_tool;
  const std::string outside = limit_violations(model, q);
  if (o.json) {
    nlohmann::json j{{"joints_rad", q},
                     {"within_limits", outside.empty()},
                     {"T_base_tool", pose_json(T_base_tool)},
                     {"T_world_tool", pose_json(T_world_tool)},
                     {"pox_dh_disagreement_m", disagreement}};
    if (!outside.empty()) j["outside_limits"] = outside;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf(
      "joints (deg)   waist shoulder elbow wrist_angle wrist_rotate:\n              %s%s%s%s\n",
      joints_deg(q).c_str(),
      outside.empty() ? "" : "   (OUTSIDE the joint limits: ", outside.c_str(),
      outside.empty() ? "" : ")");
  print_pose("tool in base", T_base_tool);
  print_pose("tool in world", T_world_tool);
  std::printf("PoX and DH agree to %.3g mm\n", disagreement * 1e3);
  return kExitOk;
}

struct IkOptions {
  std::string psi = "90 deg";
  std::string yaw = "0";
  std::string frame = "world";
  bool reachable = false;
};

int run_ik(const CommonOptions& o, const IkOptions& io, const std::vector<std::string>& args) {
  if (args.size() != 3) {
    std::cerr << "armlabd ik: give the tool position x y z (m, or with a unit: 'armlabd ik 250mm "
                 "150mm 20mm')\n";
    return kExitUsage;
  }
  Vec3 p;
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    // Far beyond any arm's reach, but keeps the geometry's squares finite.
    if (!parse_arg_in(axes[i], args[static_cast<std::size_t>(i)], Quantity::kLength, -100.0, 100.0,
                      "[-100, 100] m", p[i])) {
      return kExitUsage;
    }
  }
  double psi = 0, yaw = 0;
  if (!parse_arg_in(
          "--psi", io.psi, Quantity::kAngle, -kPi / 2, kPi / 2,
          "[-90, 90] deg (90deg points the tool straight down, 0 horizontal, -90deg straight up)",
          psi) ||
      !parse_arg_in("--yaw", io.yaw, Quantity::kAngle, -2 * kPi, 2 * kPi, "[-360, 360] deg", yaw)) {
    return kExitUsage;
  }
  const RobotModel model = load_model(o);
  const Vec3 p_base = io.frame == "world" ? Vec3(model.T_world_base.inverse() * p) : p;
  kinematics::IkTarget target{p_base, psi, yaw};
  // On the waist axis every waist angle reaches the point: the solution is not one pose but a
  // circle of them, and the waist's direction would be an accident of rounding.
  if (std::hypot(p_base.x(), p_base.y()) < kWaistAxisClearance_m) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "the point (%.1f, %.1f, %.1f) mm in the base frame is on the waist axis, where "
                  "the waist angle "
                  "is undetermined (a singularity); give a point at least %.0f mm off the axis",
                  p_base.x() * 1e3, p_base.y() * 1e3, p_base.z() * 1e3,
                  kWaistAxisClearance_m * 1e3);
    if (o.json) {
      const nlohmann::json j{{"target_base_m", {p_base.x(), p_base.y(), p_base.z()}},
                             {"chosen", nullptr},
                             {"error", why}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::cerr << "armlabd ik: " << why << "\n";
    }
    return kExitFailure;
  }

  std::optional<kinematics::IkSolution> chosen;
  std::string refusal;
  if (io.reachable) {
    auto r = kinematics::solve_reachable(model, p_base, psi, yaw, model.home_rad);
    if (r) {
      chosen = r->solution;
      target.psi_rad = r->psi_rad;
    } else {
      refusal = r.error().message;
    }
  }
  const kinematics::IkSolutions sols = kinematics::solve_ik(model, target);
  if (!io.reachable) {
    auto r = kinematics::choose_solution(model, target, sols, model.home_rad);
    if (r)
      chosen = *r;
    else
      refusal = r.error().message;
  }

  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& s : sols.solutions) {
      list.push_back({{"forward", s.forward},
                      {"elbow_up", s.elbow_up},
                      {"reachable", s.reachable},
                      {"within_limits", s.within_limits},
                      {"valid", s.valid()},
                      {"joints_rad", s.q_rad},
                      {"note", kinematics::describe(model, target, s)}});
    }
    nlohmann::json j{{"target_base_m", {p_base.x(), p_base.y(), p_base.z()}},
                     {"psi_rad", target.psi_rad},
                     {"wrist_rotate_rad", yaw},
                     {"solutions", list}};
    j["chosen"] = chosen ? nlohmann::json(chosen->q_rad) : nlohmann::json(nullptr);
    if (!chosen) j["error"] = refusal;
    std::cout << j.dump(2) << "\n";
    return chosen ? kExitOk : kExitFailure;
  }
  std::printf(
      "target (base)  x %8.2f  y %8.2f  z %8.2f mm   psi %.2f deg   wrist rotate %.2f deg\n",
      p_base.x() * 1e3, p_base.y() * 1e3, p_base.z() * 1e3, rad_to_deg(target.psi_rad),
      rad_to_deg(yaw));
  std::printf("%-22s %-7s %s\n", "solution", "valid",
              "joints (deg): waist shoulder elbow wrist_angle wrist_rotate");
  for (const auto& s : sols.solutions) {
    const std::string note = kinematics::describe(model, target, s);
    const std::string name = note.substr(0, note.find(':'));
    if (!s.reachable) {
      std::printf("%-22s %-7s %s\n", name.c_str(), "no", note.substr(note.find(':') + 2).c_str());
      continue;
    }
    std::printf("%-22s %-7s %s%s%s\n", name.c_str(), s.valid() ? "yes" : "no",
                joints_deg(s.q_rad).c_str(), s.valid() ? "" : "   ",
                s.valid() ? "" : note.substr(note.find(':') + 2).c_str());
  }
  if (!chosen) {
    std::cerr << refusal << "\n";
    return kExitFailure;
  }
  std::printf("chosen: %s\n", joints_deg(chosen->q_rad).c_str());
  return kExitOk;
}

}  // namespace

void add_kinematics_commands(CLI::App& app, int& exit_code) {
  auto common = std::make_shared<CommonOptions>();
  auto* fk =
      app.add_subcommand("fk",
                         "Forward kinematics: tool pose for 5 joint angles (rad, or '90deg'): "
                         "waist shoulder elbow wrist_angle wrist_rotate");
  fk->allow_extras();  // the angles: see positional_numbers
  fk->add_flag("--json", common->json, "print JSON in SI units");
  fk->add_option("--config", common->config, "config directory");
  fk->callback([=, &exit_code] {
    std::vector<std::string> args;
    exit_code = positional_numbers(*fk, args) ? run_fk(*common, args) : kExitUsage;
  });

  auto ik_common = std::make_shared<CommonOptions>();
  auto ik_opts = std::make_shared<IkOptions>();
  auto* ik = app.add_subcommand(
      "ik",
      "Inverse kinematics: every joint solution for a tool position x y z (m, or "
      "with a unit: 250mm)");
  ik->allow_extras();  // the position: see positional_numbers
  ik->add_option("--psi", ik_opts->psi,
                 "approach angle below horizontal (default 90deg: straight down)");
  ik->add_option("--yaw", ik_opts->yaw, "wrist rotate angle (default 0)");
  ik->add_option("--frame", ik_opts->frame,
                 "frame of the position: world (the board, default) or base")
      ->check(CLI::IsMember({"world", "base"}));
  ik->add_flag("--reachable", ik_opts->reachable,
               "tilt the approach toward horizontal until the target is reachable");
  ik->add_flag("--json", ik_common->json, "print JSON in SI units");
  ik->add_option("--config", ik_common->config, "config directory");
  ik->callback([=, &exit_code] {
    std::vector<std::string> args;
    exit_code = positional_numbers(*ik, args) ? run_ik(*ik_common, *ik_opts, args) : kExitUsage;
  });
}

}  // namespace armlab::daemon
