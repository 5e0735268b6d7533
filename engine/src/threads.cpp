#include "lexfilter/threads.hpp"

#include <cerrno>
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

// hardware threads not busy with other work, or all of them when unknown
int idle_threads(int hardware) {
#if defined(__unix__) || defined(__APPLE__)
  double load[1];
  if (getloadavg(load, 1) == 1) {
    const int idle = hardware - static_cast<int>(load[0] + 0.5);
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
