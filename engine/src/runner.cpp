#include "swell/engine/runner.hpp"

#include <chrono>
#include <cmath>

#include "swell/engine/run_output.hpp"
#include "swell/engine/simulation.hpp"

namespace swell {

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
  RunResult result;
  const double interval = sim.config().output.interval;
  auto record = [&](const Sample& s) {
    result.last = s;
    if (output) output->append(s);
    if (options.on_sample) options.on_sample(s);
  };
  record(sim.sample());
  double next_sample = sim.time() + interval;
  double next_progress = options.progress_interval;
  std::int64_t steps_at_report = sim.step_count();
  double wall_at_report = 0.0;
  try {
    while (!sim.finished()) {
      const Phase before = sim.phase();
      sim.step();
      const bool phase_ended = sim.phase() != before;
      const int signal = options.stop_signal ? options.stop_signal->load(std::memory_order_relaxed) : 0;
      if (sim.time() >= next_sample || phase_ended || signal) {
        record(sim.sample());
        while (next_sample <= sim.time()) next_sample += interval;
      }
      if (signal) {
        result.status = "interrupted";
        result.signal = signal;
        result.message = "stopped by signal " + std::to_string(signal);
        break;
      }
      if ((sim.step_count() & 255) == 0 && options.on_progress) {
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
  }
  result.wall_seconds = wall();
  if (output) output->finish(sim, result.last, result.status, result.message, result.wall_seconds);
  return result;
}

}  // namespace swell
