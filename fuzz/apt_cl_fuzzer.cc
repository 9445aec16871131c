// libFuzzer target: the apt_cl reader through ParseToolpath (fuzz/toolpath_fuzz.h).
#include <cstddef>
#include <cstdint>

#include "fuzz/toolpath_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cellpath::fuzz::FuzzToolpath(data, size, cellpath::core::ToolpathFormat::kAptCl);
  return 0;
}
