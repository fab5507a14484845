#pragma once
// Pieces of the task reader shared by its source files.

#include <vector>

#include "armlab/core/config.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::planner::detail {

Where where_of(const config::Value& v);
// The tag a value names, or nullptr after a diagnostic listing the board's tags.
const TaskContext::Tag* find_tag(const std::vector<TaskContext::Tag>& tags, const config::Value& v);
// A list of region definitions; names must differ from each other and from `existing`.
std::vector<Region> read_regions(const config::Value& list,
                                 const std::vector<TaskContext::Tag>& tags,
                                 const std::vector<Region>& existing, bool from_task);

}  // namespace armlab::planner::detail
