#include "swell/engine/contact_table.hpp"

namespace swell {
namespace {
// Calls copy(old_row, new_row) for every key present in both sorted key lists.
template <class Copy>
void for_common_rows(const std::vector<std::uint64_t>& old_keys, const std::vector<std::uint64_t>& new_keys,
                     Copy copy) {
  std::size_t a = 0;
  for (std::size_t b = 0; b < new_keys.size(); ++b) {
    while (a < old_keys.size() && old_keys[a] < new_keys[b]) ++a;
    if (a < old_keys.size() && old_keys[a] == new_keys[b]) copy(a, b);
  }
}
}  // namespace

void ContactTable::resize(std::size_t n) {
  for (auto* a : {&max_overlap, &slide_x, &slide_y, &slide_z, &roll_x, &roll_y, &roll_z, &twist_x, &twist_y,
                  &twist_z})
    a->resize(n, 0.0);
}

kernels::HistoryView ContactTable::view() {
  return {max_overlap.data(), slide_x.data(), slide_y.data(), slide_z.data(), roll_x.data(),
          roll_y.data(),      roll_z.data(),  twist_x.data(), twist_y.data(), twist_z.data()};
}

ContactTable ContactTable::merged(const std::vector<std::uint64_t>& old_keys,
                                  const std::vector<std::uint64_t>& new_keys) const {
  ContactTable out;
  out.resize(new_keys.size());
  const aligned_vector<double>* from[] = {&max_overlap, &slide_x, &slide_y, &slide_z, &roll_x,
                                          &roll_y,      &roll_z,  &twist_x, &twist_y, &twist_z};
  aligned_vector<double>* to[] = {&out.max_overlap, &out.slide_x, &out.slide_y, &out.slide_z, &out.roll_x,
                                  &out.roll_y,      &out.roll_z,  &out.twist_x, &out.twist_y, &out.twist_z};
  for_common_rows(old_keys, new_keys, [&](std::size_t a, std::size_t b) {
    for (int c = 0; c < 10; ++c) (*to[c])[b] = (*from[c])[a];
  });
  return out;
}

void PairResults::resize(std::size_t n) {
  for (auto* a : {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap}) a->assign(n, 0.0);
  flags.assign(n, 0);
}

kernels::PairResultView PairResults::view() {
  return {fx.data(), fy.data(), fz.data(), tix.data(), tiy.data(), tiz.data(), tjx.data(),
          tjy.data(), tjz.data(), normal_force.data(), overlap.data(), flags.data()};
}

PairResults PairResults::merged(const std::vector<std::uint64_t>& old_keys,
                                const std::vector<std::uint64_t>& new_keys) const {
  PairResults out;
  out.resize(new_keys.size());
  const aligned_vector<double>* from[] = {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap};
  aligned_vector<double>* to[] = {&out.fx,  &out.fy,  &out.fz,  &out.tix,          &out.tiy,    &out.tiz,
                                  &out.tjx, &out.tjy, &out.tjz, &out.normal_force, &out.overlap};
  for_common_rows(old_keys, new_keys, [&](std::size_t a, std::size_t b) {
    for (int c = 0; c < 11; ++c) (*to[c])[b] = (*from[c])[a];
    out.flags[b] = flags[a];
  });
  return out;
}

}  // namespace swell
