#include "lexfilter/threads.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "lexfilter/errors.hpp"

#if defined(__linux__)
#include <dirent.h>
#endif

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

#if defined(__linux__)
// Threads of this process runnable now (state R in /proc/self/task/*/stat),
// the calling one included; -1 when unknown.
int own_running() {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return -1;
  int running = 0;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    const std::string path = std::string("/proc/self/task/") + e->d_name + "/stat";
    std::FILE* f = std::fopen(path.c_str(), "r");
    if (f == nullptr) continue;  // the thread just ended
    char line[512];
    const std::size_t got = std::fread(line, 1, sizeof line - 1, f);
    std::fclose(f);
    line[got] = '\0';
    const char* close = std::strrchr(line, ')');  // the state follows "pid (comm) "
    if (close != nullptr && close[1] == ' ' && close[2] == 'R') ++running;
  }
  closedir(dir);
  return running;
}
#endif

// Tasks of other processes runnable now, the median of 5 looks 2 ms apart:
// the fourth field of /proc/loadavg ("running/total") counts every runnable
// thread of the machine, this process's own too, which are not competition
// (the caller; NumPy's BLAS threads spinning for a while after a matrix
// product). A look is one instant, and on this shared VM about 1 % of looks
// see a task that is gone the next millisecond; the most of 5 looks saw one
// in ~5 % of the calls on an idle machine (all of them right after a matrix
// product) and the whole pipeline then ran on one thread. A competitor that
// keeps a core busy is runnable at every look. -1 when unknown (not Linux,
// or no /proc).
int others_running() {
#if defined(__linux__)
  int seen[5];
  for (int look = 0; look < 5; ++look) {
    if (look > 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::FILE* f = std::fopen("/proc/loadavg", "r");
    if (f == nullptr) return -1;
    double l1, l5, l15;
    int running = 0, total = 0;
    const int got = std::fscanf(f, "%lf %lf %lf %d/%d", &l1, &l5, &l15, &running, &total);
    std::fclose(f);
    if (got != 5 || running < 1) return -1;
    const int own = own_running();  // read just after: may count one that woke since
    seen[look] = std::max(0, running - (own >= 1 ? own : 1));
  }
  std::nth_element(seen, seen + 2, seen + 5);
  return seen[2];
#else
  return -1;
#endif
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
