#pragma once
// Cell grid for neighbour search with a fixed smoothing length: cells at least
// 2h wide, so all neighbours of a particle lie in its own and the adjacent
// cells (exact for fixed h). Periodic directions use the minimum image.
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sphdisc/particles.hpp"

namespace sphdisc {

struct Domain {
  int dimensions = 3;
  bool periodic[3] = {false, false, false};
  double box_min[3] = {0, 0, 0}, box_max[3] = {1, 1, 1};
};

class NeighbourGrid {
 public:
  // Bins the particles into cells of width >= `radius` (the kernel support 2h).
  void build(const Particles& p, double radius, const Domain& domain);

  // Calls f(j, dx, dy, dz, r2) for every particle j != skip with r_ij^2 < radius^2,
  // where (dx, dy, dz) = r_i - r_j (minimum image in periodic directions).
  template <class F>
  void for_each_neighbour(const Particles& p, double xi, double yi, double zi, std::size_t skip,
                          F&& f) const;

  // Particle indices in cell order (a space-filling order for the arrays).
  const std::vector<std::size_t>& cell_order() const { return order_; }
  double radius() const { return radius_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }

 private:
  int cell_coord(int k, double x) const {
    int c = static_cast<int>(std::floor((x - lo_[k]) * inv_cell_[k]));
    if (periodic_[k]) {
      c %= n_[k];
      if (c < 0) c += n_[k];
    } else {
      c = c < 0 ? 0 : (c >= n_[k] ? n_[k] - 1 : c);
    }
    return c;
  }

  double radius_ = 0, radius_sq_ = 0;
  int dim_ = 3;
  bool periodic_[3] = {false, false, false};
  double lo_[3] = {0, 0, 0}, inv_cell_[3] = {1, 1, 1}, length_[3] = {0, 0, 0}, half_[3] = {0, 0, 0};
  int n_[3] = {1, 1, 1};
  std::vector<std::size_t> cell_start_;  // size cells + 1
  std::vector<std::size_t> order_;       // particle indices sorted by cell
};

template <class F>
void NeighbourGrid::for_each_neighbour(const Particles& p, double xi, double yi, double zi,
                                       std::size_t skip, F&& f) const {
  const double pos[3] = {xi, yi, zi};
  int c[3], lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    c[k] = cell_coord(k, pos[k]);
    const bool active = k < dim_ && n_[k] > 1;
    lo[k] = active ? -1 : 0;
    hi[k] = active ? 1 : 0;
    // Without periodicity, do not step outside the grid.
    if (active && !periodic_[k]) {
      if (c[k] == 0) lo[k] = 0;
      if (c[k] == n_[k] - 1) hi[k] = 0;
    }
  }
  for (int oz = lo[2]; oz <= hi[2]; ++oz) {
    int cz = c[2] + oz;
    if (periodic_[2]) cz = (cz + n_[2]) % n_[2];
    for (int oy = lo[1]; oy <= hi[1]; ++oy) {
      int cy = c[1] + oy;
      if (periodic_[1]) cy = (cy + n_[1]) % n_[1];
      for (int ox = lo[0]; ox <= hi[0]; ++ox) {
        int cx = c[0] + ox;
        if (periodic_[0]) cx = (cx + n_[0]) % n_[0];
        const std::size_t cell = (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0] + cx;
        for (std::size_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s) {
          const std::size_t j = order_[s];
          if (j == skip) continue;
          double dx = xi - p.x[j], dy = yi - p.y[j], dz = zi - p.z[j];
          // Minimum image: positions lie inside the box, so one shift suffices.
          if (periodic_[0]) dx = dx > half_[0] ? dx - length_[0] : (dx < -half_[0] ? dx + length_[0] : dx);
          if (periodic_[1]) dy = dy > half_[1] ? dy - length_[1] : (dy < -half_[1] ? dy + length_[1] : dy);
          if (periodic_[2]) dz = dz > half_[2] ? dz - length_[2] : (dz < -half_[2] ? dz + length_[2] : dz);
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 < radius_sq_) f(j, dx, dy, dz, r2);
        }
      }
    }
  }
}

}  // namespace sphdisc
