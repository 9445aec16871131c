#pragma once
// The collision world of a job (plan_job.cc, validation_job.cc): the cell's, or one of its
// own with the workpiece replaced.

#include <memory>

#include "absl/status/statusor.h"
#include "core/cell/prepared_cell.h"

namespace cellpath::core::internal {

// &cell.world() when `workpiece` is empty; else a world with the workpiece replaced, kept in
// *own. @returns PreparedCell::WorldWithWorkpiece's errors.
inline absl::StatusOr<const CollisionWorld*> JobWorld(const PreparedCell& cell,
                                                      const WorkpieceOverride& workpiece,
                                                      std::unique_ptr<CollisionWorld>* own) {
  if (workpiece.empty()) return &cell.world();
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world = cell.WorldWithWorkpiece(workpiece);
  if (!world.ok()) return world.status();
  *own = std::move(*world);
  return own->get();
}

}  // namespace cellpath::core::internal
