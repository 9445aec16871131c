// cellpath: the command-line client of cellpathd (the cellpath.v1 gRPC API).
//
//   cellpath cells [CELL_ID]                       cells the server knows, or one in detail
//   cellpath plan --cell ID --toolpath FILE        plan and sample; summary, --out CSV
//   cellpath validate --cell ID --toolpath FILE    plan, sample and validate; events, --json
//   cellpath validate --cell ID --trajectory CSV   validate an existing joint trajectory
//   cellpath ik --cell ID --pose x,y,z,a,b,c       every IK solution of a TCP pose
//   cellpath regress DIR [--bless]                 replay the cell fixtures under DIR
//
// Every command takes --server ADDR (default 127.0.0.1:50051) and the TLS and token flags of
// rpc.h (kConnectionUsage), before or after the command name (--json too). Exit codes: 0 pass, 1
// violations, 2 bad input (one message naming the file, line and field; also a failed TLS handshake
// and UNAUTHENTICATED, with what to pass), 3 no server, 4 not finished (a busy server, a
// cancellation by the server, an internal error: a retry may succeed), 5 the deadline passed
// (--timeout or the server's time limit), 130 stopped by SIGINT (Ctrl-C). After 4, 5 and 130 the
// files written (--out, --json) say that they are incomplete and why.

#include <iostream>
#include <string>
#include <vector>

#include "client/commands.h"
#include "client/flags.h"
#include "client/rpc.h"

namespace {

constexpr char kUsage[] =
    "usage: cellpath [global flags] <command> [options]   (global flags, before or after the\n"
    "       command: the connection flags below and --json; --server ADDR, default\n"
    "       127.0.0.1:50051)\n"
    "  cells [CELL_ID] [--json]                    cells the server knows, or one in detail\n"
    "  plan --cell ID --toolpath FILE [...]        plan and sample a toolpath\n"
    "  validate --cell ID --toolpath FILE [...]    plan, sample and validate a toolpath\n"
    "  validate --cell ID --trajectory traj.csv    validate an existing joint trajectory\n"
    "  ik --cell ID --pose x,y,z,alpha,beta,gamma  every IK solution of a TCP pose\n"
    "  regress DIR [--bless]                       replay every cell fixture under DIR\n"
    "Run `cellpath <command> --help` for its options.\n"
    "Exit codes: 0 pass, 1 violations, 2 bad input, 3 server unreachable, 4 not finished\n"
    "(server busy, cancelled by the server, internal error: retry may succeed), 5 deadline\n"
    "passed (--timeout or the server's time limit), 130 interrupted (Ctrl-C); after 4, 5\n"
    "and 130 the files written are marked incomplete.\n";

}  // namespace

int main(int original_argc, char** original_argv) {
  using namespace cellpath::client;
  // Global flags before the command mean what they mean after it.
  std::vector<std::string> args;
  bool help = false;
  if (std::string error = MoveGlobalFlagsAfterCommand(original_argc, original_argv, &args, &help);
      !error.empty()) {
    std::cerr << kUsage;
    return Fail(error);
  }
  if (args.size() < 2 || help) {
    std::cerr << kUsage << kConnectionUsage;
    return help ? kExitPass : kExitBadInput;
  }
  std::vector<char*> pointers;
  for (std::string& arg : args) pointers.push_back(arg.data());
  pointers.push_back(nullptr);
  const int argc = static_cast<int>(args.size());
  char** argv = pointers.data();
  const std::string command = argv[1];
  if (command == "cells") return RunCells(argc, argv);
  if (command == "plan") return RunPlan(argc, argv, false);
  if (command == "validate") return RunPlan(argc, argv, true);
  if (command == "ik") return RunIk(argc, argv);
  if (command == "regress") return RunRegress(argc, argv);
  std::cerr << kUsage;
  return Fail("unknown command '" + command + "'");
}
