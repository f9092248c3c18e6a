// A run spread over the ranks of a Communicator: each rank owns the
// particles in its box of an ORB partition (partition.hpp) and evaluates
// them alone, on a local copy that adds the halo, the other ranks' particles
// within reach of its own.
//
// Same answers on any number of ranks: the local copy is kept in particle-ID
// order, and every pass sums a particle's neighbours in index order, so each
// owned particle sees the same neighbours in the same order as in one
// process, and its results are bit for bit the same. That holds because the
// halo is complete for every pass:
//   - it holds every particle within W of the rank's particles, where W is at
//     least the widest radius the density pass took candidates from and
//     H max h (checked after the density pass; a narrower W is widened and
//     the evaluation done again);
//   - between the passes the owners' new values are copied to the halo:
//     h, rho and Omega after the density pass, the velocity gradients after
//     the gradient sums (the Cullen & Dehnen limiter reads its neighbours'
//     signs of div v).
// Every particle field travels with a particle (Particles::for_each_field).
#pragma once

#include <cstdint>
#include <vector>

#include "sph/parallel/communicator.hpp"
#include "sph/parallel/partition.hpp"
#include "sph/right_hand_side.hpp"

namespace sph {

template <int D>
class Decomposition final : public Distribution<D> {
 public:
  // `support` and `eta` are the kernel's (for the halo width and for h
  // guesses the density pass would otherwise make from the local count).
  // `rebalance`: repartition when the busiest rank has this many times the
  // mean work (each particle's 1 + neighbours, summed over its evaluations
  // since the last migration: with individual steps, activity counts).
  Decomposition(const Communicator& comm, const Domain<D>& domain, double support, double eta,
                double rebalance = 1.2);

  // Every rank passes the whole state (in ID order); returns this rank's
  // particles. Throws ConfigError on every rank if a rank would own none.
  Particles<D> distribute(const Particles<D>& all);
  // After a step: repartitions if the work is out of balance, then sends the
  // particles that left this rank's box to their new owners. Collective.
  void migrate(Particles<D>& owned);
  // Every rank's particles in ID order on rank 0; empty elsewhere. Collective.
  Particles<D> gather(Particles<D>& owned) const;
  // The particles in ID order cut into one run per rank (rank r holds the
  // r-th ~N/P of them), for a collective write; `offset` is the run's first
  // place in ID order and `total` N. Collective.
  Particles<D> slice_by_id(Particles<D>& owned, std::int64_t& offset, std::int64_t& total) const;

  void evaluate(RightHandSide<D>& rhs, Particles<D>& owned) override;
  void evaluate_active(RightHandSide<D>& rhs, Particles<D>& owned,
                       const std::vector<std::int32_t>& active) override;
  void find_neighbours(RightHandSide<D>& rhs, Particles<D>& owned,
                       const std::vector<std::int32_t>& rows) override;
  double global_min(double x) const override { return comm_.min(x); }
  const Communicator& communicator() const override { return comm_; }
  const std::vector<std::int32_t>& owned_of_rows() const override { return owned_of_row_; }
  std::vector<double> values_of_rows(const std::vector<double>& owned_values) override;
  std::vector<std::array<double, 3>> send_to_owners(
      const std::vector<std::array<double, 3>>& requests) override;

  // What the decomposition has cost, on this rank, over the run.
  struct Traffic {
    std::int64_t evaluations = 0;   // halo exchanges
    std::int64_t owned = 0;         // owned particles, summed over evaluations
    std::int64_t halo = 0;          // halo particles, summed over evaluations
    std::int64_t bytes_sent = 0;    // halo, refreshes and migration
    std::int64_t migrated = 0;      // particles sent to another owner
    std::int64_t repartitions = 0;  // partitions made after the first
    std::int64_t retries = 0;       // evaluations done again with a wider halo
  };
  const Traffic& traffic() const { return traffic_; }
  const Partition<D>& partition() const { return partition_; }

 private:
  // Every rank's box of its particles (boxes_) and the halo width they need.
  double measure(Particles<D>& owned);
  // The local copy of the owned particles and those of other ranks within
  // `width` of them.
  void assemble(RightHandSide<D>& rhs, Particles<D>& owned, double width);
  void evaluate_rows(RightHandSide<D>& rhs, Particles<D>& owned,
                     const std::vector<std::int32_t>& active, bool global_step);
  void copy_back(Particles<D>& owned);
  // After the density pass of a global step: the pair entries other ranks'
  // rows need from this rank's gather rows, sent, and those sent here kept
  // in halo_entries_ (local rows).
  void find_halo_entries(const Particles<D>& local, const NeighbourList& gathered,
                         const std::vector<std::int32_t>& rows);
  void refresh(Particles<D>& local, const std::vector<ScalarArray Particles<D>::*>& fields);
  void repartition(const Particles<D>& owned);

  const Communicator& comm_;
  Domain<D> domain_;
  double support_, eta_, rebalance_;
  Partition<D> partition_;
  Particles<D> local_;                      // owned and halo, in ID order
  std::vector<std::int32_t> owned_rows_;    // owned particle k is local row owned_rows_[k]
  std::vector<std::int32_t> owned_of_row_;  // local row -> owned index, -1 for the halo
  std::vector<int> origin_of_row_;          // local row -> its owner's rank
  std::vector<Box<D>> boxes_;               // each rank's particles' box (measure)
  std::vector<std::pair<std::int32_t, std::int32_t>> halo_entries_;  // (i, j) from j's owner
  std::vector<std::vector<std::int32_t>> sent_;       // per rank: owned indices sent as halo
  std::vector<std::vector<std::int32_t>> halo_rows_;  // per rank: local rows received from it
  std::vector<std::int64_t> local_ids_;  // the last local copy's IDs (kept lists valid?)
  std::vector<double>
      work_;  // per owned particle: 1 + neighbours, summed over evaluations since migrate
  double width_factor_ = 1.25;  // W = factor x H max h
  Traffic traffic_;
};

}  // namespace sph
