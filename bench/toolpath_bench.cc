// Toolpath readers on long programs: a plain 1M-line G1 program as CAM posts write it, the
// same moves made by an O-word loop with parameters and expressions (the interpreter's
// per-block cost), and 1M APT GOTO records. Reports lines per second.

#include <string>

#include <benchmark/benchmark.h>
#include "absl/strings/str_format.h"
#include "core/toolpath/toolpath_reader.h"

namespace {

using cellpath::core::ParseToolpath;
using cellpath::core::ToolpathFormat;

constexpr int kLines = 1'000'000;

const std::string& PlainG1() {
  static const std::string* text = [] {
    auto* s = new std::string("%\nG21 G90 G17\nG0 X0 Y0 Z5\nG1 Z0 F1200\n");
    s->reserve(40u * kLines);
    for (int i = 0; i < kLines; ++i) {
      absl::StrAppendFormat(s, "G1 X%.3f Y%.3f Z%.3f\n", 0.05 * (i % 2000), 0.5 * (i / 2000),
                            -0.001 * (i % 7));
    }
    *s += "M30\n%\n";
    return s;
  }();
  return *text;
}

const std::string& LoopedG1() {
  static const std::string* text = new std::string(
      absl::StrFormat("%%\nG21 G90 G17\nG0 X0 Y0 Z5\nG1 Z0 F1200\n#1 = 0\n"
                      "o100 while [#1 LT %d]\n"
                      "G1 X[0.05 * [#1 MOD 2000]] Y[0.5 * FIX[#1 / 2000]] Z[-0.001 * [#1 MOD 7]]\n"
                      "#1 = [#1 + 1]\n"
                      "o100 endwhile\nM30\n%%\n",
                      kLines));
  return *text;
}

const std::string& AptGotos() {
  static const std::string* text = [] {
    auto* s = new std::string("UNITS/MM\nFEDRAT/MMPM,1200\n");
    s->reserve(48u * kLines);
    for (int i = 0; i < kLines; ++i) {
      absl::StrAppendFormat(s, "GOTO/%.4f,%.4f,%.4f,0.0,0.0,1.0\n", 0.05 * (i % 2000),
                            0.5 * (i / 2000), -0.001 * (i % 7));
    }
    *s += "END\n";
    return s;
  }();
  return *text;
}

void Read(benchmark::State& state, const std::string& text, ToolpathFormat format,
          const char* name) {
  size_t waypoints = 0;
  for (auto _ : state) {
    absl::StatusOr<cellpath::core::Toolpath> t = ParseToolpath(text, format, name);
    if (!t.ok()) {
      state.SkipWithError(std::string(t.status().message()).c_str());
      return;
    }
    waypoints = t->waypoints.size();
    benchmark::DoNotOptimize(t->waypoints.data());
  }
  state.counters["waypoints"] = static_cast<double>(waypoints);
  state.counters["lines_per_s"] =
      benchmark::Counter(static_cast<double>(kLines) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

void BM_GcodePlainG1(benchmark::State& state) {
  Read(state, PlainG1(), ToolpathFormat::kGcode, "plain.nc");
}
BENCHMARK(BM_GcodePlainG1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GcodeLoopWithExpressions(benchmark::State& state) {
  Read(state, LoopedG1(), ToolpathFormat::kGcode, "loop.ngc");
}
BENCHMARK(BM_GcodeLoopWithExpressions)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AptGotos(benchmark::State& state) {
  Read(state, AptGotos(), ToolpathFormat::kAptCl, "gotos.cls");
}
BENCHMARK(BM_AptGotos)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
