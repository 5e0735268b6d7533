#include "lexfilter/threads.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "lexfilter/errors.hpp"

namespace lexfilter {

namespace {

constexpr std::size_t kParallelWork = 500000;

// LEXFILTER_THREADS, or 0 when unset or blank
int env_threads() {
  const char* env = std::getenv("LEXFILTER_THREADS");
  if (env == nullptr) return 0;
  std::string text(env);
  const auto first = text.find_first_not_of(" \t\n");
  if (first == std::string::npos) return 0;
  text = text.substr(first, text.find_last_not_of(" \t\n") - first + 1);
  errno = 0;
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (errno != 0 || end == text.c_str() || *end != '\0')
    throw InvalidInputError("LEXFILTER_THREADS must be a positive integer, got '" + text + "'");
  return value < 1 ? 1 : static_cast<int>(value);  // as thread_count(): max(1, int(env))
}

// Tasks runnable besides the caller, the most of 5 looks 2 ms apart (one
// look is a single instant): the fourth field of /proc/loadavg
// ("running/total") counts the calling thread itself. -1 when unknown (not
// Linux, or no /proc).
int others_running() {
  int most = -1;
#if defined(__linux__)
  for (int look = 0; look < 5; ++look) {
    if (look > 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::FILE* f = std::fopen("/proc/loadavg", "r");
    if (f == nullptr) return -1;
    double l1, l5, l15;
    int running = 0, total = 0;
    const int got = std::fscanf(f, "%lf %lf %lf %d/%d", &l1, &l5, &l15, &running, &total);
    std::fclose(f);
    if (got != 5 || running < 1) return -1;
    most = std::max(most, running - 1);
  }
#endif
  return most;
}

// Hardware threads not busy with other work, or all of them when unknown.
// Busy: the 1-minute load average, or the tasks runnable right now besides
// the caller when they are fewer. The average alone counts the caller's own
// recent work (a script that computed on one core just before, a benchmark's
// previous job) and so would see a busy core where there is none.
int idle_threads(int hardware) {
#if defined(__unix__) || defined(__APPLE__)
  double load[1];
  if (getloadavg(load, 1) == 1) {
    int busy = static_cast<int>(load[0] + 0.5);
    if (busy > 0) {  // the looks cost 8 ms: only when the average sees work
      const int now = others_running();
      if (now >= 0 && now < busy) busy = now;
    }
    const int idle = hardware - busy;
    return idle < 1 ? 1 : idle;
  }
#endif
  return hardware;
}

}  // namespace

int stage_threads(int requested, std::size_t work) {
  if (requested > 0) return requested;
  const int env = env_threads();
  if (env > 0) return env;
  const int hardware = static_cast<int>(std::thread::hardware_concurrency());
  if (work < kParallelWork || hardware < 2) return 1;
  return idle_threads(hardware);
}

}  // namespace lexfilter
