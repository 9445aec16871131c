#include "core/scene/mesh_precheck.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace cellpath::core {
namespace {

constexpr std::uint64_t kMax64 = std::numeric_limits<std::uint64_t>::max();

std::uint64_t AddSaturated(std::uint64_t a, std::uint64_t b) {
  return a > kMax64 - b ? kMax64 : a + b;
}
std::uint64_t MulSaturated(std::uint64_t a, std::uint64_t b) {
  return a != 0 && b > kMax64 / a ? kMax64 : a * b;
}

absl::Status Refuse(const std::string& name, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(name, ": ", what));
}

// A word of the file for a message: at most 40 characters, escaped.
std::string Word(absl::string_view text) {
  constexpr std::size_t kMax = 40;
  std::string quoted = absl::CHexEscape(text.substr(0, kMax));
  if (text.size() > kMax) quoted += "...";
  return absl::StrCat("'", quoted, "'");
}

// The bytes of a mesh file: a buffer in memory or an open file, read at offsets.
class Source {
 public:
  explicit Source(std::string_view data) : data_(data), size_(data.size()) {}
  Source(int fd, std::uint64_t size) : fd_(fd), size_(size) {}

  std::uint64_t size() const { return size_; }
  bool in_memory() const { return fd_ < 0; }
  std::string_view data() const { return data_; }

  // Reads up to n bytes at `offset` (fewer at the end of the file or on a read error).
  std::size_t ReadAt(std::uint64_t offset, char* out, std::size_t n) const {
    if (offset >= size_) return 0;
    n = static_cast<std::size_t>(std::min<std::uint64_t>(n, size_ - offset));
    if (in_memory()) {
      std::memcpy(out, data_.data() + offset, n);
      return n;
    }
    std::size_t done = 0;
    while (done < n) {
      const ssize_t got = ::pread(fd_, out + done, n - done, static_cast<off_t>(offset + done));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) break;
      done += static_cast<std::size_t>(got);
    }
    return done;
  }

 private:
  std::string_view data_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// Reads a Source front to back through a fixed window: the whole buffer in memory, 64 KiB of
// a file at a time.
class Scanner {
 public:
  Scanner(const Source& source, std::uint64_t start) : source_(source) {
    if (source.in_memory()) {
      begin_ = source.data().data();
      end_ = begin_ + source.data().size();
      cur_ = begin_ + std::min<std::uint64_t>(start, source.size());
    } else {
      buffer_ = std::make_unique<char[]>(kWindow);
      begin_ = cur_ = end_ = buffer_.get();
      window_start_ = start;
    }
  }

  // The offset of the next byte.
  std::uint64_t position() const {
    return window_start_ + static_cast<std::uint64_t>(cur_ - begin_);
  }

  // The next byte without reading it, or -1 at the end.
  int Peek() {
    if (cur_ == end_ && !Refill()) return -1;
    return static_cast<unsigned char>(*cur_);
  }

  // The next byte, or -1 at the end.
  int Next() {
    if (cur_ == end_ && !Refill()) return -1;
    return static_cast<unsigned char>(*cur_++);
  }

  // Skips n bytes; false (at the end) when fewer are left.
  bool Skip(std::uint64_t n) {
    const std::uint64_t at = position();
    if (n > source_.size() - std::min(at, source_.size())) {
      MoveTo(source_.size());
      return false;
    }
    if (n <= static_cast<std::uint64_t>(end_ - cur_)) {
      cur_ += n;
    } else {
      MoveTo(at + n);
    }
    return true;
  }

  // Moves past the next byte `c`, adding the newlines skipped to *lines; false at the end.
  bool SkipPast(char c, std::uint64_t* lines) {
    while (true) {
      if (cur_ == end_ && !Refill()) return false;
      const void* found = std::memchr(cur_, c, static_cast<std::size_t>(end_ - cur_));
      const char* stop = found != nullptr ? static_cast<const char*>(found) : end_;
      *lines += static_cast<std::uint64_t>(std::count(cur_, stop, '\n'));
      if (found != nullptr) {
        cur_ = stop + 1;
        return true;
      }
      cur_ = end_;
    }
  }

 private:
  static constexpr std::size_t kWindow = std::size_t{64} << 10;

  void MoveTo(std::uint64_t offset) {
    if (source_.in_memory()) {
      cur_ = begin_ + offset;
      return;
    }
    window_start_ = offset;
    cur_ = end_ = begin_;
  }

  bool Refill() {
    if (source_.in_memory()) return false;
    window_start_ = position();
    const std::size_t got = source_.ReadAt(window_start_, buffer_.get(), kWindow);
    begin_ = cur_ = buffer_.get();
    end_ = begin_ + got;
    return got > 0;
  }

  const Source& source_;
  std::unique_ptr<char[]> buffer_;
  std::uint64_t window_start_ = 0;  // offset of begin_
  const char* begin_ = nullptr;
  const char* cur_ = nullptr;
  const char* end_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// STL

absl::Status CheckStl(const Source& source, const std::string& name,
                      const MeshLoadOptions& options) {
  std::array<char, 84> head{};
  const std::size_t got = source.ReadAt(0, head.data(), head.size());
  const std::uint64_t size = source.size();
  if (got == head.size()) {
    std::uint32_t count = 0;
    std::memcpy(&count, head.data() + 80, sizeof(count));  // little-endian, as STL is
    const std::uint64_t expected = 84 + 50 * static_cast<std::uint64_t>(count);
    if (size == expected) {  // binary, as assimp decides
      if (count > options.max_triangles) {
        return Refuse(name, absl::StrCat("byte 80: the binary STL header states ", count,
                                         " facets, more than the ", options.max_triangles,
                                         " triangles allowed"));
      }
      return absl::OkStatus();
    }
  }
  // Anything else is read as ASCII, which must start with "solid" (after spaces and tabs).
  std::size_t start = 0;
  while (start < got && (head[start] == ' ' || head[start] == '\t')) ++start;
  if (got - start >= 5 && std::memcmp(head.data() + start, "solid", 5) == 0) {
    return absl::OkStatus();
  }
  if (got == head.size()) {
    std::uint32_t count = 0;
    std::memcpy(&count, head.data() + 80, sizeof(count));
    return Refuse(
        name, absl::StrCat("cannot read the mesh: binary STL header states ", count, " facets (",
                           84 + 50 * static_cast<std::uint64_t>(count),
                           " bytes), but the file has ", size, " bytes (truncated or corrupt)"));
  }
  return Refuse(name, absl::StrCat("cannot read the mesh: ", size,
                                   " bytes are neither a binary STL (84 bytes and 50 per facet) "
                                   "nor an ASCII STL (starting with 'solid')"));
}

// ---------------------------------------------------------------------------------------------
// PLY

struct PlyType {
  int bytes = 0;
  bool integer = false;
  bool is_signed = false;
};

std::optional<PlyType> PlyTypeOf(absl::string_view word) {
  struct Entry {
    const char* a;
    const char* b;
    PlyType type;
  };
  static const Entry kTypes[] = {
      {"char", "int8", {1, true, true}},      {"uchar", "uint8", {1, true, false}},
      {"short", "int16", {2, true, true}},    {"ushort", "uint16", {2, true, false}},
      {"int", "int32", {4, true, true}},      {"uint", "uint32", {4, true, false}},
      {"float", "float32", {4, false, true}}, {"double", "float64", {8, false, true}},
  };
  for (const Entry& e : kTypes) {
    if (word == e.a || word == e.b) return e.type;
  }
  return std::nullopt;
}

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count;  // list only
  PlyType value;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  int line = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { kAscii, kLittleEndian, kBigEndian };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::uint64_t size = 0;  // bytes up to and including the end_header line
};

absl::StatusOr<PlyHeader> ParsePlyHeader(const Source& source, const std::string& name) {
  std::string head(
      static_cast<std::size_t>(std::min<std::uint64_t>(source.size(), kMaxPlyHeaderBytes)), '\0');
  head.resize(source.ReadAt(0, head.data(), head.size()));
  PlyHeader header;
  bool format = false;
  std::size_t at = 0;
  for (int line = 1;; ++line) {
    const std::size_t newline = head.find('\n', at);
    if (newline == std::string::npos) {
      if (source.size() > kMaxPlyHeaderBytes) {
        return Refuse(name, absl::StrCat("line ", line,
                                         ": the PLY header has no end_header line "
                                         "in its first ",
                                         kMaxPlyHeaderBytes, " bytes"));
      }
      // The last line may end the file without a newline.
      if (at >= head.size() ||
          absl::StripAsciiWhitespace(absl::string_view(head).substr(at)) != "end_header") {
        return Refuse(name, absl::StrCat("line ", line,
                                         ": the PLY header ends without an end_header line (the "
                                         "file has ",
                                         source.size(), " bytes)"));
      }
    }
    const std::size_t stop = newline == std::string::npos ? head.size() : newline;
    const absl::string_view text =
        absl::StripTrailingAsciiWhitespace(absl::string_view(head).substr(at, stop - at));
    at = newline == std::string::npos ? head.size() : newline + 1;
    const std::vector<absl::string_view> words =
        absl::StrSplit(text, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    const std::string where = absl::StrCat("line ", line, ": ");
    if (line == 1) {
      if (text != "ply") {
        return Refuse(name,
                      absl::StrCat(where, "a PLY file starts with a line 'ply', got ", Word(text)));
      }
      continue;
    }
    if (words.empty()) {
      return Refuse(name, absl::StrCat(where, "empty line in the PLY header"));
    }
    const absl::string_view keyword = words[0];
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      if (!format) return Refuse(name, absl::StrCat(where, "the PLY header has no format line"));
      header.size = at;
      return header;
    }
    if (keyword == "format") {
      if (format) return Refuse(name, absl::StrCat(where, "a second PLY format line"));
      if (words.size() != 3 || words[2] != "1.0") {
        return Refuse(name,
                      absl::StrCat(where, "expected 'format <encoding> 1.0', got ", Word(text)));
      }
      if (words[1] == "ascii") {
        header.encoding = PlyEncoding::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.encoding = PlyEncoding::kLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.encoding = PlyEncoding::kBigEndian;
      } else {
        return Refuse(name, absl::StrCat(where, "unknown PLY format ", Word(words[1]),
                                         " (ascii, binary_little_endian, binary_big_endian)"));
      }
      format = true;
      continue;
    }
    if (keyword == "element") {
      PlyElement element;
      if (words.size() != 3 || !absl::SimpleAtoi(words[2], &element.count) ||
          !std::isdigit(static_cast<unsigned char>(words[2][0]))) {
        return Refuse(name, absl::StrCat(where,
                                         "expected 'element <name> <count>' with a whole "
                                         "number, got ",
                                         Word(text)));
      }
      element.name = std::string(words[1]);
      element.line = line;
      header.elements.push_back(std::move(element));
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty()) {
        return Refuse(name, absl::StrCat(where, "a PLY property before any element"));
      }
      PlyProperty property;
      if (words.size() == 5 && words[1] == "list") {
        const std::optional<PlyType> count = PlyTypeOf(words[2]);
        const std::optional<PlyType> value = PlyTypeOf(words[3]);
        if (!count || !count->integer || !value) {
          return Refuse(name, absl::StrCat(where,
                                           "expected 'property list <integer type> <type> "
                                           "<name>', got ",
                                           Word(text)));
        }
        property = {std::string(words[4]), true, *count, *value};
      } else if (words.size() == 3) {
        const std::optional<PlyType> value = PlyTypeOf(words[1]);
        if (!value) {
          return Refuse(name, absl::StrCat(where, "unknown PLY property type ", Word(words[1])));
        }
        property = {std::string(words[2]), false, {}, *value};
      } else {
        return Refuse(name, absl::StrCat(where,
                                         "expected 'property <type> <name>' or 'property "
                                         "list <type> <type> <name>', got ",
                                         Word(text)));
      }
      header.elements.back().properties.push_back(std::move(property));
      continue;
    }
    return Refuse(name, absl::StrCat(where, "unknown PLY header keyword ", Word(keyword)));
  }
}

// A list count of `type` read from `bytes` (little- or big-endian); negative when signed and
// below zero.
std::int64_t ListCount(const unsigned char* bytes, const PlyType& type, bool big_endian) {
  std::uint64_t raw = 0;
  for (int i = 0; i < type.bytes; ++i) {
    const int k = big_endian ? i : type.bytes - 1 - i;
    raw = (raw << 8) | bytes[k];
  }
  if (type.is_signed && (raw >> (8 * type.bytes - 1)) != 0) {
    return static_cast<std::int64_t>(raw) - (std::int64_t{1} << (8 * type.bytes));
  }
  return static_cast<std::int64_t>(raw);
}

absl::Status CheckPly(const Source& source, const std::string& name,
                      const MeshLoadOptions& options) {
  absl::StatusOr<PlyHeader> parsed = ParsePlyHeader(source, name);
  if (!parsed.ok()) return parsed.status();
  const PlyHeader& header = *parsed;
  for (const PlyElement& element : header.elements) {
    const std::string where = absl::StrCat("line ", element.line, ": ");
    if (element.name == "vertex" && element.count > options.max_vertices) {
      return Refuse(name,
                    absl::StrCat(where, "the PLY header declares ", element.count,
                                 " vertices, more than the ", options.max_vertices, " allowed"));
    }
    if (element.name == "face" && element.count > options.max_triangles) {
      return Refuse(name, absl::StrCat(where, "the PLY header declares ", element.count,
                                       " faces, more than the ", options.max_triangles,
                                       " triangles allowed"));
    }
  }
  const std::uint64_t body = source.size() - header.size;

  if (header.encoding == PlyEncoding::kAscii) {
    std::uint64_t values = 0;
    for (const PlyElement& element : header.elements) {
      values = AddSaturated(values, MulSaturated(element.count, element.properties.size()));
    }
    const std::uint64_t needed = values == 0 ? 0 : MulSaturated(values, 2) - 1;
    if (body < needed) {
      return Refuse(name, absl::StrCat("byte ", header.size, ": the PLY header declares ", values,
                                       " values, but only ", body,
                                       " bytes follow it (an ASCII PLY needs at least 2 bytes "
                                       "per value)"));
    }
    return absl::OkStatus();
  }

  // Binary: the elements, in order, must fill the file exactly.
  const bool big_endian = header.encoding == PlyEncoding::kBigEndian;
  Scanner scanner(source, header.size);
  for (const PlyElement& element : header.elements) {
    std::uint64_t row = 0;
    bool lists = false;
    for (const PlyProperty& p : element.properties) {
      lists = lists || p.list;
      if (!p.list) row += static_cast<std::uint64_t>(p.value.bytes);
    }
    auto cut_off = [&](std::uint64_t index) {
      return Refuse(name, absl::StrCat("byte ", scanner.position(), ": binary PLY element '",
                                       element.name, "' ", index, " of ", element.count,
                                       " is cut off: the file ends at byte ", source.size(),
                                       " (declared on line ", element.line, ")"));
    };
    if (!lists) {
      const std::uint64_t start = scanner.position();
      if (!scanner.Skip(MulSaturated(element.count, row))) {
        return cut_off(row == 0 ? 0 : (source.size() - start) / row);
      }
      continue;
    }
    for (std::uint64_t i = 0; i < element.count; ++i) {
      for (const PlyProperty& p : element.properties) {
        if (!p.list) {
          if (!scanner.Skip(static_cast<std::uint64_t>(p.value.bytes))) return cut_off(i);
          continue;
        }
        std::array<unsigned char, 8> bytes{};
        for (int k = 0; k < p.count.bytes; ++k) {
          const int c = scanner.Next();
          if (c < 0) return cut_off(i);
          bytes[static_cast<std::size_t>(k)] = static_cast<unsigned char>(c);
        }
        const std::int64_t count = ListCount(bytes.data(), p.count, big_endian);
        if (count < 0) {
          return Refuse(
              name,
              absl::StrCat("byte ", scanner.position() - static_cast<std::uint64_t>(p.count.bytes),
                           ": binary PLY element '", element.name, "' ", i, ": list '", p.name,
                           "' has a negative count ", count));
        }
        if (!scanner.Skip(MulSaturated(static_cast<std::uint64_t>(count),
                                       static_cast<std::uint64_t>(p.value.bytes)))) {
          return cut_off(i);
        }
      }
    }
  }
  if (scanner.position() != source.size()) {
    return Refuse(name, absl::StrCat("byte ", scanner.position(),
                                     ": the binary PLY elements end here, but the file has ",
                                     source.size(), " bytes (the header's counts are wrong)"));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// COLLADA (XML)

// Moves past `terminator` (e.g. "-->"), counting newlines; false at the end.
bool SkipPastText(Scanner* scanner, std::string_view terminator, std::uint64_t* lines) {
  std::size_t matched = 0;
  while (true) {
    const int c = scanner->Next();
    if (c < 0) return false;
    if (c == '\n') ++*lines;
    if (c == static_cast<unsigned char>(terminator[matched])) {
      if (++matched == terminator.size()) return true;
    } else {
      matched = c == static_cast<unsigned char>(terminator[0]) ? 1 : 0;
    }
  }
}

// Reads the text of the index list <tag> from after its start tag to the '<' of the next
// tag that is neither a comment nor a CDATA section (left in *c; -1 at the end): digits, white
// space, '-' in <v>, character references (&#32;) and comments pass; the text of a CDATA
// section is held to the same rule.
absl::Status CheckIndexList(Scanner* scanner, const std::string& name, const std::string& tag,
                            std::uint64_t* lines, int* c) {
  const auto allowed = [&](int ch) {
    return std::isdigit(ch) || std::isspace(ch) || (ch == '-' && tag == "v");
  };
  const auto refuse = [&](int ch) {
    return Refuse(name, absl::StrCat("line ", *lines + 1, ": <", tag, "> holds '",
                                     std::isprint(ch) ? std::string(1, static_cast<char>(ch))
                                                      : absl::StrCat("\\x", absl::Hex(ch)),
                                     "'; it takes whole numbers only"));
  };
  for (*c = scanner->Next(); *c >= 0; *c = scanner->Next()) {
    if (*c == '\n') ++*lines;
    if (*c == '&') {  // a character reference, e.g. &#32;
      for (int k = 0; k < 12 && *c >= 0 && *c != ';'; ++k) *c = scanner->Next();
      if (*c != ';') return refuse('&');
      continue;
    }
    if (*c != '<') {
      if (!allowed(*c)) return refuse(*c);
      continue;
    }
    // "<!--" and "<![CDATA[" stay inside the list; any other tag ends it (its '<' read, the
    // rest left for the caller).
    if (scanner->Peek() != '!') return absl::OkStatus();
    scanner->Next();
    const int kind = scanner->Next();
    if (kind == '-') {
      if (scanner->Next() != '-' || !SkipPastText(scanner, "-->", lines)) {
        *c = -1;
        return absl::OkStatus();
      }
      continue;
    }
    if (kind != '[') return refuse('!');
    for (const char expected : std::string_view("CDATA[")) {
      if (scanner->Next() != expected) return refuse('!');
    }
    // The section's text to "]]>".
    int brackets = 0;
    for (int ch = scanner->Next();; ch = scanner->Next()) {
      if (ch < 0) {
        *c = -1;
        return absl::OkStatus();
      }
      if (ch == '\n') ++*lines;
      if (ch == ']') {
        ++brackets;
        continue;
      }
      if (ch == '>' && brackets >= 2) break;
      for (; brackets > 0; --brackets) {
        if (!allowed(']')) return refuse(']');
      }
      if (!allowed(ch)) return refuse(ch);
    }
  }
  return absl::OkStatus();
}

absl::Status CheckXmlDepth(const Source& source, const std::string& name) {
  Scanner scanner(source, 0);
  std::uint64_t lines = 0;  // newlines before the current byte
  int depth = 0;
  bool at_tag = false;  // the '<' of the next tag was read with an element's text
  while (at_tag || scanner.SkipPast('<', &lines)) {
    at_tag = false;
    const int first = scanner.Next();
    if (first < 0) break;
    if (first == '\n') ++lines;
    if (first == '?') {
      if (!SkipPastText(&scanner, "?>", &lines)) break;
      continue;
    }
    if (first == '!') {
      // A comment, CDATA, or a declaration such as DOCTYPE (with an internal subset in [ ]).
      const int second = scanner.Next();
      if (second == '-') {
        if (scanner.Next() != '-' || !SkipPastText(&scanner, "-->", &lines)) break;
        continue;
      }
      if (second == '[') {
        if (!SkipPastText(&scanner, "]]>", &lines)) break;
        continue;
      }
      int brackets = 0;
      int quote = 0;
      for (int c = second; c >= 0; c = scanner.Next()) {
        if (c == '\n') ++lines;
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '[') {
          ++brackets;
        } else if (c == ']') {
          --brackets;
        } else if (c == '>' && brackets <= 0) {
          break;
        }
      }
      continue;
    }
    // A start tag (maybe empty: <a/>) or an end tag; quoted attribute values may hold '>'.
    int quote = 0;
    int last = first;
    int c = first;
    std::string tag(1, static_cast<char>(first));  // its name, up to 8 characters
    bool in_name = true;
    while (c >= 0 && !(quote == 0 && c == '>')) {
      c = scanner.Next();
      in_name = in_name && c >= 0 && c != '>' && c != '/' && !std::isspace(c);
      if (in_name && tag.size() <= 8) tag += static_cast<char>(c);
      if (c == '\n') ++lines;
      if (quote != 0) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c != '>' && c >= 0 && !std::isspace(c)) {
        last = c;
      }
    }
    if (first == '/') {
      depth = std::max(0, depth - 1);
    } else if (last != '/') {
      if (++depth > kMaxXmlDepth) {
        return Refuse(name, absl::StrCat("line ", lines + 1, ": XML elements nested more than ",
                                         kMaxXmlDepth, " deep"));
      }
      // The index lists of a COLLADA primitive hold whole numbers only (<v> of
      // <vertex_weights> may hold -1): assimp 5.2 parses one with another character in it
      // without end, allocating until it is killed. Checked through comments and CDATA
      // sections (assimp reads their text too) to the next tag.
      if (c >= 0 && (tag == "p" || tag == "vcount" || tag == "v" || tag == "h")) {
        if (absl::Status s = CheckIndexList(&scanner, name, tag, &lines, &c); !s.ok()) return s;
        at_tag = c == '<';
      }
    }
    if (c < 0) break;
  }
  return absl::OkStatus();
}

absl::Status Check(const Source& source, const std::string& name, MeshFormat format,
                   const MeshLoadOptions& options) {
  if (source.size() > options.max_bytes) {
    return Refuse(name, absl::StrCat("the mesh file has ", source.size(), " bytes, more than the ",
                                     options.max_bytes, " allowed"));
  }
  switch (format) {
    case MeshFormat::kStl:
      return CheckStl(source, name, options);
    case MeshFormat::kPly:
      return CheckPly(source, name, options);
    case MeshFormat::kCollada:
      return CheckXmlDepth(source, name);
    case MeshFormat::kObj:
      return absl::OkStatus();
  }
  return absl::OkStatus();
}

}  // namespace

std::optional<MeshFormat> MeshFormatOfName(std::string_view name) {
  const std::size_t dot = name.rfind('.');
  const std::size_t slash = name.rfind('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) {
    return std::nullopt;
  }
  const std::string extension =
      absl::AsciiStrToLower(absl::string_view(name.data(), name.size()).substr(dot));
  if (extension == ".stl") return MeshFormat::kStl;
  if (extension == ".obj") return MeshFormat::kObj;
  if (extension == ".ply") return MeshFormat::kPly;
  if (extension == ".dae") return MeshFormat::kCollada;
  return std::nullopt;
}

absl::Status PrecheckMeshData(std::string_view data, const std::string& name, MeshFormat format,
                              const MeshLoadOptions& options) {
  return Check(Source(data), name, format, options);
}

absl::Status PrecheckMeshFile(const std::string& path, const std::string& name, MeshFormat format,
                              const MeshLoadOptions& options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return Refuse(name, absl::StrCat("cannot open the mesh file: ", std::strerror(errno)));
  }
  struct stat info {};
  absl::Status status;
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    status = Refuse(name, "is not a regular file");
  } else {
    status = Check(Source(fd, static_cast<std::uint64_t>(info.st_size)), name, format, options);
  }
  ::close(fd);
  return status;
}

}  // namespace cellpath::core
