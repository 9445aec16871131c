#pragma once
// `cellpath validate`: collision scene from the cell, validation of the planned trajectory,
// the summary and the events as a table, and optionally a JSON report.

#include <string>

#include "client/job.h"

namespace cellpath::client {

/// Validates a planned job. Returns kExitPass, kExitViolation, or kExitBadInput with
/// `error` set (a mesh or the OctoMap of the cell could not be loaded, a file not written).
int RunValidation(const JobArgs& args, Job* job, std::string* error);

}  // namespace cellpath::client
