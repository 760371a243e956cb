#include "tof/core/stop.h"

#include <atomic>

namespace tof {
namespace {
std::atomic<int> g_stop{0};
static_assert(std::atomic<int>::is_always_lock_free, "a signal handler stores into it");
}  // namespace

void request_stop(int signal) { g_stop.store(signal, std::memory_order_relaxed); }
int stop_requested() { return g_stop.load(std::memory_order_relaxed); }

}  // namespace tof
