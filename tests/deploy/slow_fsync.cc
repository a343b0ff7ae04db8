// LD_PRELOAD shim for the slow-disk tests: every fsync / fdatasync first sleeps
// CEMRRL_SLOW_FSYNC_MS milliseconds, as on a contended or network disk, then syncs. It is
// how a loaded CI machine's disk was reproduced (a checkpoint is three syncs).
#include <dlfcn.h>
#include <time.h>

#include <cerrno>
#include <cstdlib>

namespace {

void Delay() {
  static const long ms = [] {
    const char* v = std::getenv("CEMRRL_SLOW_FSYNC_MS");
    return v != nullptr ? std::atol(v) : 0L;
  }();
  if (ms <= 0) return;
  timespec left{ms / 1000, (ms % 1000) * 1000000L};
  while (nanosleep(&left, &left) != 0 && errno == EINTR) {
  }
}

template <typename Fn>
Fn Next(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_NEXT, name));
}

}  // namespace

extern "C" int fsync(int fd) {
  static const auto real = Next<int (*)(int)>("fsync");
  Delay();
  return real(fd);
}

extern "C" int fdatasync(int fd) {
  static const auto real = Next<int (*)(int)>("fdatasync");
  Delay();
  return real(fd);
}
