#include "client/flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace cellpath::client {
namespace {

// The connection flags of rpc.h (kConnectionUsage), which every command takes.
const std::set<std::string>& ConnectionValueFlags() {
  static const std::set<std::string> flags = {"--server",  "--tls-ca",          "--tls-cert",
                                              "--tls-key", "--tls-server-name", "--token-file"};
  return flags;
}
constexpr char kConnectionSwitch[] = "--tls";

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
    if (arg == "--token") {
      return "--token is not a flag: a token on the command line shows in ps; put it in a file "
             "for --token-file FILE or in the CELLPATH_TOKEN environment variable";
    }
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

}  // namespace cellpath::client
