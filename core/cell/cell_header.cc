#include "core/cell/cell_header.h"

#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>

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

}  // namespace

absl::StatusOr<CellHeader> ReadCellHeader(const std::string& directory) {
  const fs::path file = fs::path(directory) / "cell.yaml";
  std::error_code error;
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
  try {
    const YAML::Node root = YAML::Load(text.str());
    if (!root.IsMap()) return absl::InvalidArgumentError("cell.yaml: the file must be a mapping");
    for (const auto& [key, out] :
         {std::pair{"name", &header.name}, std::pair{"description", &header.description}}) {
      const YAML::Node node = root[key];
      if (!node) continue;
      if (!node.IsScalar()) {
        return absl::InvalidArgumentError(
            absl::StrCat("cell.yaml:", node.Mark().line + 1, ": ", key, " must be a string"));
      }
      *out = node.Scalar();
    }
    if (const YAML::Node robot = root["robot"]; robot && robot.IsMap()) {
      const fs::path urdf = UrdfPath(robot, fs::path(directory));
      if (!urdf.empty()) header.robot_name = RobotName(urdf);
    }
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cell.yaml:", e.mark.line + 1, ": ", e.msg));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cell.yaml: ", e.what()));
  }
  return header;
}

}  // namespace cellpath::core
