// What it costs two cores to share a step: the round trip of one cache line between two
// threads pinned on cores 0 and 1; reading what the other core has just written against reading
// it again on the core that holds it, both as 256 kB in order and as scattered 96-byte rows (the
// way a contact loop reads the packed particles); and the OpenMP synchronisation a threaded step
// needs (a barrier in a running parallel region; a fork, two barriers and a join). The case
// against threading a step of N = 1728 in docs/benchmarks.md comes from these figures.
// Run with nothing else on the machine: build/bench/core_to_core
#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double ns_since(Clock::time_point t0) { return std::chrono::duration<double, std::nano>(Clock::now() - t0).count(); }

// Pins the calling thread; the pinned tests restore the main thread's own set afterwards, which
// OpenMP's threads would otherwise inherit (two spinning threads on one core).
void pin_to(int core) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

double round_trip_ns() {
  alignas(64) static std::atomic<long> ping{0};
  alignas(64) static std::atomic<long> pong{0};
  constexpr long kTrips = 200000;
  std::thread partner([] {
    pin_to(1);
    for (long i = 1; i <= kTrips; ++i) {
      while (ping.load(std::memory_order_acquire) != i) {}
      pong.store(i, std::memory_order_release);
    }
  });
  pin_to(0);
  const auto t0 = Clock::now();
  for (long i = 1; i <= kTrips; ++i) {
    ping.store(i, std::memory_order_release);
    while (pong.load(std::memory_order_acquire) != i) {}
  }
  const double ns = ns_since(t0) / kTrips;
  partner.join();
  return ns;
}

// Sums the buffer with eight independent chains, so that the loads, not the adds, set the pace.
double sum(const std::vector<double>& v) {
  double lane[8] = {};
  for (std::size_t k = 0; k + 8 <= v.size(); k += 8)
    for (int l = 0; l < 8; ++l) lane[l] += v[k + static_cast<std::size_t>(l)];
  double s = 0;
  for (double x : lane) s += x;
  return s;
}

// Sums 10 of the 12 doubles of each 96-byte row (the packed copy's layout: packed.hpp) in the
// order given, as a contact loop reads its pairs' particles: scattered and independent.
double sum_rows(const std::vector<double>& v, const std::vector<std::size_t>& order) {
  double lane[8] = {};
  for (std::size_t r : order) {
    const double* row = v.data() + 12 * r;
    for (int l = 0; l < 8; ++l) lane[l] += row[l];
    lane[0] += row[8], lane[1] += row[9];
  }
  double s = 0;
  for (double x : lane) s += x;
  return s;
}

// Nanoseconds to read `buffer` with `read` just after the other core has written it, and to
// read it again where it is (averaged over rounds).
template <class Read>
void read_after_other_core(std::vector<double>& buffer, Read read, double& remote_ns, double& local_ns) {
  std::atomic<int> turn{0};
  constexpr int kRounds = 2000;
  double remote = 0, local = 0, check = 0;
  std::thread writer([&] {
    pin_to(1);
    for (int r = 0; r < kRounds; ++r) {
      while (turn.load(std::memory_order_acquire) != 2 * r) {}
      for (std::size_t k = 0; k < buffer.size(); ++k) buffer[k] = static_cast<double>(r) + static_cast<double>(k);
      turn.store(2 * r + 1, std::memory_order_release);
    }
  });
  pin_to(0);
  for (int r = 0; r < kRounds; ++r) {
    while (turn.load(std::memory_order_acquire) != 2 * r + 1) {}
    auto t0 = Clock::now();
    check += read(buffer);
    remote += ns_since(t0);
    t0 = Clock::now();
    check += read(buffer);
    local += ns_since(t0);
    turn.store(2 * r + 2, std::memory_order_release);
  }
  writer.join();
  remote_ns = remote / kRounds, local_ns = local / kRounds;
  if (check == 0.5) std::puts("");  // keeps the sums
}

double barrier_us() {
  constexpr int kBarriers = 100000;
  const auto t0 = Clock::now();
#pragma omp parallel num_threads(2)
  for (int s = 0; s < kBarriers; ++s) {
#pragma omp barrier
  }
  return ns_since(t0) / kBarriers / 1000;
}

double fork_two_barriers_join_us() {
  constexpr int kSteps = 100000;
  const auto t0 = Clock::now();
  for (int s = 0; s < kSteps; ++s) {
#pragma omp parallel num_threads(2)
    {
#pragma omp barrier
#pragma omp barrier
    }
  }
  return ns_since(t0) / kSteps / 1000;
}

}  // namespace

int main() {
  cpu_set_t all;
  pthread_getaffinity_np(pthread_self(), sizeof all, &all);
  std::printf("cache line round trip, core 0 to core 1 and back: %.0f ns\n", round_trip_ns());
  double remote = 0, local = 0;
  std::vector<double> buffer(32768);  // 256 kB: about the particle and force arrays of a step at N = 1728
  read_after_other_core(buffer, sum, remote, local);
  std::printf("reading 256 kB just written by the other core: %.2f us; by this core: %.2f us\n", remote / 1000,
              local / 1000);
  // 1728 rows of the packed copy, each read once in a random order: what a contact loop pays
  // for the particles another core kicked and packed.
  constexpr std::size_t kRows = 1728;
  std::vector<double> rows(12 * kRows);
  std::vector<std::size_t> order(kRows);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(1);
  std::shuffle(order.begin(), order.end(), rng);
  read_after_other_core(rows, [&](const std::vector<double>& v) { return sum_rows(v, order); }, remote, local);
  std::printf("reading 1728 rows of 96 bytes in a random order, just written by the other core: %.1f ns per row; "
              "by this core: %.1f ns per row\n",
              remote / kRows, local / kRows);
  pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  std::printf("OpenMP barrier of 2 threads in a running parallel region: %.2f us\n", barrier_us());
  std::printf("OpenMP fork, two barriers and join (2 threads): %.2f us\n", fork_two_barriers_join_us());
  return 0;
}
