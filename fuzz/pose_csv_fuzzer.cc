// libFuzzer target: the pose_csv reader through ParseToolpath (fuzz/toolpath_fuzz.h).
#include <cstddef>
#include <cstdint>

#include "fuzz/toolpath_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cellpath::fuzz::FuzzToolpath(data, size, cellpath::core::ToolpathFormat::kPoseCsv);
  return 0;
}
