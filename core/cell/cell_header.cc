#include "core/cell/cell_header.h"

#include <algorithm>
#include <cctype>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <vector>

#include <yaml-cpp/yaml.h>
#include "absl/strings/str_cat.h"
#include "core/cell/cell.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

// The URDF robot.urdf names: package://<name>/<path> through robot.packages, file://, an
// absolute path or one relative to the cell folder. Empty when it cannot be told.
fs::path UrdfPath(const YAML::Node& robot, const fs::path& directory) {
  const YAML::Node urdf = robot["urdf"];
  if (!urdf || !urdf.IsScalar()) return {};
  std::string uri = urdf.Scalar();
  constexpr std::string_view kPackage = "package://", kFile = "file://";
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest = uri.substr(kPackage.size());
    const std::size_t slash = rest.find('/');
    const YAML::Node packages = robot["packages"];
    if (slash == std::string::npos || !packages || !packages.IsMap()) return {};
    const YAML::Node folder = packages[rest.substr(0, slash)];
    if (!folder || !folder.IsScalar()) return {};
    const fs::path base(folder.Scalar());
    return (base.is_absolute() ? base : directory / base) / rest.substr(slash + 1);
  }
  if (uri.rfind(kFile, 0) == 0) uri = uri.substr(kFile.size());
  const fs::path path(uri);
  return path.is_absolute() ? path : directory / path;
}

// The name attribute of the first <robot ...> element in the file's first 64 KiB.
std::string RobotName(const fs::path& urdf) {
  // A regular file only: a FIFO or a device would block the listing.
  std::error_code error;
  if (!fs::is_regular_file(urdf, error)) return "";
  std::ifstream in(urdf, std::ios::binary);
  if (!in) return "";
  std::string text(64 * 1024, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  for (std::size_t at = text.find("<robot"); at != std::string::npos;
       at = text.find("<robot", at + 1)) {
    const std::size_t end = text.find('>', at);
    if (end == std::string::npos) return "";
    const char after = text[at + 6];
    if (after != ' ' && after != '\t' && after != '\n' && after != '\r') continue;
    const std::string tag = text.substr(at, end - at);
    std::size_t name = tag.find("name");
    while (name != std::string::npos) {
      std::size_t i = name + 4;
      while (i < tag.size() && (tag[i] == ' ' || tag[i] == '\t')) ++i;
      const bool boundary = tag[name - 1] == ' ' || tag[name - 1] == '\t' ||
                            tag[name - 1] == '\n' || tag[name - 1] == '\r';
      if (boundary && i < tag.size() && tag[i] == '=') {
        ++i;
        while (i < tag.size() && (tag[i] == ' ' || tag[i] == '\t')) ++i;
        if (i < tag.size() && (tag[i] == '"' || tag[i] == '\'')) {
          const std::size_t close = tag.find(tag[i], i + 1);
          if (close != std::string::npos)
            return tag.substr(i + 1, std::min<std::size_t>(close - i - 1, 200));
        }
      }
      name = tag.find("name", name + 4);
    }
    return "";
  }
  return "";
}

// The lines of a YAML text, each with its 0-based line number in the file.
struct Lines {
  std::vector<std::string_view> text;
  std::vector<int> number;
};

// Spaces before a line's content; -1 for a blank or comment-only line.
int Indent(std::string_view line) {
  const std::size_t at = line.find_first_not_of(' ');
  if (at == std::string_view::npos || line[at] == '#' || line[at] == '\r') return -1;
  return static_cast<int>(at);
}

// The key of a block-mapping line at `indent` ("key: ..." or "key:"), "" when it is not one.
std::string_view KeyAt(std::string_view line, int indent) {
  if (Indent(line) != indent) return {};
  const std::string_view rest = line.substr(static_cast<std::size_t>(indent));
  std::size_t end = 0;
  while (end < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[end])) ||
                               rest[end] == '_' || rest[end] == '-')) {
    ++end;
  }
  if (end == 0 || end >= rest.size() || rest[end] != ':') return {};
  if (end + 1 < rest.size() && rest[end + 1] != ' ' && rest[end + 1] != '\r') return {};
  return rest.substr(0, end);
}

// Appends to `out` the block of the key `key` at `indent` in lines [begin, end): its key line
// and the lines after it that are blank, comments or indented deeper. @returns false when the
// key is there twice (the caller then parses the whole file).
bool TakeBlock(const Lines& lines, std::size_t begin, std::size_t end, int indent,
               std::string_view key, Lines* out, std::size_t* block_end = nullptr) {
  bool found = false;
  for (std::size_t i = begin; i < end; ++i) {
    if (KeyAt(lines.text[i], indent) != key) continue;
    if (found) return false;
    found = true;
    std::size_t j = i + 1;
    // A block sequence may sit at its key's indent ("key:" then "- item").
    const auto inside = [&](std::string_view line) {
      const int at = Indent(line);
      return at < 0 || at > indent ||
             (line.substr(static_cast<std::size_t>(at)).rfind("- ", 0) == 0 ||
              line.substr(static_cast<std::size_t>(at)) == "-");
    };
    while (j < end && inside(lines.text[j])) ++j;
    for (std::size_t k = i; k < j; ++k) {
      out->text.push_back(lines.text[k]);
      out->number.push_back(lines.number[k]);
    }
    if (block_end != nullptr) *block_end = j;
  }
  return true;
}

// The part of cell.yaml the header needs, as YAML text: the top-level name and description,
// and robot with only its urdf and packages (the joints, tool, workpiece, fixtures, scans and
// toolpaths are not parsed: yaml-cpp took ~2 ms per cell.yaml, 100 cells 180 ms). Each line
// keeps its file line number. Unset when the file is not a plain block mapping this can cut
// safely (flow style, several documents, anchors, tabs): the caller parses it whole.
std::optional<Lines> HeaderLines(std::string_view text) {
  Lines all;
  for (std::size_t at = 0, number = 0; at < text.size(); ++number) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    if (line.find('\t') != std::string_view::npos) return std::nullopt;
    const int indent = Indent(line);
    if (indent == 0 && KeyAt(line, 0).empty()) return std::nullopt;  // ---, flow, a quoted key
    all.text.push_back(line);
    all.number.push_back(static_cast<int>(number));
    at = end + 1;
  }
  Lines header;
  if (!TakeBlock(all, 0, all.text.size(), 0, "name", &header) ||
      !TakeBlock(all, 0, all.text.size(), 0, "description", &header)) {
    return std::nullopt;
  }
  Lines robot;
  std::size_t robot_end = 0;
  if (!TakeBlock(all, 0, all.text.size(), 0, "robot", &robot, &robot_end)) return std::nullopt;
  if (!robot.text.empty()) {
    const std::string_view key_line = robot.text.front();
    const std::size_t colon = key_line.find(':');
    const std::string_view after = key_line.substr(colon + 1);
    const std::size_t value = after.find_first_not_of(" \r");
    header.text.push_back(key_line);
    header.number.push_back(robot.number.front());
    if (value != std::string_view::npos && after[value] != '#') {
      // robot: {...} on its line, or something else: the block as it is.
      for (std::size_t i = 1; i < robot.text.size(); ++i) {
        header.text.push_back(robot.text[i]);
        header.number.push_back(robot.number[i]);
      }
    } else {
      int child = -1;
      for (std::size_t i = 1; i < robot.text.size() && child < 0; ++i) {
        child = Indent(robot.text[i]);
      }
      if (child > 0) {
        for (const char* key : {"urdf", "packages"}) {
          if (!TakeBlock(robot, 1, robot.text.size(), child, key, &header)) return std::nullopt;
        }
      }
    }
  }
  for (const std::string_view line : header.text) {
    if (line.find_first_of("&*") != std::string_view::npos &&
        line.find_first_of("&*") < line.find('#')) {
      return std::nullopt;  // an anchor or alias may refer to what is cut out
    }
  }
  return header;
}

}  // namespace

absl::StatusOr<CellHeader> ReadCellHeader(const std::string& directory) {
  const fs::path file = fs::path(directory) / "cell.yaml";
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return absl::NotFoundError("cell.yaml not found");
  const std::uintmax_t size = fs::file_size(file, error);
  if (error) return absl::NotFoundError("cell.yaml not found");
  if (size > kMaxCellFileBytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "cell.yaml has ", size, " bytes, more than the ", kMaxCellFileBytes, " allowed"));
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  CellHeader header;
  const std::string contents = text.str();
  std::optional<Lines> lines = HeaderLines(contents);
  std::string cut;
  if (lines) {
    for (const std::string_view line : lines->text) {
      cut.append(line);
      cut.push_back('\n');
    }
  }
  // A mark of the YAML parsed (the cut or the file) as a 1-based line of the file.
  const auto line_of = [&](const YAML::Mark& mark) {
    if (!lines || mark.line < 0) return mark.line + 1;
    if (lines->number.empty()) return 1;
    const std::size_t at = std::min(static_cast<std::size_t>(mark.line), lines->number.size() - 1);
    return lines->number[at] + 1;
  };
  try {
    const YAML::Node root = YAML::Load(lines ? cut : contents);
    if (lines && root.IsNull()) return header;  // none of the keys: an empty header
    if (!root.IsMap()) return absl::InvalidArgumentError("cell.yaml: the file must be a mapping");
    for (const auto& [key, out] :
         {std::pair{"name", &header.name}, std::pair{"description", &header.description}}) {
      const YAML::Node node = root[key];
      if (!node) continue;
      if (!node.IsScalar()) {
        return absl::InvalidArgumentError(
            absl::StrCat("cell.yaml:", line_of(node.Mark()), ": ", key, " must be a string"));
      }
      *out = node.Scalar();
    }
    if (const YAML::Node robot = root["robot"]; robot && robot.IsMap()) {
      const fs::path urdf = UrdfPath(robot, fs::path(directory));
      if (!urdf.empty()) header.robot_name = RobotName(urdf);
    }
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cell.yaml:", line_of(e.mark), ": ", e.msg));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cell.yaml: ", e.what()));
  }
  return header;
}

}  // namespace cellpath::core
