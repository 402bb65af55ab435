#include "swell/engine/contact_table.hpp"

#include "swell/kernels/params.hpp"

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

namespace {

// Column `to` for the new rows: the old row's value where `from` names one, zero elsewhere.
void carry_column(double* __restrict to, const double* __restrict old, const std::int32_t* __restrict from,
                  std::size_t n) {
  for (std::size_t b = 0; b < n; ++b) to[b] = from[b] >= 0 ? old[from[b]] : 0.0;
}

}  // namespace

void ContactTable::merge_from(const ContactTable& old, const KeyedRows& old_rows, const KeyedRows& new_rows) {
  std::vector<std::int32_t> from;
  old_row_of_each(old_rows, new_rows, from);
  carry_from(old, from);
}

void ContactTable::carry_from(const ContactTable& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  const aligned_vector<double>* source[] = {&old.max_overlap, &old.slide_x, &old.slide_y, &old.slide_z, &old.roll_x,
                                            &old.roll_y,      &old.roll_z,  &old.twist_x, &old.twist_y, &old.twist_z};
  aligned_vector<double>* target[] = {&max_overlap, &slide_x, &slide_y, &slide_z, &roll_x,
                                      &roll_y,      &roll_z,  &twist_x, &twist_y, &twist_z};
  for (int c = 0; c < 10; ++c) {
    target[c]->resize(n);
    carry_column(target[c]->data(), source[c]->data(), from.data(), n);
  }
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
  std::vector<std::int32_t> from;
  old_row_of_each(old_rows, new_rows, from);
  carry_from(old, from);
}

void PairResults::carry_from(const PairResults& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  const aligned_vector<double>* source[] = {&old.fx,  &old.fy,  &old.fz,  &old.tix,          &old.tiy,    &old.tiz,
                                            &old.tjx, &old.tjy, &old.tjz, &old.normal_force, &old.overlap};
  aligned_vector<double>* target[] = {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap};
  for (int c = 0; c < 11; ++c) {
    target[c]->resize(n);
    carry_column(target[c]->data(), source[c]->data(), from.data(), n);
  }
  flags.resize(n);
  for (std::size_t b = 0; b < n; ++b) flags[b] = from[b] >= 0 ? old.flags[static_cast<std::size_t>(from[b])] : 0;
}

void PairResults::carry_flags_from(const PairResults& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  for (auto* a : {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &normal_force, &overlap}) a->resize(n);
  flags.resize(n);
  constexpr auto keep = static_cast<std::uint8_t>(~kernels::kApartZeroed);
  for (std::size_t b = 0; b < n; ++b)
    flags[b] = from[b] >= 0 ? static_cast<std::uint8_t>(old.flags[static_cast<std::size_t>(from[b])] & keep) : 0;
}

}  // namespace swell
