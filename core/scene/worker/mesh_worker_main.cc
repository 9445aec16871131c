// cellpath-mesh-worker: parses meshes for a MeshSandbox (core/scene/mesh_sandbox.h) in a
// process of its own, so that a hostile file can crash, hang or exhaust only this process.
//
//   cellpath-mesh-worker --fd 3 --parent PID
//
// Started by the sandbox only: it speaks the sandbox's protocol on the socket `--fd` and dies
// with the thread of process PID that started it. Its limits are set by that process.

#include <malloc.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/scene/mesh_sandbox_internal.h"

int main(int argc, char** argv) {
  int fd = -1;
  long parent = -1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--fd") fd = std::atoi(argv[i + 1]);
    if (flag == "--parent") parent = std::atol(argv[i + 1]);
  }
  if (fd < 0 || parent <= 0) {
    std::fputs("usage: cellpath-mesh-worker --fd N --parent PID (started by cellpathd)\n", stderr);
    return 2;
  }
  // Dies with its starter; if that is gone already, there is no one to answer.
  if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent) return 3;
  // A fresh process pays a page fault for every page it touches: keep what the heap grows
  // to (no mmap per large block, no trimming), so that the meshes after the first of a session
  // reuse it (link_1.stl: 35 -> 14 ms for the second mesh). The limits bound it all the same.
  ::mallopt(M_MMAP_THRESHOLD, 256 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  ::mallopt(M_TOP_PAD, 64 << 20);
  return cellpath::core::internal::RunMeshWorker(fd);
}
