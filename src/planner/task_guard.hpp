#pragma once
// The checks a task file's text passes before yaml-cpp builds nodes from it: a size limit, no
// binary content, bounded nesting, and a bounded node count with every alias expanded (yaml-cpp
// shares an aliased node, so a "billion laughs" file loads small but any walk over it explodes).

#include <string>

#include "armlab/core/config.hpp"

namespace armlab::planner::detail {

// Adds one diagnostic and returns false when the text must be refused. A YAML syntax error is not
// reported here (the parser reports it with its mark).
bool guard_task_text(const std::string& text, const std::string& file,
                     config::Diagnostics& diagnostics);

}  // namespace armlab::planner::detail
