#pragma once
/// Mesh parsing of untrusted bytes in a worker process under limits. assimp has no limits of
/// its own: a deeply nested COLLADA file overflows its stack, some broken files make it spin
/// or allocate without end, and none of that can be stopped inside the caller's process. A
/// MeshSandbox runs the same parse (LoadMesh / LoadMeshFromMemory, in process) in a worker
/// executable, `cellpath-mesh-worker`, and takes back only checked triangles.
///
/// - The worker is started with posix_spawn (fork + exec: no fork without exec in a
///   multithreaded caller), with the default signal dispositions and an empty signal mask,
///   stdin/stdout/stderr on /dev/null, a socket to the caller on fd 3 and no other file
///   descriptor; it dies with the thread that started it (PR_SET_PDEATHSIG).
/// - Before it reads a byte of the request, the caller sets its limits (prlimit): address space
///   (RLIMIT_AS; not in sanitizer builds, whose shadow memory needs terabytes), CPU time per
///   mesh (RLIMIT_CPU), stack (RLIMIT_STACK), no core file (RLIMIT_CORE 0), no file written
///   (RLIMIT_FSIZE 0), 16 file descriptors. The caller also enforces a wall-clock timeout.
/// - The request (the file's path, or its bytes and name, and the MeshLoadOptions) goes over
///   the socket; the answer is the error (code and message) or the triangles. The caller
///   checks the answer as untrusted input: its framing, counts within the options' caps (the
///   worker is killed as soon as an answer states more), every vertex finite, every index in
///   range, and the message's length and characters.
/// - The worker is killed (SIGKILL) when the load's interrupt fires (checked every 10 ms while
///   waiting), when the timeout passes, or when its answer breaks the rules; it is always
///   reaped (no zombies).
/// - At most MeshSandboxLimits::max_workers run at once: further loads wait for a slot,
///   honouring their interrupt, so that many hostile requests cannot start many processes.
///
/// A crashed or stopped parse is an InvalidArgumentError naming the mesh and what happened,
/// e.g. "part.dae: the mesh parser crashed (SIGSEGV; e.g. a file nested too deeply)" or
/// "part.obj: the mesh parser was stopped after 30.6 s of CPU (its limit)"; an interrupt gives its
/// DeadlineExceededError or CancelledError ("part.obj: the deadline passed before the mesh
/// parse finished"). A worker that cannot be started is an InternalError.
///
/// Use: set MeshLoadOptions::sandbox (one worker per mesh), or open a Session to parse a
/// series of meshes (a cell's) in one worker. The sandbox holds no process-global state; one
/// object is shared by all threads.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/scene/mesh.h"

namespace cellpath::core {

namespace internal {
class WorkerProcess;
struct SessionAccess;
}  // namespace internal

struct MeshSandboxLimits {
  /// Address space of a worker (RLIMIT_AS) [bytes]. assimp needs about 2 kB per triangle of a
  /// binary STL whose corners are not shared (a 200,000-facet file peaks at 430 MB resident).
  std::uint64_t address_space_bytes = std::uint64_t{2} << 30;
  /// CPU time per mesh [s], at least 1: a worker's RLIMIT_CPU is cpu_seconds + 1, and a
  /// session replaces a worker that has used more than 1 s before its next mesh, so each mesh
  /// gets between cpu_seconds and cpu_seconds + 1.
  int cpu_seconds = 30;
  /// Stack of a worker (RLIMIT_STACK) [bytes].
  std::uint64_t stack_bytes = std::uint64_t{8} << 20;
  /// Wall-clock time per mesh, from sending the request to the end of the answer.
  std::chrono::milliseconds timeout{60'000};
  /// Most workers running at once, at least 1.
  int max_workers = 2;
};

class MeshSandbox {
 public:
  /// A sandbox running the worker executable at `worker_path` (DefaultMeshWorkerPath() for
  /// this build's). Starts the worker once to check that it is one and speaks this protocol.
  /// @returns InvalidArgumentError for limits out of range, NotFoundError when the path is not
  ///          an executable file, FailedPreconditionError when it does not answer as a worker.
  static absl::StatusOr<std::unique_ptr<MeshSandbox>> Create(const std::string& worker_path,
                                                             const MeshSandboxLimits& limits = {});
  ~MeshSandbox();
  MeshSandbox(const MeshSandbox&) = delete;
  MeshSandbox& operator=(const MeshSandbox&) = delete;

  const std::string& worker_path() const { return worker_path_; }
  const MeshSandboxLimits& limits() const { return limits_; }
  /// Worker processes alive now (started and not reaped yet), and started since Create.
  int live_workers() const { return live_.load(); }
  std::int64_t started_workers() const { return started_.load(); }

  /// One worker for a series of meshes, started by the first load and ended (reaped, its slot
  /// freed) by the destructor, so that a cell's meshes cost one process start. Each load
  /// behaves as LoadMesh / LoadMeshFromMemory with options.sandbox set (options.sandbox itself
  /// is ignored); its limits (CPU, timeout) apply per mesh. A worker that crashed or was
  /// stopped is replaced by the next load. Use a session from one thread at a time, and from
  /// the thread that made its first load (the worker dies with that thread).
  class Session {
   public:
    explicit Session(const MeshSandbox& sandbox);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path,
                                          const MeshLoadOptions& options = {});
    absl::StatusOr<TriangleMesh> LoadMeshFromMemory(std::string_view data, const std::string& name,
                                                    const MeshLoadOptions& options = {});

   private:
    friend struct internal::SessionAccess;
    const MeshSandbox& sandbox_;
    bool slot_ = false;  // holds one of the sandbox's max_workers slots
    std::unique_ptr<internal::WorkerProcess> worker_;
  };

 private:
  friend struct internal::SessionAccess;
  MeshSandbox(std::string worker_path, const MeshSandboxLimits& limits);
  // Takes a worker slot, waiting while all are taken, until `interrupt` fires.
  absl::Status AcquireSlot(const Interrupt* interrupt, const std::string& name) const;
  void ReleaseSlot() const;

  std::string worker_path_;
  MeshSandboxLimits limits_;
  mutable std::mutex mutex_;
  mutable std::condition_variable slot_freed_;
  mutable int free_slots_ = 0;
  mutable std::atomic<int> live_{0};
  mutable std::atomic<std::int64_t> started_{0};
};

/// The worker executable: `cellpath-mesh-worker` next to this process's executable
/// (/proc/self/exe), else the one this build made (its path compiled in); empty when neither
/// is an executable file.
std::string DefaultMeshWorkerPath();

}  // namespace cellpath::core
