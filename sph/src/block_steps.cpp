// Individual block time-steps ([time] stepping = "block"), as Phantom and
// GADGET use them: each particle steps with the largest power-of-two fraction
// of the big step that its own limit allows, so the inner disc (orbits ~100x
// faster than the outer disc and the stream) does not set the pace for all.
//
// Each particle runs its own kick-drift-kick: a half kick when its step starts,
// a drift every substep (all particles, with their half-step velocities), and
// forces plus the closing half kick when its step ends. Between, its velocity
// and energy are predicted linearly from the step's midpoint for the neighbours
// that need them; its density and pressure are those of its last force time.
// Steps are counted in integer ticks (2^30 per big step), so the block
// hierarchy is exact; a particle may lengthen its step only where the new step
// is aligned on the hierarchy.
//
// The time-step limiter ([time] limiter, on by default) keeps a particle on a
// long step from missing a shock that its neighbours on short steps carry in:
// - no step starts longer than kLimiterRatio times the shortest step among the
//   particle's neighbours at its force time (Saitoh & Makino 2009, ApJ 697, L99);
// - a particle whose pair signal speed with an active neighbour asks for a
//   step kLimiterRatio times shorter than the one it is on is woken at the next
//   substep (Durier & Dalla Vecchia 2012, MNRAS 419, 465): the part of its
//   opening half kick that belongs to the time not yet elapsed is undone, its
//   drift is redone with the corrected half-step velocity, and the step ends
//   now, so that it gets forces, the closing half kick of the elapsed time and
//   a new, shorter step. The step is then an ordinary kick-drift-kick of the
//   elapsed time: no energy is created or lost by the wake-up itself.
// The force passes gather both (LimiterGather in hydro_terms.hpp), so the limiter
// adds no neighbour loop.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "parallel_filter.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/simulation.hpp"

namespace sphdisc {
namespace {

constexpr std::uint64_t kTicks = std::uint64_t{1} << 30;
// Saitoh & Makino (2009) find a ratio of 4 between neighbours' steps enough
// for strong shocks; Durier & Dalla Vecchia (2012) wake at the same ratio.
constexpr std::uint64_t kLimiterRatio = 4;
constexpr double kNoSignal = std::numeric_limits<double>::max();

// The longest power-of-two step (ticks) that starts at `now` on the hierarchy,
// ends by the end of the big step and does not exceed dt_limit.
std::uint64_t block_length(double dt_limit, double tick_dt, std::uint64_t now) {
  std::uint64_t len = now == 0 ? kTicks : (now & (~now + 1));  // alignment of `now`
  while (len > 1 && static_cast<double>(len) * tick_dt > dt_limit) len >>= 1;
  return len;
}

// Half kick with the implicit Coriolis rotation (see Simulation::kick).
inline void half_kick(double c, bool coriolis, double ax, double ay, double az, double& vx, double& vy,
                      double& vz) {
  if (coriolis) {
    const double bx = vx + c * ax + c * vy, by = vy + c * ay - c * vx;
    const double inv = 1.0 / (1.0 + c * c);
    vx = (bx + c * by) * inv;
    vy = (by - c * bx) * inv;
  } else {
    vx += c * ax;
    vy += c * ay;
  }
  vz += c * az;
}

}  // namespace

// The wake-up of the limiter (see the top of this file). A woken particle i
// started at s with length L and opening half kick L/2 a; now, tau = now - s
// later, its step becomes one of length tau: v(s) is recovered by the inverse
// half kick (the implicit Coriolis map with -L/2 is the exact inverse), the
// opening kick redone with tau/2, and the drift of tau redone with the new
// half-step velocity.
void Simulation::wake_up(std::uint64_t now, double tick_dt) {
  auto& p = p_;
  const std::size_t n = p.size();
  const double ratio = static_cast<double>(kLimiterRatio);
  std::size_t woken = 0;
#pragma omp parallel for reduction(+ : woken) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t len = p.tick_length[i], start = p.tick_start[i];
    if (len == 0 || start + len <= now) continue;
    if (!(static_cast<double>(len) * tick_dt > ratio * p.dt_signal[i])) continue;
    const std::uint64_t tau = now - start;
    const double half_old = 0.5 * static_cast<double>(len) * tick_dt;
    const double half_new = 0.5 * static_cast<double>(tau) * tick_dt;
    const double elapsed = static_cast<double>(tau) * tick_dt;
    double vx = p.vhx[i], vy = p.vhy[i], vz = p.vhz[i];
    half_kick(-half_old, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);  // v(s)
    half_kick(half_new, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);
    p.x[i] += elapsed * (vx - p.vhx[i]);
    p.y[i] += elapsed * (vy - p.vhy[i]);
    p.z[i] += elapsed * (vz - p.vhz[i]);
    p.vhx[i] = vx;
    p.vhy[i] = vy;
    p.vhz[i] = vz;
    p.u_half[i] -= (half_old - half_new) * p.du_dt[i];
    p.tick_length[i] = tau;
    ++woken;
  }
  clamps_.limiter_wakeups += woken;
  if (woken == 0) return;
  wrap_periodic();
}

double Simulation::step_block(double t_stop) {
  const double big = std::min(scene_.max_dt, t_stop - time_);
  if (!(big > 0)) throw RuntimeError("time-step collapsed to " + std::to_string(big) + " at t = " + std::to_string(time_));
  const double tick_dt = big / static_cast<double>(kTicks);
  auto& p = p_;
  // Split viscosity: P(big/2) on all particles at both synchronisation points
  // of the big step (super_time_stepping.cpp).
  viscous_substep(0.5 * big);
  if (scene_.reorder_every > 0 && steps_ % scene_.reorder_every == 0 && p.size() > 1) {
    grid_.build(p, hydro_.support_radius(), domain_);
    p.permute(grid_.cell_order());
  }
  const bool limiter = scene_.step_limiter;
  // Everyone starts a step now (synchronised).
  auto start_step = [&](std::size_t i, std::uint64_t now) {
    p.tick_start[i] = now;
    std::uint64_t len = block_length(p.dt_limit[i], tick_dt, now);
    // A shorter power of two stays aligned on the hierarchy.
    if (limiter && p.tick_neighbour[i] > 0 && p.tick_neighbour[i] <= kTicks / kLimiterRatio)
      len = std::min(len, kLimiterRatio * p.tick_neighbour[i]);
    p.tick_length[i] = len;
    p.dt_signal[i] = kNoSignal;  // its own forces now cover its neighbours' signals
    const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
    p.vhx[i] = p.vx[i];
    p.vhy[i] = p.vy[i];
    p.vhz[i] = p.vz[i];
    half_kick(half, coriolis_, p.ax[i], p.ay[i], p.az[i], p.vhx[i], p.vhy[i], p.vhz[i]);
    p.u_half[i] = p.internal_energy[i] + half * p.du_dt[i];
  };
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < p.size(); ++i) start_step(i, 0);

  ActiveSet ending;
  std::uint64_t now = 0;
  while (now < kTicks) {
    std::uint64_t next = kTicks;
    const std::size_t n0 = p.size();
#pragma omp parallel for reduction(min : next) schedule(static)
    for (std::size_t i = 0; i < n0; ++i) next = std::min(next, p.tick_start[i] + p.tick_length[i]);
    drift(static_cast<double>(next - now) * tick_dt);
    now = next;
    apply_boundaries();
    const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      if (p.tick_length[i] == 0) p.tick_start[i] = now;  // injected just now: a step of length 0 ends now
    if (limiter) wake_up(now, tick_dt);
    parallel_filter(n, [&](std::size_t i) { return p.tick_start[i] + p.tick_length[i] == now; }, ending);
    // Velocities and energies at `now`: closing values for the particles whose
    // step ends, linear predictions from the midpoint for the others.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
      double vx = p.vhx[i], vy = p.vhy[i], vz = p.vhz[i];
      double e = half;  // time since the midpoint
      if (p.tick_start[i] + p.tick_length[i] == now) {
        half_kick(half, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);
      } else {
        e = static_cast<double>(now - p.tick_start[i]) * tick_dt - half;
        double ax = p.ax[i], ay = p.ay[i];
        if (coriolis_) {
          ax += 2.0 * vy;
          ay -= 2.0 * vx;
        }
        vx += e * ax;
        vy += e * ay;
        vz += e * p.az[i];
      }
      p.vx[i] = vx;
      p.vy[i] = vy;
      p.vz[i] = vz;
      p.internal_energy[i] = std::max(p.u_half[i] + e * p.du_dt[i], 1e-3 * p.u_half[i]);
    }
    compute_forces(ending);
    // Close the ending steps with the new forces and open the next ones.
    std::uint64_t floored = 0;
#pragma omp parallel for reduction(+ : floored) schedule(static)
    for (std::size_t k = 0; k < ending.size(); ++k) {
      const std::size_t i = ending[k];
      const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
      p.vx[i] = p.vhx[i];
      p.vy[i] = p.vhy[i];
      p.vz[i] = p.vhz[i];
      half_kick(half, coriolis_, p.ax[i], p.ay[i], p.az[i], p.vx[i], p.vy[i], p.vz[i]);
      const double u = p.u_half[i] + half * p.du_dt[i], floor = 1e-3 * p.u_half[i];
      p.internal_energy[i] = std::max(u, floor);
      floored += u < floor;
      if (now < kTicks) start_step(i, now);
    }
    clamps_.energy_floor += floored;
  }
  viscous_substep(0.5 * big);
  // All steps end together at the end of the big step: the last substep gave
  // every particle its forces and limits (dt_next_ is the global minimum).
  time_ = (t_stop - time_ - big) <= 1e-14 * std::max(1.0, std::abs(t_stop)) ? t_stop : time_ + big;
  ++steps_;
  return big;
}

}  // namespace sphdisc
