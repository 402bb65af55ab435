#include "info_command.hpp"

#include <fmt/format.h>

#include <cstdio>

#include "swell/engine/hdf5_file.hpp"

namespace swell::cli {
namespace {

std::string attribute_text(hid_t object, const std::string& name) {
  h5::Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
  h5::Handle type(H5Aget_type(attr.get()), H5Tclose, "type of " + name);
  switch (H5Tget_class(type.get())) {
    case H5T_STRING: return h5::read_attribute_string(object, name);
    case H5T_INTEGER: return fmt::format("{}", h5::read_attribute_int(object, name));
    default: return fmt::format("{:.10g}", h5::read_attribute_double(object, name));
  }
}

}  // namespace

int info_command(const std::string& path) {
  try {
    h5::Handle file = h5::open_file(path);
    const hid_t f = file.get();
    if (!h5::has_attribute(f, "creator") || h5::read_attribute_string(f, "creator") != "swell")
      throw h5::Hdf5Error(fmt::format("'{}' is not a swell output file (no creator = \"swell\" attribute)", path));
    std::printf("%s", fmt::format("file        {}\nversion     {}\ncreated     {}\nconfig file {}\nseed        {}\n"
                                  "kernel      {}\nthreads     {}\n",
                                  path, h5::read_attribute_string(f, "version"), h5::read_attribute_string(f, "created"),
                                  h5::read_attribute_string(f, "config_file"), h5::read_attribute_int(f, "seed"),
                                  h5::read_attribute_string(f, "kernel"), h5::read_attribute_int(f, "threads"))
                          .c_str());
    const std::string overrides = h5::read_attribute_string(f, "overrides");
    if (!overrides.empty()) std::printf("overrides   %s\n", overrides.c_str());
    std::printf("\nparameters\n");
    h5::Handle params = h5::open_group(f, "parameters");
    for (const auto& section : h5::member_names(params.get())) {
      h5::Handle g = h5::open_group(params.get(), section);
      for (const auto& key : h5::attribute_names(g.get())) {
        if (key.size() > 5 && key.compare(key.size() - 5, 5, "_unit") == 0) continue;
        std::string unit = h5::has_attribute(g.get(), key + "_unit") ? h5::read_attribute_string(g.get(), key + "_unit") : "";
        if (unit == "1") unit.clear();
        std::printf("  %s\n", fmt::format("{:<34} {:<14} {}", section + "." + key, attribute_text(g.get(), key), unit).c_str());
      }
    }
    std::printf("\nsummary\n");
    h5::Handle summary = h5::open_group(f, "summary");
    for (const auto& key : h5::attribute_names(summary.get()))
      std::printf("  %s\n", fmt::format("{:<34} {}", key, attribute_text(summary.get(), key)).c_str());
    if (h5::exists(f, "series/time"))
      std::printf("  %-34s %llu\n", "samples in /series",
                  static_cast<unsigned long long>(h5::dataset_shape(f, "series/time")[0]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  return 0;
}

}  // namespace swell::cli
