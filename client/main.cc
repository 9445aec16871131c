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
// rpc.h (kConnectionUsage). Exit codes: 0 pass, 1 violations, 2 bad input (one message naming
// the file, line and field; also a failed TLS handshake and UNAUTHENTICATED, with what to
// pass), 3 no server, 4 not finished (a busy server, a cancellation by the server, an internal
// error: a retry may succeed), 5 the deadline passed (--timeout or the server's time limit),
// 130 stopped by SIGINT (Ctrl-C). After 4, 5 and 130 the files written (--out, --json) say
// that they are incomplete and why.

#include <cstring>
#include <iostream>
#include <string>

#include "client/commands.h"
#include "client/rpc.h"

namespace {

constexpr char kUsage[] =
    "usage: cellpath <command> [options]   (--server ADDR, default 127.0.0.1:50051)\n"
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

int main(int argc, char** argv) {
  using namespace cellpath::client;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::cerr << kUsage << kConnectionUsage;
    return argc < 2 ? kExitBadInput : kExitPass;
  }
  const std::string command = argv[1];
  if (command == "cells") return RunCells(argc, argv);
  if (command == "plan") return RunPlan(argc, argv, false);
  if (command == "validate") return RunPlan(argc, argv, true);
  if (command == "ik") return RunIk(argc, argv);
  if (command == "regress") return RunRegress(argc, argv);
  std::cerr << kUsage;
  return Fail("unknown command '" + command + "'");
}
