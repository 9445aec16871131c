// ValidateTrajectory: the samples of a plan, sent back, give the plan's events.

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::CellToolpathRequest;
using testing::Plan;
using testing::PlanResult;
using testing::SharedServer;

struct Sent {
  grpc::Status status;
  v1::ValidateTrajectoryResponse response;
};

// Streams settings, then the samples in chunks of `chunk`.
Sent Validate(const std::string& cell, const std::vector<v1::JointSample>& samples,
              size_t chunk = 500, bool settings = true) {
  grpc::ClientContext context;
  Sent sent;
  std::unique_ptr<grpc::ClientWriter<v1::ValidateTrajectoryRequest>> writer =
      SharedServer().trajectories().ValidateTrajectory(&context, &sent.response);
  v1::ValidateTrajectoryRequest message;
  if (settings) {
    message.mutable_settings()->set_cell_id(cell);
    writer->Write(message);
  }
  for (size_t first = 0; first < samples.size(); first += chunk) {
    message.Clear();
    for (size_t i = first; i < std::min(samples.size(), first + chunk); ++i) {
      *message.mutable_sample_chunk()->add_samples() = samples[i];
    }
    if (!writer->Write(message)) break;
  }
  writer->WritesDone();
  sent.status = writer->Finish();
  return sent;
}

std::vector<v1::JointSample> Returned(const PlanResult& plan, bool derivatives) {
  std::vector<v1::JointSample> samples;
  const v1::SampleChunk& r = plan.samples;
  const auto joints = [](const google::protobuf::RepeatedField<double>& column, int i,
                         google::protobuf::RepeatedField<double>* out) {
    out->Add(column.begin() + 6 * i, column.begin() + 6 * i + 6);
  };
  for (int i = 0; i < r.sample_count(); ++i) {
    v1::JointSample j;
    j.set_t_s(r.times_s(i));
    joints(r.joint_positions_deg(), i, j.mutable_joint_positions_deg());
    if (derivatives) {
      joints(r.joint_velocities_deg_per_s(), i, j.mutable_joint_velocities_deg_per_s());
      joints(r.joint_accelerations_deg_per_s2(), i, j.mutable_joint_accelerations_deg_per_s2());
    }
    j.set_move(r.moves(i));
    j.set_source_line(r.source_lines(i));
    samples.push_back(j);
  }
  return samples;
}

TEST(ValidateTrajectoryTest, PlannedSamplesGiveThePlansEvents) {
  for (const auto& [cell, toolpath] :
       std::vector<std::pair<std::string, std::string>>{{"paper", "table3"},
                                                        {"violations", "velocity_limit"},
                                                        {"violations", "thin_plate"},
                                                        {"violations", "wrist_singularity"}}) {
    SCOPED_TRACE(toolpath);
    const PlanResult plan =
        Plan(SharedServer().trajectories(), CellToolpathRequest(cell, toolpath));
    ASSERT_TRUE(plan.status.ok()) << plan.status.error_message();
    const Sent sent = Validate(cell, Returned(plan, true));
    ASSERT_TRUE(sent.status.ok()) << sent.status.error_message();
    EXPECT_EQ(sent.response.sample_count(), plan.samples.sample_count());
    EXPECT_EQ(sent.response.summary().pass(), plan.summary.validation().pass());
    // Every event of the plan that a trajectory without its plan can show (not the planner's
    // own notes: unreachable, deviation) comes back with its kind, move, line and bodies.
    auto key = [](const v1::Event& e) {
      return v1::EventKind_Name(e.kind()) + " " + std::to_string(e.move()) + " " +
             std::to_string(e.source_line()) + " " + e.body_a() + " " + e.body_b() + " " +
             e.joint_name();
    };
    std::vector<std::string> planned, returned;
    for (const v1::Event& e : plan.events) planned.push_back(key(e));
    for (const v1::Event& e : sent.response.events()) returned.push_back(key(e));
    std::sort(planned.begin(), planned.end());
    std::sort(returned.begin(), returned.end());
    EXPECT_EQ(returned, planned);
  }
}

TEST(ValidateTrajectoryTest, PositionsAloneAreDifferentiated) {
  const PlanResult plan =
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table3"));
  ASSERT_TRUE(plan.status.ok());
  const Sent sent = Validate("paper", Returned(plan, false), 97);
  ASSERT_TRUE(sent.status.ok()) << sent.status.error_message();
  for (const v1::Event& e : sent.response.events()) {
    EXPECT_NE(e.kind(), v1::EVENT_KIND_VELOCITY_LIMIT) << e.message();
  }
  ASSERT_EQ(sent.response.summary().joint_ratios_size(), 6);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(sent.response.summary().joint_ratios(j).velocity_ratio(),
                plan.summary.validation().joint_ratios(j).velocity_ratio(), 0.01);
  }
}

TEST(ValidateTrajectoryTest, BadStreamsAreInvalidArguments) {
  const PlanResult plan =
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table1"));
  ASSERT_TRUE(plan.status.ok());
  std::vector<v1::JointSample> samples = Returned(plan, false);
  struct Case {
    const char* name;
    std::vector<v1::JointSample> samples;
    bool settings;
    grpc::StatusCode code;
    std::string fragment;
  };
  std::vector<Case> cases;
  cases.push_back({"no settings", samples, false, grpc::StatusCode::INVALID_ARGUMENT,
                   "first message must carry settings"});
  cases.push_back({"no samples", {}, true, grpc::StatusCode::INVALID_ARGUMENT, "no samples"});
  std::vector<v1::JointSample> five = samples;
  five[7].mutable_joint_positions_deg()->RemoveLast();
  cases.push_back({"five joints", five, true, grpc::StatusCode::INVALID_ARGUMENT,
                   "samples[7].joint_positions_deg has 5 values, expected 6"});
  std::vector<v1::JointSample> nan = samples;
  nan[3].mutable_joint_positions_deg()->Set(2, std::nan(""));
  cases.push_back({"nan", nan, true, grpc::StatusCode::INVALID_ARGUMENT,
                   "samples[3].joint_positions_deg[2] must be finite"});
  std::vector<v1::JointSample> backwards = samples;
  backwards[9].set_t_s(backwards[8].t_s());
  cases.push_back(
      {"backwards", backwards, true, grpc::StatusCode::INVALID_ARGUMENT, "samples[9].t"});
  std::vector<v1::JointSample> mixed = samples;
  for (int j = 0; j < 6; ++j) mixed[4].add_joint_velocities_deg_per_s(0);
  cases.push_back({"velocities on one sample", mixed, true, grpc::StatusCode::INVALID_ARGUMENT,
                   "samples[4].joint_velocities_deg_per_s has 6 values, expected 0"});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Sent sent = Validate("paper", c.samples, 100, c.settings);
    EXPECT_EQ(sent.status.error_code(), c.code) << sent.status.error_message();
    EXPECT_NE(sent.status.error_message().find(c.fragment), std::string::npos)
        << sent.status.error_message();
    // The server keeps serving.
    EXPECT_TRUE(Validate("paper", samples).status.ok());
  }
  EXPECT_EQ(Validate("nowhere", samples).status.error_code(), grpc::StatusCode::NOT_FOUND);
}

}  // namespace
}  // namespace cellpath::server
