#pragma once
// What every planner returns: a small enum, safe to return from the realtime path. `to_string`
// gives a fixed text for logs (no allocation).

#include <cstdint>

namespace armlab::trajectory {

enum class [[nodiscard]] PlanResult : std::uint8_t{
    kOk = 0,
    kErrorInvalidInput,  // NaN, limit not positive, target outside the position or velocity limits,
                         // too many waypoints: call the input's validate() for the message
    kErrorNotAtRest,     // the seed profile only starts from rest (use the jerk-limited profile)
    kErrorPositionLimit,    // the motion would leave [min_rad, max_rad] (e.g. braking from speed)
    kErrorSynchronization,  // no common duration found that every joint can meet (not expected)
    kErrorCapacity,         // the result would not fit in Trajectory's fixed segment arrays
    kErrorUnreachable,      // Cartesian: a point of the line has no IK solution
    kErrorJointJump,        // Cartesian: the IK branch jumps between neighbouring samples
    kErrorPathDeviation,    // Cartesian: the planned tool point strays from the line
};

const char* to_string(PlanResult result);

}  // namespace armlab::trajectory
