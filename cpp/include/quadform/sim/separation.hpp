// The smallest distance between any two of N points in expected O(N) (docs/algorithm.md section 6,
// "separation"): a uniform grid whose cell is the last answer (vehicles move little between rows), hashed,
// each occupied cell compared with itself and its 13 forward neighbours. A pair closer than the cell lies in
// neighbouring cells, so an answer below the cell is exact; otherwise the cell doubles and the search repeats.
// Points that are not finite are ignored (as the quadratic search's std::min ignores their NaN distances).
// Up to kBruteForce points the quadratic search is cheaper and is used.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace quadform {

template <typename Scalar>
class ClosestPair {
 public:
  static constexpr std::size_t kBruteForce = 32;

  /// Room for up to `n` points (allocates; `min_distance` then does not).
  void reserve(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n) cap *= 2;
    table_.assign(cap, Cell{});
    next_.assign(n, -1);
    occupied_.reserve(n);
    finite_.reserve(n);
    cell_hint_ = Scalar(0);
  }

  /// Forget the last answer (a new run).
  void reset() noexcept { cell_hint_ = Scalar(0); }

  /// [m] the smallest distance between two of the `n` points `xyz(i)` (a callable returning a 3-vector
  /// expression); inf with fewer than two finite points. Requires n <= the configured size.
  template <typename Positions>
  Scalar min_distance(std::size_t n, const Positions& xyz) noexcept {
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    if (n <= kBruteForce) return brute_force(n, xyz);
    finite_.clear();
    Scalar lo[3] = {inf, inf, inf}, hi[3] = {-inf, -inf, -inf};
    for (std::size_t i = 0; i < n; ++i) {
      const auto p = xyz(i);
      if (!(std::isfinite(p(0)) && std::isfinite(p(1)) && std::isfinite(p(2)))) continue;
      finite_.push_back(static_cast<int>(i));
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], Scalar(p(a)));
        hi[a] = std::max(hi[a], Scalar(p(a)));
      }
    }
    if (finite_.size() < 2) return inf;
    Scalar extent = 0, reach = 0;
    for (int a = 0; a < 3; ++a) {
      extent = std::max(extent, hi[a] - lo[a]);
      reach = std::max(reach, std::max(std::abs(lo[a]), std::abs(hi[a])));
    }
    if (extent == Scalar(0)) return Scalar(0);  // every finite point at one place
    // The cell: the last answer, or the mean spacing of the points in the box; never so small that a cell
    // index leaves +-2^40 (then the grid is refined no further: the answer stays exact, only slower).
    Scalar cell = cell_hint_ > Scalar(0) ? cell_hint_
                                          : extent / std::cbrt(Scalar(finite_.size()));
    cell = std::max({cell, reach * Scalar(1.0 / 1099511627776.0), extent * Scalar(1e-9)});
    for (;;) {
      const Scalar d2 = search(cell, xyz);
      if (d2 < cell * cell || cell > extent) {
        const Scalar d = std::sqrt(d2);
        cell_hint_ = Scalar(1.25) * d;  // a little room: the next row's answer is usually found at once
        return d;
      }
      cell *= Scalar(2);
    }
  }

  /// The quadratic search (also the reference the tests compare with).
  template <typename Positions>
  static Scalar brute_force(std::size_t n, const Positions& xyz) noexcept {
    Scalar closest = std::numeric_limits<Scalar>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) closest = std::min(closest, Scalar((xyz(i) - xyz(j)).squaredNorm()));
    }
    return std::sqrt(closest);
  }

 private:
  struct Cell {
    std::int64_t x{0}, y{0}, z{0};
    int head{-1};  // first point of the cell; -1: the slot is empty
  };

  std::size_t slot_of(std::int64_t x, std::int64_t y, std::int64_t z) const noexcept {
    std::uint64_t h = std::uint64_t(x) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(y) * 0xC2B2AE3D27D4EB4Full ^
                      std::uint64_t(z) * 0x165667B19E3779F9ull;
    h ^= h >> 29;
    return std::size_t(h) & (table_.size() - 1);
  }
  const Cell* find(std::int64_t x, std::int64_t y, std::int64_t z) const noexcept {
    for (std::size_t s = slot_of(x, y, z);; s = (s + 1) & (table_.size() - 1)) {
      const Cell& c = table_[s];
      if (c.head < 0) return nullptr;
      if (c.x == x && c.y == y && c.z == z) return &c;
    }
  }

  /// The smallest squared distance among pairs in neighbouring cells of size `cell` (inf if none).
  template <typename Positions>
  Scalar search(Scalar cell, const Positions& xyz) noexcept {
    for (std::size_t s : occupied_) table_[s].head = -1;
    occupied_.clear();
    const Scalar inv = Scalar(1) / cell;
    for (int i : finite_) {
      const auto p = xyz(std::size_t(i));
      const std::int64_t x = std::int64_t(std::floor(p(0) * inv)), y = std::int64_t(std::floor(p(1) * inv)),
                         z = std::int64_t(std::floor(p(2) * inv));
      std::size_t s = slot_of(x, y, z);
      while (table_[s].head >= 0 && !(table_[s].x == x && table_[s].y == y && table_[s].z == z))
        s = (s + 1) & (table_.size() - 1);
      Cell& c = table_[s];
      if (c.head < 0) {
        c.x = x;
        c.y = y;
        c.z = z;
        occupied_.push_back(s);
      }
      next_[std::size_t(i)] = c.head;
      c.head = i;
    }
    Scalar best = std::numeric_limits<Scalar>::infinity();
    static constexpr int kForward[13][3] = {{1, -1, -1}, {1, -1, 0}, {1, -1, 1}, {1, 0, -1}, {1, 0, 0},
                                            {1, 0, 1},   {1, 1, -1}, {1, 1, 0},  {1, 1, 1},  {0, 1, -1},
                                            {0, 1, 0},   {0, 1, 1},  {0, 0, 1}};
    for (std::size_t s : occupied_) {
      const Cell& a = table_[s];
      for (int i = a.head; i >= 0; i = next_[std::size_t(i)]) {
        const auto pi = xyz(std::size_t(i));
        for (int j = next_[std::size_t(i)]; j >= 0; j = next_[std::size_t(j)])
          best = std::min(best, Scalar((pi - xyz(std::size_t(j))).squaredNorm()));
      }
      for (const auto& o : kForward) {
        const Cell* b = find(a.x + o[0], a.y + o[1], a.z + o[2]);
        if (b == nullptr) continue;
        for (int i = a.head; i >= 0; i = next_[std::size_t(i)]) {
          const auto pi = xyz(std::size_t(i));
          for (int j = b->head; j >= 0; j = next_[std::size_t(j)])
            best = std::min(best, Scalar((pi - xyz(std::size_t(j))).squaredNorm()));
        }
      }
    }
    return best;
  }

  std::vector<Cell> table_;
  std::vector<int> next_;
  std::vector<std::size_t> occupied_;
  std::vector<int> finite_;
  Scalar cell_hint_{0};
};

}  // namespace quadform
