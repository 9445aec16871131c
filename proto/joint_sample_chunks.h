#pragma once
// Helpers on the wire types of the API that the client and the server's tests share.

#include "cellpath/v1/trajectory_service.pb.h"

namespace cellpath::api {

/// Samples [first, first + count) of `samples` (a JointSampleChunk holding a whole
/// trajectory, column by column) as one chunk of a ValidateTrajectory stream; columns that
/// are empty stay empty.
v1::JointSampleChunk SliceJointSamples(const v1::JointSampleChunk& samples, int first, int count);

}  // namespace cellpath::api
