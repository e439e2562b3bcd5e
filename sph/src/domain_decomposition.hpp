#pragma once
// One run spread over the processes of an MPI launch (docs/performance.md,
// "Processes"). Every process holds the particles it owns, those in a range of
// Morton keys of a coarse grid split by measured cost, and before each force
// evaluation receives copies (the halo) of every particle within `depth` of
// its domain. A process's array, owned and halo together, is kept sorted by
// Particles::order_key, the key of a particle's place in the single-process array,
// and its neighbour grid is laid out from the whole run's bounds: each owned
// particle then finds the neighbours of the single-process run in the same
// order and sums the same terms in the same order, so the results are
// bitwise those of one process.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "sphdisc/hydro.hpp"
#include "sphdisc/neighbours.hpp"
#include "sphdisc/particles.hpp"

namespace sphdisc {

// Particles::order_key of a particle injected with this id: after every other
// (injection appends), in id order.
inline std::uint64_t injected_order(std::uint64_t id) { return (std::uint64_t{1} << 63) | id; }
// The keys of the array sorted into the grid's cell order (Particles::permute
// with grid.cell_order()): cell, then place in the cell. Set before the
// permutation; for the particles whose cells the grid holds whole.
void assign_cell_order(const NeighbourGrid& grid, Particles& p);

// Counted over a run, on this process (for the scaling figures).
struct DecompositionCounts {
  std::uint64_t exchanges = 0;       // halo exchanges (one per force evaluation)
  std::uint64_t halo_particles = 0;  // particle copies received as halo
  std::uint64_t migrated = 0;        // particles received from their last owner
  std::uint64_t bytes = 0;           // bytes sent (migration, halo, gathers)
  std::uint64_t messages = 0;        // point-to-point messages with data sent
  std::uint64_t rebalances = 0;
  std::uint64_t refreshes = 0;       // halo refreshes between the passes
  std::uint64_t retries = 0;         // adaptive h: evaluations redone on a deeper halo
  bool adaptive = false;             // adaptive h: each particle's own halo
  double imbalance = 0;              // max / mean - 1 of the measured cost, last exchange
  bool shared = false;               // counted by a ForceShare (halo_particles: results received)
  // CPU seconds of this process's thread in exchange() and finish() (halo
  // selection, packing, sorting, the grid build), and of that in MPI calls
  // (transfers, and waiting for the other processes).
  double exchange_cpu_s = 0, mpi_cpu_s = 0;
};

class DomainDecomposition {
 public:
  // Rebalance when the most loaded process carries this much more than the
  // mean cost (neighbour pairs + 1 per owned particle in the last density pass).
  static constexpr double kRebalanceAbove = 0.10;

  explicit DomainDecomposition(const Domain& domain);
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Of particles every process holds alike (t = 0, a checkpoint), keeps this
  // process's contiguous share; the first exchange moves them to their owners.
  void keep_share(Particles& p) const;
  // Before a force evaluation: each particle to its owner, then the halo
  // within `depth` (`layers` kernel supports; with `reorder`, at least the
  // diagonal of a grid cell) added, the array sorted by order_key and `grid`
  // built on it with the run's bounds. With `reorder`, the keys are first
  // renumbered in cell order and the array sorted by them (the single-process
  // reorder).
  // With `adaptive` (adaptive h), the halo is each particle's own: a copy of
  // particle j goes to each process with a coarse cell c within the larger
  // of j's and c's reach, a reach being the radius of the density pass's
  // first gather (Hydro::first_gather: 1.1 times the support, so the scatter
  // of the h the iteration settles on while h grows less than a tenth), c's
  // the widest of its particles'. figures() then holds the run's figures for
  // the levels.
  void exchange(Particles& p, double radius, int layers, bool reorder, NeighbourGrid& grid,
                const Hydro* adaptive = nullptr);
  const SpreadFigures& figures() const { return figures_; }
  // Adaptive h, after the density pass (a collective): whether every
  // process's halo held all its owned particles read, each having gathered
  // within its reach (Hydro::gathered_within). If not, each owned particle's
  // h is that before the evaluation again, the halo dropped, and the next
  // exchange() widens the reach of those that gathered beyond it to their
  // widest gather: the evaluation is to be redone (a particle whose gathers
  // its halo covered repeats the single-process iteration; one that then
  // gathers wider still is caught again).
  bool halo_held(Particles& p, const Hydro& hydro);
  // Thrown from the density pass's exchange where halo_held() is false.
  struct HaloOutgrown {};
  // Between exchange() and finish(): the owned particles' indices, and the
  // halo's copies of the `written` fields overwritten with their owners'
  // values (after a pass over the owned particles, for the next pass to read).
  const ActiveSet& owned() const { return owned_; }
  void refresh(const std::vector<SharedField>& written);
  // After the evaluation: the owned particles' cost (for the next balance),
  // then the halo dropped.
  void finish(Particles& p, const Hydro& hydro);
  // All particles onto rank 0, in the single-process order; none elsewhere.
  void gather_to_root(Particles& p);

  // Block steps on domains ([time] block_domains): between big steps a
  // process holds its own particles alone. exchange() then drop_halo() hands
  // them to their owners at a big step's start; measure() after its last
  // substep (every particle active) records their costs.
  void drop_halo(Particles& p);
  void measure(const Particles& p, const Hydro& hydro);
  bool owns(double x, double y, double z) const;
  // A substep opens with next_substep(): the earliest step end over the
  // processes (this process's is `next`) is sent with the ghosts' dt_signal
  // of the last substep (lowered by its force pass, packed by keep_signals()),
  // one collective for both; an owner keeps the minimum of the signals, but
  // for the particles that started a step at that substep (their own forces
  // cover their neighbours' signals), and appends those whose signal arrived
  // to `arrived`. Then gather_substep() sends every process, in one gather
  // (its counts first), the positions (x, y, z) of this process's particles
  // near the injectors (`near`) and of its active particles: near_all() is
  // every process's near, active_at(r) process r's active positions, with
  // those injected there since (add_injected(): every process decides the
  // injections alike). The signals of a big step's last substep are dropped
  // (drop_signals()): every step then starts afresh.
  std::uint64_t next_substep(std::uint64_t next, Particles& p, std::vector<std::size_t>& arrived);
  void gather_substep(const std::vector<double>& near, const Particles& p, const ActiveSet& active);
  const std::vector<double>& near_all() const { return near_all_; }
  const std::vector<double>& active_at(int r) const { return active_at_[r]; }
  void add_injected(double x, double y, double z);
  // Within a substep: `exports[r]` (this process's particles, their state
  // predicted at the substep's time) sent to process r; what the others send
  // here is appended to p as ghosts, for this process's active particles to
  // read. After a pass over the active particles, refresh_ghosts() sends the
  // `written` fields of those of them that are ghosts elsewhere;
  // keep_signals() packs the ghosts' dt_signal for their owners (sent by the
  // next next_substep()); drop_ghosts() ends the substep.
  // The active particles, here and among the ghosts, are those whose step
  // ends at `now` (tick_start + tick_length): both ends know which they are.
  void import_ghosts(Particles& p, const std::vector<std::vector<std::size_t>>& exports, std::uint64_t now);
  void refresh_ghosts(Particles& p, const std::vector<SharedField>& written);
  void keep_signals(const Particles& p);
  void drop_signals();
  void drop_ghosts(Particles& p);
  std::size_t ghosts() const { return ghosts_; }

  // Collectives over the processes.
  static double min_all(double v);
  static std::uint64_t sum_all(std::uint64_t v);
  static double max_all(double v);
  static bool any_all(bool v);
  // Every process's v, in rank order (and each one's length); counted as sent
  // to each other process.
  std::vector<double> all_gather(const std::vector<double>& v, std::vector<int>* lengths = nullptr);
  // In one all-reduce, the first `mins` values of v become their minimum over
  // the processes and the rest their sum (exact for the integer counts and
  // costs it sums, below 2^53, in any order).
  static void reduce_all(std::vector<double>& v, int mins);
  // CPU seconds this process spent in the collectives above (the time-step's
  // minimum is where a process waits for the slowest), over the run.
  static double collective_cpu_s();
  // The collective calls (all-reduces, gathers, all-to-alls) this process
  // made in this file's code, this and ForceShare's, over the run: every
  // process makes the same ones.
  static std::uint64_t collective_calls();

  std::size_t total() const { return total_; }  // particles in the run, at the last exchange
  const DecompositionCounts& counts() const { return counts_; }

 private:
  struct Coarse {
    int n[3] = {1, 1, 1};
    double lo[3] = {0, 0, 0}, w[3] = {1, 1, 1};
    bool periodic[3] = {false, false, false};
    double depth = 0;
    int coord(int k, double x) const;
    std::size_t cell(const int c[3]) const {
      return (static_cast<std::size_t>(c[2]) * n[1] + c[1]) * n[0] + c[0];
    }
  };
  void rebalance(const Particles& p, const GridBounds& b, double depth);
  int owner(const Particles& p, std::size_t i) const;
  int owner_at(double x, double y, double z) const;
  // Sends buffers[r] to rank r; returns what arrived, all ranks' in rank order
  // (from: the bytes from each rank; `expect`: those counts where the caller
  // knows them, and none are exchanged).
  std::vector<unsigned char> exchange_bytes(const std::vector<std::vector<unsigned char>>& buffers,
                                            std::vector<int>* from = nullptr, const std::vector<int>* expect = nullptr);
  // The indices of the copies each peer holds and of those it sent (refresh).
  void link_halo(const Particles& p);
  // The k-th smallest of every process's values (positive), from their
  // minimum lo and maximum hi: a radix selection on the bits, 64 bins of
  // the next 6 per all-reduce (SpreadFigures::select).
  double select(const std::vector<double>& v, std::size_t k, double lo, double hi);
  // An all-reduce of SpreadFigures::reduce, counted.
  void reduce_counted(std::vector<double>& v, int mins);

  Domain domain_;
  int rank_ = 0, size_ = 1;
  std::size_t total_ = 0;
  Coarse coarse_;
  bool balanced_ = false;
  std::uint64_t since_rebalance_ = 0;
  std::vector<int> owner_;             // per coarse cell
  std::vector<char> halo_;             // per local particle, between exchange() and finish()
  // The ghosts of a substep: what was sent to each process, where each
  // process's ghosts start here, and a mark per own particle.
  std::vector<std::vector<std::size_t>> exported_;
  // The last substep's ghosts' signals for each owner, the particles they
  // are for (what was exported there) and that substep's time.
  std::vector<std::vector<unsigned char>> signals_;
  std::vector<std::vector<std::size_t>> signalled_;
  std::uint64_t signals_at_ = 0;
  std::vector<double> near_all_;                 // gather_substep()
  std::vector<std::vector<double>> active_at_;
  std::vector<std::size_t> ghost_from_;
  std::size_t own_ = 0, ghosts_ = 0;
  std::uint64_t now_ = 0;
  ActiveSet owned_;                    // the indices of the owned particles, the same
  // Adaptive h: the run's figures, and the owned particles' h and reach at
  // the exchange (in owned_'s order).
  SpreadFigures figures_;
  std::vector<double> h_before_, reach_before_;
  // Adaptive h: particles (ids, ascending) whose reach is widened by a factor
  // (their h grew at the last evaluation, or their gather outgrew the halo).
  std::vector<std::pair<std::uint64_t, double>> widen_;
  // The ids of the particles that had an evaluation are below seen_below_;
  // the others' reach is widened by fresh_. ids_now_: 1 + the largest id at
  // the last exchange.
  std::uint64_t seen_below_ = 0, ids_now_ = 0;
  double fresh_ = 1.0;
  double reach(const Hydro& hydro, double h, std::uint64_t id) const;
  std::vector<std::vector<std::uint64_t>> send_ids_, recv_ids_;  // per peer: ids of the copies sent, received
  std::vector<std::vector<std::size_t>> send_at_, recv_at_;      // and their indices, in id order
  std::vector<std::uint64_t> cost_order_;  // owned particles' keys at the last finish(), ascending
  std::vector<float> cost_;            // and their costs
  double local_cost_ = 0;
  DecompositionCounts counts_;
};

// Block steps and adaptive h spread over processes: every process holds every
// particle and takes every step, substep, reorder, injection and removal
// alike (the single-process code, unchanged); only the work of each force
// evaluation is cut. Its active set (in array order, which the reorder keeps
// in cell order, so a cut is compact in space) is cut into runs of equal
// estimated cost, one per process; a process computes the densities and then
// the forces of its run, and after each pass every run's particles are sent
// to every process. Each particle's results are then those the single process
// computes (the same state, the same neighbours in the same order), so the
// answers are bitwise; the memory is not spread (docs/performance.md).
class ForceShare {
 public:
  ForceShare();
  int rank() const { return rank_; }
  int size() const { return size_; }
  // This process's run of `active` (every particle when nullptr), every
  // process's runs kept for exchange(). Estimated cost of a particle: 1 + the
  // neighbours its density implies, rho_i V(2 h_i) / m_i.
  ActiveSet cut(const Particles& p, const ActiveSet* active, int dimensions);
  // Of every process's run, the `written` fields (those the pass wrote of its
  // particles; dt_signal, a minimum over the neighbours' signals, goes by
  // min_signal) onto every process. With `measured` (the force pass that ends
  // an evaluation), this process's cost is measured from its neighbour lists
  // (pairs + particles) for the imbalance figure.
  void exchange(const std::vector<SharedField>& written, const Hydro* measured);
  // p.dt_signal of the particles in `which` (all when nullptr): the minimum
  // over the processes (each lowered it from the pairs of its own run).
  void min_signal(Particles& p, const std::vector<std::size_t>* which);
  // HydroFloors counts summed over the processes (each counted its own run).
  static void sum_all(std::uint64_t* v, int count);
  const DecompositionCounts& counts() const { return counts_; }

 private:
  int rank_ = 0, size_ = 1;
  std::vector<ActiveSet> runs_;
  double most_ = 0, mean_ = 0;  // summed over the evaluations (imbalance)
  DecompositionCounts counts_;
};

}  // namespace sphdisc
