#pragma once
// Sorted cell list: a counting sort of the particles by cell index gives cell_start[] and the
// particle order; no linked lists, no per-cell vectors (design.md).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace swell {

class CellList {
 public:
  // Bins n particles into cubic cells of edge >= min_edge in a periodic cube of side L.
  // Positions need not be inside the box.
  void build(const double* x, const double* y, const double* z, std::size_t n, double box_length,
             double min_edge);

  int cells_per_side() const { return cells_per_side_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  // Particles of cell c are order()[cell_start()[c] .. cell_start()[c+1]).
  const std::vector<std::int32_t>& cell_start() const { return cell_start_; }
  const std::vector<std::int32_t>& order() const { return order_; }
  const std::vector<std::int32_t>& cell_of() const { return cell_of_; }
  int cell_index(int cx, int cy, int cz) const;  // periodic wrap of each coordinate

 private:
  int cells_per_side_ = 0;
  std::vector<std::int32_t> cell_of_, cell_start_, order_;
};

}  // namespace swell
