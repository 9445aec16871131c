#pragma once
// G-code blocks: words, parameter assignments, comments and O-words of one line; a step of
// the G-code reader (gcode.h documents the language). Not public API.

#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include "core/toolpath/gcode_expression.h"

namespace cellpath::core::gcode {

/// A word of a block: its letter (upper case), its text as written (for messages) and its
/// value (expressions and parameters evaluated with the values before the block's
/// assignments, as RS274NGC reads a block).
struct Word {
  char letter = 0;
  absl::string_view text;
  double value = 0;
  bool literal = true;     ///< written as a number (not an expression or a parameter)
  bool has_point = false;  ///< the number was written with a decimal point
};

/// `#n = value` or `#<name> = value` (applied after the block's words are read).
struct Assignment {
  int number = 0;    ///< > 0: a numbered parameter
  std::string name;  ///< else: a named one (lower case)
  double value = 0;
  absl::string_view text;
};

enum class OKeyword {
  kNone,  ///< a program number or name (`O1000`, NX's `Omnf01`): a Fanuc subprogram's start
  kSub,
  kEndsub,
  kCall,
  kReturn,
  kDo,
  kWhile,
  kEndwhile,
  kIf,
  kElseif,
  kElse,
  kEndif,
  kRepeat,
  kEndrepeat,
  kBreak,
  kContinue,
};

const char* OKeywordName(OKeyword keyword);

/// An O-word line: `o100 while [...]`, `o<name> call [1] [2]`.
struct OWord {
  bool present = false;
  std::string label;  ///< "100" or "<name>" (lower case, blanks removed); "" for a name O-word
  OKeyword keyword = OKeyword::kNone;
  std::size_t rest = 0;  ///< offset in the line after the keyword (its arguments)
};

struct Block {
  bool tape_mark = false;  ///< a '%' line
  std::vector<Word> words;
  std::vector<Assignment> assignments;
  std::vector<absl::string_view> comments;  ///< texts inside ( ) and after ';'
  OWord oword;
  void Clear();
  bool empty() const {
    return !tape_mark && words.empty() && assignments.empty() && !oword.present;
  }
};

/// Reads the O-word at the start of `line` (after blanks, '/', an N number), if any: the
/// structure of a program is known before it runs. Returns false with `error` set when the
/// O-word is malformed.
bool ScanOWord(absl::string_view line, OWord* oword, std::string* error);

/// Splits one line into a block, evaluating its values with `parameters`. Returns false with
/// a message (without file and line) on a malformed block.
bool LexBlock(absl::string_view line, const Parameters& parameters, Block* block,
              std::string* error);

/// Evaluates the arguments of an O-word (after its keyword): bracketed values up to the end of
/// the line or a comment.
bool EvaluateArguments(absl::string_view line, std::size_t rest, const Parameters& parameters,
                       std::vector<double>* values, std::string* error);

/// True when a line holds anything but blanks, comments and a block-delete slash.
bool HasWords(absl::string_view line);

}  // namespace cellpath::core::gcode
