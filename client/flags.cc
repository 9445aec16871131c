#include "client/flags.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace cellpath::client {
namespace {

// The connection flags of rpc.h (kConnectionUsage), which every command takes.
const std::set<std::string>& ConnectionValueFlags() {
  static const std::set<std::string> flags = {"--server",  "--tls-ca",          "--tls-cert",
                                              "--tls-key", "--tls-server-name", "--token-file"};
  return flags;
}
constexpr char kConnectionSwitch[] = "--tls";
constexpr char kTokenRefusal[] =
    "--token is not a flag: a token on the command line shows in ps; put it in a file for "
    "--token-file FILE or in the CELLPATH_TOKEN environment variable";

}  // namespace

std::string Flags::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values.find(name);
  return it == values.end() ? fallback : it->second;
}

std::string ParseFlags(int argc, char** argv, int first, const FlagSpec& spec, Flags* flags) {
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0) {
      if (static_cast<int>(flags->positional.size()) >= spec.max_positional) {
        return "unexpected argument '" + arg + "'";
      }
      flags->positional.push_back(arg);
      continue;
    }
    std::optional<std::string> inline_value;
    if (const size_t equals = arg.find('='); equals != std::string::npos) {
      inline_value = arg.substr(equals + 1);
      arg = arg.substr(0, equals);
    }
    if (flags->Has(arg)) return "flag " + arg + " given twice";
    if (arg == "--token") return kTokenRefusal;
    if (spec.switches.count(arg) > 0 || arg == kConnectionSwitch) {
      if (inline_value) return "flag " + arg + " takes no value";
      flags->switches.insert(arg);
    } else if (spec.optional_values.count(arg) > 0) {
      if (inline_value) {
        flags->values[arg] = *inline_value;
      } else if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) {
        flags->values[arg] = argv[++i];
      } else {
        flags->switches.insert(arg);
      }
    } else if (spec.values.count(arg) > 0 || ConnectionValueFlags().count(arg) > 0) {
      if (inline_value) {
        flags->values[arg] = *inline_value;
      } else {
        if (i + 1 >= argc) return "flag " + arg + " needs a value";
        flags->values[arg] = argv[++i];
      }
      if (flags->values[arg].empty()) return "flag " + arg + " has an empty value";
    } else {
      return "unknown flag " + arg;
    }
  }
  return "";
}

std::string MoveGlobalFlagsAfterCommand(int argc, char** argv, std::vector<std::string>* args,
                                        bool* help) {
  args->clear();
  *help = false;
  if (argc < 1) return "";
  args->push_back(argv[0]);
  std::vector<std::string> moved;
  int i = 1;
  for (; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      *help = true;
      continue;
    }
    if (arg.rfind("-", 0) != 0) break;  // the command
    const size_t equals = arg.find('=');
    const std::string name = arg.substr(0, equals);
    if (ConnectionValueFlags().count(name) > 0) {
      moved.push_back(arg);
      if (equals == std::string::npos) {
        if (i + 1 >= argc) return "flag " + name + " needs a value";
        moved.push_back(argv[++i]);
      }
    } else if (name == "--token") {
      return kTokenRefusal;
    } else if (name == kConnectionSwitch || name == "--json") {
      // As typed: the command's parser refuses --tls=x, and --json where it has none.
      moved.push_back(arg);
    } else {
      return "unknown flag " + name +
             " before the command (there: --server, --tls, --tls-ca, --tls-cert, --tls-key, "
             "--tls-server-name, --token-file, --json)";
    }
  }
  if (i >= argc) return "";
  args->push_back(argv[i++]);
  args->insert(args->end(), moved.begin(), moved.end());
  for (; i < argc; ++i) args->push_back(argv[i]);
  return "";
}

std::string PositiveNumber(const Flags& flags, const std::string& name, bool allow_zero,
                           std::optional<double>* value) {
  value->reset();
  const auto it = flags.values.find(name);
  if (it == flags.values.end()) return "";
  const std::string& text = it->second;
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(x)) {
    return name + " must be a number, got '" + text + "'";
  }
  if (allow_zero ? x < 0 : x <= 0) {
    return name + " must be " + (allow_zero ? ">= 0" : "> 0") + ", got " + text;
  }
  *value = x;
  return "";
}

const std::vector<FieldFlag>& PlanFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"toolpath_file.format", "--format"},
      {"toolpath_file.content", "--toolpath"},
      {"toolpath_file", "--toolpath"},
      {"cell_toolpath_name", "--cell-toolpath"},
      {"cell_id", "--cell"},
      {"settings.cell_id", "--cell"},
      {"options.tolerance_mm", "--tolerance"},
      {"options.angular_tolerance_deg", "--angular-tolerance"},
      {"options.period_s", "--period"},
      {"options.feed_override_mm_per_s", "--feed"},
      {"options.rapid_feed_mm_per_s", "--rapid-feed"},
      {"options.arc_tolerance_mm", "--arc-tolerance"},
      {"options.toolpath_frame", "--frame"},
      {"options.toolpath_length_unit", "--unit"},
      {"options.machine.rotary_axes", "--rotary-axes"},
      {"options.machine", "--rotary-axes"},
      {"options.apt_circle_sense", "--apt-circle-sense"},
      {"options.abc_angles", "--abc-angles"},
      {"options.adapt_feed", "--adapt-feed"},
      {"options.as_programmed", "--as-programmed"},
      // The core's toolpath readers name their C++ option.
      {"ToolpathReadOptions::machine", "--rotary-axes"},
      {"ToolpathReadOptions::arc_tolerance", "--arc-tolerance"},
      {"ToolpathReadOptions::rapid_feed", "--rapid-feed"},
      {"ToolpathReadOptions::default_length_unit", "--unit"},
  };
  return table;
}

const std::vector<FieldFlag>& IkFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"cell_id", "--cell"},
      {"tcp_pose.position.x_mm", "--pose x"},
      {"tcp_pose.position.y_mm", "--pose y"},
      {"tcp_pose.position.z_mm", "--pose z"},
      {"tcp_pose.paper_angles.alpha_deg", "--pose alpha"},
      {"tcp_pose.paper_angles.beta_deg", "--pose beta"},
      {"tcp_pose.paper_angles.gamma_deg", "--pose gamma"},
      {"tcp_pose", "--pose"},
  };
  return table;
}

namespace {

bool PathChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '.' || c == ':' ||
         c == '[' || c == ']';
}

}  // namespace

std::string NameFlags(const std::string& message, const std::vector<FieldFlag>& table) {
  std::string out;
  size_t i = 0;
  while (i < message.size()) {
    // A path starts where the previous character cannot continue one.
    if (i > 0 && PathChar(message[i - 1])) {
      out += message[i++];
      continue;
    }
    const FieldFlag* best = nullptr;
    size_t best_length = 0;
    for (const FieldFlag& entry : table) {
      const size_t n = std::char_traits<char>::length(entry.field);
      if (n <= best_length || message.compare(i, n, entry.field) != 0) continue;
      // Alone (a full stop may end the sentence), or followed by a deeper path ('.' or '[').
      const char next = i + n < message.size() ? message[i + n] : ' ';
      const bool deeper = (next == '.' || next == '[') && i + n + 1 < message.size() &&
                          PathChar(message[i + n + 1]);
      if (PathChar(next) && !deeper && next != '.') continue;
      best = &entry;
      best_length = n;
    }
    if (best == nullptr) {
      out += message[i++];
      continue;
    }
    out += best->flag;
    size_t end = i + best_length;
    if (end + 1 < message.size() && (message[end] == '.' || message[end] == '[') &&
        PathChar(message[end + 1])) {
      size_t deeper = end;
      while (deeper < message.size() && PathChar(message[deeper])) ++deeper;
      // A sentence's full stop is not part of the path.
      while (deeper > end && message[deeper - 1] == '.') --deeper;
      std::string rest = message.substr(end, deeper - end);
      if (!rest.empty() && rest[0] == '.') rest.erase(0, 1);
      // The last component of the field (e.g. "rotary_axes") leads the deeper path.
      const std::string field = best->field;
      const size_t dot = field.find_last_of(".:");
      const std::string leaf = dot == std::string::npos ? field : field.substr(dot + 1);
      out += " (" + (message[end] == '[' ? leaf + rest : rest) + ")";
      end = deeper;
    }
    i = end;
  }
  return out;
}

}  // namespace cellpath::client
