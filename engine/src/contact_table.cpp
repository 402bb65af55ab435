#include "swell/engine/contact_table.hpp"

namespace swell {

void ContactTable::resize(std::size_t n) {
  for (auto* a : {&max_overlap, &slide_x, &slide_y, &slide_z, &roll_x, &roll_y, &roll_z, &twist_x, &twist_y,
                  &twist_z})
    a->resize(n, 0.0);
}

kernels::HistoryView ContactTable::view() {
  return {max_overlap.data(), slide_x.data(), slide_y.data(), slide_z.data(), roll_x.data(),
          roll_y.data(),      roll_z.data(),  twist_x.data(), twist_y.data(), twist_z.data()};
}

void ContactTable::merge_from(const ContactTable& old, const KeyedRows& old_rows, const KeyedRows& new_rows) {
  for (auto* a : {&max_overlap, &slide_x, &slide_y, &slide_z, &roll_x, &roll_y, &roll_z, &twist_x, &twist_y,
                  &twist_z})
    a->resize(new_rows.size());
  const aligned_vector<double>* from[] = {&old.max_overlap, &old.slide_x, &old.slide_y, &old.slide_z, &old.roll_x,
                                          &old.roll_y,      &old.roll_z,  &old.twist_x, &old.twist_y, &old.twist_z};
  double* to[] = {max_overlap.data(), slide_x.data(), slide_y.data(), slide_z.data(), roll_x.data(),
                  roll_y.data(),      roll_z.data(),  twist_x.data(), twist_y.data(), twist_z.data()};
  for_every_new_row(
      old_rows, new_rows, [&](std::size_t a, std::size_t b) { for (int c = 0; c < 10; ++c) to[c][b] = (*from[c])[a]; },
      [&](std::size_t b) { for (int c = 0; c < 10; ++c) to[c][b] = 0.0; });
}

void PairResults::resize(std::size_t n) {
  for (auto* a : {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap}) a->assign(n, 0.0);
  flags.assign(n, 0);
}

kernels::PairResultView PairResults::view() {
  return {fx.data(), fy.data(), fz.data(), tix.data(), tiy.data(), tiz.data(), tjx.data(),
          tjy.data(), tjz.data(), normal_force.data(), overlap.data(), flags.data()};
}

void PairResults::merge_from(const PairResults& old, const KeyedRows& old_rows, const KeyedRows& new_rows) {
  for (auto* a : {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap}) a->resize(new_rows.size());
  flags.resize(new_rows.size());
  const aligned_vector<double>* from[] = {&old.fx,  &old.fy,  &old.fz,  &old.tix,          &old.tiy,    &old.tiz,
                                          &old.tjx, &old.tjy, &old.tjz, &old.normal_force, &old.overlap};
  double* to[] = {fx.data(),  fy.data(),  fz.data(),  tix.data(),          tiy.data(),    tiz.data(),
                  tjx.data(), tjy.data(), tjz.data(), normal_force.data(), overlap.data()};
  for_every_new_row(
      old_rows, new_rows,
      [&](std::size_t a, std::size_t b) {
        for (int c = 0; c < 11; ++c) to[c][b] = (*from[c])[a];
        flags[b] = old.flags[a];
      },
      [&](std::size_t b) {
        for (int c = 0; c < 11; ++c) to[c][b] = 0.0;
        flags[b] = 0;
      });
}

}  // namespace swell
