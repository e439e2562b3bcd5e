#include "sphdisc/neighbours.hpp"

#include <algorithm>
#include <limits>

namespace sphdisc {

void NeighbourGrid::build(const Particles& p, double radius, const Domain& d) {
  radius_ = radius;
  radius_sq_ = radius * radius;
  dim_ = d.dimensions;
  const std::size_t n = p.size();
  const std::vector<double>* pos[3] = {&p.x, &p.y, &p.z};
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    periodic_[k] = d.periodic[k] && k < dim_;
    if (periodic_[k]) {
      lo[k] = d.box_min[k];
      hi[k] = d.box_max[k];
    } else {
      double a = std::numeric_limits<double>::max(), b = -a;
#pragma omp parallel for reduction(min : a) reduction(max : b)
      for (std::size_t i = 0; i < n; ++i) {
        a = std::min(a, (*pos[k])[i]);
        b = std::max(b, (*pos[k])[i]);
      }
      if (n == 0) a = b = 0;
      lo[k] = a;
      hi[k] = b;
    }
  }
  // Cell width >= radius. Keep the number of cells bounded by ~4N + 1e5 so a
  // few far-flung particles cannot blow up memory: wider cells stay correct.
  double cell = radius;
  for (int pass = 0; pass < 64; ++pass) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      if (k >= dim_) continue;
      cells *= periodic_[k] ? std::max(1.0, std::floor((hi[k] - lo[k]) / cell))
                            : std::floor((hi[k] - lo[k]) / cell) + 1;
    }
    if (cells <= 4.0 * n + 1e5) break;
    cell *= 1.25;
  }
  for (int k = 0; k < 3; ++k) {
    lo_[k] = lo[k];
    length_[k] = hi[k] - lo[k];
    half_[k] = 0.5 * length_[k];
    if (k >= dim_) {
      n_[k] = 1;
      inv_cell_[k] = 0;
    } else if (periodic_[k]) {
      n_[k] = std::max(1, static_cast<int>(std::floor(length_[k] / cell)));
      inv_cell_[k] = n_[k] / length_[k];
    } else {
      n_[k] = static_cast<int>(std::floor(length_[k] / cell)) + 1;
      inv_cell_[k] = 1.0 / cell;
    }
  }
  const std::size_t ncell = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  std::vector<std::size_t> cell_of(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(0, p.x[i]), cy = cell_coord(1, p.y[i]), cz = cell_coord(2, p.z[i]);
    cell_of[i] = (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0] + cx;
  }
  // Counting sort: stable, deterministic, O(N + cells).
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(n);
  std::vector<std::size_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[fill[cell_of[i]]++] = i;
}

}  // namespace sphdisc
