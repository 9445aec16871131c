// libFuzzer target: URDF → RobotModel, RobotModel::FromUrdfString (core/robot/robot_model.h).
// The last byte picks the base and flange links (the cells name them; a final newline gives the
// defaults: found in the tree), the rest is the XML. A loaded model must keep what robot_model.h
// promises (CheckRobotModel: 6 joints with lower < upper, unit axes, positive limits, rigid
// frames).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/robot/robot_model.h"
#include "fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t byte = data[size - 1] ^ std::uint8_t{'\n'};  // a newline: the defaults
  constexpr const char* kBases[4] = {"", "base_link", "base", "world"};
  constexpr const char* kFlanges[4] = {"", "tool0", "flange", "link_6"};
  cellpath::core::RobotModelOptions options;
  options.base_link = kBases[byte & 3];
  options.flange_link = kFlanges[(byte >> 2) & 3];
  const std::string xml(reinterpret_cast<const char*>(data), size - 1);
  absl::StatusOr<cellpath::core::RobotModel> robot =
      cellpath::core::RobotModel::FromUrdfString(xml, "fuzz.urdf", options);
  cellpath::fuzz::CheckOutcome(robot.status());
  if (!robot.ok()) return 0;
  cellpath::fuzz::CheckRobotModel(*robot);
  FUZZ_CHECK(options.base_link.empty() || robot->base_link() == options.base_link);
  FUZZ_CHECK(options.flange_link.empty() || robot->flange_link() == options.flange_link);
  return 0;
}
