#include "swell/engine/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <time.h>

#include "swell/engine/run_output.hpp"
#include "swell/engine/simulation.hpp"

namespace swell {
namespace {
// A failed checkpoint write, told apart from a numerical failure of the step.
class CheckpointWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// Steps between looks at the wall clock for a progress line.
constexpr std::int64_t kProgressSteps = 256;
// This process's processor time, all threads (a run sharing its core with other runs takes
// longer in wall time, not in this).
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

double estimated_steps_left(const Simulation& sim) {
  const Config& c = sim.config();
  const double dt = sim.next_dt();
  double steps = 0.0;
  double dt_after_growth = dt;
  if (sim.phase() == Phase::Mixing) steps += sim.phase_time_left() / dt;
  if (sim.phase() == Phase::Mixing || sim.phase() == Phase::Growth) {
    const double T = sim.phase() == Phase::Growth
                         ? sim.phase_time_left()
                         : std::log(c.growth.target_volume_fraction / sim.volume_fraction()) / (3.0 * c.growth.rate);
    if (c.time.dt > 0.0) {
      steps += T / dt;
    } else {
      // D3: dt grows as a^(3/2) = exp(1.5 g_r t); integrate 1/dt over the remaining growth.
      const double g = 1.5 * c.growth.rate;
      steps += (1.0 - std::exp(-g * T)) / (g * dt);
      dt_after_growth = dt * std::exp(g * T);
    }
  }
  if (sim.phase() != Phase::Done && c.relaxation.duration > 0.0) {
    const double t_relax = sim.phase() == Phase::Relaxation ? sim.phase_time_left() : c.relaxation.duration;
    steps += t_relax / dt_after_growth;
  }
  return steps;
}

RunResult run(Simulation& sim, RunOutput* output, const RunOptions& options) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto wall = [&] { return std::chrono::duration<double>(clock::now() - start).count(); };
  const double cpu_start = process_cpu_seconds();
  auto cpu = [&] { return process_cpu_seconds() - cpu_start; };
  RunResult result;
  const double interval = sim.config().output.interval;
  const double checkpoint_interval = options.on_checkpoint ? options.checkpoint_interval : 0.0;
  auto record = [&](const Sample& s) {
    result.last = s;
    if (output) output->append(s);
    if (options.on_sample) options.on_sample(s);
  };
  RunnerState state;
  if (options.resume) {
    state = *options.resume;
    result.last = sim.sample();  // the state's sample, already in the series
  } else {
    record(sim.sample());
    state.samples = 1;
    state.next_sample = sim.time() + interval;
    state.next_checkpoint = sim.time() + checkpoint_interval;
  }
  const double wall_before = state.wall_seconds, cpu_before = state.cpu_seconds;
  auto checkpoint = [&] {
    state.wall_seconds = wall_before + wall();
    state.cpu_seconds = cpu_before + cpu();
    options.on_checkpoint(sim, state);
  };
  double next_progress = options.progress_interval;
  std::int64_t steps_at_report = sim.step_count();
  double wall_at_report = 0.0;
  try {
    while (!sim.finished()) {
      const Phase before = sim.phase();
      // Up to the next step after which something below may be due: the steps in between
      // run with their kicks fused (Simulation::advance), the same steps as one at a time.
      const std::int64_t to_progress = kProgressSteps - sim.step_count() % kProgressSteps;
      sim.advance(to_progress, checkpoint_interval > 0.0 ? std::min(state.next_sample, state.next_checkpoint)
                                                         : state.next_sample,
                  options.stop_signal);
      const bool phase_ended = sim.phase() != before;
      const int signal = options.stop_signal ? options.stop_signal->load(std::memory_order_relaxed) : 0;
      const bool due = sim.time() >= state.next_sample || phase_ended;
      if (due) {
        record(sim.sample());
        ++state.samples;
        while (state.next_sample <= sim.time()) state.next_sample += interval;
      }
      if (checkpoint_interval > 0.0 && (signal || (sim.time() >= state.next_checkpoint && !sim.finished()))) {
        while (state.next_checkpoint <= sim.time()) state.next_checkpoint += checkpoint_interval;
        try {
          checkpoint();
        } catch (const std::exception& e) {
          throw CheckpointWriteError(e.what());
        }
      }
      if (signal) {
        // The state where the run stopped, after the checkpoint: a resumed run drops this row,
        // which an uninterrupted run does not have.
        if (!due) record(sim.sample());
        result.status = "interrupted";
        result.signal = signal;
        result.message = "stopped by signal " + std::to_string(signal);
        break;
      }
      if (sim.step_count() % kProgressSteps == 0 && options.on_progress) {
        const double w = wall();
        if (w >= next_progress) {
          const double rate = static_cast<double>(sim.step_count() - steps_at_report) / (w - wall_at_report);
          options.on_progress({sim.phase(), result.last, rate, rate > 0 ? estimated_steps_left(sim) / rate : -1.0, w});
          steps_at_report = sim.step_count();
          wall_at_report = w;
          next_progress = w + options.progress_interval;
        }
      }
    }
    if (result.status.empty()) result.status = "completed";
  } catch (const NumericalError& e) {
    result.status = "failed";
    result.message = e.what();
  } catch (const CheckpointWriteError& e) {
    result.status = "failed";
    result.message = std::string("cannot write the checkpoint: ") + e.what();
    result.checkpoint_failed = true;
  }
  result.wall_seconds = wall_before + wall();
  result.cpu_seconds = cpu_before + cpu();
  if (output)
    output->finish(sim, result.last, result.status, result.message, result.wall_seconds, result.cpu_seconds);
  return result;
}

}  // namespace swell
