#pragma once
// Bitwise comparison of two run files' /series and /final, for the restart tests.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "swell/engine/hdf5_file.hpp"

namespace swell_test {

// Every dataset under `group` (recursively) as raw doubles or integers, by path.
inline void collect(hid_t group, const std::string& prefix, std::vector<std::pair<std::string, std::vector<char>>>& out,
                    std::size_t first_row = 0) {
  for (const auto& name : swell::h5::member_names(group)) {
    H5O_info_t info;
    H5Oget_info_by_name2(group, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT);
    if (info.type == H5O_TYPE_GROUP) {
      swell::h5::Handle g = swell::h5::open_group(group, name);
      collect(g.get(), prefix + name + "/", out, first_row);
      continue;
    }
    swell::h5::Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
    swell::h5::Handle type(H5Dget_type(set.get()), H5Tclose, "type " + name);
    const bool integer = H5Tget_class(type.get()) == H5T_INTEGER;
    std::vector<char> bytes;
    if (integer) {
      const auto v = swell::h5::read_dataset_int(group, name);
      bytes.assign(reinterpret_cast<const char*>(v.data()), reinterpret_cast<const char*>(v.data() + v.size()));
    } else {
      const auto v = swell::h5::read_dataset_double(group, name);
      bytes.assign(reinterpret_cast<const char*>(v.data()), reinterpret_cast<const char*>(v.data() + v.size()));
    }
    // Drop the first rows (a file that starts later in the series); rows are a fixed size.
    if (first_row > 0) {
      const auto shape = swell::h5::dataset_shape(group, name);
      const std::size_t row_bytes = shape.empty() || shape[0] == 0 ? 0 : bytes.size() / shape[0];
      bytes.erase(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(std::min(bytes.size(), first_row * row_bytes)));
    }
    out.emplace_back(prefix + name, std::move(bytes));
  }
}

inline std::vector<std::pair<std::string, std::vector<char>>> contents(const std::string& path, const std::string& group,
                                                                      std::size_t first_row = 0) {
  swell::h5::Handle f = swell::h5::open_file(path);
  swell::h5::Handle g = swell::h5::open_group(f.get(), group);
  std::vector<std::pair<std::string, std::vector<char>>> out;
  collect(g.get(), "/" + group + "/", out, first_row);
  return out;
}

// /series of `b` (from row `b_skip` of `a` on, when b starts later) and /final equal bitwise.
inline void expect_same_run(const std::string& a, const std::string& b, std::size_t b_first_row = 0) {
  for (const char* group : {"series", "final"}) {
    const auto x = contents(a, group, std::string(group) == "series" ? b_first_row : 0);
    const auto y = contents(b, group);
    ASSERT_EQ(x.size(), y.size()) << group;
    ASSERT_GT(x.size(), 0u) << group;
    for (std::size_t k = 0; k < x.size(); ++k) {
      EXPECT_EQ(x[k].first, y[k].first);
      EXPECT_EQ(x[k].second.size(), y[k].second.size()) << x[k].first;
      EXPECT_TRUE(x[k].second == y[k].second) << x[k].first << " differs between " << a << " and " << b;
    }
  }
}

}  // namespace swell_test
