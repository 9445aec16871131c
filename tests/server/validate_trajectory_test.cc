// ValidateTrajectory: the samples of a plan, sent back, give the plan's events.

#include <functional>

#include "proto/joint_sample_chunks.h"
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

// Streams settings, then the samples in chunks of `chunk`; `alter` (optional) may change
// each chunk (its index, the chunk) before it is sent.
Sent Validate(const std::string& cell, const v1::JointSampleChunk& all, int chunk = 500,
              bool settings = true,
              const std::function<void(int, v1::JointSampleChunk*)>& alter = {}) {
  grpc::ClientContext context;
  Sent sent;
  std::unique_ptr<grpc::ClientWriter<v1::ValidateTrajectoryRequest>> writer =
      SharedServer().trajectories().ValidateTrajectory(&context, &sent.response);
  v1::ValidateTrajectoryRequest message;
  if (settings) {
    message.mutable_settings()->set_cell_id(cell);
    writer->Write(message);
  }
  for (int first = 0, k = 0; first < all.sample_count(); first += chunk, ++k) {
    message.Clear();
    *message.mutable_sample_chunk() =
        api::SliceJointSamples(all, first, std::min(chunk, all.sample_count() - first));
    if (alter) alter(k, message.mutable_sample_chunk());
    if (!writer->Write(message)) break;
  }
  writer->WritesDone();
  sent.status = writer->Finish();
  return sent;
}

// A plan's samples as a ValidateTrajectory client sends them back.
v1::JointSampleChunk Returned(const PlanResult& plan, bool derivatives) {
  const v1::SampleChunk& r = plan.samples;
  v1::JointSampleChunk all;
  all.set_sample_count(r.sample_count());
  *all.mutable_times_s() = r.times_s();
  *all.mutable_joint_positions_deg() = r.joint_positions_deg();
  if (derivatives) {
    *all.mutable_joint_velocities_deg_per_s() = r.joint_velocities_deg_per_s();
    *all.mutable_joint_accelerations_deg_per_s2() = r.joint_accelerations_deg_per_s2();
  }
  *all.mutable_moves() = r.moves();
  *all.mutable_source_lines() = r.source_lines();
  return all;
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
    for (const v1::Event& e : plan.events) {
      // The feed schedule's slow-downs are the plan's own, like its notes.
      if (e.kind() != v1::EVENT_KIND_FEED_REDUCED) planned.push_back(key(e));
    }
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
  const v1::JointSampleChunk samples = Returned(plan, false);
  struct Case {
    const char* name;
    v1::JointSampleChunk samples;
    bool settings;
    std::function<void(int, v1::JointSampleChunk*)> alter;
    std::string fragment;
  };
  std::vector<Case> cases;
  cases.push_back({"no settings", samples, false, {}, "first message must carry settings"});
  cases.push_back({"no samples", {}, true, {}, "no samples"});
  cases.push_back({"a value short", samples, true,
                   [](int k, v1::JointSampleChunk* c) {
                     if (k == 0) c->mutable_joint_positions_deg()->RemoveLast();
                   },
                   "the chunk from samples[0]: sample_chunk.joint_positions_deg has 599 values, "
                   "expected 600 (6 per sample)"});
  cases.push_back({"an empty chunk", samples, true,
                   [](int k, v1::JointSampleChunk* c) {
                     if (k == 1) c->set_sample_count(0);
                   },
                   "the chunk from samples[100]: sample_chunk.sample_count must be >= 1, got 0"});
  v1::JointSampleChunk nan = samples;
  nan.set_joint_positions_deg(6 * 3 + 2, std::nan(""));
  cases.push_back({"nan", nan, true, {}, "samples[3].joint_positions_deg[2] must be finite"});
  v1::JointSampleChunk backwards = samples;
  backwards.set_times_s(9, backwards.times_s(8));
  cases.push_back({"backwards", backwards, true, {}, "samples[9].t"});
  cases.push_back({"velocities in one chunk", samples, true,
                   [](int k, v1::JointSampleChunk* c) {
                     if (k != 1) return;
                     for (int i = 0; i < 6 * c->sample_count(); ++i) {
                       c->add_joint_velocities_deg_per_s(0);
                     }
                   },
                   "the chunk from samples[100]: sample_chunk.joint_velocities_deg_per_s has "});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Sent sent = Validate("paper", c.samples, 100, c.settings, c.alter);
    EXPECT_EQ(sent.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << sent.status.error_message();
    EXPECT_NE(sent.status.error_message().find(c.fragment), std::string::npos)
        << sent.status.error_message();
    // The server keeps serving.
    EXPECT_TRUE(Validate("paper", samples).status.ok());
  }
  EXPECT_EQ(Validate("nowhere", samples).status.error_code(), grpc::StatusCode::NOT_FOUND);
}

}  // namespace
}  // namespace cellpath::server
