#include "session.hpp"

#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>

namespace swell::cli {
namespace {

std::atomic<int> g_stop{0};
extern "C" void on_signal(int signal) { g_stop.store(signal); }

void print_progress(const Progress& p) {
  const Sample& s = p.last;
  std::string eta = p.seconds_left < 0 ? "?" : fmt::format("{:.0f} s", p.seconds_left);
  std::fprintf(stderr, "%s\n",
               fmt::format("[{:7.1f} s] {:<10} t={:<9.4g} nu={:.4f} p={:<10.4g} p~={:<10.4g} Z={:<6.3f} "
                           "{:.3g} steps/s  left ~{}",
                           p.wall_seconds, phase_name(p.phase), s.time, s.volume_fraction, s.pressure,
                           s.pressure_dimensionless, s.coordination, p.steps_per_second, eta)
                   .c_str());
}

}  // namespace

int drive(Simulation& sim, RunOutput& output, Session& session, const RunnerState* resume) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  RunOptions options;
  options.stop_signal = &g_stop;
  options.resume = resume;
  if (!session.quiet) options.on_progress = print_progress;
  if (!session.checkpoint_path.empty() && session.run.checkpoint_interval > 0.0) {
    options.checkpoint_interval = session.run.checkpoint_interval;
    options.on_checkpoint = [&session](const Simulation& s, const RunnerState& state) {
      session.run.runner = state;
      write_checkpoint(session.checkpoint_path, s, session.run);
    };
  }
  const RunResult result = run(sim, &output, options);
  if (result.status == "completed" && options.on_checkpoint && !session.keep_checkpoint)
    std::remove(session.checkpoint_path.c_str());
  const Sample& s = result.last;
  std::printf("%s", fmt::format("status      {}\n"
                                "output      {}\n"
                                "steps       {}\n"
                                "time        {:.6g} us\n"
                                "wall time   {:.2f} s ({:.3g} steps/s)\n"
                                "cpu time    {:.2f} s\n"
                                "nu          {:.6f}\n"
                                "e           {:.6f}\n"
                                "p           {:.6g} (1e8 Pa)\n"
                                "p~ = p d/k1 {:.6g}\n"
                                "Z           {:.4f}\n"
                                "Z*          {:.4f}\n",
                                result.status, session.output_path, s.step, s.time, result.wall_seconds,
                                static_cast<double>(s.step) / std::max(result.wall_seconds, 1e-9),
                                result.cpu_seconds,
                                s.volume_fraction, s.void_ratio, s.pressure, s.pressure_dimensionless,
                                s.coordination, s.coordination_nonrattler)
                        .c_str());
  if (result.status == "failed") {
    if (result.checkpoint_failed)
      std::fprintf(stderr, "swell: %s (the file %s holds the run up to here)\n", result.message.c_str(),
                   session.output_path.c_str());
    else
      std::fprintf(stderr, "swell: numerical failure: %s (the file %s holds the run up to here)\n",
                   result.message.c_str(), session.output_path.c_str());
    return 3;
  }
  if (result.status == "interrupted") {
    const bool saved = options.on_checkpoint != nullptr;
    std::fprintf(stderr, "swell: %s; %s closed%s\n", result.message.c_str(), session.output_path.c_str(),
                 saved ? fmt::format(", continue with: swell resume {}", session.checkpoint_path).c_str() : "");
    return 128 + result.signal;
  }
  return 0;
}

}  // namespace swell::cli
