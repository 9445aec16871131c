#include "core/toolpath/gcode_lexer.h"

#include <charconv>
#include <cmath>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core::gcode {
namespace {

using internal::Quote;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }
bool IsDigit(char c) { return absl::ascii_isdigit(static_cast<unsigned char>(c)); }
bool IsAlpha(char c) { return absl::ascii_isalpha(static_cast<unsigned char>(c)); }

// Words of Fanuc macro B control flow, refused with a reason (their letters would otherwise
// read as other words).
bool StartsWithKeyword(absl::string_view s, std::size_t i, absl::string_view word) {
  if (i + word.size() > s.size()) return false;
  for (std::size_t k = 0; k < word.size(); ++k) {
    if (absl::ascii_toupper(static_cast<unsigned char>(s[i + k])) != word[k]) return false;
  }
  return true;
}

bool IsFunctionAt(absl::string_view s, std::size_t i) {
  static constexpr absl::string_view kNames[] = {"ABS", "ACOS", "ASIN", "ATAN",  "COS",
                                                 "EXP", "FIX",  "FUP",  "LN",    "ROUND",
                                                 "SIN", "SQRT", "TAN",  "EXISTS"};
  std::size_t end = i;
  while (end < s.size() && IsAlpha(s[end])) ++end;
  std::size_t next = end;
  while (next < s.size() && IsBlank(s[next])) ++next;
  if (next >= s.size() || s[next] != '[') return false;
  for (absl::string_view name : kNames) {
    if (name.size() == end - i && StartsWithKeyword(s, i, name)) return true;
  }
  return false;
}

// Position after blanks, a block-delete slash and an N sequence number.
std::size_t SkipLead(absl::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && IsBlank(line[i])) ++i;
  if (i < line.size() && line[i] == '/') ++i;
  while (i < line.size() && IsBlank(line[i])) ++i;
  if (i < line.size() && (line[i] == 'N' || line[i] == 'n')) {
    std::size_t j = i + 1;
    while (j < line.size() && IsBlank(line[j])) ++j;
    if (j < line.size() && IsDigit(line[j])) {
      while (j < line.size() && (IsDigit(line[j]) || line[j] == '.')) ++j;
      i = j;
      while (i < line.size() && IsBlank(line[i])) ++i;
    }
  }
  return i;
}

}  // namespace

const char* OKeywordName(OKeyword keyword) {
  switch (keyword) {
    case OKeyword::kNone:
      return "";
    case OKeyword::kSub:
      return "sub";
    case OKeyword::kEndsub:
      return "endsub";
    case OKeyword::kCall:
      return "call";
    case OKeyword::kReturn:
      return "return";
    case OKeyword::kDo:
      return "do";
    case OKeyword::kWhile:
      return "while";
    case OKeyword::kEndwhile:
      return "endwhile";
    case OKeyword::kIf:
      return "if";
    case OKeyword::kElseif:
      return "elseif";
    case OKeyword::kElse:
      return "else";
    case OKeyword::kEndif:
      return "endif";
    case OKeyword::kRepeat:
      return "repeat";
    case OKeyword::kEndrepeat:
      return "endrepeat";
    case OKeyword::kBreak:
      return "break";
    case OKeyword::kContinue:
      return "continue";
  }
  return "";
}

void Block::Clear() {
  tape_mark = false;
  words.clear();
  assignments.clear();
  comments.clear();
  oword = OWord{};
}

bool ScanOWord(absl::string_view line, OWord* oword, std::string* error) {
  *oword = OWord{};
  std::size_t i = SkipLead(line);
  if (i >= line.size() || (line[i] != 'O' && line[i] != 'o')) return true;
  oword->present = true;
  ++i;
  while (i < line.size() && IsBlank(line[i])) ++i;
  if (i < line.size() && line[i] == '<') {
    const std::size_t close = line.find('>', i);
    if (close == absl::string_view::npos) {
      *error = absl::StrCat("O-word name is not closed by '>': ", Quote(line.substr(i)));
      return false;
    }
    std::string label(1, '<');
    for (std::size_t k = i + 1; k < close; ++k) {
      if (!IsBlank(line[k])) label += absl::ascii_tolower(static_cast<unsigned char>(line[k]));
    }
    label += '>';
    oword->label = std::move(label);
    i = close + 1;
  } else if (i < line.size() && IsDigit(line[i])) {
    std::size_t begin = i;
    while (i < line.size() && IsDigit(line[i])) ++i;
    // Leading zeros do not make another label: O0100 is O100.
    std::size_t first = begin;
    while (first + 1 < i && line[first] == '0') ++first;
    oword->label = std::string(line.substr(first, i - first));
    if (i < line.size() && IsAlpha(line[i]) && !IsBlank(line[i])) {
      // e.g. NX's program name Omnf01_vx_0: a name, the rest of the line is skipped.
      std::size_t k = i;
      while (k < line.size() && IsAlpha(line[k])) ++k;
      if (k < line.size() && (line[k] == '_' || IsDigit(line[k]))) {
        oword->label.clear();
        oword->rest = line.size();
        return true;
      }
    }
  } else {
    oword->label.clear();  // a program name (NX's Omnf01_vx_0): the rest is skipped
    oword->rest = line.size();
    return true;
  }
  while (i < line.size() && IsBlank(line[i])) ++i;
  std::size_t end = i;
  while (end < line.size() && IsAlpha(line[end])) ++end;
  std::string keyword(line.substr(i, end - i));
  for (char& c : keyword) c = absl::ascii_tolower(static_cast<unsigned char>(c));
  static constexpr OKeyword kAll[] = {OKeyword::kSub,       OKeyword::kEndsub, OKeyword::kCall,
                                      OKeyword::kReturn,    OKeyword::kDo,     OKeyword::kWhile,
                                      OKeyword::kEndwhile,  OKeyword::kIf,     OKeyword::kElseif,
                                      OKeyword::kElse,      OKeyword::kEndif,  OKeyword::kRepeat,
                                      OKeyword::kEndrepeat, OKeyword::kBreak,  OKeyword::kContinue};
  if (keyword.empty()) {
    // A program number: only a comment may follow.
    if (HasWords(line.substr(i))) {
      *error = absl::StrCat("words after the program number O", oword->label, ": ",
                            Quote(line.substr(i)));
      return false;
    }
    oword->rest = line.size();
    return true;
  }
  for (OKeyword k : kAll) {
    if (keyword == OKeywordName(k)) {
      oword->keyword = k;
      oword->rest = end;
      return true;
    }
  }
  *error = absl::StrCat("unknown O-word keyword ", Quote(keyword),
                        " (known: sub endsub call "
                        "return do while endwhile if elseif else endif repeat endrepeat "
                        "break continue)");
  return false;
}

bool HasWords(absl::string_view line) {
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (IsBlank(c) || c == '/') {
      ++i;
    } else if (c == ';') {
      return false;
    } else if (c == '(') {
      const std::size_t close = line.find(')', i);
      if (close == absl::string_view::npos) return true;
      i = close + 1;
    } else {
      return true;
    }
  }
  return false;
}

bool EvaluateArguments(absl::string_view line, std::size_t rest, const Parameters& parameters,
                       std::vector<double>* values, std::string* error) {
  values->clear();
  std::size_t i = rest;
  while (true) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    if (i >= line.size() || line[i] == ';') return true;
    if (line[i] == '(') {
      if (HasWords(line.substr(i))) {
        const std::size_t close = line.find(')', i);
        if (close == absl::string_view::npos) {
          *error = absl::StrCat("comment is not closed: ", Quote(line.substr(i)));
          return false;
        }
        i = close + 1;
        continue;
      }
      return true;
    }
    if (values->size() >= 30) {
      *error = "more than 30 arguments";
      return false;
    }
    double value = 0;
    const std::size_t begin = i;
    if (!EvaluateValue(line, &i, parameters, /*binary=*/false, &value, error)) {
      *error = absl::StrCat(*error, " in ", Quote(line.substr(begin)));
      return false;
    }
    values->push_back(value);
  }
}

bool LexBlock(absl::string_view line, const Parameters& parameters, Block* block,
              std::string* error) {
  block->Clear();
  std::size_t i = 0;
  const auto skip_blanks = [&] {
    while (i < line.size() && IsBlank(line[i])) ++i;
  };
  skip_blanks();
  if (i >= line.size()) return true;
  if (line[i] == '%') {
    block->tape_mark = true;
    return true;
  }
  if (!ScanOWord(line, &block->oword, error)) return false;
  if (block->oword.present) {
    // Comments on an O-word line (e.g. a directive) still count.
    for (std::size_t k = block->oword.rest; k < line.size(); ++k) {
      if (line[k] == '(') {
        const std::size_t close = line.find(')', k);
        if (close == absl::string_view::npos) break;
        block->comments.push_back(line.substr(k + 1, close - k - 1));
        k = close;
      }
    }
    return true;
  }
  if (line[i] == '/') ++i;  // block delete: read as with the switch off
  while (true) {
    skip_blanks();
    if (i >= line.size()) break;
    const char c = line[i];
    if (c == ';') {
      block->comments.push_back(line.substr(i + 1));
      break;
    }
    if (c == '(') {
      const std::size_t close = line.find(')', i);
      if (close == absl::string_view::npos) {
        *error = absl::StrCat("comment is not closed: ", Quote(line.substr(i)));
        return false;
      }
      block->comments.push_back(line.substr(i + 1, close - i - 1));
      i = close + 1;
      continue;
    }
    if (c == '#') {
      const std::size_t begin = i;
      ++i;
      Assignment assignment;
      if (!ParseParameterTarget(line, &i, parameters, &assignment.number, &assignment.name,
                                error)) {
        *error = absl::StrCat(*error, ": ", Quote(line.substr(begin)));
        return false;
      }
      skip_blanks();
      if (i >= line.size() || line[i] != '=') {
        *error =
            absl::StrCat("a parameter outside an assignment or a word: ", Quote(line.substr(begin)),
                         " (write #n = value)");
        return false;
      }
      ++i;
      if (!EvaluateValue(line, &i, parameters, /*binary=*/true, &assignment.value, error)) {
        *error = absl::StrCat(*error, " in ", Quote(line.substr(begin)));
        return false;
      }
      assignment.text = line.substr(begin, i - begin);
      block->assignments.push_back(std::move(assignment));
      continue;
    }
    if (!IsAlpha(c)) {
      *error = absl::StrCat("unexpected character: ", Quote(line.substr(i, 1)), " in ",
                            Quote(line.substr(i)));
      return false;
    }
    for (absl::string_view macro : {"IF", "WHILE", "GOTO", "END", "DO"}) {
      if (StartsWithKeyword(line, i, macro) &&
          (i + macro.size() >= line.size() || !IsAlpha(line[i + macro.size()]))) {
        *error = absl::StrCat("unsupported word: ", Quote(line.substr(i)),
                              " (Fanuc macro B control flow IF/GOTO/WHILE/DO/END is not "
                              "supported; write it with O-words: o100 if, o101 while)");
        return false;
      }
    }
    Word word;
    word.letter = absl::ascii_toupper(static_cast<unsigned char>(c));
    const std::size_t word_begin = i;
    ++i;
    skip_blanks();
    const std::size_t number_begin = i;
    bool literal = false;
    if (i < line.size() && (IsDigit(line[i]) || line[i] == '.')) {
      literal = true;
    } else if (i < line.size() && (line[i] == '+' || line[i] == '-')) {
      const std::size_t next = i + 1;
      literal = next < line.size() && (IsDigit(line[next]) || line[next] == '.');
      if (!literal &&
          !(next < line.size() && (line[next] == '[' || line[next] == '#' ||
                                   (IsAlpha(line[next]) && IsFunctionAt(line, next))))) {
        *error = absl::StrCat("word '", std::string(1, word.letter),
                              "' has no number: ", Quote(line.substr(word_begin)));
        return false;
      }
    } else if (!(i < line.size() && (line[i] == '[' || line[i] == '#' ||
                                     (IsAlpha(line[i]) && IsFunctionAt(line, i))))) {
      *error = absl::StrCat("word '", std::string(1, word.letter),
                            "' has no number: ", Quote(line.substr(word_begin)));
      return false;
    }
    if (literal) {
      std::size_t j = i;
      if (line[j] == '+' || line[j] == '-') ++j;
      std::size_t digits = 0;
      while (j < line.size() && IsDigit(line[j])) ++j, ++digits;
      if (j < line.size() && line[j] == '.') {
        word.has_point = true;
        ++j;
        while (j < line.size() && IsDigit(line[j])) ++j, ++digits;
      }
      if (digits == 0) {
        *error = absl::StrCat("word '", std::string(1, word.letter),
                              "' has no number: ", Quote(line.substr(word_begin)));
        return false;
      }
      absl::string_view number = line.substr(number_begin, j - number_begin);
      if (number.front() == '+') number.remove_prefix(1);
      word.text = line.substr(word_begin, j - word_begin);
      const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(),
                                             word.value, std::chars_format::fixed);
      if (ec != std::errc() || end != number.data() + number.size() || !std::isfinite(word.value)) {
        *error = absl::StrCat("number out of range: ", Quote(word.text));
        return false;
      }
      i = j;
    } else {
      word.literal = false;
      word.has_point = true;
      if (!EvaluateValue(line, &i, parameters, /*binary=*/false, &word.value, error)) {
        *error = absl::StrCat(*error, " in ", Quote(line.substr(word_begin)));
        return false;
      }
      word.text = line.substr(word_begin, i - word_begin);
    }
    if (word.letter == 'N') continue;  // sequence number
    block->words.push_back(word);
  }
  return true;
}

}  // namespace cellpath::core::gcode
