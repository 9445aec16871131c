#include "core/toolpath/gcode_program.h"

#include <map>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/toolpath/gcode.h"
#include "core/toolpath/gcode_expression.h"
#include "core/toolpath/gcode_interpreter.h"
#include "core/toolpath/gcode_lexer.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core::gcode {
namespace {

using internal::Quote;

// Lines of a text with their offsets: LF or CRLF ends, a UTF-8 byte order mark skipped.
class Cursor {
 public:
  explicit Cursor(absl::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") position_ = 3;
  }
  bool Next(absl::string_view* line) {
    if (position_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', position_);
    const std::size_t stop = end == absl::string_view::npos ? text_.size() : end;
    *line = text_.substr(position_, stop - position_);
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    begin_ = position_;
    position_ = end == absl::string_view::npos ? text_.size() : end + 1;
    ++line_number_;
    return true;
  }
  void Seek(std::size_t position, int line_before) {
    position_ = position;
    line_number_ = line_before;
  }
  std::size_t position() const { return position_; }
  std::size_t begin() const { return begin_; }
  int line_number() const { return line_number_; }

 private:
  absl::string_view text_;
  std::size_t position_ = 0;
  std::size_t begin_ = 0;
  int line_number_ = 0;
};

struct OLine {
  int line = 0;
  std::size_t begin = 0;  // offset of the line
  std::size_t next = 0;   // offset of the next line
  OWord word;
  bool closes_do = false;  // a `while` that ends a `do`
  int partner = -1;        // sub→endsub, loop head→end, end→head, branch→next branch
  int end = -1;            // if/elseif/else: the endif
  int loop = -1;           // break/continue: the loop's head
};

struct Loop {
  int head = 0;  // OLine index
  long long remaining = 0;
};

struct Frame {
  std::size_t return_position = 0;
  int return_line = 0;
  int call_line = 0;
  std::string name;
  bool fanuc = false;
  int head = -1;  // OLine of the sub / program number
  long long repeats = 1;
  std::vector<Loop> loops;
  std::string context;
};

class Program {
 public:
  Program(absl::string_view text, const std::string& source, const ToolpathReadOptions& options)
      : text_(text),
        source_(source),
        poller_(options.interrupt, 256),
        max_blocks_(std::min(options.max_gcode_blocks, kMaxGcodeBlocks)),
        interpreter_(source, options) {}

  absl::StatusOr<Toolpath> Run() {
    if (absl::Status s = interpreter_.Begin(); !s.ok()) return s;
    if (absl::Status s = internal::CheckTextSize(text_, source_, kMaxGcodeBytes); !s.ok()) {
      return s;
    }
    if (absl::Status s = Scan(); !s.ok()) return s;
    parameters_.machine = [this](int number) { return interpreter_.Machine(number); };
    frames_.emplace_back();
    if (absl::Status s = Execute(); !s.ok()) return s;
    return interpreter_.Finish();
  }

 private:
  absl::Status ErrorAt(int line, absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(source_, ":", line, ": ", message));
  }
  absl::Status Error(absl::string_view message) const {
    return absl::InvalidArgumentError(
        absl::StrCat(source_, ":", cursor_.line_number(), ": ", message, frames_.back().context));
  }

  std::string Label(const OLine& o) const {
    return o.word.label.empty() ? "O" : absl::StrCat("o", o.word.label);
  }

  // The O-word structure, the tape's end and the line limits, before anything runs.
  absl::Status Scan() {
    Cursor cursor(text_);
    absl::string_view line;
    std::vector<int> stack;
    bool seen_block = false;
    bool opened = false;
    end_ = text_.size();
    while (cursor.Next(&line)) {
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      if (absl::Status s = internal::CheckLine(source_, cursor.line_number(), line, kMaxGcodeLines,
                                               kMaxGcodeLineBytes);
          !s.ok()) {
        return s;
      }
      const absl::string_view trimmed = internal::Trim(line);
      if (!trimmed.empty() && trimmed.front() == '%') {
        if (!opened && !seen_block) {
          opened = true;
          continue;
        }
        end_ = cursor.begin();
        break;
      }
      if (!seen_block && HasWords(line)) seen_block = true;
      OWord word;
      std::string error;
      if (!ScanOWord(line, &word, &error)) return ErrorAt(cursor.line_number(), error);
      if (!word.present) continue;
      const int index = static_cast<int>(olines_.size());
      OLine& o = olines_.emplace_back();
      o.line = cursor.line_number();
      o.begin = cursor.begin();
      o.next = cursor.position();
      o.word = word;
      const auto mismatch = [&](const char* expected) {
        return ErrorAt(o.line, absl::StrCat(Quote(internal::Trim(line)), " does not close an open ",
                                            expected, " with the same label"));
      };
      const auto top_is = [&](OKeyword keyword) {
        return !stack.empty() && olines_[stack.back()].word.keyword == keyword &&
               olines_[stack.back()].word.label == o.word.label;
      };
      switch (word.keyword) {
        case OKeyword::kNone:
          if (!word.label.empty()) {
            if (!stack.empty()) {
              return ErrorAt(o.line, absl::StrCat("program number O", word.label, " inside ",
                                                  Label(olines_[stack.back()]), " (line ",
                                                  olines_[stack.back()].line, ")"));
            }
            programs_.emplace(word.label, index);
          }
          break;
        case OKeyword::kSub:
          if (!stack.empty()) {
            return ErrorAt(o.line, absl::StrCat("subroutine ", Label(o), " defined inside ",
                                                Label(olines_[stack.back()]), " (line ",
                                                olines_[stack.back()].line, ")"));
          }
          if (subs_.count(word.label)) {
            return ErrorAt(o.line, absl::StrCat("subroutine ", Label(o), " is defined twice (line ",
                                                olines_[subs_[word.label]].line, ")"));
          }
          subs_[word.label] = index;
          stack.push_back(index);
          break;
        case OKeyword::kDo:
        case OKeyword::kRepeat:
        case OKeyword::kIf:
          stack.push_back(index);
          break;
        case OKeyword::kWhile:
          if (top_is(OKeyword::kDo)) {
            o.closes_do = true;
            o.partner = stack.back();
            olines_[stack.back()].partner = index;
            stack.pop_back();
          } else {
            stack.push_back(index);
          }
          break;
        case OKeyword::kEndsub:
        case OKeyword::kEndwhile:
        case OKeyword::kEndrepeat: {
          const OKeyword head = word.keyword == OKeyword::kEndsub     ? OKeyword::kSub
                                : word.keyword == OKeyword::kEndwhile ? OKeyword::kWhile
                                                                      : OKeyword::kRepeat;
          if (!top_is(head)) return mismatch(OKeywordName(head));
          o.partner = stack.back();
          olines_[stack.back()].partner = index;
          stack.pop_back();
          break;
        }
        case OKeyword::kElseif:
        case OKeyword::kElse:
        case OKeyword::kEndif: {
          // The open if (its branches are chained through partner).
          if (!top_is(OKeyword::kIf)) return mismatch("if");
          int branch = stack.back();
          while (olines_[branch].partner >= 0) branch = olines_[branch].partner;
          if (olines_[branch].word.keyword == OKeyword::kElse && word.keyword != OKeyword::kEndif) {
            return ErrorAt(o.line, absl::StrCat(Quote(internal::Trim(line)), " after ", Label(o),
                                                " else (line ", olines_[branch].line, ")"));
          }
          olines_[branch].partner = index;
          if (word.keyword == OKeyword::kEndif) {
            for (int b = stack.back(); b != index; b = olines_[b].partner) olines_[b].end = index;
            stack.pop_back();
          }
          break;
        }
        case OKeyword::kBreak:
        case OKeyword::kContinue: {
          for (auto it = stack.rbegin(); it != stack.rend(); ++it) {
            const OLine& head = olines_[*it];
            const OKeyword k = head.word.keyword;
            if ((k == OKeyword::kDo || k == OKeyword::kWhile || k == OKeyword::kRepeat) &&
                head.word.label == word.label) {
              o.loop = *it;
              break;
            }
          }
          if (o.loop < 0) {
            return ErrorAt(o.line, absl::StrCat(Quote(internal::Trim(line)),
                                                " is not inside a loop with the label ", Label(o)));
          }
          break;
        }
        case OKeyword::kReturn: {
          bool inside = false;
          for (int i : stack) {
            inside = inside || (olines_[i].word.keyword == OKeyword::kSub &&
                                olines_[i].word.label == word.label);
          }
          if (!inside) {
            return ErrorAt(o.line, absl::StrCat(Quote(internal::Trim(line)),
                                                " is not inside the subroutine ", Label(o)));
          }
          break;
        }
        case OKeyword::kCall:
          break;
      }
    }
    if (!stack.empty()) {
      const OLine& open = olines_[stack.back()];
      return ErrorAt(open.line, absl::StrCat(Label(open), " ", OKeywordName(open.word.keyword),
                                             " is never closed"));
    }
    if (opened) start_ = 0;
    return absl::OkStatus();
  }

  void Jump(int index, bool after) {
    const OLine& o = olines_[index];
    if (after) {
      cursor_.Seek(o.next, o.line);
    } else {
      cursor_.Seek(o.begin, o.line - 1);
    }
  }

  int IndexAt(std::size_t begin) const {
    // The O-lines are sorted by offset.
    std::size_t lo = 0, hi = olines_.size();
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (olines_[mid].begin < begin) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    return lo < olines_.size() && olines_[lo].begin == begin ? static_cast<int>(lo) : -1;
  }

  absl::Status Condition(const OLine& o, absl::string_view line, double* value) {
    std::vector<double> values;
    std::string error;
    if (!EvaluateArguments(line, o.word.rest, parameters_, &values, &error)) return Error(error);
    if (values.size() != 1) {
      return Error(absl::StrCat(Label(o), " ", OKeywordName(o.word.keyword),
                                " needs one value in brackets: ", Quote(internal::Trim(line))));
    }
    *value = values[0];
    return absl::OkStatus();
  }

  absl::Status Call(int head, const std::string& name, bool fanuc, long long repeats,
                    const std::vector<double>& arguments) {
    if (frames_.size() > kMaxGcodeCallDepth) {
      return absl::ResourceExhaustedError(
          absl::StrCat(source_, ":", cursor_.line_number(), ": calls nested more than ",
                       kMaxGcodeCallDepth, " deep (", name, " calls itself without end?)"));
    }
    Frame frame;
    frame.return_position = cursor_.position();
    frame.return_line = cursor_.line_number();
    frame.call_line = cursor_.line_number();
    frame.name = name;
    frame.fanuc = fanuc;
    frame.head = head;
    frame.repeats = repeats;
    frame.context = absl::StrCat(" (in ", name, ", called at line ", frame.call_line, ")");
    parameters_.PushFrame(arguments);
    frames_.push_back(std::move(frame));
    Jump(head, true);
    return absl::OkStatus();
  }

  void Return() {
    const Frame& frame = frames_.back();
    cursor_.Seek(frame.return_position, frame.return_line);
    parameters_.PopFrame();
    frames_.pop_back();
  }

  absl::Status RunOWord(int index, absl::string_view line) {
    const OLine& o = olines_[index];
    Frame& frame = frames_.back();
    double value = 0;
    switch (o.word.keyword) {
      case OKeyword::kNone:
        return absl::OkStatus();  // a program number: nothing to do
      case OKeyword::kSub:
        Jump(o.partner, true);  // a definition: skipped where it stands
        return absl::OkStatus();
      case OKeyword::kEndsub:
      case OKeyword::kReturn: {
        if (frames_.size() == 1 || frame.fanuc || olines_[frame.head].word.label != o.word.label) {
          return Error(absl::StrCat(Quote(internal::Trim(line)), " outside a call of ", Label(o)));
        }
        std::vector<double> values;
        std::string error;
        if (!EvaluateArguments(line, o.word.rest, parameters_, &values, &error))
          return Error(error);
        Return();
        if (!values.empty()) parameters_.SetNamed("_value", values[0]);
        return absl::OkStatus();
      }
      case OKeyword::kCall: {
        auto it = subs_.find(o.word.label);
        if (it == subs_.end()) {
          return Error(absl::StrCat("call of ", Label(o), ", which the program does not define (o",
                                    o.word.label, " sub … endsub)"));
        }
        std::vector<double> arguments;
        std::string error;
        if (!EvaluateArguments(line, o.word.rest, parameters_, &arguments, &error)) {
          return Error(error);
        }
        return Call(it->second, Label(o), false, 1, arguments);
      }
      case OKeyword::kDo:
        if (frame.loops.empty() || frame.loops.back().head != index) {
          frame.loops.push_back({index, 0});
        }
        return absl::OkStatus();
      case OKeyword::kWhile:
        if (absl::Status s = Condition(o, line, &value); !s.ok()) return s;
        if (o.closes_do) {
          if (value != 0) {
            Jump(o.partner, true);
          } else if (!frame.loops.empty()) {
            frame.loops.pop_back();
          }
          return absl::OkStatus();
        }
        if (frame.loops.empty() || frame.loops.back().head != index) {
          frame.loops.push_back({index, 0});
        }
        if (value == 0) {
          frame.loops.pop_back();
          Jump(o.partner, true);
        }
        return absl::OkStatus();
      case OKeyword::kEndwhile:
        Jump(o.partner, false);
        return absl::OkStatus();
      case OKeyword::kRepeat: {
        if (absl::Status s = Condition(o, line, &value); !s.ok()) return s;
        if (value != std::floor(value) || value < 0 || value > 1e12) {
          return Error(absl::StrCat(Label(o), " repeat needs a whole number >= 0, got ", value));
        }
        if (value == 0) {
          Jump(o.partner, true);
        } else {
          frame.loops.push_back({index, static_cast<long long>(value)});
        }
        return absl::OkStatus();
      }
      case OKeyword::kEndrepeat:
        if (frame.loops.empty() || frame.loops.back().head != o.partner) {
          return Error(absl::StrCat(Quote(internal::Trim(line)), " reached without its repeat"));
        }
        if (--frame.loops.back().remaining > 0) {
          Jump(o.partner, true);
        } else {
          frame.loops.pop_back();
        }
        return absl::OkStatus();
      case OKeyword::kIf:
      case OKeyword::kElseif:
      case OKeyword::kElse: {
        if (o.word.keyword != OKeyword::kIf && pending_branch_ != index) {
          Jump(o.end, true);  // the branch before ran: skip to endif
          return absl::OkStatus();
        }
        pending_branch_ = -1;
        if (o.word.keyword == OKeyword::kElse) return absl::OkStatus();
        if (absl::Status s = Condition(o, line, &value); !s.ok()) return s;
        if (value == 0) {
          pending_branch_ = o.partner;
          Jump(o.partner, false);
        }
        return absl::OkStatus();
      }
      case OKeyword::kEndif:
        pending_branch_ = -1;
        return absl::OkStatus();
      case OKeyword::kBreak:
      case OKeyword::kContinue: {
        const int head = o.loop;
        while (!frame.loops.empty() && frame.loops.back().head != head) frame.loops.pop_back();
        if (frame.loops.empty()) {
          return Error(absl::StrCat(Quote(internal::Trim(line)), " reached outside its loop"));
        }
        const OLine& loop = olines_[head];
        if (o.word.keyword == OKeyword::kBreak) {
          frame.loops.pop_back();
          Jump(loop.partner, true);
        } else if (loop.word.keyword == OKeyword::kDo) {
          Jump(loop.partner, false);  // the closing while
        } else if (loop.word.keyword == OKeyword::kWhile) {
          Jump(head, false);
        } else {
          Jump(loop.partner, false);  // endrepeat counts the turn
        }
        return absl::OkStatus();
      }
    }
    return absl::OkStatus();
  }

  absl::Status CheckAfterEnd(int end_line) {
    absl::string_view line;
    while (cursor_.position() < end_ && cursor_.Next(&line)) {
      if (!HasWords(line)) continue;
      const int index = IndexAt(cursor_.begin());
      if (index >= 0 && olines_[index].word.keyword == OKeyword::kSub) {
        Jump(olines_[index].partner, true);
        continue;
      }
      if (index >= 0 && olines_[index].word.keyword == OKeyword::kNone) {
        // A Fanuc subprogram: up to the next O-line that is not inside it.
        int next = index + 1;
        while (next < static_cast<int>(olines_.size()) &&
               olines_[next].word.keyword != OKeyword::kNone &&
               olines_[next].word.keyword != OKeyword::kSub) {
          ++next;
        }
        if (next < static_cast<int>(olines_.size())) {
          Jump(next, false);
        } else {
          cursor_.Seek(end_, cursor_.line_number());
        }
        continue;
      }
      return ErrorAt(cursor_.line_number(),
                     absl::StrCat("block after the end of the program (M2/M30 on line ", end_line,
                                  "): ", Quote(internal::Trim(line))));
    }
    return absl::OkStatus();
  }

  absl::Status Execute() {
    cursor_ = Cursor(text_);
    absl::string_view line;
    Block block;
    BlockResult result;
    std::uint64_t blocks = 0;
    bool opened = false;
    while (cursor_.position() < end_ && cursor_.Next(&line)) {
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      std::string error;
      if (!LexBlock(line, parameters_, &block, &error)) return Error(error);
      if (block.tape_mark) {
        opened = true;  // the opening '%' (the scan found where the tape ends)
        continue;
      }
      if (block.empty()) {
        if (block.comments.empty()) continue;
        interpreter_.SetLine(cursor_.line_number(), frames_.back().context);
        if (absl::Status s = interpreter_.Execute(block, &result); !s.ok()) return s;  // directives
        continue;
      }
      if (++blocks > max_blocks_) {
        const Frame& frame = frames_.back();
        std::string where;
        if (!frame.loops.empty()) {
          const OLine& loop = olines_[frame.loops.back().head];
          where = absl::StrCat("; the loop ", Label(loop), " ", OKeywordName(loop.word.keyword),
                               " at line ", loop.line, " does not end?");
        } else if (frames_.size() > 1) {
          where = absl::StrCat("; the calls of ", frame.name, " from line ", frame.call_line,
                               " do not end?");
        }
        return absl::ResourceExhaustedError(absl::StrCat(source_, ":", cursor_.line_number(),
                                                         ": more than the limit of ", max_blocks_,
                                                         " blocks executed", where));
      }
      for (const Assignment& a : block.assignments) {
        if (a.number > 0) {
          if (!parameters_.Set(a.number, a.value, &error)) return Error(error);
        } else {
          parameters_.SetNamed(a.name, a.value);
        }
      }
      if (block.oword.present) {
        if (!block.words.empty() || !block.assignments.empty()) {
          return Error(absl::StrCat("words beside an O-word: ", Quote(internal::Trim(line))));
        }
        const int index = IndexAt(cursor_.begin());
        if (index < 0) return Error("internal: an O-word the scan did not see");
        if (block.oword.keyword == OKeyword::kNone) {
          interpreter_.SetLine(cursor_.line_number(), frames_.back().context);
          if (absl::Status s = interpreter_.Execute(block, &result); !s.ok()) return s;
        }
        if (absl::Status s = RunOWord(index, line); !s.ok()) return s;
        continue;
      }
      interpreter_.SetLine(cursor_.line_number(), frames_.back().context);
      if (absl::Status s = interpreter_.Execute(block, &result); !s.ok()) return s;
      if (result.end) return CheckAfterEnd(cursor_.line_number());
      if (result.call) {
        auto it = programs_.find(std::to_string(result.program));
        if (it == programs_.end()) {
          return Error(absl::StrCat(
              "M98 P", result.program, " calls O", result.program,
              ", which the file does not hold (a P that packs the repeat count into its first "
              "digits is not read: give the count as L)"));
        }
        if (result.repeats == 0) continue;
        if (absl::Status s =
                Call(it->second, absl::StrCat("O", result.program), true, result.repeats, {});
            !s.ok()) {
          return s;
        }
        continue;
      }
      if (result.ret) {
        Frame& frame = frames_.back();
        if (frames_.size() == 1) {
          return Error(
              "M99 in the main program (a Fanuc control restarts the program from its start, "
              "without end)");
        }
        if (!frame.fanuc) {
          return Error(
              absl::StrCat("M99 inside ", frame.name, " (end it with ", frame.name, " endsub)"));
        }
        if (--frame.repeats > 0) {
          frame.loops.clear();
          Jump(frame.head, true);
        } else {
          Return();
        }
      }
    }
    (void)opened;
    if (frames_.size() > 1) {
      return Error(absl::StrCat("the program ends inside ", frames_.back().name,
                                " (called at line ", frames_.back().call_line, "), before its ",
                                frames_.back().fanuc ? "M99" : "endsub"));
    }
    return absl::OkStatus();
  }

  absl::string_view text_;
  const std::string& source_;
  InterruptPoller poller_;
  std::uint64_t max_blocks_;  // options.max_gcode_blocks, at most kMaxGcodeBlocks
  Interpreter interpreter_;
  Parameters parameters_;
  std::vector<OLine> olines_;
  std::map<std::string, int> subs_;
  std::map<std::string, int> programs_;
  std::vector<Frame> frames_;
  std::size_t end_ = 0;
  std::size_t start_ = 0;
  Cursor cursor_{absl::string_view()};
  int pending_branch_ = -1;
};

}  // namespace

absl::StatusOr<Toolpath> RunProgram(absl::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options) {
  return Program(text, source, options).Run();
}

}  // namespace cellpath::core::gcode
