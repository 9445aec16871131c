// The G-code interpreter: parameters and expressions, O-word control flow and subroutines,
// canned cycles, inverse time, stops, work offsets, start positions, M-codes and the A B C
// declaration, each checked move by move against a hand expansion, and each refusal by its
// message.
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/input_ranges.h"
#include "core/common/interrupt.h"
#include "core/toolpath/gcode.h"

namespace cellpath::core {
namespace {

absl::StatusOr<Toolpath> Parse(const std::string& text, const ToolpathReadOptions& options = {}) {
  return ParseGcode(text, "part.ngc", options);
}

// A waypoint as a hand expansion writes it: "line: x y z [mm]" and, when set, " rapid",
// " <stop>", " dwell=<s>", " feed=<mm/min>", " from=<bits>".
std::string Describe(const Waypoint& w) {
  std::string out =
      absl::StrFormat("%d: %g %g %g", w.source_line, std::round(w.p.x() * 1e7) / 1e4,
                      std::round(w.p.y() * 1e7) / 1e4, std::round(w.p.z() * 1e7) / 1e4);
  if (w.rapid) absl::StrAppend(&out, " rapid");
  if (w.stop != StopKind::kNone) absl::StrAppend(&out, " ", StopKindName(w.stop));
  if (w.dwell != 0) absl::StrAppend(&out, absl::StrFormat(" dwell=%g", w.dwell));
  if (w.axes_from_start != 0) absl::StrAppend(&out, " from=", static_cast<int>(w.axes_from_start));
  return out;
}

std::vector<std::string> Moves(const Toolpath& toolpath) {
  std::vector<std::string> out;
  for (const Waypoint& w : toolpath.waypoints) out.push_back(Describe(w));
  return out;
}

struct ExpansionCase {
  const char* name;
  std::string program;
  std::vector<std::string> moves;  // the hand expansion
};

void PrintTo(const ExpansionCase& c, std::ostream* os) { *os << c.name; }

class GcodeExpansionTest : public ::testing::TestWithParam<ExpansionCase> {};

TEST_P(GcodeExpansionTest, MatchesTheHandExpansion) {
  const ExpansionCase& c = GetParam();
  absl::StatusOr<Toolpath> toolpath = Parse(c.program);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(absl::StrJoin(Moves(*toolpath), "\n"), absl::StrJoin(c.moves, "\n"));
}

const std::string kAt0 = "G21 G90 G17 G0 X0 Y0 Z10\n";  // line 1

INSTANTIATE_TEST_SUITE_P(
    Constructs, GcodeExpansionTest,
    ::testing::Values(
        ExpansionCase{"NumberedAndNamedParameters",
                      kAt0 + "#1 = 5\n#<depth> = [#1 * 2]\n#<_feed> = 300\n"
                             "G1 X#1 Y[#<depth> - 1] Z-#1 F#<_feed>\n",
                      {"1: 0 0 10 rapid", "5: 5 9 -5"}},
        ExpansionCase{"AssignmentTakesEffectAfterTheBlock",
                      kAt0 + "#1 = 1\n#1 = 7 G1 X#1 F100\nG1 Y#1\n",
                      {"1: 0 0 10 rapid", "3: 1 0 10", "4: 1 7 10"}},
        ExpansionCase{"OperatorsAndPrecedence",
                      kAt0 + "G1 X[1 + 2 * 3] Y[2 ** 3 - 1] Z[7 MOD 4] F100\n"
                             "G1 X[[1 + 2] * 3] Y[10 / 4] Z[-7 MOD 4]\n"
                             "G1 X[1 LT 2] Y[[1 EQ 1] AND [2 GT 3]] Z[[1 OR 0] XOR 1]\n"
                             "G1 X[3 GE 3] Y[3 LE 2] Z[2 NE 2]\n",
                      {"1: 0 0 10 rapid", "2: 7 7 3", "3: 9 2.5 1", "4: 1 0 0", "5: 1 0 0"}},
        ExpansionCase{
            "FunctionsInDegrees",
            kAt0 + "G1 X[SIN[30] * 10] Y[COS[60] * 10] Z[TAN[45]] F100\n"
                   "G1 X[ATAN[1]/[1]] Y[ACOS[0]] Z[ASIN[1]]\n"
                   "G1 X[SQRT[16]] Y[ABS[-3]] Z[EXP[0]]\n"
                   "G1 X[LN[1]] Y[ROUND[2.5]] Z[FIX[-2.5]]\n"
                   "G1 X[FUP[2.1]] Y[EXISTS[#<nothing>]] Z[EXISTS[#<_x>]]\n",
            {"1: 0 0 10 rapid", "2: 5 5 1", "3: 45 90 90", "4: 4 3 1", "5: 0 3 -3", "6: 3 0 0"}},
        ExpansionCase{"FanucMacroAssignment",
                      kAt0 + "#100=2\n#101=#100*3+1\nG1 X#101 F100\n",
                      {"1: 0 0 10 rapid", "4: 7 0 10"}},
        ExpansionCase{"RepeatLoop",
                      kAt0 + "G91 F100\no100 repeat [3]\nG1 X1\no100 endrepeat\nG90 G1 Y1\n",
                      {"1: 0 0 10 rapid", "4: 1 0 10", "4: 2 0 10", "4: 3 0 10", "6: 3 1 10"}},
        ExpansionCase{"WhileLoopWithBreakAndContinue",
                      kAt0 + "#1 = 0\no101 while [#1 LT 10]\n#1 = [#1 + 1]\n"
                             "o102 if [#1 EQ 2]\no101 continue\no102 endif\n"
                             "o103 if [#1 GT 3]\no101 break\no103 endif\n"
                             "G1 X#1 F100\no101 endwhile\n",
                      {"1: 0 0 10 rapid", "11: 1 0 10", "11: 3 0 10"}},
        ExpansionCase{"DoWhile",
                      kAt0 + "#1 = 0\no1 do\n#1 = [#1 + 2]\nG1 X#1 F100\no1 while [#1 LT 5]\n",
                      {"1: 0 0 10 rapid", "5: 2 0 10", "5: 4 0 10", "5: 6 0 10"}},
        ExpansionCase{"IfElseifElse",
                      kAt0 + "#1 = 2\no1 if [#1 EQ 1]\nG1 X1 F100\no1 elseif [#1 EQ 2]\n"
                             "G1 X2 F100\no1 elseif [#1 EQ 2]\nG1 X3 F100\no1 else\nG1 X4 F100\n"
                             "o1 endif\no2 if [0]\nG1 Y1\no2 else\nG1 Y2\no2 endif\n",
                      {"1: 0 0 10 rapid", "6: 2 0 10", "15: 2 2 10"}},
        ExpansionCase{"SubroutineWithArgumentsCalledFromALoop",
                      "o<hole> sub\nG0 X#1 Y#2\nG1 Z#3 F100\nG0 Z10\no<hole> endsub\n" + kAt0 +
                          "#10 = 0\no10 repeat [2]\n#10 = [#10 + 1]\n"
                          "o<hole> call [#10 * 10] [5] [-1]\no10 endrepeat\n",
                      {"6: 0 0 10 rapid", "2: 10 5 10 rapid", "3: 10 5 -1", "4: 10 5 10 rapid",
                       "2: 20 5 10 rapid", "3: 20 5 -1", "4: 20 5 10 rapid"}},
        ExpansionCase{"NestedCallsReturnValueAndLocals",
                      "o<inner> sub\n#1 = [#1 * 2]\no<inner> return [#1 + 1]\no<inner> endsub\n"
                      "o<outer> sub\n#<local> = #1\no<inner> call [#1]\nG1 X#<_value> Y#<local> "
                      "F100\no<outer> endsub\n" +
                          kAt0 + "#1 = 100\no<outer> call [3]\nG1 Z#1\n",
                      {"10: 0 0 10 rapid", "8: 7 3 10", "13: 7 3 100"}},
        ExpansionCase{
            "FanucSubprogram",
            "O0001\n" + kAt0 +
                "G91 F100\nM98 P1000 L2\nG90 G1 Z0\nM30\nO1000\nG1 X1\n"
                "G1 Y1\nM99\n",
            {"2: 0 0 10 rapid", "8: 1 0 10", "9: 1 1 10", "8: 2 1 10", "9: 2 2 10", "5: 2 2 0"}},
        ExpansionCase{
            "DrillG81AbsoluteG98",
            "G21 G90 G0 X1 Y2 Z3\nF100 G98 G81 X4 Y5 Z1.5 R2.8\nX6\nG80\n",
            {"1: 1 2 3 rapid", "2: 4 5 3 rapid exact_stop", "2: 4 5 2.8 rapid exact_stop",
             "2: 4 5 1.5 exact_stop", "2: 4 5 3 rapid exact_stop", "3: 6 5 3 rapid exact_stop",
             "3: 6 5 2.8 rapid exact_stop", "3: 6 5 1.5 exact_stop", "3: 6 5 3 rapid exact_stop"}},
        // LinuxCNC's G81 example 2: from (1, 2, 3), G91 G98 G81 X4 Y5 Z-0.6 R1.8 L3.
        ExpansionCase{
            "DrillG81IncrementalWithRepeats",
            "G21 G90 G0 X1 Y2 Z3\nF100 G91 G98 G81 X4 Y5 Z-0.6 R1.8 L3\n",
            {"1: 1 2 3 rapid", "2: 1 2 4.8 rapid exact_stop", "2: 5 7 4.8 rapid exact_stop",
             "2: 5 7 4.2 exact_stop", "2: 5 7 4.8 rapid exact_stop", "2: 9 12 4.8 rapid exact_stop",
             "2: 9 12 4.2 exact_stop", "2: 9 12 4.8 rapid exact_stop",
             "2: 13 17 4.8 rapid exact_stop", "2: 13 17 4.2 exact_stop",
             "2: 13 17 4.8 rapid exact_stop"}},
        ExpansionCase{"DwellCycleG82G99",
                      "G21 G90 G0 X0 Y0 Z10\nF100 G99 G82 X1 Y1 Z-2 R1 P0.5\n",
                      {"1: 0 0 10 rapid", "2: 1 1 10 rapid exact_stop", "2: 1 1 1 rapid exact_stop",
                       "2: 1 1 -2 dwell dwell=0.5", "2: 1 1 1 rapid exact_stop"}},
        ExpansionCase{
            "PeckG83",
            "G21 G90 G0 X0 Y0 Z5\nF100 G98 G83 X0 Y0 Z-2.5 R1 Q1.5\n",
            {"1: 0 0 5 rapid", "2: 0 0 1 rapid exact_stop", "2: 0 0 -0.5 exact_stop",
             "2: 0 0 1 rapid exact_stop", "2: 0 0 -0.246 rapid exact_stop", "2: 0 0 -2 exact_stop",
             "2: 0 0 1 rapid exact_stop", "2: 0 0 -1.746 rapid exact_stop",
             "2: 0 0 -2.5 exact_stop", "2: 0 0 5 rapid exact_stop"}},
        ExpansionCase{"ChipBreakG73",
                      "G21 G90 G0 X0 Y0 Z1\nF100 G99 G73 Z-1 R1 Q1.2\n",
                      {"1: 0 0 1 rapid", "2: 0 0 -0.2 exact_stop", "2: 0 0 0.054 rapid exact_stop",
                       "2: 0 0 -1 exact_stop", "2: 0 0 1 rapid exact_stop"}},
        ExpansionCase{
            "BoringG85G86G89",
            "G21 G90 G0 X0 Y0 Z5\nF100 G98 G85 Z-1 R1\nG86 Z-1 R1 P1\nG89 Z-1 R1 P2\n",
            {"1: 0 0 5 rapid", "2: 0 0 1 rapid exact_stop", "2: 0 0 -1 exact_stop",
             "2: 0 0 1 exact_stop", "2: 0 0 5 rapid exact_stop", "3: 0 0 1 rapid exact_stop",
             "3: 0 0 -1 dwell dwell=1", "3: 0 0 5 rapid exact_stop", "4: 0 0 1 rapid exact_stop",
             "4: 0 0 -1 dwell dwell=2", "4: 0 0 5 exact_stop"}},
        ExpansionCase{"MotionWordCancelsTheCycle",
                      "G21 G90 G0 X0 Y0 Z5\nF100 G81 X1 Z-1 R1\nG1 X2\n",
                      {"1: 0 0 5 rapid", "2: 1 0 5 rapid exact_stop", "2: 1 0 1 rapid exact_stop",
                       "2: 1 0 -1 exact_stop", "2: 1 0 5 rapid exact_stop", "3: 2 0 5"}},
        ExpansionCase{"StopsDwellToolChangeExactStop",
                      kAt0 + "T2 M6 (10 MM END MILL)\nG1 X1 F100\nG4 P1.5\nG4 P0.5\nG1 X2\nM0\n"
                             "G61\nG1 X3\nG1 X4\nG64\nG1 X5\nG9 G1 X6\nG1 X7\nM1\n",
                      {"1: 0 0 10 rapid tool_change", "3: 1 0 10 dwell dwell=2",
                       "6: 2 0 10 program_stop", "9: 3 0 10 exact_stop", "10: 4 0 10 exact_stop",
                       "12: 5 0 10", "13: 6 0 10 exact_stop", "14: 7 0 10 program_stop"}},
        ExpansionCase{"WorkOffsetsG10L2L20AndG92",
                      "G10 L2 P1 X100 Y0 Z0\nG10 L2 P2 X150 Y10 Z0\nG21 G90 G54 G0 X0 Y0 Z10\n"
                      "G55 G0 X0 Y0\nG10 L20 P3 X0 Y0 Z0\nG56 G0 X1\nG54 G92 X0 Y0\n"
                      "G0 X1 Y1\nG92.1\nG0 X1 Y1\nG52 Z5\nG0 Z0\n",
                      {"3: 0 0 10 rapid", "4: 50 10 10 rapid", "6: 51 10 10 rapid",
                       "8: 52 11 10 rapid", "10: 1 1 10 rapid", "12: 1 1 5 rapid"}},
        ExpansionCase{"StartBeforeXyzIsKnown",
                      "G21 G90 G0 Z50\nG0 X10 Y20\nG1 Z0 F100\n",
                      {"1: 0 0 50 rapid from=3", "2: 10 20 50 rapid", "3: 10 20 0"}},
        ExpansionCase{"InchesAndExpressionsInEveryWord",
                      "#1=1\nG[20] G90 G0 X[#1] Y[#1*2] Z[#1+2]\nG[1] X#1 F[10*#1]\n",
                      {"2: 25.4 50.8 76.2 rapid", "3: 25.4 50.8 76.2"}}),
    [](const ::testing::TestParamInfo<ExpansionCase>& param) {
      return std::string(param.param.name);
    });

struct RefusalCase {
  const char* name;
  std::string program;
  absl::StatusCode code;
  const char* message;
};

void PrintTo(const RefusalCase& c, std::ostream* os) { *os << c.name; }

class GcodeRefusalTest : public ::testing::TestWithParam<RefusalCase> {};

TEST_P(GcodeRefusalTest, RefusesNamingLineAndWord) {
  const RefusalCase& c = GetParam();
  absl::StatusOr<Toolpath> toolpath = Parse(c.program);
  ASSERT_FALSE(toolpath.ok()) << absl::StrJoin(Moves(*toolpath), "\n");
  EXPECT_EQ(toolpath.status().code(), c.code) << toolpath.status();
  EXPECT_TRUE(absl::StrContains(toolpath.status().message(), c.message))
      << toolpath.status().message();
}

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;
constexpr auto kExhausted = absl::StatusCode::kResourceExhausted;

INSTANTIATE_TEST_SUITE_P(
    Refusals, GcodeRefusalTest,
    ::testing::Values(
        RefusalCase{"UnsetNumberedParameter", kAt0 + "G1 X#100 F100\n", kInvalid,
                    "part.ngc:2: parameter #100 is read before the program sets it"},
        RefusalCase{"UnsetNamedParameter", kAt0 + "G1 X#<depth> F100\n", kInvalid,
                    "part.ngc:2: parameter #<depth> is read before the program sets it"},
        RefusalCase{"MachineOffsetParameter", kAt0 + "G1 X#5221 F100\n", kInvalid,
                    "part.ngc:2: parameter #5221 is the machine's state (the G54 work offset)"},
        RefusalCase{"HomeParameter", kAt0 + "#1 = #5161\n", kInvalid,
                    "parameter #5161 is the machine's state (the G28/G30 home positions)"},
        RefusalCase{"WriteMachineParameter", kAt0 + "#5221 = 3\n", kInvalid,
                    "part.ngc:2: parameter #5221 is the machine's state"},
        RefusalCase{"DivisionByZero", kAt0 + "G1 X[1/0] F100\n", kInvalid,
                    "part.ngc:2: division by zero in 'X[1/0] F100'"},
        RefusalCase{"UnclosedBracket", kAt0 + "G1 X[1+2 F100\n", kInvalid, "']' expected"},
        RefusalCase{"UnknownFunction", kAt0 + "G1 X[FOO[1]] F100\n", kInvalid,
                    "unknown function or operator 'FOO'"},
        RefusalCase{"FanucMacroIf", kAt0 + "IF [#1 GT 2] GOTO 10\n", kInvalid,
                    "part.ngc:2: unsupported word: 'IF [#1 GT 2] GOTO 10' (Fanuc macro B"},
        RefusalCase{"UnclosedLoop", kAt0 + "o1 while [1]\nG1 X1\n", kInvalid,
                    "part.ngc:2: o1 while is never closed"},
        RefusalCase{"MismatchedEnd", kAt0 + "o1 repeat [2]\no2 endrepeat\n", kInvalid,
                    "part.ngc:3: 'o2 endrepeat' does not close an open repeat"},
        RefusalCase{"BreakOutsideLoop", kAt0 + "o1 break\n", kInvalid,
                    "part.ngc:2: 'o1 break' is not inside a loop with the label o1"},
        RefusalCase{"CallOfUndefinedSub", kAt0 + "o<nothing> call\n", kInvalid,
                    "part.ngc:2: call of o<nothing>, which the program does not define"},
        RefusalCase{"EndlessLoop", kAt0 + "o1 while [1]\n#1 = 1\no1 endwhile\n", kExhausted,
                    "blocks executed; the loop o1 while at line 2 does not end?"},
        RefusalCase{"EndlessRecursion", "o<r> sub\no<r> call\no<r> endsub\no<r> call\n", kExhausted,
                    "calls nested more than 64 deep (o<r> calls itself"},
        RefusalCase{"ErrorInsideACallNamesTheCall",
                    "o<s> sub\nG1 X#<undefined>\no<s> endsub\n" + kAt0 + "o<s> call\n", kInvalid,
                    "part.ngc:2: parameter #<undefined> is read before the program sets it in "
                    "'X#<undefined>' (in o<s>, called at line 5)"},
        RefusalCase{"M99InMain", kAt0 + "M99\n", kInvalid, "part.ngc:2: M99 in the main program"},
        RefusalCase{"M98ProgramNumberBeyondRange", kAt0 + "M98 P" + std::string(120, '4') + "\n",
                    kInvalid, "part.ngc:2: M98 needs P, the number of the O subprogram"},
        RefusalCase{"ToolNumberBeyondRange", kAt0 + "T[10 ** 300] M6\n", kInvalid,
                    "part.ngc:2: tool number must be a whole number in [0, 1e9]: 'T[10 ** 300]'"},
        RefusalCase{"M98WithoutProgram", kAt0 + "M98 P21000\n", kInvalid,
                    "M98 P21000 calls O21000, which the file does not hold"},
        RefusalCase{"CycleWithoutR", kAt0 + "F100 G81 X1 Z-1\n", kInvalid,
                    "part.ngc:2: canned cycle G81 needs R (the retract plane)"},
        RefusalCase{"PeckWithoutQ", kAt0 + "F100 G83 X1 Z-1 R1\n", kInvalid, "G83 needs Q"},
        RefusalCase{"PeckWithP", kAt0 + "F100 G83 X1 Z-1 R1 Q1 P1\n", kInvalid,
                    "word 'P1' in G83: LinuxCNC reads it as the peck clearance and Fanuc as a "
                    "dwell"},
        RefusalCase{"CycleBottomAboveR", kAt0 + "F100 G81 X1 Z2 R1\n", kInvalid,
                    "the hole bottom Z is above the retract plane R"},
        RefusalCase{"CycleRepeatZero", kAt0 + "F100 G81 X1 Z-1 R1 L0\n", kInvalid,
                    "canned cycle repeats L must be a whole number >= 1"},
        RefusalCase{"Tapping", kAt0 + "F100 G84 X1 Z-1 R1\n", kInvalid,
                    "'G84' (tapping needs a feed synchronized with the spindle"},
        RefusalCase{"FeedPerRevolution", kAt0 + "G95\n", kInvalid,
                    "'G95' (feed per revolution needs the spindle speed"},
        RefusalCase{"AxisWordsAfterG80", kAt0 + "G80 X1\n", kInvalid,
                    "part.ngc:2: axis words with G80 (canned cycle off)"},
        RefusalCase{"InverseTimeWithoutF", kAt0 + "G93 G1 X1 F2\nX2\n", kInvalid,
                    "part.ngc:3: a feed move in inverse time mode (G93) needs its own F"},
        RefusalCase{"FeedAgainAfterInverseTime", kAt0 + "G93 G1 X1 F2\nG94 G1 X2\n", kInvalid,
                    "part.ngc:3: a feed move after G94 with no F since G93"},
        RefusalCase{"DwellWithoutP", kAt0 + "G4\n", kInvalid, "G4 (dwell) needs P"},
        RefusalCase{"OffsetNeverSet", kAt0 + "G55 G0 X1\n", kInvalid,
                    "part.ngc:2: the program switches to G55 but never sets its X offset "
                    "relative to G54"},
        RefusalCase{"G92FromUnknownPosition", "G92 X0 Y0 Z0\nG0 X1 Y1 Z1\n", kInvalid,
                    "part.ngc:1: G92 sets the X coordinate of the current position, which is "
                    "not known here"},
        RefusalCase{"ChangingTheReferenceFrame", kAt0 + "G10 L2 P1 X5\n", kInvalid,
                    "G10 changes the offset of G54, the frame the poses are in"},
        RefusalCase{"ToolTable", kAt0 + "G10 L1 P1 R2\n", kInvalid,
                    "'G10 L1' (only G10 L2 and L20"},
        RefusalCase{"IncrementalFromUnknown", "G91 G0 X10\n", kInvalid,
                    "part.ngc:1: incremental move (G91) of X from an unknown position"},
        RefusalCase{"RotaryWordsUndeclared", kAt0 + "G1 X1 A10 F100\n", kInvalid,
                    "part.ngc:2: 'A10': the program does not say what its A B C words are; "
                    "declare the machine's rotary axes (--rotary-axes"},
        RefusalCase{"UnknownDirective", "(cellpath: abc=machine)\n" + kAt0, kInvalid,
                    "part.ngc:1: unknown cellpath directive"},
        RefusalCase{"Kinstype2", kAt0 + "M430\n", kInvalid,
                    "'M430' (LinuxCNC switchkins kinstype 2"},
        RefusalCase{"UnknownG", kAt0 + "G12.3\n", kInvalid,
                    "part.ngc:2: unsupported word: 'G12.3'"},
        RefusalCase{"UnknownLetter", kAt0 + "G1 X1 U5\n", kInvalid,
                    "part.ngc:2: unsupported word: 'U5'"},
        RefusalCase{"TrailingBlock", kAt0 + "M30\nG1 X5\n", kInvalid,
                    "part.ngc:3: block after the end of the program (M2/M30 on line 2)"}),
    [](const ::testing::TestParamInfo<RefusalCase>& param) {
      return std::string(param.param.name);
    });

TEST(GcodeInterpreterTest, InverseTimeFeedIsLengthOverTimeAndRotationOverTime) {
  ToolpathReadOptions options;
  options.abc_angles = true;
  // F2: each move takes 0.5 min = 30 s.
  absl::StatusOr<Toolpath> toolpath =
      Parse(kAt0 + "G93 G1 X30 F2\nG1 A15 F2\nG1 X60 A45 F1\nG94 G1 X61 F600\n", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 5u);
  const std::vector<Waypoint>& w = toolpath->waypoints;
  EXPECT_NEAR(*w[1].feed, 0.030 / 30, 1e-15);
  EXPECT_FALSE(w[1].angular_feed.has_value());
  EXPECT_FALSE(w[2].feed.has_value());  // a pure rotation: its angle over its time
  EXPECT_NEAR(*w[2].angular_feed, 15 * kDegree / 30, 1e-12);
  EXPECT_NEAR(*w[3].feed, 0.030 / 60, 1e-15);
  EXPECT_NEAR(*w[3].angular_feed, 30 * kDegree / 60, 1e-12);
  EXPECT_NEAR(*w[4].feed, 0.010, 1e-15);  // back to mm/min
  EXPECT_FALSE(w[4].angular_feed.has_value());
}

TEST(GcodeInterpreterTest, NotesNameToolsCodesAndTolerances) {
  std::string program = kAt0 + "G64 P0.05 Q0.01\nT3 M6 (6MM DRILL)\nM3 S1000\n";
  for (int i = 0; i < 1000; ++i) absl::StrAppend(&program, "M8\nG1 X", i % 7, " F100\n");
  absl::StrAppend(&program, "G64 P0.02\nM100\nM428\nG1 Y1\nG4 P1500\nM2\n");
  absl::StatusOr<Toolpath> toolpath = Parse(program);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_TRUE(toolpath->tolerance.has_value());
  EXPECT_NEAR(*toolpath->tolerance, 0.02e-3, 1e-15);  // the smallest P
  std::vector<std::string> notes;
  for (const ToolpathNote& note : toolpath->notes) {
    notes.push_back(absl::StrCat(note.warning ? "W " : "I ", note.source_line, " ", note.message));
  }
  const std::string all = absl::StrJoin(notes, "\n");
  EXPECT_TRUE(absl::StrContains(all, "I 3 tool change (M6) at line 3 to tool T3 (6MM DRILL)"))
      << all;
  EXPECT_TRUE(absl::StrContains(all, "M8 (coolant) 1000 times, first at line 5")) << all;
  EXPECT_TRUE(absl::StrContains(all, "W 2006 M100 (a user M-code")) << all;
  EXPECT_TRUE(absl::StrContains(all, "M428 (LinuxCNC switchkins kinstype 0")) << all;
  EXPECT_TRUE(absl::StrContains(all, "W 2005 G64 P changes along the program")) << all;
  EXPECT_TRUE(absl::StrContains(all, "G64 Q (LinuxCNC's naive CAM detector) at line 2")) << all;
  EXPECT_TRUE(absl::StrContains(all, "G4 P1500 at line 2009 is read as 1500 s")) << all;
  EXPECT_LE(notes.size(), 10u);  // one note per code, not one per block
  for (std::size_t i = 1; i < toolpath->notes.size(); ++i) {
    EXPECT_LE(toolpath->notes[i - 1].waypoint, toolpath->notes[i].waypoint);
  }
}

TEST(GcodeInterpreterTest, AbcAnglesByDirectiveOrOption) {
  const std::string program = kAt0 + "G1 X1 B30 F100\n";
  absl::StatusOr<Toolpath> directive = Parse("(cellpath: abc=angles)\n" + program);
  ASSERT_TRUE(directive.ok()) << directive.status();
  EXPECT_NEAR(directive->waypoints[1].R(0, 2), std::sin(30 * kDegree), 1e-12);
  ToolpathReadOptions options;
  options.abc_angles = true;
  absl::StatusOr<Toolpath> option = Parse(program, options);
  ASSERT_TRUE(option.ok()) << option.status();
  EXPECT_NEAR(option->waypoints[1].R(0, 2), std::sin(30 * kDegree), 1e-12);
  options.machine = MachineKinematics{{{'B', RotaryAxisCarrier::kTable, Vector3::UnitY()}}};
  EXPECT_FALSE(Parse(program, options).ok());  // both: an error
}

TEST(GcodeInterpreterTest, MachineWithToolAxesIntoThePartIsWarned) {
  ToolpathReadOptions options;
  // A head axis turning the spindle by 150°: the tool axis points down into the part.
  options.machine = MachineKinematics{{{'A', RotaryAxisCarrier::kHead, Vector3::UnitX()}}};
  absl::StatusOr<Toolpath> toolpath =
      Parse("G43.4 H1\nG0 X0 Y0 Z10 A150\nG1 X1 F100\nG1 X2\n", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_FALSE(toolpath->notes.empty());
  EXPECT_TRUE(absl::StrContains(toolpath->notes[0].message,
                                "3 of 3 waypoints have the tool axis pointing into the part"));
  EXPECT_TRUE(toolpath->notes[0].warning);
  // M429 switches tool centre point control on as G43.4 does; M428 off.
  EXPECT_TRUE(Parse("M429\nG0 X0 Y0 Z10 A10\n", options).ok());
  EXPECT_FALSE(Parse("M429\nM428\nG0 X0 Y0 Z10 A10\n", options).ok());
}

// A caller's lower limits hold for each way of making waypoints and running blocks, and are
// named in the refusal.
TEST(GcodeInterpreterTest, LowerWorkLimitsAreHeldAndNamed) {
  ToolpathReadOptions options;
  options.max_waypoints = 50;
  const std::string loop = kAt0 + "o1 repeat [100]\nG1 X1 F100\nG1 X2\no1 endrepeat\n";
  const std::string arc = kAt0 + "F100 G2 X0 Y0 I10 J0\n";  // a full circle at 0.01 µm
  const std::string cycle = kAt0 + "F100 G83 X1 Z-50 R1 Q0.1\n";
  for (const std::string& program : {loop, arc, cycle}) {
    absl::StatusOr<Toolpath> toolpath = Parse(program, options);
    ASSERT_FALSE(toolpath.ok()) << program;
    EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), "limit of 50 waypoints"))
        << toolpath.status().message();
    ASSERT_TRUE(Parse(program).ok()) << program;  // the reader's own limits
  }
  ToolpathReadOptions at_limit;
  at_limit.max_waypoints = Parse(loop)->waypoints.size();
  EXPECT_TRUE(Parse(loop, at_limit).ok());
  --at_limit.max_waypoints;
  EXPECT_FALSE(Parse(loop, at_limit).ok());

  ToolpathReadOptions blocks;
  blocks.max_gcode_blocks = 1000;
  const std::string counted = kAt0 + "#1 = 0\no1 while [#1 LT 2000]\n#1 = [#1 + 1]\no1 endwhile\n";
  absl::StatusOr<Toolpath> toolpath = Parse(counted, blocks);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_TRUE(absl::StrContains(toolpath.status().message(),
                                "more than the limit of 1000 blocks executed; the loop o1 while "
                                "at line 3 does not end?"))
      << toolpath.status().message();
  EXPECT_TRUE(Parse(counted).ok());
}

TEST(GcodeInterpreterTest, EndlessLoopStopsOnInterrupt) {
  std::atomic<bool> cancelled{true};
  Interrupt interrupt(Interrupt::Clock::time_point::max(), &cancelled);
  ToolpathReadOptions options;
  options.interrupt = &interrupt;
  absl::StatusOr<Toolpath> toolpath = Parse(kAt0 + "o1 while [1]\no1 endwhile\n", options);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kCancelled);
}

// Issue 12's acceptance: loops, a subroutine, parameters, a canned cycle, G93, G4, M6, G64 P.
TEST(GcodeInterpreterTest, AProgramUsingEverythingMatchesItsHandExpansion) {
  const std::string program =
      "%\n"                                      // 1
      "(cellpath: abc=angles)\n"                 // 2
      "o<slot> sub\n"                            // 3
      "G1 X[#1 + #2] F#<_feed>\n"                // 4
      "G1 Y#3\n"                                 // 5
      "o<slot> endsub\n"                         // 6
      "G21 G90 G17 G64 P0.05\n"                  // 7
      "T1 M6 (8MM END MILL)\n"                   // 8
      "#<_feed> = 600\n"                         // 9
      "G0 X0 Y0 Z5\n"                            // 10
      "#10 = 0\n"                                // 11
      "o100 while [#10 LT 2]\n"                  // 12
      "o<slot> call [#10 * 10] [5] [#10 + 1]\n"  // 13
      "#10 = [#10 + 1]\n"                        // 14
      "o100 endwhile\n"                          // 15
      "G4 P0.5\n"                                // 16
      "G98 G81 X30 Y0 Z-2 R1\n"                  // 17
      "G80\n"                                    // 18
      "G93 G1 X40 A10 F6\n"                      // 19
      "G94 F300\n"                               // 20
      "o101 repeat [2]\n"                        // 21
      "G91 G1 Z-1\n"                             // 22
      "o101 endrepeat\n"                         // 23
      "G90 M30\n"                                // 24
      "%\n";
  absl::StatusOr<Toolpath> toolpath = Parse(program);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<std::string> expected = {
      "10: 0 0 5 rapid",  // M6 before the first move: a note only
      "4: 5 0 5",
      "5: 5 1 5",  // call 1: X = 0 + 5, Y = 1
      "4: 15 1 5",
      "5: 15 2 5 dwell dwell=0.5",  // call 2, then the dwell where the tool is
      "17: 30 0 5 rapid exact_stop",
      "17: 30 0 1 rapid exact_stop",
      "17: 30 0 -2 exact_stop",
      "17: 30 0 5 rapid exact_stop",
      "19: 40 0 5",  // G93: 10 mm and 10° in 1/6 min
      "22: 40 0 4",
      "22: 40 0 3"};
  EXPECT_EQ(absl::StrJoin(Moves(*toolpath), "\n"), absl::StrJoin(expected, "\n"));
  ASSERT_EQ(toolpath->waypoints.size(), expected.size());
  const std::vector<Waypoint>& w = toolpath->waypoints;
  EXPECT_NEAR(*w[1].feed, 0.010, 1e-15);  // 600 mm/min
  EXPECT_NEAR(*w[9].feed, 0.010 / 10, 1e-15);
  EXPECT_NEAR(*w[9].angular_feed, 10 * kDegree / 10, 1e-12);
  EXPECT_NEAR(*w[10].feed, 0.005, 1e-15);
  EXPECT_NEAR(*toolpath->tolerance, 0.05e-3, 1e-15);
  bool tool_note = false;
  for (const ToolpathNote& note : toolpath->notes) {
    tool_note = tool_note || absl::StrContains(note.message, "to tool T1 (8MM END MILL)");
  }
  EXPECT_TRUE(tool_note);
}

}  // namespace
}  // namespace cellpath::core
