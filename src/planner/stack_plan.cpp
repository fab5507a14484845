#include "armlab/planner/stack_plan.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::planner {
namespace {

constexpr double kFreeTagRadius_m = 0.06;  // a block this close to a tag's centre is in the way
constexpr double kOnBoard_m = 0.005;  // a block this close to resting on the board stands there

double horizontal_distance(const Vec3& a, const Vec3& b) {
  return (a - b).head<2>().norm();
}

}  // namespace

bool stands_on_board(const BoardBlock& b) {
  const double half = b.side_m / 2;
  const Vec3 up = b.T_world_block.linear().transpose() * Vec3::UnitZ();  // world up in block axes
  return std::abs(b.T_world_block.translation().z() - half) < kOnBoard_m &&
         up.cwiseAbs().maxCoeff() > 0.98;
}

std::vector<StackRequest> plan_stacks(const std::vector<BoardBlock>& blocks,
                                      const std::vector<Vec3>& tags_m, int height,
                                      const Vec3& arm_base_world) {
  std::vector<std::size_t> free_blocks;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (blocks[i].large && stands_on_board(blocks[i])) free_blocks.push_back(i);
  }
  std::vector<Vec3> tags = tags_m;
  std::sort(tags.begin(), tags.end(), [&](const Vec3& a, const Vec3& b) {
    return horizontal_distance(a, arm_base_world) < horizontal_distance(b, arm_base_world);
  });
  std::vector<StackRequest> stacks;
  if (height <= 0) return stacks;
  const auto count = static_cast<std::size_t>(height);
  for (const Vec3& tag : tags) {
    if (free_blocks.size() < count) break;
    const bool taken = std::any_of(blocks.begin(), blocks.end(), [&](const BoardBlock& b) {
      return horizontal_distance(b.T_world_block.translation(), tag) < kFreeTagRadius_m;
    });
    if (taken) continue;
    std::sort(free_blocks.begin(), free_blocks.end(), [&](std::size_t a, std::size_t b) {
      return horizontal_distance(blocks[a].T_world_block.translation(), tag) <
             horizontal_distance(blocks[b].T_world_block.translation(), tag);
    });
    StackRequest request;
    request.base_m = tag;
    request.any_order = true;  // large blocks, any colour
    request.blocks.assign(free_blocks.begin(),
                          free_blocks.begin() + static_cast<std::ptrdiff_t>(count));
    free_blocks.erase(free_blocks.begin(),
                      free_blocks.begin() + static_cast<std::ptrdiff_t>(count));
    stacks.push_back(std::move(request));
  }
  return stacks;
}

BlockPose block_pose(const Transform& T_world_block, double side_m) {
  BlockPose pose;
  pose.centre_m = T_world_block.translation();
  pose.side_m = side_m;
  // The yaw of a side face: take the block axis least aligned with world z.
  const Eigen::Matrix3d R = T_world_block.linear();
  int side_axis = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(R(2, i)) < std::abs(R(2, side_axis))) side_axis = i;
  }
  pose.yaw_rad = std::atan2(R(1, side_axis), R(0, side_axis));
  return pose;
}

}  // namespace armlab::planner
