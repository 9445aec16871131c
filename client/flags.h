#pragma once
// Command-line flags of `cellpath`: `--name value`, `--name=value` and `--switch`, plus
// positional arguments, checked against what a command takes.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace cellpath::client {

struct FlagSpec {
  std::set<std::string> values;    ///< flags that take a value, e.g. "--cell"
  std::set<std::string> switches;  ///< flags without a value, e.g. "--bless"
  /// Flags whose value is optional (`--json` alone or `--json FILE`): the next argument is
  /// their value unless it starts with "--".
  std::set<std::string> optional_values;
  int max_positional = 0;
};

struct Flags {
  std::map<std::string, std::string> values;
  std::set<std::string> switches;
  std::vector<std::string> positional;

  bool Has(const std::string& name) const {
    return values.count(name) > 0 || switches.count(name) > 0;
  }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
};

/// Parses argv[first..argc). Every command also takes the connection flags of rpc.h
/// (kConnectionUsage: --server, --tls, --tls-ca, ...), whatever `spec` lists. Returns an error
/// message naming the flag, or empty (`--token` is refused: a token belongs in a file).
std::string ParseFlags(int argc, char** argv, int first, const FlagSpec& spec, Flags* flags);

/// The command line with the global flags given before the command moved to just after it,
/// where every command's ParseFlags reads them with the same meaning: `cellpath --server ADDR
/// cells` is `cellpath cells --server ADDR`. Global flags are the connection flags of rpc.h
/// (kConnectionUsage: --server, --tls, --tls-ca, --tls-cert, --tls-key, --tls-server-name,
/// --token-file, as `--name value` or `--name=value`) and --json (alone, or --json=FILE:
/// before the command a bare --json takes no value). *args gets argv[0], the command, the
/// moved flags, then the rest in order; *help is set for --help or -h before the command.
/// Returns an error message naming an unknown flag before the command or a flag there
/// without its value, or empty (also when there is no command: *args then has argv[0] only).
std::string MoveGlobalFlagsAfterCommand(int argc, char** argv, std::vector<std::string>* args,
                                        bool* help);

/// A flag's value as a number > 0 (or ≥ 0 when allow_zero). Returns an error message naming
/// the flag and the value, or empty; *value unset when the flag is absent.
std::string PositiveNumber(const Flags& flags, const std::string& name, bool allow_zero,
                           std::optional<double>* value);

/// An API field path (or a C++ name the core's messages use) and what the user typed for it.
struct FieldFlag {
  const char* field;  ///< e.g. "options.tolerance_mm", "toolpath_file.format"
  const char* flag;   ///< e.g. "--tolerance", "--format"
};

/// The field paths of PlanToolpath's messages and the flags of `cellpath plan|validate`.
const std::vector<FieldFlag>& PlanFieldFlags();
/// SolveInverseKinematics's field paths and the flags of `cellpath ik`.
const std::vector<FieldFlag>& IkFieldFlags();

/// `message` (a server's or the core's) with every field path of `table` replaced by the flag
/// the user typed: a path standing alone (not part of a longer name), or followed by a deeper
/// path, which is kept in parentheses ("options.machine.rotary_axes[0].letter must be A, B
/// or C" → "--rotary-axes (rotary_axes[0].letter) must be A, B or C"). The longest path
/// wins.
std::string NameFlags(const std::string& message, const std::vector<FieldFlag>& table);

}  // namespace cellpath::client
