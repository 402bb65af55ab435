#include "swell/engine/cell_list.hpp"

#include <algorithm>
#include <cmath>

namespace swell {

int CellList::cell_index(int cx, int cy, int cz) const {
  const int m = cells_per_side_;
  cx = (cx % m + m) % m;
  cy = (cy % m + m) % m;
  cz = (cz % m + m) % m;
  return cx + m * (cy + m * cz);
}

void CellList::build(const double* x, const double* y, const double* z, std::size_t n, double box_length,
                     double min_edge) {
  // Cells no smaller than min_edge, and no more of them than particles: in the dilute start
  // the interaction range is a tenth of the box at N = 1728, and a finer grid would be mostly
  // empty cells that the pair search still visits.
  const int finest = static_cast<int>(std::floor(box_length / min_edge));
  const int enough = static_cast<int>(std::cbrt(static_cast<double>(n)));
  cells_per_side_ = std::max(1, std::min(finest, std::max(enough, 3)));
  const int m = cells_per_side_;
  const double inv_edge = m / box_length;
  cell_of_.resize(n);
  cell_start_.assign(static_cast<std::size_t>(m) * m * m + 1, 0);
  auto bin = [&](double c) {
    double w = c - box_length * std::floor(c / box_length);  // wrap into [0, L)
    int k = static_cast<int>(w * inv_edge);
    return std::min(std::max(k, 0), m - 1);  // w == L after round-off
  };
  for (std::size_t p = 0; p < n; ++p) {
    const int c = bin(x[p]) + m * (bin(y[p]) + m * bin(z[p]));
    cell_of_[p] = c;
    ++cell_start_[static_cast<std::size_t>(c) + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  order_.resize(n);
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t p = 0; p < n; ++p) order_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of_[p])]++)] = static_cast<std::int32_t>(p);
}

}  // namespace swell
