// `armlabd scene show` and `armlabd scene score`: look at a simulated scene's blocks (after the
// seeded placement), and score the lab events on them after the physics has let them settle.
// Positions print in mm and angles in degrees; --json gives SI units for scripts.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "armlab/camera/board.hpp"
#include "armlab/core/units.hpp"
#include "armlab/world/scene.hpp"
#include "armlab/world/scoring.hpp"
#include "armlab/world/world.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

namespace fs = std::filesystem;

struct SceneOptions {
  std::string config;
  std::string scene;
  std::optional<std::uint64_t> seed;
  std::string event;
  double settle_s = 2.0;
  bool json = false;
};

// A scene is a file path, or a name under the config directory's sim/ ("pick_n_stack").
fs::path scene_path(const SceneOptions& o) {
  if (fs::exists(o.scene)) return o.scene;
  return config_dir(o.config) / "sim" / (o.scene + ".yaml");
}

sim::Scene load(const SceneOptions& o) {
  config::Diagnostics diagnostics;
  sim::Scene scene = sim::load_scene(scene_path(o), o.seed, diagnostics);
  diagnostics.throw_if_any();
  return scene;
}

void print_blocks(const std::vector<sim::BlockState>& blocks) {
  std::printf("%3s  %-6s %-5s %9s %9s %9s %8s\n", "#", "colour", "size", "x mm", "y mm", "z mm",
              "yaw deg");
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const auto& b = blocks[i];
    const Vec3 p = b.T_world_block.translation() * 1e3;
    const Mat3 R = b.T_world_block.rotation();
    std::printf("%3zu  %-6s %-5s %9.1f %9.1f %9.1f %8.1f\n", i,
                std::string(sim::colour_name(b.colour)).c_str(),
                std::string(sim::size_name(b.size)).c_str(), p.x(), p.y(), p.z(),
                rad_to_deg(std::atan2(R(1, 0), R(0, 0))));
  }
}

int run_show(const SceneOptions& o) {
  const sim::Scene scene = load(o);
  if (o.json) {
    sim::ScoreReport listing;  // to_json's block list, with nothing scored
    listing.blocks = scene.blocks;
    const nlohmann::json out{{"name", scene.name},
                             {"event", scene.event},
                             {"seed", scene.seed},
                             {"blocks", sim::to_json(listing)["blocks"]}};
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("scene %s (%s), seed %llu, %zu blocks\n", scene.name.c_str(),
              scene.event.empty() ? "no event" : scene.event.c_str(),
              static_cast<unsigned long long>(scene.seed), scene.blocks.size());
  print_blocks(scene.blocks);
  for (const auto& d : scene.distractors) {
    const Vec3 p = d.T_world_object.translation() * 1e3;
    std::printf("distractor: %s %s at (%.1f, %.1f) mm\n",
                std::string(sim::colour_name(d.colour)).c_str(),
                std::string(sim::shape_name(d.shape)).c_str(), p.x(), p.y());
  }
  return kExitOk;
}

int run_score(const SceneOptions& o) {
  const sim::Scene scene = load(o);
  const std::string event_word = o.event.empty() ? scene.event : o.event;
  const auto event = sim::event_from_name(event_word);
  if (!event) {
    std::cerr << "armlabd scene score: "
              << (event_word.empty() ? "the scene names no event" : "no event '" + event_word + "'")
              << "; give --event pick_n_sort|pick_n_stack|line_em_up|stack_em_high|to_the_sky\n";
    return kExitUsage;
  }
  sim::World world(scene);
  const auto steps = static_cast<long>(o.settle_s / 0.01);
  for (long i = 0; i < steps; ++i) world.step(std::chrono::milliseconds(10));
  const auto board = camera::load_board_config(config_dir(o.config) / "board.yaml");
  const sim::ScoreReport report =
      sim::score_event(*event, world.blocks(), sim::scoring_rules_for(board));
  if (o.json) {
    std::cout << sim::to_json(report).dump(2) << "\n";
  } else {
    std::printf("scene %s, seed %llu, after %.1f s of physics\n", scene.name.c_str(),
                static_cast<unsigned long long>(scene.seed), o.settle_s);
    print_blocks(report.blocks);
    std::cout << "\n" << sim::format_table(report);
  }
  return kExitOk;
}

void add_common(CLI::App* cmd, SceneOptions& o) {
  cmd->add_option("scene", o.scene, "scene file, or a name in <config>/sim/ (e.g. pick_n_stack)")
      ->required();
  add_seed_option(*cmd, o.seed, "seed for the random blocks (default: the scene's)");
  cmd->add_option("--config", o.config, "config directory");
  cmd->add_flag("--json", o.json, "JSON output, SI units");
}

}  // namespace

void add_scene_commands(CLI::App& app, int& exit_code) {
  auto* scene =
      app.add_subcommand("scene", "simulated scenes: their blocks, and the event scores on them");
  scene->require_subcommand(1);
  auto options = std::make_shared<SceneOptions>();

  auto* show = scene->add_subcommand("show", "list a scene's blocks after the seeded placement");
  add_common(show, *options);
  show->callback([options, &exit_code] { exit_code = run_show(*options); });

  auto* score =
      scene->add_subcommand("score", "let a scene's blocks settle, then score an event on them");
  add_common(score, *options);
  score->add_option("--event", options->event, "event to score (default: the scene's)");
  score->add_option("--settle", options->settle_s, "seconds of physics before scoring")
      ->check(CLI::Range(0.0, 600.0));
  score->callback([options, &exit_code] { exit_code = run_score(*options); });
}

}  // namespace armlab::daemon
