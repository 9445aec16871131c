#include "core/scene/mesh_sandbox.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <new>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/interrupt.h"
#include "core/scene/mesh_sandbox_internal.h"

extern char** environ;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CELLPATH_SHADOW_MEMORY 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define CELLPATH_SHADOW_MEMORY 1
#endif
#endif

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// The protocol. Both ends are this build on this machine: native byte order.

constexpr std::uint32_t kHelloMagic = 0x4f4c4548;    // "HELO"
constexpr std::uint32_t kRequestMagic = 0x5153454d;  // "MESQ"
constexpr std::uint32_t kAnswerMagic = 0x4153454d;   // "MESA"
constexpr std::uint32_t kProtocolVersion = 1;
constexpr int kWorkerFd = 3;
constexpr std::size_t kMaxNameBytes = 4096;     // a name or a path
constexpr std::size_t kMaxMessageBytes = 2048;  // an error message of the worker
constexpr std::chrono::milliseconds kPollInterval{10};
constexpr char kWorkerName[] = "cellpath-mesh-worker";

// Fixed part of a request, then the name and the payload (the path, or the bytes).
struct RequestHead {
  std::uint32_t magic = kRequestMagic;
  std::uint32_t in_memory = 0;
  double unit = 1;
  double scale[3] = {1, 1, 1};
  std::uint64_t max_bytes = 0, max_vertices = 0, max_triangles = 0;
  std::uint32_t override_collada_unit = 0;
  std::uint32_t name_bytes = 0;
  std::uint64_t payload_bytes = 0;
};

// Fixed part of an answer: an error (ok = 0: code, then `message_bytes` of text) or a mesh
// (ok = 1: `vertices` × 3 doubles, then `triangles` × 3 int32).
struct AnswerHead {
  std::uint32_t magic = kAnswerMagic;
  std::uint32_t ok = 0;
  std::int32_t code = 0;
  std::uint32_t message_bytes = 0;
  std::uint64_t vertices = 0, triangles = 0;
};

struct Hello {
  std::uint32_t magic = kHelloMagic;
  std::uint32_t version = kProtocolVersion;
};

// ---------------------------------------------------------------------------------------------
// The worker's side: blocking I/O on its socket.

bool WriteAll(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t done = ::write(fd, p, n);
    if (done < 0 && errno == EINTR) continue;
    if (done <= 0) return false;
    p += done;
    n -= static_cast<std::size_t>(done);
  }
  return true;
}

// 1: read all n bytes; 0: the peer closed before the first byte; -1: error or a cut-off read.
int ReadAll(int fd, void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::read(fd, p + done, n - done);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return -1;
    if (got == 0) return done == 0 ? 0 : -1;
    done += static_cast<std::size_t>(got);
  }
  return 1;
}

bool WriteError(int fd, const absl::Status& status) {
  std::string message(status.message().substr(0, kMaxMessageBytes));
  AnswerHead head;
  head.ok = 0;
  head.code = static_cast<std::int32_t>(status.code());
  head.message_bytes = static_cast<std::uint32_t>(message.size());
  return WriteAll(fd, &head, sizeof(head)) && WriteAll(fd, message.data(), message.size());
}

bool WriteMesh(int fd, const TriangleMesh& mesh) {
  AnswerHead head;
  head.ok = 1;
  head.vertices = mesh.vertices.size();
  head.triangles = mesh.triangles.size();
  if (!WriteAll(fd, &head, sizeof(head))) return false;
  constexpr std::size_t kChunk = 4096;
  std::vector<double> coordinates;
  coordinates.reserve(3 * kChunk);
  for (std::size_t i = 0; i < mesh.vertices.size(); i += kChunk) {
    coordinates.clear();
    const std::size_t end = std::min(mesh.vertices.size(), i + kChunk);
    for (std::size_t k = i; k < end; ++k) {
      for (int c = 0; c < 3; ++c) coordinates.push_back(mesh.vertices[k][c]);
    }
    if (!WriteAll(fd, coordinates.data(), coordinates.size() * sizeof(double))) return false;
  }
  static_assert(sizeof(std::array<int, 3>) == 3 * sizeof(std::int32_t));
  return WriteAll(fd, mesh.triangles.data(), mesh.triangles.size() * sizeof(std::array<int, 3>));
}

// ---------------------------------------------------------------------------------------------
// The caller's side.

std::string SignalName(int signal) {
  const char* abbreviation = ::sigabbrev_np(signal);
  return abbreviation != nullptr ? absl::StrCat("SIG", abbreviation)
                                 : absl::StrCat("signal ", signal);
}

// CPU time [s] a live process has used, from /proc/<pid>/stat (utime + stime); 0 if unknown.
double CpuSecondsOf(pid_t pid) {
  const std::string path = absl::StrCat("/proc/", pid, "/stat");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  std::array<char, 1024> buffer{};
  const ssize_t got = ::read(fd, buffer.data(), buffer.size() - 1);
  ::close(fd);
  if (got <= 0) return 0;
  const std::string_view text(buffer.data(), static_cast<std::size_t>(got));
  const std::size_t paren = text.rfind(')');
  if (paren == std::string_view::npos) return 0;
  // After "pid (comm) ": state is field 3, utime field 14, stime field 15.
  const char* p = buffer.data() + paren + 1;
  unsigned long long utime = 0, stime = 0;
  for (int field = 3; field <= 15; ++field) {
    while (*p == ' ') ++p;
    const unsigned long long value = std::strtoull(p, nullptr, 10);
    if (field == 14) utime = value;
    if (field == 15) stime = value;
    while (*p != ' ' && *p != '\0') ++p;
  }
  const long ticks = ::sysconf(_SC_CLK_TCK);
  return ticks > 0 ? static_cast<double>(utime + stime) / static_cast<double>(ticks) : 0;
}

// A message of the worker as text for ours: printable ASCII, at most kMaxMessageBytes.
std::string Printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    out.push_back(u >= 0x20 && u < 0x7f ? c : '?');
  }
  return out;
}

bool IsExecutableFile(const std::string& path) {
  struct stat info {};
  return !path.empty() && ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
         ::access(path.c_str(), X_OK) == 0;
}

}  // namespace

namespace internal {

// One running worker process and the caller's end of its socket.
class WorkerProcess {
 public:
  // Why a wait for the worker ended early.
  enum class Stop { kNone, kInterrupt, kTimeout, kClosed };

  static absl::StatusOr<std::unique_ptr<WorkerProcess>> Start(const MeshSandbox& sandbox,
                                                              std::atomic<int>* live,
                                                              std::atomic<std::int64_t>* started,
                                                              const Interrupt* interrupt,
                                                              const std::string& name) {
    const MeshSandboxLimits& limits = sandbox.limits();
    int sockets[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0) {
      return absl::InternalError(
          absl::StrCat(name, ": cannot start the mesh parser: socketpair: ", std::strerror(errno)));
    }
    int child_end = sockets[1];
    if (child_end <= kWorkerFd) {  // dup2 onto itself would keep close-on-exec
      const int moved = ::fcntl(child_end, F_DUPFD_CLOEXEC, kWorkerFd + 1);
      ::close(child_end);
      child_end = moved;
    }
    std::unique_ptr<WorkerProcess> worker(new WorkerProcess(limits, live));
    worker->fd_ = sockets[0];
    if (child_end < 0 || ::fcntl(worker->fd_, F_SETFL, O_NONBLOCK) != 0) {
      if (child_end >= 0) ::close(child_end);
      return absl::InternalError(
          absl::StrCat(name, ": cannot start the mesh parser: fcntl: ", std::strerror(errno)));
    }

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, child_end, kWorkerFd);
    posix_spawn_file_actions_addclosefrom_np(&actions, kWorkerFd + 1);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attributes, &none);
    posix_spawnattr_setsigdefault(&attributes, &all);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

    const std::string parent = std::to_string(::getpid());
    const std::string fd = std::to_string(kWorkerFd);
    std::string path = sandbox.worker_path();
    std::vector<char*> argv = {path.data(),
                               const_cast<char*>("--fd"),
                               const_cast<char*>(fd.c_str()),
                               const_cast<char*>("--parent"),
                               const_cast<char*>(parent.c_str()),
                               nullptr};
    // Only the sanitizers' settings pass (they matter in sanitizer builds of the tests).
    std::vector<std::string> variables;
    for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
      const std::string_view entry(*e);
      const std::string_view key = entry.substr(0, entry.find('='));
      if (key.ends_with("SAN_OPTIONS")) variables.emplace_back(entry);
    }
#ifdef CELLPATH_SHADOW_MEMORY
    // A sanitizer would turn a crash into a report and exit code 1: let the signal kill the
    // worker, so that the caller names it as in a normal build.
    for (const char* key : {"ASAN_OPTIONS", "TSAN_OPTIONS"}) {
      const std::string prefix = absl::StrCat(key, "=");
      auto it = std::find_if(variables.begin(), variables.end(),
                             [&](const std::string& v) { return v.starts_with(prefix); });
      if (it == variables.end()) it = variables.insert(variables.end(), prefix);
      *it += ":handle_segv=0:handle_sigbus=0:handle_abort=0:detect_leaks=0";
    }
#endif
    std::vector<char*> environment;
    for (std::string& v : variables) environment.push_back(v.data());
    environment.push_back(nullptr);
    pid_t pid = -1;
    const int spawned =
        ::posix_spawn(&pid, path.c_str(), &actions, &attributes, argv.data(), environment.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    ::close(child_end);
    if (spawned != 0) {
      return absl::InternalError(absl::StrCat(name, ": cannot start the mesh parser ",
                                              sandbox.worker_path(), ": ", std::strerror(spawned)));
    }
    worker->pid_ = pid;
    live->fetch_add(1);
    started->fetch_add(1);

    // The limits hold before the worker reads a byte of the request.
    struct Limit {
      int resource;
      rlim_t value;
      const char* what;
    };
    std::vector<Limit> limits_to_set = {
        {RLIMIT_CORE, 0, "RLIMIT_CORE"},
        {RLIMIT_FSIZE, 0, "RLIMIT_FSIZE"},
        {RLIMIT_NOFILE, 16, "RLIMIT_NOFILE"},
        {RLIMIT_STACK, static_cast<rlim_t>(limits.stack_bytes), "RLIMIT_STACK"},
    };
#ifndef CELLPATH_SHADOW_MEMORY
    limits_to_set.push_back(
        {RLIMIT_AS, static_cast<rlim_t>(limits.address_space_bytes), "RLIMIT_AS"});
#endif
    for (const Limit& limit : limits_to_set) {
      const struct rlimit value = {limit.value, limit.value};
      if (::prlimit(pid, static_cast<__rlimit_resource>(limit.resource), &value, nullptr) != 0) {
        const int error = errno;
        worker->Kill();
        return absl::InternalError(absl::StrCat(
            name, ": cannot limit the mesh parser: ", limit.what, ": ", std::strerror(error)));
      }
    }
    if (absl::Status s = worker->SetCpuLimit(name); !s.ok()) return s;

    Hello hello;
    worker->deadline_ = Clock::now() + limits.timeout;
    worker->interrupt_ = interrupt;
    if (const Stop stop = worker->Receive(&hello, sizeof(hello)); stop != Stop::kNone) {
      return worker->Failure(stop, name);
    }
    if (hello.magic != kHelloMagic || hello.version != kProtocolVersion) {
      worker->Kill();
      return absl::FailedPreconditionError(absl::StrCat(
          sandbox.worker_path(), " is not a mesh worker of protocol version ", kProtocolVersion));
    }
    return worker;
  }

  ~WorkerProcess() {
    if (fd_ >= 0) ::close(fd_);  // the worker reads the end of its requests and exits
    fd_ = -1;
    if (pid_ > 0) Reap(std::chrono::milliseconds(200));
  }

  bool dead() const { return pid_ <= 0; }
  // CPU time the worker has used so far [s].
  double cpu_seconds() const { return pid_ > 0 ? CpuSecondsOf(pid_) : 0; }

  absl::StatusOr<TriangleMesh> Parse(const MeshRequest& request) {
    const std::string& name = request.name;
    interrupt_ = request.options.interrupt;
    cpu_at_start_ = CpuSecondsOf(pid_);
    deadline_ = Clock::now() + limits_.timeout;

    const std::string_view payload =
        request.in_memory ? request.data : std::string_view(request.path);
    RequestHead head;
    head.in_memory = request.in_memory ? 1 : 0;
    head.unit = request.options.unit;
    for (int i = 0; i < 3; ++i) head.scale[i] = request.options.scale[i];
    head.max_bytes = request.options.max_bytes;
    head.max_vertices = request.options.max_vertices;
    head.max_triangles = request.options.max_triangles;
    head.override_collada_unit = request.options.override_collada_unit ? 1 : 0;
    head.name_bytes = static_cast<std::uint32_t>(std::min(name.size(), kMaxNameBytes));
    head.payload_bytes = payload.size();
    Stop stop = Send(&head, sizeof(head));
    if (stop == Stop::kNone) stop = Send(name.data(), head.name_bytes);
    if (stop == Stop::kNone) stop = Send(payload.data(), payload.size());
    if (stop != Stop::kNone) return Failure(stop, name);

    AnswerHead answer;
    if (stop = Receive(&answer, sizeof(answer)); stop != Stop::kNone) return Failure(stop, name);
    if (answer.magic != kAnswerMagic || answer.ok > 1) {
      return Invalid(name, "its framing is broken");
    }
    if (answer.ok == 0) {
      if (answer.message_bytes > kMaxMessageBytes) {
        return Invalid(name, absl::StrCat("its message has ", answer.message_bytes, " bytes"));
      }
      std::string message(answer.message_bytes, '\0');
      if (stop = Receive(message.data(), message.size()); stop != Stop::kNone) {
        return Failure(stop, name);
      }
      // LoadMesh gives these two; anything else is not the file's fault to report as such.
      const auto code = static_cast<absl::StatusCode>(answer.code);
      if (code != absl::StatusCode::kInvalidArgument && code != absl::StatusCode::kNotFound) {
        return Invalid(name, absl::StrCat("its status code is ", answer.code));
      }
      return absl::Status(code, Printable(message));
    }
    if (answer.vertices > request.options.max_vertices) {
      Kill();
      return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has ", answer.vertices,
                                                     " vertices, more than the ",
                                                     request.options.max_vertices, " allowed"));
    }
    if (answer.triangles > request.options.max_triangles) {
      Kill();
      return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has ", answer.triangles,
                                                     " triangles, more than the ",
                                                     request.options.max_triangles, " allowed"));
    }
    if (answer.triangles == 0) return Invalid(name, "it holds no triangles");

    TriangleMesh mesh;
    mesh.source = name;
    constexpr std::size_t kChunk = 4096;
    const std::size_t vertices = static_cast<std::size_t>(answer.vertices);
    const std::size_t triangles = static_cast<std::size_t>(answer.triangles);
    // Grown as the bytes arrive: a worker that states large counts and stalls holds little.
    mesh.vertices.reserve(std::min(vertices, kChunk));
    std::array<double, 3 * kChunk> coordinates;
    for (std::size_t i = 0; i < vertices; i += kChunk) {
      const std::size_t n = std::min(kChunk, vertices - i);
      if (stop = Poll(); stop == Stop::kNone) {
        stop = Receive(coordinates.data(), 3 * n * sizeof(double));
      }
      if (stop != Stop::kNone) {
        return Failure(stop, name);
      }
      for (std::size_t k = 0; k < n; ++k) {
        const Vector3 p(coordinates[3 * k], coordinates[3 * k + 1], coordinates[3 * k + 2]);
        if (!p.allFinite()) return Invalid(name, absl::StrCat("vertex ", i + k, " is not finite"));
        mesh.vertices.push_back(p);
      }
    }
    mesh.triangles.reserve(std::min(triangles, kChunk));
    std::array<std::array<int, 3>, kChunk> corners;
    for (std::size_t i = 0; i < triangles; i += kChunk) {
      const std::size_t n = std::min(kChunk, triangles - i);
      if (stop = Poll(); stop == Stop::kNone)
        stop = Receive(corners.data(), n * sizeof(corners[0]));
      if (stop != Stop::kNone) {
        return Failure(stop, name);
      }
      for (std::size_t k = 0; k < n; ++k) {
        for (int v : corners[k]) {
          if (v < 0 || static_cast<std::size_t>(v) >= vertices) {
            return Invalid(name,
                           absl::StrCat("triangle ", i + k, " names vertex ", v, " of ", vertices));
          }
        }
        mesh.triangles.push_back(corners[k]);
      }
    }
    return mesh;
  }

 private:
  WorkerProcess(const MeshSandboxLimits& limits, std::atomic<int>* live)
      : limits_(limits), live_(live) {}

  // RLIMIT_CPU, set once: one mesh's allowance and the second a session may have used
  // before it (SessionAccess::Start replaces a worker that has used more), then SIGXCPU;
  // SIGKILL a second later.
  absl::Status SetCpuLimit(const std::string& name) {
    cpu_limit_ = static_cast<rlim_t>(limits_.cpu_seconds) + 1;
    const struct rlimit value = {cpu_limit_, cpu_limit_ + 1};
    if (::prlimit(pid_, RLIMIT_CPU, &value, nullptr) != 0) {
      const int error = errno;
      Kill();
      return absl::InternalError(
          absl::StrCat(name, ": cannot limit the mesh parser: RLIMIT_CPU: ", std::strerror(error)));
    }
    return absl::OkStatus();
  }

  // kInterrupt once the interrupt has fired, kTimeout once the deadline has passed.
  Stop Poll() {
    if (interrupt_ != nullptr) {
      if (absl::Status s = interrupt_->Check("mesh parse"); !s.ok()) {
        interrupted_ = s;
        return Stop::kInterrupt;
      }
    }
    return Clock::now() >= deadline_ ? Stop::kTimeout : Stop::kNone;
  }

  // Waits until the socket is ready for `events`, the interrupt fires or the deadline passes.
  Stop Wait(short events) {
    while (true) {
      if (const Stop stop = Poll(); stop != Stop::kNone) return stop;
      const Clock::time_point now = Clock::now();
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline_ - now);
      struct pollfd p = {fd_, events, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(std::min(left, kPollInterval).count()) + 1);
      if (ready < 0 && errno != EINTR) return Stop::kClosed;
      if (ready > 0) return Stop::kNone;
    }
  }

  Stop Send(const void* data, std::size_t n) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      if (const Stop stop = Poll(); stop != Stop::kNone) return stop;
      const ssize_t done = ::send(fd_, p, n, MSG_NOSIGNAL);
      if (done > 0) {
        p += done;
        n -= static_cast<std::size_t>(done);
        continue;
      }
      if (done < 0 && errno == EINTR) continue;
      if (done < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (const Stop stop = Wait(POLLOUT); stop != Stop::kNone) return stop;
        continue;
      }
      return Stop::kClosed;  // EPIPE, ECONNRESET: the worker is gone
    }
    return Stop::kNone;
  }

  Stop Receive(void* data, std::size_t n) {
    char* p = static_cast<char*>(data);
    while (n > 0) {
      const ssize_t got = ::recv(fd_, p, n, 0);
      if (got > 0) {
        p += got;
        n -= static_cast<std::size_t>(got);
        continue;
      }
      if (got == 0) return Stop::kClosed;
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        if (const Stop stop = Wait(POLLIN); stop != Stop::kNone) return stop;
        continue;
      }
      return Stop::kClosed;
    }
    return Stop::kNone;
  }

  void Kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    Reap(std::chrono::milliseconds(0));
  }

  // Waits up to `grace` for the worker to exit, then kills it; always reaps it.
  void Reap(std::chrono::milliseconds grace) {
    if (pid_ <= 0) return;
    const Clock::time_point until = Clock::now() + grace;
    int status = 0;
    struct rusage usage {};
    pid_t done = 0;
    while ((done = ::wait4(pid_, &status, WNOHANG, &usage)) == 0 && Clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (done == 0) {
      ::kill(pid_, SIGKILL);
      while ((done = ::wait4(pid_, &status, 0, &usage)) < 0 && errno == EINTR) {
      }
    }
    status_ = status;
    cpu_used_ = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    pid_ = -1;
    live_->fetch_sub(1);
  }

  absl::Status Invalid(const std::string& name, const std::string& what) {
    Kill();
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": the mesh parser's answer is invalid: ", what));
  }

  // The error for a wait that ended early; the worker is reaped (killed if need be).
  absl::Status Failure(Stop stop, const std::string& name) {
    switch (stop) {
      case Stop::kNone:
        break;
      case Stop::kInterrupt:
        Kill();
        return absl::Status(interrupted_.code(), absl::StrCat(name, ": ", interrupted_.message()));
      case Stop::kTimeout:
        Kill();
        return absl::InvalidArgumentError(absl::StrCat(
            name, ": the mesh parser was stopped after ",
            std::chrono::duration<double>(limits_.timeout).count(), " s (its time limit)"));
      case Stop::kClosed:
        Reap(std::chrono::milliseconds(1000));
        break;
    }
    if (WIFEXITED(status_)) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh parser exited with status ",
                                                     WEXITSTATUS(status_), " before answering"));
    }
    const int signal = WIFSIGNALED(status_) ? WTERMSIG(status_) : 0;
    if (signal == SIGXCPU ||
        (signal == SIGKILL && cpu_used_ + 0.1 >= static_cast<double>(cpu_limit_))) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: the mesh parser was stopped after %.1f s of CPU (its limit)", name,
                          std::max(0.0, cpu_used_ - cpu_at_start_)));
    }
    std::string hint;
    if (signal == SIGSEGV || signal == SIGBUS) hint = "; e.g. a file nested too deeply";
    if (signal == SIGABRT) hint = "; e.g. out of memory";
    if (signal == SIGKILL) hint = "; e.g. by the system's out-of-memory killer";
    return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh parser ",
                                                   signal == SIGKILL ? "was killed" : "crashed",
                                                   " (", SignalName(signal), hint, ")"));
  }

  MeshSandboxLimits limits_;
  std::atomic<int>* live_;
  pid_t pid_ = -1;
  int fd_ = -1;
  rlim_t cpu_limit_ = 0;
  int status_ = 0;
  double cpu_used_ = 0;      // by the reaped worker, in all
  double cpu_at_start_ = 0;  // by the worker before this mesh
  const Interrupt* interrupt_ = nullptr;
  Clock::time_point deadline_;
  absl::Status interrupted_;
};

absl::Status SessionAccess::Start(MeshSandbox::Session& session, const Interrupt* interrupt,
                                  const std::string& name) {
  const MeshSandbox& sandbox = session.sandbox_;
  if (!session.slot_) {
    if (absl::Status s = sandbox.AcquireSlot(interrupt, name); !s.ok()) return s;
    session.slot_ = true;
  }
  // A worker that has used more than a second gets replaced, so that each mesh has at least
  // its full CPU allowance under the worker's one RLIMIT_CPU.
  constexpr double kMaxCpuBeforeMesh = 1.0;
  if (session.worker_ != nullptr && !session.worker_->dead() &&
      session.worker_->cpu_seconds() <= kMaxCpuBeforeMesh) {
    return absl::OkStatus();
  }
  session.worker_.reset();
  absl::StatusOr<std::unique_ptr<WorkerProcess>> worker =
      WorkerProcess::Start(sandbox, &sandbox.live_, &sandbox.started_, interrupt, name);
  if (!worker.ok()) return worker.status();
  session.worker_ = std::move(*worker);
  return absl::OkStatus();
}

absl::StatusOr<TriangleMesh> SessionAccess::Parse(MeshSandbox::Session& session,
                                                  const MeshRequest& request) {
  if (absl::Status s = Start(session, request.options.interrupt, request.name); !s.ok()) return s;
  try {
    return session.worker_->Parse(request);
  } catch (const std::bad_alloc&) {  // this process has no room for the mesh
    session.worker_.reset();
    return absl::ResourceExhaustedError(
        absl::StrCat(request.name, ": not enough memory here for the parsed mesh"));
  }
}

int RunMeshWorker(int fd) {
  const Hello hello;
  if (!WriteAll(fd, &hello, sizeof(hello))) return 2;
  while (true) {
    RequestHead head;
    const int read = ReadAll(fd, &head, sizeof(head));
    if (read == 0) return 0;  // the caller is done
    if (read < 0 || head.magic != kRequestMagic || head.name_bytes > kMaxNameBytes ||
        head.payload_bytes > (head.in_memory != 0 ? head.max_bytes : kMaxNameBytes)) {
      return 2;
    }
    std::string name(head.name_bytes, '\0');
    if (ReadAll(fd, name.data(), name.size()) < 0) return 2;
    absl::Status failure;
    try {
      std::string payload(static_cast<std::size_t>(head.payload_bytes), '\0');
      if (ReadAll(fd, payload.data(), payload.size()) < 0) return 2;
      MeshLoadOptions options;
      options.unit = head.unit;
      options.scale = Vector3(head.scale[0], head.scale[1], head.scale[2]);
      options.max_bytes = head.max_bytes;
      options.max_vertices = static_cast<std::size_t>(head.max_vertices);
      options.max_triangles = static_cast<std::size_t>(head.max_triangles);
      options.override_collada_unit = head.override_collada_unit != 0;
      const absl::StatusOr<TriangleMesh> mesh =
          head.in_memory != 0 ? core::LoadMeshFromMemory(payload, name, options)
                              : core::LoadMesh(payload, options);
      const bool written = mesh.ok() ? WriteMesh(fd, *mesh) : WriteError(fd, mesh.status());
      if (!written) return 2;
      continue;
    } catch (const std::bad_alloc&) {
      struct rlimit limit {};
      ::getrlimit(RLIMIT_AS, &limit);
      failure = absl::InvalidArgumentError(
          limit.rlim_cur == RLIM_INFINITY
              ? absl::StrCat(name, ": the mesh parser ran out of memory")
              : absl::StrCat(name, ": the mesh parser ran out of memory (its limit is ",
                             limit.rlim_cur >> 20, " MB)"));
    }
    if (!WriteError(fd, failure)) return 2;
  }
}

}  // namespace internal

MeshSandbox::MeshSandbox(std::string worker_path, const MeshSandboxLimits& limits)
    : worker_path_(std::move(worker_path)), limits_(limits), free_slots_(limits.max_workers) {}

MeshSandbox::~MeshSandbox() = default;

absl::StatusOr<std::unique_ptr<MeshSandbox>> MeshSandbox::Create(const std::string& worker_path,
                                                                 const MeshSandboxLimits& limits) {
  if (limits.cpu_seconds < 1 || limits.max_workers < 1 || limits.timeout.count() < 1 ||
      limits.address_space_bytes < (std::uint64_t{64} << 20) ||
      limits.stack_bytes < (std::uint64_t{256} << 10)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "mesh sandbox limits out of range: cpu_seconds ", limits.cpu_seconds, " (>= 1), ",
        "max_workers ", limits.max_workers, " (>= 1), timeout ", limits.timeout.count(),
        " ms (>= 1), address_space_bytes ", limits.address_space_bytes, " (>= 64 MiB), ",
        "stack_bytes ", limits.stack_bytes, " (>= 256 KiB)"));
  }
  if (!IsExecutableFile(worker_path)) {
    return absl::NotFoundError(
        absl::StrCat("the mesh worker '", worker_path, "' is not an executable file"));
  }
  std::unique_ptr<MeshSandbox> sandbox(new MeshSandbox(worker_path, limits));
  // One start, to check that it is a worker of this protocol.
  {
    Session session(*sandbox);
    if (absl::Status s = internal::SessionAccess::Start(session, nullptr, "mesh worker"); !s.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat("the mesh worker '", worker_path, "' does not work: ", s.message()));
    }
  }
  return sandbox;
}

absl::Status MeshSandbox::AcquireSlot(const Interrupt* interrupt, const std::string& name) const {
  std::unique_lock<std::mutex> lock(mutex_);
  while (free_slots_ == 0) {
    if (interrupt != nullptr) {
      if (absl::Status s = interrupt->Check("wait for a mesh parser"); !s.ok()) {
        return absl::Status(s.code(), absl::StrCat(name, ": ", s.message()));
      }
    }
    slot_freed_.wait_for(lock, kPollInterval);
  }
  --free_slots_;
  return absl::OkStatus();
}

void MeshSandbox::ReleaseSlot() const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++free_slots_;
  }
  slot_freed_.notify_one();
}

MeshSandbox::Session::Session(const MeshSandbox& sandbox) : sandbox_(sandbox) {}

MeshSandbox::Session::~Session() {
  worker_.reset();  // reaped before its slot is freed
  if (slot_) sandbox_.ReleaseSlot();
}

absl::StatusOr<TriangleMesh> MeshSandbox::Session::LoadMesh(const std::string& path,
                                                            const MeshLoadOptions& options) {
  return internal::LoadMesh(path, options, this);
}

absl::StatusOr<TriangleMesh> MeshSandbox::Session::LoadMeshFromMemory(
    std::string_view data, const std::string& name, const MeshLoadOptions& options) {
  return internal::LoadMeshFromMemory(data, name, options, this);
}

std::string DefaultMeshWorkerPath() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::string beside = (self.parent_path() / kWorkerName).string();
    if (IsExecutableFile(beside)) return beside;
  }
#ifdef CELLPATH_MESH_WORKER_BUILD_PATH
  if (IsExecutableFile(CELLPATH_MESH_WORKER_BUILD_PATH)) return CELLPATH_MESH_WORKER_BUILD_PATH;
#endif
  return "";
}

}  // namespace cellpath::core
