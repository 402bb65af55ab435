#include "swell/engine/pair_list.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "swell/kernels/packed.hpp"

namespace swell {
namespace {

struct Candidate {
  std::uint64_t key;
  std::int32_t i, j;
};

// Whether particles a and b are closer than a_a + a_b + skin (minimum image): the one test of
// build() and filter(), so that a filtered list keeps exactly what a build would find.
bool within_reach(const Particles& p, std::size_t a, std::size_t b, double box_length, double inv_box, double skin) {
  auto wrap = [&](double d) { return d - box_length * std::nearbyint(d * inv_box); };
  const double dx = wrap(p.x[a] - p.x[b]);
  const double dy = wrap(p.y[a] - p.y[b]);
  const double dz = wrap(p.z[a] - p.z[b]);
  const double reach = p.radius[a] + p.radius[b] + skin;
  return dx * dx + dy * dy + dz * dz < reach * reach;
}
}  // namespace

void PairList::build(const Particles& p, double box_length, double skin) {
  const std::size_t n = p.size();
  const double r_max = n ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  cells_.build(p.x.data(), p.y.data(), p.z.data(), n, box_length, 2.0 * r_max + skin);
  std::vector<Candidate> found;
  found.reserve(4 * n);
  const double inv_box = 1.0 / box_length;
  auto consider = [&](std::int32_t a, std::int32_t b) {
    const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    if (!within_reach(p, ua, ub, box_length, inv_box, skin)) return;
    if (p.id[ua] > p.id[ub]) std::swap(a, b);
    found.push_back({pair_key(p.id[static_cast<std::size_t>(a)], p.id[static_cast<std::size_t>(b)]), a, b});
  };
  const int m = cells_.cells_per_side();
  if (m < 3) {
    // Fewer than three cells per side: neighbour cells would repeat; test every pair.
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) consider(static_cast<std::int32_t>(a), static_cast<std::int32_t>(b));
  } else {
    const auto& start = cells_.cell_start();
    const auto& order = cells_.order();
    for (int cz = 0; cz < m; ++cz)
      for (int cy = 0; cy < m; ++cy)
        for (int cx = 0; cx < m; ++cx) {
          const int c = cx + m * (cy + m * cz);
          // Half stencil: the cell itself (pairs a < b) and 13 of its 26 neighbours.
          for (int s = 0; s < 14; ++s) {
            static const int offsets[14][3] = {{0, 0, 0},  {1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},
                                               {-1, -1, 1}, {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},
                                               {1, 0, 1},  {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
            // Offsets are -1, 0, 1: wrap with a compare, not an integer division.
            auto wrap_cell = [m](int w) { return w < 0 ? w + m : (w >= m ? w - m : w); };
            const int d = wrap_cell(cx + offsets[s][0]) + m * (wrap_cell(cy + offsets[s][1]) + m * wrap_cell(cz + offsets[s][2]));
            for (std::int32_t u = start[static_cast<std::size_t>(c)]; u < start[static_cast<std::size_t>(c) + 1]; ++u) {
              const std::int32_t a = order[static_cast<std::size_t>(u)];
              const std::int32_t v0 = s == 0 ? u + 1 : start[static_cast<std::size_t>(d)];
              for (std::int32_t v = v0; v < start[static_cast<std::size_t>(d) + 1]; ++v)
                consider(a, order[static_cast<std::size_t>(v)]);
            }
          }
        }
  }
  std::sort(found.begin(), found.end(), [](const Candidate& a, const Candidate& b) { return a.key < b.key; });
  key_.resize(found.size());
  i_.resize(found.size());
  j_.resize(found.size());
  for (std::size_t k = 0; k < found.size(); ++k) {
    key_[k] = found[k].key;
    i_[k] = found[k].i;
    j_[k] = found[k].j;
  }
  // No row offsets: a built list is the engine's neighbour list, which no kernel reads (the
  // kernel computes them for a list viewed without).
  i_row_.clear(), j_row_.clear();
  remember_build(p, skin);
}

void PairList::filter(const PairList& wider, const Particles& p, double box_length, double skin) {
  const std::size_t m = wider.size();
  key_.resize(m);
  i_.resize(m);
  j_.resize(m);
  const double inv_box = 1.0 / box_length;
  std::size_t kept = 0;
  for (std::size_t q = 0; q < m; ++q) {
    const auto a = static_cast<std::size_t>(wider.i_[q]), b = static_cast<std::size_t>(wider.j_[q]);
    key_[kept] = wider.key_[q];
    i_[kept] = wider.i_[q];
    j_[kept] = wider.j_[q];
    kept += within_reach(p, a, b, box_length, inv_box, skin) ? 1 : 0;
  }
  key_.resize(kept);
  i_.resize(kept);
  j_.resize(kept);
  remember_build(p, skin);
  packed_rows();
}

void PairList::arrange(const std::vector<std::uint8_t>& front, std::size_t boundary) {
  const std::size_t m = key_.size();
  if (!by_key_.empty() || front.size() != m || boundary > m)
    throw std::logic_error("PairList::arrange: the pairs are not in key order, or the flags do not fit them");
  by_key_.resize(m);
  rank_.resize(m);
  arranged_boundary_ = boundary;
  std::size_t slot = 0;
  for (int part = 0; part < 2; ++part) {
    const std::size_t begin = part == 0 ? 0 : boundary, end = part == 0 ? boundary : m;
    for (int pass = 0; pass < 2; ++pass) {  // the front, then the rest
      for (std::size_t k = begin; k < end; ++k) {
        if ((front[k] != 0) != (pass == 0)) continue;
        by_key_[k] = static_cast<std::int32_t>(slot);
        rank_[slot] = static_cast<std::int32_t>(k);
        ++slot;
      }
      if (pass == 0) front_end_[part] = slot;
    }
  }
  // Into spare arrays, whose storage is kept: lists are filtered every ~50 steps.
  spare_key_.resize(m), spare_i_.resize(m), spare_j_.resize(m);
  for (std::size_t q = 0; q < m; ++q) {
    const auto k = static_cast<std::size_t>(rank_[q]);
    spare_key_[q] = key_[k], spare_i_[q] = i_[k], spare_j_[q] = j_[k];
  }
  std::swap(key_, spare_key_);
  std::swap(i_, spare_i_);
  std::swap(j_, spare_j_);
  packed_rows();
}

void PairList::packed_rows() {
  constexpr auto stride = static_cast<std::int32_t>(kernels::kPackedStride);
  i_row_.resize(i_.size()), j_row_.resize(j_.size());
  for (std::size_t q = 0; q < i_.size(); ++q) i_row_[q] = stride * i_[q], j_row_[q] = stride * j_[q];
}

std::size_t PairList::find(std::uint64_t key) const {
  const KeyedRows r = rows();
  std::size_t lo = 0, hi = r.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (r.key(mid) < key) lo = mid + 1;
    else hi = mid;
  }
  return lo < r.size() && r.key(lo) == key ? r.row(lo) : size();
}

void PairList::in_key_order() {
  by_key_.clear();
  rank_.clear();
  front_end_[0] = front_end_[1] = key_.size();
}

void PairList::remember_build(const Particles& p, double skin) {
  in_key_order();
  skin_ = skin;
  x0_.assign(p.x.begin(), p.x.end());
  y0_.assign(p.y.begin(), p.y.end());
  z0_.assign(p.z.begin(), p.z.end());
  r0_.assign(p.radius.begin(), p.radius.end());
  r_max0_ = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  travel_ = 0.0;
  growth_ = 1.0;
  ++builds_;
}

PairList::State PairList::export_state() const {
  State s;
  const KeyedRows r = rows();
  for (std::size_t k = 0; k < size(); ++k) {
    s.first.push_back(i_[r.row(k)]);
    s.second.push_back(j_[r.row(k)]);
    s.keys.push_back(key_[r.row(k)]);
  }
  s.x0.assign(x0_.begin(), x0_.end());
  s.y0.assign(y0_.begin(), y0_.end());
  s.z0.assign(z0_.begin(), z0_.end());
  s.r0.assign(r0_.begin(), r0_.end());
  s.skin = skin_, s.travel = travel_, s.growth = growth_, s.r_max0 = r_max0_;
  s.builds = builds_;
  return s;
}

void PairList::import_state(const State& s) {
  i_.assign(s.first.begin(), s.first.end());
  j_.assign(s.second.begin(), s.second.end());
  key_ = s.keys;
  in_key_order();
  packed_rows();
  x0_.assign(s.x0.begin(), s.x0.end());
  y0_.assign(s.y0.begin(), s.y0.end());
  z0_.assign(s.z0.begin(), s.z0.end());
  r0_.assign(s.r0.begin(), s.r0.end());
  skin_ = s.skin, travel_ = s.travel, growth_ = s.growth, r_max0_ = s.r_max0;
  builds_ = s.builds;
  cells_ = CellList();  // not those of an earlier build by this object
}

bool PairList::needs_rebuild(const Particles& p) const {
  if (x0_.size() != p.size()) return true;
  double max_disp_sq = 0.0, max_growth = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double dx = p.x[k] - x0_[k], dy = p.y[k] - y0_[k], dz = p.z[k] - z0_[k];
    max_disp_sq = std::max(max_disp_sq, dx * dx + dy * dy + dz * dz);
    max_growth = std::max(max_growth, p.radius[k] - r0_[k]);
  }
  return 2.0 * std::sqrt(max_disp_sq) + 2.0 * max_growth >= skin_;
}

}  // namespace swell
