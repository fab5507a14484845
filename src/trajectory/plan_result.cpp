#include "armlab/trajectory/plan_result.hpp"

namespace armlab::trajectory {

const char* to_string(PlanResult result) {
  switch (result) {
    case PlanResult::kOk:
      return "ok";
    case PlanResult::kErrorInvalidInput:
      return "invalid input (see validate())";
    case PlanResult::kErrorNotAtRest:
      return "the seed profile starts from rest only";
    case PlanResult::kErrorPositionLimit:
      return "the motion would leave the joint's position limits";
    case PlanResult::kErrorSynchronization:
      return "no common duration found for all joints";
    case PlanResult::kErrorCapacity:
      return "the trajectory does not fit in its fixed segment arrays";
    case PlanResult::kErrorUnreachable:
      return "a point of the Cartesian line has no IK solution";
    case PlanResult::kErrorJointJump:
      return "the IK solution jumps along the Cartesian line";
    case PlanResult::kErrorPathDeviation:
      return "the planned tool point strays from the Cartesian line";
  }
  return "unknown plan result";
}

}  // namespace armlab::trajectory
