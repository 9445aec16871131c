#pragma once
// The parts of the mesh sandbox that mesh.cc, the worker's main() and the tests share.

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/scene/mesh.h"
#include "core/scene/mesh_sandbox.h"

namespace cellpath::core::internal {

// What a worker is asked to parse: the file at `path`, or `data` (in_memory) named `name`.
// `name` names the mesh in the caller's messages either way.
struct MeshRequest {
  bool in_memory = false;
  std::string path;
  std::string name;
  std::string_view data;
  MeshLoadOptions options;  // its sandbox and interrupt stay with the caller
};

struct SessionAccess {
  // Takes a slot (waiting until `interrupt` fires) and starts the session's worker, unless
  // it has both.
  static absl::Status Start(MeshSandbox::Session& session, const Interrupt* interrupt,
                            const std::string& name);
  // Parses `request` in the session's worker (taking a slot and starting one first), under
  // the request's options.interrupt.
  static absl::StatusOr<TriangleMesh> Parse(MeshSandbox::Session& session,
                                            const MeshRequest& request);
};

// LoadMesh and LoadMeshFromMemory (mesh.cc): their checks, then the parse in `session` when
// given, else in a session of options.sandbox when set, else in this process.
absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options,
                                      MeshSandbox::Session* session);
absl::StatusOr<TriangleMesh> LoadMeshFromMemory(std::string_view data, const std::string& name,
                                                const MeshLoadOptions& options,
                                                MeshSandbox::Session* session);

// The worker's side of the protocol on the socket `fd`: a hello, then one answer per request
// (the in-process LoadMesh / LoadMeshFromMemory) until the caller closes the socket.
// @returns the worker's exit code: 0 when the caller closed, 2 for a broken request.
int RunMeshWorker(int fd);

}  // namespace cellpath::core::internal
