// swell-fit: the two-exponential (and one-exponential) fit of e(p) for one or more runs.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <string>
#include <vector>

#include "fit.hpp"

namespace {

std::string json_parameters(const swell::fit::Result& r, const std::vector<const char*>& names) {
  std::string s;
  for (std::size_t k = 0; k < names.size(); ++k)
    s += fmt::format("{}\"{}\": {{\"value\": {:.10g}, \"error\": {:.4g}}}", k ? ", " : "", names[k],
                     r.parameters[k].value, r.parameters[k].error);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"swell-fit: fit e(p) = c1 exp(-p/h1) + c2 exp(-p/h2) to the growth phase of swell runs"};
  std::vector<std::string> files;
  double threshold = 1e-3;
  bool json = false;
  app.add_option("files", files, "HDF5 files written by swell run")->required();
  app.add_option("--threshold", threshold, "keep p above this fraction of the final growth pressure")
      ->default_val(1e-3)
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--json", json, "JSON output (one object per file)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  int status = 0;
  if (json) std::printf("[\n");
  else
    std::printf("%s\n", fmt::format("{:<28} {:>5} {:>11} {:>9} {:>11} {:>9} {:>11} {:>9} {:>11} {:>9} {:>10} {:>8} | {:>11} {:>11} {:>10}",
                                    "file", "n", "c1", "+-", "h1", "+-", "c2", "+-", "h2", "+-", "rms", "R^2",
                                    "c (1 exp)", "h (1 exp)", "rms").c_str());
  bool first = true;
  for (const auto& path : files) {
    try {
      const auto curve = swell::fit::load_growth_curve(path, threshold);
      const auto two = swell::fit::fit_two_exponentials(curve.pressure, curve.void_ratio);
      const auto one = swell::fit::fit_one_exponential(curve.pressure, curve.void_ratio);
      const auto& q = two.parameters;
      if (json) {
        std::printf("%s  {\"file\": \"%s\", \"points\": %zu, \"p_min\": %.10g, \"p_max\": %.10g, \"threshold\": %.6g,\n"
                    "   \"two_exponentials\": {%s, \"rms\": %.6g, \"r_squared\": %.10g},\n"
                    "   \"one_exponential\": {%s, \"rms\": %.6g, \"r_squared\": %.10g}}",
                    first ? "" : ",\n", path.c_str(), two.points, two.p_min, two.p_max, curve.threshold,
                    json_parameters(two, {"c1", "h1", "c2", "h2"}).c_str(), two.rms, two.r_squared,
                    json_parameters(one, {"c", "h"}).c_str(), one.rms, one.r_squared);
      } else {
        std::printf("%s\n", fmt::format("{:<28} {:>5} {:>11.5g} {:>9.2g} {:>11.5g} {:>9.2g} {:>11.5g} {:>9.2g} {:>11.5g} {:>9.2g} "
                                        "{:>10.3g} {:>8.5f} | {:>11.5g} {:>11.5g} {:>10.3g}",
                                        path, two.points, q[0].value, q[0].error, q[1].value, q[1].error, q[2].value,
                                        q[2].error, q[3].value, q[3].error, two.rms, two.r_squared,
                                        one.parameters[0].value, one.parameters[1].value, one.rms)
                                .c_str());
      }
      first = false;
    } catch (const swell::fit::FitError& e) {
      std::fprintf(stderr, "swell-fit: %s\n", e.what());
      status = 2;
    }
  }
  if (json) std::printf("\n]\n");
  return status;
}
