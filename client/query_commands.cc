// cellpath cells / cellpath ik: the CellService and KinematicsService queries.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cellpath/v1/cell_service.grpc.pb.h"
#include "cellpath/v1/kinematics_service.grpc.pb.h"
#include "client/commands.h"
#include "client/flags.h"
#include "client/report.h"
#include "client/rpc.h"

namespace cellpath::client {

std::string CellIdFromFlag(const std::string& value);  // plan_command.cc

namespace {

constexpr std::chrono::milliseconds kConnectTimeout(3000);
constexpr std::chrono::seconds kQueryDeadline(60);

void PrintPose(const char* label, const v1::Pose& pose) {
  const v1::Position& p = pose.position();
  const v1::Quaternion& q = pose.orientation();
  std::printf("%-17s [%.3f, %.3f, %.3f] mm, q = (%.6f, %.6f, %.6f, %.6f) in %s\n", label, p.x_mm(),
              p.y_mm(), p.z_mm(), q.w(), q.x(), q.y(), q.z(), v1::Frame_Name(pose.frame()).c_str());
}

// The solver family as the CLI names it.
const char* SolverName(v1::SolverKind kind) {
  switch (kind) {
    case v1::SOLVER_KIND_ANALYTIC:
      return "analytic OPW";
    case v1::SOLVER_KIND_THREE_PARALLEL:
      return "analytic three-parallel";
    case v1::SOLVER_KIND_NUMERIC:
      return "numeric";
    default:
      return "unknown";
  }
}

// Why the server chose the family (a server before solver_reason existed sends only
// numeric_reason).
template <typename Message>
std::string SolverReason(const Message& message) {
  const std::string& reason =
      message.solver_reason().empty() ? message.numeric_reason() : message.solver_reason();
  if (message.configurations_defined()) return reason;
  return reason + (reason.empty() ? "" : "; ") + "no configurations";
}

void PrintCell(const v1::Cell& cell) {
  std::printf("cell              %s (%s)\n", cell.cell_id().c_str(), cell.name().c_str());
  if (!cell.description().empty())
    std::printf("                  %s\n", cell.description().c_str());
  const v1::Robot& robot = cell.robot();
  std::printf("robot             %s (%s -> %s), %s IK: %s\n", robot.name().c_str(),
              robot.base_link().c_str(), robot.flange_link().c_str(),
              SolverName(robot.solver_kind()), SolverReason(robot).c_str());
  std::printf("  %-10s %10s %10s %12s %14s %14s\n", "joint", "lower", "upper", "vel [deg/s]",
              "acc [deg/s^2]", "jerk [deg/s^3]");
  for (const v1::Joint& j : robot.joints()) {
    const v1::JointLimits& l = j.limits();
    std::printf("  %-10s %10.2f %10.2f %12.1f %14.1f %14.1f\n", j.name().c_str(), l.lower_deg(),
                l.upper_deg(), l.velocity_deg_per_s(), l.acceleration_deg_per_s2(),
                l.jerk_deg_per_s3());
  }
  for (const std::string& warning : cell.warnings()) std::printf("warning: %s\n", warning.c_str());
  if (cell.has_tool()) {
    std::printf("tool              %s (%d parts)\n", cell.tool().name().c_str(),
                cell.tool().parts_size());
    PrintPose("  tcp on flange", cell.tool().tcp_pose());
  }
  if (cell.has_workpiece()) {
    const v1::Workpiece& w = cell.workpiece();
    std::string shape = w.mesh_file_name();
    char size[128] = "";
    if (w.shape() == v1::FIXTURE_SHAPE_BOX) {
      std::snprintf(size, sizeof size, "box %g x %g x %g mm", w.box_size().x_mm(),
                    w.box_size().y_mm(), w.box_size().z_mm());
    } else if (w.shape() == v1::FIXTURE_SHAPE_CYLINDER) {
      std::snprintf(size, sizeof size, "cylinder r %g mm, length %g mm", w.radius_mm(),
                    w.length_mm());
    } else if (w.shape() == v1::FIXTURE_SHAPE_SPHERE) {
      std::snprintf(size, sizeof size, "sphere r %g mm", w.radius_mm());
    }
    if (size[0] != '\0') shape = size;
    std::printf("workpiece         %s (%s, %d triangles)\n", w.name().c_str(), shape.c_str(),
                w.triangle_count());
    PrintPose("  placement", cell.workpiece().pose());
  }
  for (const v1::Fixture& f : cell.fixtures()) {
    std::printf("fixture           %s (%s)\n", f.name().c_str(),
                f.mesh_file_name().empty() ? v1::FixtureShape_Name(f.shape()).c_str()
                                           : f.mesh_file_name().c_str());
  }
  for (const v1::CellToolpath& t : cell.toolpaths()) {
    std::printf("toolpath          %-24s %s\n", t.name().c_str(), t.description().c_str());
  }
}

bool ParsePose(const std::string& text, double values[6], std::string* error) {
  std::stringstream in(text);
  std::string field;
  int n = 0;
  while (std::getline(in, field, ',')) {
    if (n == 6) break;
    errno = 0;
    char* end = nullptr;
    values[n] = std::strtod(field.c_str(), &end);
    if (field.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(values[n])) {
      *error = "--pose field " + std::to_string(n + 1) + " is not a number: '" + field + "'";
      return false;
    }
    ++n;
  }
  if (n != 6 || in.good()) {
    *error = "--pose needs six numbers x,y,z,alpha,beta,gamma (mm, deg), got '" + text + "'";
    return false;
  }
  return true;
}

}  // namespace

int RunCells(int argc, char** argv) {
  FlagSpec spec;
  spec.values = {"--server"};
  spec.switches = {"--json"};
  spec.max_positional = 1;
  Flags flags;
  if (std::string error = ParseFlags(argc, argv, 2, spec, &flags); !error.empty()) {
    std::cerr << "usage: cellpath cells [CELL_ID] [--json] [--server ADDR]\n";
    return Fail(error);
  }
  std::string error;
  int connect_exit = kExitUnreachable;
  auto channel = Connect(flags, kConnectTimeout, &error, &connect_exit);
  if (!channel) return Fail(error, connect_exit);
  auto stub = v1::CellService::NewStub(channel);
  const bool json = flags.Has("--json");
  if (!flags.positional.empty()) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
    v1::GetCellRequest request;
    request.set_cell_id(CellIdFromFlag(flags.positional[0]));
    v1::GetCellResponse response;
    const grpc::Status status = stub->GetCell(&context, request, &response);
    if (!status.ok()) return Fail(status);
    if (json) {
      std::printf("%s\n", MessageJson(response).c_str());
    } else {
      PrintCell(response.cell());
    }
    return kExitPass;
  }
  std::vector<v1::CellSummary> cells;
  std::string token;
  do {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
    v1::ListCellsRequest request;
    request.set_page_token(token);
    v1::ListCellsResponse response;
    const grpc::Status status = stub->ListCells(&context, request, &response);
    if (!status.ok()) return Fail(status);
    cells.insert(cells.end(), response.cells().begin(), response.cells().end());
    token = response.next_page_token();
  } while (!token.empty());
  if (json) {
    v1::ListCellsResponse all;
    for (const v1::CellSummary& c : cells) *all.add_cells() = c;
    std::printf("%s\n", MessageJson(all).c_str());
    return kExitPass;
  }
  const auto state = [](const v1::CellSummary& c) {
    switch (c.load_state()) {
      case v1::CELL_LOAD_STATE_LOADED:
        return "loaded";
      case v1::CELL_LOAD_STATE_LOADING:
        return "loading";
      case v1::CELL_LOAD_STATE_FAILED:
        return "failed";
      default:
        return "-";
    }
  };
  std::printf("%-20s %-24s %-8s %s\n", "cell", "robot", "loaded", "description");
  for (const v1::CellSummary& c : cells) {
    std::printf("%-20s %-24s %-8s %s\n", c.cell_id().c_str(), c.robot_name().c_str(), state(c),
                c.load_error().empty() ? c.description().c_str()
                                       : ("cannot load: " + c.load_error()).c_str());
  }
  return kExitPass;
}

int RunIk(int argc, char** argv) {
  FlagSpec spec;
  spec.values = {"--cell", "--pose", "--frame", "--server"};
  spec.switches = {"--json"};
  Flags flags;
  constexpr char kUsage[] =
      "usage: cellpath ik --cell ID --pose x,y,z,alpha,beta,gamma [--frame base|workpiece]\n"
      "                   [--json] [--server ADDR]\n";
  if (std::string error = ParseFlags(argc, argv, 2, spec, &flags); !error.empty()) {
    std::cerr << kUsage;
    return Fail(error);
  }
  if (!flags.Has("--cell") || !flags.Has("--pose")) {
    std::cerr << kUsage;
    return Fail("--cell and --pose are required");
  }
  double pose[6];
  std::string error;
  if (!ParsePose(flags.Get("--pose"), pose, &error)) return Fail(error);
  v1::SolveInverseKinematicsRequest request;
  request.set_cell_id(CellIdFromFlag(flags.Get("--cell")));
  v1::ToolPose* tcp = request.mutable_tcp_pose();
  tcp->mutable_position()->set_x_mm(pose[0]);
  tcp->mutable_position()->set_y_mm(pose[1]);
  tcp->mutable_position()->set_z_mm(pose[2]);
  tcp->mutable_paper_angles()->set_alpha_deg(pose[3]);
  tcp->mutable_paper_angles()->set_beta_deg(pose[4]);
  tcp->mutable_paper_angles()->set_gamma_deg(pose[5]);
  const std::string frame = flags.Get("--frame", "base");
  if (frame == "base") {
    request.set_frame(v1::FRAME_BASE);
  } else if (frame == "workpiece") {
    request.set_frame(v1::FRAME_WORKPIECE);
  } else {
    return Fail("--frame must be base or workpiece, got '" + frame + "'");
  }
  int connect_exit = kExitUnreachable;
  auto channel = Connect(flags, kConnectTimeout, &error, &connect_exit);
  if (!channel) return Fail(error, connect_exit);
  auto stub = v1::KinematicsService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
  v1::SolveInverseKinematicsResponse response;
  const grpc::Status status = stub->SolveInverseKinematics(&context, request, &response);
  if (!status.ok()) {
    return Fail(
        grpc::Status(status.error_code(), NameFlags(status.error_message(), IkFieldFlags())));
  }
  if (flags.Has("--json")) {
    std::printf("%s\n", MessageJson(response).c_str());
    return kExitPass;
  }
  std::printf("%d solutions (%s solver: %s)\n", response.solutions_size(),
              SolverName(response.solver_kind()), SolverReason(response).c_str());
  if (response.solutions_size() == 0) return kExitPass;
  const bool configurations = response.configurations_defined();
  if (!configurations) std::printf("  (no configurations: the numeric solver defines none)\n");
  std::printf("  %3s %9s %9s %9s %9s %9s %9s  %8s %5s %5s  %s\n", "#", "j1 [deg]", "j2", "j3", "j4",
              "j5", "j6", "shoulder", "elbow", "wrist", "limits");
  int n = 0;
  for (const v1::IkSolution& s : response.solutions()) {
    std::printf("  %3d", ++n);
    for (double q : s.joint_positions_deg()) std::printf(" %9.3f", q);
    const v1::Configuration& c = s.configuration();
    std::printf("  %8s %5s %5s  %s\n",
                !configurations    ? "-"
                : c.shoulder() > 0 ? "front"
                                   : "back",
                !configurations ? "-"
                : c.elbow() > 0 ? "up"
                                : "down",
                !configurations ? "-"
                : c.wrist() > 0 ? "+"
                                : "-",
                !s.within_limits()   ? "outside"
                : s.within_margins() ? "ok"
                                     : "in margin");
  }
  return kExitPass;
}

}  // namespace cellpath::client
