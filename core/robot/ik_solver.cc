#include "core/robot/ik_solver.h"

#include "absl/strings/str_cat.h"
#include "core/robot/numeric_solver.h"
#include "core/robot/opw_solver.h"
#include "core/robot/three_parallel_solver.h"

namespace cellpath::core {

const char* IkFamilyName(IkFamily family) {
  switch (family) {
    case IkFamily::kOpw:
      return "opw";
    case IkFamily::kThreeParallel:
      return "three_parallel";
    case IkFamily::kNumeric:
      return "numeric";
  }
  return "numeric";
}

std::unique_ptr<IkSolver> MakeIkSolver(const RobotModel& robot) {
  OpwGeometry opw;
  std::string opw_reason;
  if (DeriveOpwGeometry(robot, &opw, &opw_reason)) return std::make_unique<OpwSolver>(robot, opw);
  ThreeParallelGeometry three_parallel;
  std::string three_parallel_reason;
  if (DeriveThreeParallelGeometry(robot, &three_parallel, &three_parallel_reason)) {
    return std::make_unique<ThreeParallelSolver>(robot, three_parallel);
  }
  return std::make_unique<NumericSolver>(
      robot, absl::StrCat("numeric: not OPW (", opw_reason, ") and not three-parallel (",
                          three_parallel_reason, "), checked at q = 0 to 1e-09"));
}

std::unique_ptr<IkSolver> MakeNumericIkSolver(const RobotModel& robot) {
  return std::make_unique<NumericSolver>(robot, "numeric: forced");
}

}  // namespace cellpath::core
