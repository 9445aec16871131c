#include "core/toolpath/toolpath_reader.h"

#include <array>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/toolpath/apt_cl.h"
#include "core/toolpath/gcode.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::core {
namespace {

// Largest toolpath file read from disk [bytes]; each reader has its own limits as well.
constexpr std::uintmax_t kMaxToolpathFileBytes = std::uintmax_t{64} << 20;

std::string Lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

absl::string_view ToolpathFormatName(ToolpathFormat format) {
  switch (format) {
    case ToolpathFormat::kPoseCsv:
      return "pose_csv";
    case ToolpathFormat::kGcode:
      return "gcode";
    case ToolpathFormat::kAptCl:
      return "apt_cl";
  }
  return "unknown";
}

absl::StatusOr<ToolpathFormat> ToolpathFormatFromPath(std::string_view path) {
  const std::filesystem::path file{std::string(path)};
  const std::string extension = Lowercase(file.extension().string());
  if (extension == ".csv") return ToolpathFormat::kPoseCsv;
  if (extension == ".nc" || extension == ".ngc" || extension == ".gc" || extension == ".gcode" ||
      extension == ".tap" || extension == ".cnc" || extension == ".mpf") {
    return ToolpathFormat::kGcode;
  }
  if (extension == ".cl" || extension == ".cls" || extension == ".clsf" || extension == ".apt") {
    return ToolpathFormat::kAptCl;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      file.filename().string(),
      ": cannot tell the toolpath format from the extension; known: .csv (pose_csv), "
      ".nc .ngc .gc .gcode .tap .cnc .mpf (gcode), .cl .cls .clsf .apt (apt_cl); name the format"));
}

absl::StatusOr<Toolpath> ParseToolpath(std::string_view text, ToolpathFormat format,
                                       const std::string& source,
                                       const ToolpathReadOptions& options) {
  switch (format) {
    case ToolpathFormat::kPoseCsv:
      return ParsePoseCsv(text, source, options.interrupt);
    case ToolpathFormat::kGcode:
      return ParseGcode(text, source, options);
    case ToolpathFormat::kAptCl:
      return ParseAptCl(text, source, options);
  }
  return absl::InvalidArgumentError(
      absl::StrCat(source, ": unknown toolpath format ", static_cast<int>(format)));
}

absl::StatusOr<Toolpath> ReadToolpath(const std::string& path, ToolpathFormat format,
                                      const ToolpathReadOptions& options) {
  namespace fs = std::filesystem;
  if (path.empty()) return absl::InvalidArgumentError("toolpath path is empty");
  const fs::path file(path);
  const std::string name = file.filename().string();
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (!fs::exists(status)) {
    return absl::NotFoundError(absl::StrCat(name, ": toolpath file not found"));
  }
  if (!fs::is_regular_file(status)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": is not a regular file"));
  }
  const std::uintmax_t size = fs::file_size(file, error);
  if (!error && size > kMaxToolpathFileBytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        name, ": is ", size, " bytes, more than the limit of ", kMaxToolpathFileBytes, " bytes"));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(name, ": cannot open the toolpath file"));
  // Read at most one block past the limit, whatever file_size said (the file may grow).
  std::string text;
  if (!error) text.reserve(static_cast<std::size_t>(size));
  std::array<char, 1 << 16> buffer;
  while (in && text.size() <= kMaxToolpathFileBytes) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat(name, ": read error"));
  if (text.size() > kMaxToolpathFileBytes) {
    return absl::ResourceExhaustedError(
        absl::StrCat(name, ": is more than the limit of ", kMaxToolpathFileBytes, " bytes"));
  }
  return ParseToolpath(text, format, name, options);
}

}  // namespace cellpath::core
