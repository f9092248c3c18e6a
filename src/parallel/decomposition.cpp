#include "sph/parallel/decomposition.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>

#include "sph/config.hpp"

namespace sph {

namespace {

// The fields a particle carries, as a bit per field of Particles (in
// for_each_field's order): those that are allocated.
template <int D>
std::uint32_t field_mask(Particles<D>& p) {
  std::uint32_t mask = 0;
  int f = 0;
  p.for_each_field([&](auto& field) {
    if (field.size() > 0) mask |= 1u << f;
    ++f;
  });
  return mask;
}

template <class Field>
constexpr int words_of() {
  return Field::RowsAtCompileTime == Eigen::Dynamic ? 1 : Field::RowsAtCompileTime;
}

// Sizes the fields of `mask` for n particles and empties the others.
template <int D>
void allocate(Particles<D>& p, std::uint32_t mask, Eigen::Index n) {
  int f = 0;
  p.for_each_field([&](auto& field) {
    using Field = std::decay_t<decltype(field)>;
    const Eigen::Index size = (mask >> f++) & 1u ? n : 0;
    if constexpr (words_of<Field>() == 1)
      field.resize(size);
    else
      field.resize(words_of<Field>(), size);
  });
}

// Appends particle i's fields of `mask` (those allocated) to `out`, sized
// once per particle: a push_back per word cost a tenth of a rank's time.
template <int D>
void pack(Particles<D>& p, Eigen::Index i, std::vector<double>& out, std::uint32_t mask = ~0u) {
  std::size_t words = 0;
  int f = 0;
  p.for_each_field([&](auto& field) {
    using Field = std::decay_t<decltype(field)>;
    if (field.size() > 0 && ((mask >> f) & 1u)) words += words_of<Field>();
    ++f;
  });
  const std::size_t at = out.size();
  if (out.capacity() < at + words) out.reserve(2 * (at + words));
  out.resize(at + words);
  double* w = out.data() + at;
  f = 0;
  p.for_each_field([&](auto& field) {
    using Field = std::decay_t<decltype(field)>;
    const bool wanted = (mask >> f++) & 1u;
    if (field.size() == 0 || !wanted) return;
    if constexpr (std::is_same_v<typename Field::Scalar, std::int64_t>)
      *w++ = std::bit_cast<double>(field[i]);
    else if constexpr (words_of<Field>() == 1)
      *w++ = field[i];
    else
      for (int k = 0; k < words_of<Field>(); ++k) *w++ = field(k, i);
  });
}

template <int D>
const double* unpack(const double* in, Particles<D>& p, Eigen::Index i, std::uint32_t mask = ~0u) {
  int f = 0;
  p.for_each_field([&](auto& field) {
    using Field = std::decay_t<decltype(field)>;
    const bool wanted = (mask >> f++) & 1u;
    if (field.size() == 0 || !wanted) return;
    if constexpr (std::is_same_v<typename Field::Scalar, std::int64_t>)
      field[i] = std::bit_cast<std::int64_t>(*in++);
    else if constexpr (words_of<Field>() == 1)
      field[i] = *in++;
    else
      for (int k = 0; k < words_of<Field>(); ++k) field(k, i) = *in++;
  });
  return in;
}

template <int D>
int words_per_particle(Particles<D>& p) {
  int words = 0;
  p.for_each_field([&](auto& field) {
    if (field.size() > 0) words += words_of<std::decay_t<decltype(field)>>();
  });
  return words;
}

// The fields of `mask` of particle `from` of a into row `to` of b (both
// have them allocated).
template <int D>
void copy_particle(Particles<D>& a, Eigen::Index from, Particles<D>& b, Eigen::Index to,
                   std::uint32_t mask = ~0u) {
  static thread_local std::vector<double> words;
  words.clear();
  pack(a, from, words, mask);
  unpack(words.data(), b, to, mask);
}

// The fields a halo particle brings at the start of an evaluation: what the
// passes read of a neighbour before its owner's refreshes (position,
// velocity, u, mass, ID, h, and the switches' alpha and alpha_u). Bits in
// Particles::for_each_field's order.
std::uint32_t halo_fields() {
  std::uint32_t mask = 0;
  for (int f : {0, 1, 2, 3, 4, 5, 13, 18}) mask |= 1u << f;
  return mask;
}

// Every field not in `mask` set to NaN (IDs and bins to -1): a pass that
// read a halo field nobody sent would then show it.
template <int D>
void poison_unsent(Particles<D>& p, std::uint32_t mask) {
  int f = 0;
  p.for_each_field([&](auto& field) {
    using Field = std::decay_t<decltype(field)>;
    if ((mask >> f++) & 1u) return;
    if constexpr (std::is_same_v<typename Field::Scalar, std::int64_t>)
      field.setConstant(-1);
    else
      field.setConstant(std::numeric_limits<double>::quiet_NaN());
  });
}

// Messages start with the sender's field mask; every rank allocates the
// same fields (the effects are the same), so a difference is a bug.
template <int D>
std::uint32_t agreed_mask(const std::vector<double>& received, const std::vector<int>& counts,
                          std::uint32_t own, bool own_known) {
  std::uint32_t mask = own;
  bool known = own_known;
  std::size_t offset = 0;
  for (int count : counts) {
    if (count > 0) {
      const auto theirs = static_cast<std::uint32_t>(received[offset]);
      if (known && theirs != mask)
        throw std::logic_error(
            "ranks disagree on the particle fields (an effect allocated a "
            "field on some ranks only)");
      mask = theirs;
      known = true;
    }
    offset += static_cast<std::size_t>(count);
  }
  return mask;
}

// A halo narrower than the density pass reached: done again, wider.
struct HaloTooNarrow {
  double needed;
};

template <int D>
void sort_by_id(Particles<D>& p) {
  std::vector<std::int32_t> order(static_cast<std::size_t>(p.size()));
  std::iota(order.begin(), order.end(), 0);
  if (std::is_sorted(order.begin(), order.end(),
                     [&](std::int32_t a, std::int32_t b) { return p.id[a] < p.id[b]; }))
    return;
  std::sort(order.begin(), order.end(),
            [&](std::int32_t a, std::int32_t b) { return p.id[a] < p.id[b]; });
  p.reorder(order);
}

// Appends to p the particles of the messages in `received` (each message: the
// sender's field mask, then its particles), in message order.
template <int D>
void append_received(Particles<D>& p, const std::vector<double>& received,
                     const std::vector<int>& counts) {
  const std::uint32_t mask = agreed_mask<D>(received, counts, field_mask(p), p.size() > 0);
  Particles<D> probe;
  allocate(probe, mask, 1);
  const int words = words_per_particle(probe);
  Eigen::Index arriving = 0;
  for (int count : counts)
    if (count > 0) arriving += (count - 1) / words;
  if (arriving == 0) return;
  Particles<D> merged;
  const Eigen::Index n = p.size();
  allocate(merged, mask, n + arriving);
  for (Eigen::Index i = 0; i < n; ++i) copy_particle(p, i, merged, i);
  Eigen::Index row = n;
  std::size_t offset = 0;
  for (int count : counts) {
    const double* in = received.data() + offset + 1;
    for (int m = 0; m < (count > 0 ? (count - 1) / words : 0); ++m) in = unpack(in, merged, row++);
    offset += static_cast<std::size_t>(count);
  }
  p = std::move(merged);
}

}  // namespace

template <int D>
Decomposition<D>::Decomposition(const Communicator& comm, const Domain<D>& domain, double support,
                                double eta, double rebalance)
    : comm_(comm), domain_(domain), support_(support), eta_(eta), rebalance_(rebalance) {}

template <int D>
Particles<D> Decomposition<D>::distribute(const Particles<D>& all_in) {
  Particles<D> all = all_in;
  const Eigen::Index n = all.size();
  const int ranks = comm_.size();
  if (n < ranks)
    throw ConfigError(std::to_string(ranks) + " ranks is more than " + std::to_string(n) +
                      " particles allow: every rank must own at least one particle; run on at "
                      "most " +
                      std::to_string(n) + " ranks");
  for (Eigen::Index i = 0; i < n; ++i) {
    domain_.wrap(all.position.col(i));
    // The guess the density pass would make from the whole count.
    if (!(all.smoothing_length[i] > 0.0) || !std::isfinite(all.smoothing_length[i]))
      all.smoothing_length[i] = spacing_guess(domain_, n, eta_);
  }
  partition_ = Partition<D>(domain_, all.position, std::vector<double>(n, 1.0), ranks);
  std::vector<std::int32_t> mine;
  std::vector<std::int64_t> owned_count(ranks, 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int r = partition_.owner(all.position.col(i));
    ++owned_count[r];
    if (r == comm_.rank()) mine.push_back(static_cast<std::int32_t>(i));
  }
  for (int r = 0; r < ranks; ++r)
    if (owned_count[r] == 0)
      throw ConfigError(std::to_string(ranks) + " ranks is more than this particle layout " +
                        "allows: rank " + std::to_string(r) +
                        " would own no particle; run on fewer ranks");
  std::sort(mine.begin(), mine.end(),
            [&](std::int32_t a, std::int32_t b) { return all.id[a] < all.id[b]; });
  Particles<D> owned;
  allocate(owned, field_mask(all), static_cast<Eigen::Index>(mine.size()));
  for (std::size_t k = 0; k < mine.size(); ++k)
    copy_particle(all, mine[k], owned, static_cast<Eigen::Index>(k));
  work_.assign(mine.size(), 0.0);
  return owned;
}

template <int D>
void Decomposition<D>::repartition(const Particles<D>& owned) {
  // Every rank's positions and work, on every rank: the same partition.
  std::vector<double> mine;
  mine.reserve(static_cast<std::size_t>(owned.size()) * (D + 1));
  for (Eigen::Index i = 0; i < owned.size(); ++i) {
    for (int k = 0; k < D; ++k) mine.push_back(owned.position(k, i));
    // A particle not evaluated since the last partition still costs something.
    mine.push_back(i < static_cast<Eigen::Index>(work_.size()) ? std::max(work_[i], 1.0) : 1.0);
  }
  std::vector<int> counts;
  const std::vector<double> all = comm_.all_gather(mine, counts);
  const Eigen::Index n = static_cast<Eigen::Index>(all.size() / (D + 1));
  VecArray<D> x(D, n);
  std::vector<double> work(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < D; ++k) x(k, i) = all[i * (D + 1) + k];
    work[i] = all[i * (D + 1) + D];
  }
  partition_ = Partition<D>(domain_, x, work, comm_.size());
  ++traffic_.repartitions;
}

template <int D>
void Decomposition<D>::migrate(Particles<D>& owned) {
  const int ranks = comm_.size();
  double work = 0.0;
  for (const double w : work_) work += w;
  const double busiest = comm_.max(work), mean = comm_.sum(work) / ranks;
  if (mean > 0.0 && busiest > rebalance_ * mean) repartition(owned);
  std::vector<std::vector<double>> to(ranks);
  std::vector<std::int32_t> keep;
  const double mask = static_cast<double>(field_mask(owned));
  for (Eigen::Index i = 0; i < owned.size(); ++i) {
    domain_.wrap(owned.position.col(i));
    const int r = partition_.owner(owned.position.col(i));
    if (r == comm_.rank()) {
      keep.push_back(static_cast<std::int32_t>(i));
      continue;
    }
    if (to[r].empty()) to[r].push_back(mask);
    pack(owned, i, to[r]);
    ++traffic_.migrated;
  }
  for (const auto& message : to)
    traffic_.bytes_sent += 8 * static_cast<std::int64_t>(message.size());
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);
  if (keep.size() != static_cast<std::size_t>(owned.size())) owned.reorder(keep);
  append_received(owned, received, counts);
  sort_by_id(owned);
  work_.assign(static_cast<std::size_t>(owned.size()), 0.0);  // summed by the evaluations
}

template <int D>
Particles<D> Decomposition<D>::gather(Particles<D>& owned) const {
  std::vector<double> mine;
  if (owned.size() > 0) mine.push_back(static_cast<double>(field_mask(owned)));
  for (Eigen::Index i = 0; i < owned.size(); ++i) pack(owned, i, mine);
  // The counts of every rank's message, for the mask check and unpacking.
  std::vector<int> counts;
  const std::vector<double> sizes = comm_.all_gather({static_cast<double>(mine.size())}, counts);
  const std::vector<double> all = comm_.gather(mine);
  Particles<D> gathered;
  if (!comm_.root()) return gathered;
  std::vector<int> message(sizes.size());
  for (std::size_t r = 0; r < sizes.size(); ++r) message[r] = static_cast<int>(sizes[r]);
  append_received(gathered, all, message);
  sort_by_id(gathered);
  return gathered;
}

template <int D>
Particles<D> Decomposition<D>::slice_by_id(Particles<D>& owned, std::int64_t& offset,
                                           std::int64_t& total) const {
  const int ranks = comm_.size();
  // Every ID on every rank (8 bytes a particle): each particle's place in
  // ID order, so its run's rank. A sample sort would spare the memory.
  std::vector<double> mine(static_cast<std::size_t>(owned.size()));
  for (Eigen::Index i = 0; i < owned.size(); ++i) mine[i] = std::bit_cast<double>(owned.id[i]);
  std::vector<int> counts;
  const std::vector<double> all = comm_.all_gather(mine, counts);
  std::vector<std::int64_t> ids(all.size());
  for (std::size_t t = 0; t < all.size(); ++t) ids[t] = std::bit_cast<std::int64_t>(all[t]);
  std::sort(ids.begin(), ids.end());
  total = static_cast<std::int64_t>(ids.size());
  auto first_of = [&](int r) { return total * r / ranks; };
  offset = first_of(comm_.rank());
  std::vector<std::vector<double>> to(ranks);
  const double mask = static_cast<double>(field_mask(owned));
  for (Eigen::Index i = 0; i < owned.size(); ++i) {
    const auto place = static_cast<std::int64_t>(
        std::lower_bound(ids.begin(), ids.end(), owned.id[i]) - ids.begin());
    int r = static_cast<int>(place * ranks / total);  // then corrected for the rounding of first_of
    while (r + 1 < ranks && place >= first_of(r + 1)) ++r;
    while (r > 0 && place < first_of(r)) --r;
    if (to[r].empty()) to[r].push_back(mask);
    pack(owned, i, to[r]);
  }
  const std::vector<double> received = comm_.exchange(to, counts);
  Particles<D> slice;
  append_received(slice, received, counts);
  sort_by_id(slice);
  return slice;
}

template <int D>
void Decomposition<D>::refresh(Particles<D>& local,
                               const std::vector<ScalarArray Particles<D>::*>& fields) {
  std::vector<ScalarArray Particles<D>::*> present;
  for (auto field : fields)
    if ((local.*field).size() == local.size() && local.size() > 0) present.push_back(field);
  const int ranks = comm_.size();
  std::vector<std::vector<double>> to(ranks);
  for (int r = 0; r < ranks; ++r)
    for (const std::int32_t k : sent_[r])
      for (auto field : present) to[r].push_back((local.*field)[owned_rows_[k]]);
  for (const auto& message : to)
    traffic_.bytes_sent += 8 * static_cast<std::int64_t>(message.size());
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);
  std::size_t offset = 0;
  for (int r = 0; r < ranks; ++r) {
    if (counts[r] != static_cast<int>(halo_rows_[r].size() * present.size()))
      throw std::logic_error("halo refresh: rank " + std::to_string(r) + " sent " +
                             std::to_string(counts[r]) + " values for " +
                             std::to_string(halo_rows_[r].size()) + " particles");
    for (const std::int32_t row : halo_rows_[r])
      for (auto field : present) (local.*field)[row] = received[offset++];
  }
}

template <int D>
double Decomposition<D>::measure(Particles<D>& owned) {
  const int ranks = comm_.size(), me = comm_.rank();
  for (Eigen::Index i = 0; i < owned.size(); ++i) domain_.wrap(owned.position.col(i));
  // This rank's particles' box (the image nearest its partition box on a
  // periodic axis: a particle may have drifted across the edge).
  const Box<D>& own_box = partition_.box(me);
  std::vector<double> bounds(2 * D);
  for (int k = 0; k < D; ++k) {
    bounds[k] = std::numeric_limits<double>::infinity();
    bounds[D + k] = -std::numeric_limits<double>::infinity();
  }
  double h_max = 0.0;
  for (Eigen::Index i = 0; i < owned.size(); ++i) {
    for (int k = 0; k < D; ++k) {
      double x = owned.position(k, i);
      if (domain_.periodic(k)) {
        const double length = domain_.upper[k] - domain_.lower[k];
        double best = x, gap = std::numeric_limits<double>::infinity();
        for (int image = -1; image <= 1; ++image) {
          const double xi = x + image * length;
          const double g = std::max({own_box.lower[k] - xi, 0.0, xi - own_box.upper[k]});
          if (g < gap) gap = g, best = xi;
        }
        x = best;
      }
      bounds[k] = std::min(bounds[k], x);
      bounds[D + k] = std::max(bounds[D + k], x);
    }
    h_max = std::max(h_max, owned.smoothing_length[i]);
  }
  std::vector<int> counts;
  const std::vector<double> all_bounds = comm_.all_gather(bounds, counts);
  boxes_.assign(ranks, {});
  for (int r = 0; r < ranks; ++r)
    for (int k = 0; k < D; ++k) {
      boxes_[r].lower[k] = all_bounds[2 * D * r + k];
      boxes_[r].upper[k] = all_bounds[2 * D * r + D + k];
    }
  return width_factor_ * support_ * comm_.max(h_max);
}

template <int D>
void Decomposition<D>::assemble(RightHandSide<D>& rhs, Particles<D>& owned, double width) {
  const int ranks = comm_.size(), me = comm_.rank();
  // The halo: this rank's particles within `width` of another rank's.
  sent_.assign(ranks, {});
  std::vector<std::vector<double>> to(ranks);
  const std::uint32_t sent_fields = field_mask(owned) & halo_fields();
  for (Eigen::Index i = 0; i < owned.size(); ++i)
    for (int r = 0; r < ranks; ++r) {
      if (r == me || boxes_[r].lower[0] > boxes_[r].upper[0]) continue;  // rank r owns none
      if (distance_to_box(domain_, Vec<D>(owned.position.col(i)), boxes_[r]) >= width) continue;
      if (to[r].empty()) to[r].push_back(static_cast<double>(sent_fields));
      pack(owned, i, to[r], sent_fields);
      sent_[r].push_back(static_cast<std::int32_t>(i));
    }
  for (const auto& message : to)
    traffic_.bytes_sent += 8 * static_cast<std::int64_t>(message.size());
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);

  // The local copy: owned and halo together in ID order. Each message is in
  // ID order; the halo as a whole is sorted, remembering where each came from.
  Particles<D> halo;
  append_received(halo, received, counts);
  const Eigen::Index n_owned = owned.size(), n_halo = halo.size();
  const std::uint32_t halo_mask = n_halo > 0 ? field_mask(halo) : 0u;
  if (n_owned > 0 && n_halo > 0 && halo_mask != (field_mask(owned) & halo_fields()))
    throw std::logic_error("halo particles carry other fields than this rank's");
  std::vector<int> origin;
  origin.reserve(static_cast<std::size_t>(n_halo));
  {
    const int words = n_halo > 0 ? words_per_particle(halo) : 1;
    for (int r = 0; r < ranks; ++r)
      origin.insert(origin.end(), counts[r] > 0 ? (counts[r] - 1) / words : 0, r);
  }
  std::vector<std::int32_t> by_id(static_cast<std::size_t>(n_halo));
  std::iota(by_id.begin(), by_id.end(), 0);
  std::sort(by_id.begin(), by_id.end(),
            [&](std::int32_t a, std::int32_t b) { return halo.id[a] < halo.id[b]; });
  const std::uint32_t local_mask =
      n_owned > 0 ? field_mask(owned) : (n_halo > 0 ? field_mask(halo) : 0u);
  allocate(local_, local_mask, n_owned + n_halo);
  if (n_halo > 0) poison_unsent(local_, halo_mask);
  owned_rows_.assign(static_cast<std::size_t>(n_owned), 0);
  owned_of_row_.assign(static_cast<std::size_t>(n_owned + n_halo), -1);
  origin_of_row_.assign(static_cast<std::size_t>(n_owned + n_halo), me);
  halo_rows_.assign(ranks, {});
  Eigen::Index a = 0, b = 0, row = 0;
  while (a < n_owned || b < n_halo) {
    const bool take_owned = b == n_halo || (a < n_owned && owned.id[a] < halo.id[by_id[b]]);
    if (take_owned) {
      copy_particle(owned, a, local_, row);
      owned_of_row_[row] = static_cast<std::int32_t>(a);
      owned_rows_[a++] = static_cast<std::int32_t>(row++);
    } else {
      // Rank r's particles keep their order: the order r sent them in.
      const std::int32_t m = by_id[b++];
      copy_particle(halo, m, local_, row, halo_mask);
      origin_of_row_[row] = origin[m];
      halo_rows_[origin[m]].push_back(static_cast<std::int32_t>(row++));
    }
  }
  const std::vector<std::int64_t> ids(local_.id.data(), local_.id.data() + local_.size());
  if (ids != local_ids_) {
    rhs.forget_kept_lists();
    local_ids_ = ids;
  }
  traffic_.evaluations += 1;
  traffic_.owned += n_owned;
  traffic_.halo += n_halo;
}

template <int D>
void Decomposition<D>::evaluate(RightHandSide<D>& rhs, Particles<D>& owned) {
  std::vector<std::int32_t> all(static_cast<std::size_t>(owned.size()));
  std::iota(all.begin(), all.end(), 0);
  evaluate_rows(rhs, owned, all, true);
}

template <int D>
void Decomposition<D>::evaluate_active(RightHandSide<D>& rhs, Particles<D>& owned,
                                       const std::vector<std::int32_t>& active) {
  evaluate_rows(rhs, owned, active, false);
}

template <int D>
void Decomposition<D>::evaluate_rows(RightHandSide<D>& rhs, Particles<D>& owned,
                                     const std::vector<std::int32_t>& active, bool global_step) {
  double width = measure(owned);
  std::vector<std::int32_t> rows;
  for (;;) {
    assemble(rhs, owned, width);
    rows.clear();
    for (const std::int32_t k : active) rows.push_back(owned_rows_[k]);
    PassHooks<D> hooks;
    hooks.global_step = global_step;
    hooks.halo_entries = &halo_entries_;
    hooks.after_density = [&](Particles<D>& local, const DensityStatistics& stats,
                              const NeighbourList& gathered) {
      comm_.agree("");
      // The halo must hold every particle within the reach of the pair rows:
      // the density pass's widest search and H h of any particle of this
      // rank (a sub-step's inactive ones keep theirs).
      double reach = stats.widest_radius;
      for (const std::int32_t row : owned_rows_)
        reach = std::max(reach, support_ * local.smoothing_length[row]);
      reach = comm_.max(reach);
      if (reach >= width) throw HaloTooNarrow{reach};
      refresh(local,
              {&Particles<D>::smoothing_length, &Particles<D>::density, &Particles<D>::omega});
      if (global_step) find_halo_entries(local, gathered, rows);
    };
    hooks.after_gradient_sums = [&](Particles<D>& local) {
      comm_.agree("");
      refresh(local, {&Particles<D>::velocity_divergence, &Particles<D>::velocity_curl,
                      &Particles<D>::energy_laplacian});
    };
    try {
      rhs.evaluate_active(local_, rows, &hooks);
    } catch (const HaloTooNarrow& narrow) {
      width = width_factor_ * narrow.needed;
      ++traffic_.retries;
      continue;
    } catch (const AgreedError&) {
      throw;
    } catch (const ConfigError& e) {
      comm_.agree(e.what(), true);
    } catch (const std::exception& e) {
      comm_.agree(std::string(e.what()).empty() ? "evaluation failed" : e.what());
    }
    comm_.agree("");
    break;
  }
  copy_back(owned);
  const NeighbourList& list = rhs.neighbours();
  // Work since the last migration: with individual steps a particle adds
  // its pairs each time it is active, so the work weighs activity too.
  work_.resize(static_cast<std::size_t>(owned.size()), 0.0);
  for (std::size_t k = 0; k < active.size(); ++k)
    work_[active[k]] += 1.0 + static_cast<double>(list.offset[k + 1] - list.offset[k]);
}

template <int D>
void Decomposition<D>::find_halo_entries(const Particles<D>& local, const NeighbourList& gathered,
                                         const std::vector<std::int32_t>& rows) {
  // Rank R's rows need (i, j) for its particle i and a j of this rank when
  // r_ij < H h_j but r_ij >= H h_i: i is in j's gather row here, as a halo
  // particle. Sent as IDs; every j sent is in R's halo (r_ij < H h_j <= W).
  const int ranks = comm_.size();
  std::vector<std::vector<double>> to(ranks);
  for (std::size_t k = 0; k < rows.size(); ++k)
    for (std::int64_t s = gathered.offset[k]; s < gathered.offset[k + 1]; ++s) {
      const std::int32_t i = gathered.index[s];
      if (owned_of_row_[i] >= 0 || gathered.distance[s] < support_ * local.smoothing_length[i])
        continue;
      to[origin_of_row_[i]].insert(
          to[origin_of_row_[i]].end(),
          {std::bit_cast<double>(local.id[i]), std::bit_cast<double>(local.id[rows[k]])});
    }
  for (const auto& message : to)
    traffic_.bytes_sent += 8 * static_cast<std::int64_t>(message.size());
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);
  const std::int64_t* ids = local.id.data();
  const std::int64_t* end = ids + local.size();
  auto row_of = [&](double word) {
    const auto id = std::bit_cast<std::int64_t>(word);
    const std::int64_t* at = std::lower_bound(ids, end, id);
    if (at == end || *at != id)
      throw std::logic_error("a pair entry names particle " + std::to_string(id) +
                             ", which is not in this rank's local copy");
    return static_cast<std::int32_t>(at - ids);
  };
  halo_entries_.clear();
  for (std::size_t t = 0; t + 1 < received.size(); t += 2)
    halo_entries_.emplace_back(row_of(received[t]), row_of(received[t + 1]));
}

template <int D>
void Decomposition<D>::copy_back(Particles<D>& owned) {
  // Every field the evaluation allocated comes back too.
  const Eigen::Index n_owned = owned.size();
  if (field_mask(local_) != field_mask(owned) && n_owned > 0) {
    Particles<D> grown;
    allocate(grown, field_mask(local_), n_owned);
    for (Eigen::Index k = 0; k < n_owned; ++k) copy_particle(owned, k, grown, k);
    owned = std::move(grown);
  }
  for (Eigen::Index k = 0; k < n_owned; ++k) copy_particle(local_, owned_rows_[k], owned, k);
}

template <int D>
void Decomposition<D>::find_neighbours(RightHandSide<D>& rhs, Particles<D>& owned,
                                       const std::vector<std::int32_t>& list) {
  // No pass changes h here: the halo of the current h is complete.
  assemble(rhs, owned, measure(owned));
  std::vector<std::int32_t> rows;
  for (const std::int32_t k : list) rows.push_back(owned_rows_[k]);
  std::string error;
  try {
    rhs.find_local_neighbours(local_, rows);
  } catch (const std::exception& e) {
    error = std::string(e.what()).empty() ? "neighbour search failed" : e.what();
  }
  comm_.agree(error);
}

template <int D>
std::vector<double> Decomposition<D>::values_of_rows(const std::vector<double>& owned_values) {
  const int ranks = comm_.size();
  std::vector<double> values(owned_of_row_.size(), 0.0);
  for (std::size_t row = 0; row < owned_of_row_.size(); ++row)
    if (owned_of_row_[row] >= 0) values[row] = owned_values[owned_of_row_[row]];
  std::vector<std::vector<double>> to(ranks);
  for (int r = 0; r < ranks; ++r)
    for (const std::int32_t k : sent_[r]) to[r].push_back(owned_values[k]);
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);
  std::size_t offset = 0;
  for (int r = 0; r < ranks; ++r)
    for (const std::int32_t row : halo_rows_[r]) values[row] = received[offset++];
  return values;
}

template <int D>
std::vector<std::array<double, 3>> Decomposition<D>::send_to_owners(
    const std::vector<std::array<double, 3>>& requests) {
  const int ranks = comm_.size();
  std::vector<std::vector<double>> to(ranks);
  for (const auto& [row, a, b] : requests) {
    const auto r = static_cast<std::size_t>(row);
    to[origin_of_row_[r]].insert(to[origin_of_row_[r]].end(),
                                 {static_cast<double>(local_.id[r]), a, b});
  }
  std::vector<int> counts;
  const std::vector<double> received = comm_.exchange(to, counts);
  std::vector<std::array<double, 3>> mine;
  const std::int64_t* ids = local_.id.data();
  for (std::size_t t = 0; t + 2 < received.size(); t += 3) {
    const auto id = static_cast<std::int64_t>(received[t]);
    const std::int64_t* at = std::lower_bound(ids, ids + local_.size(), id);
    const std::int32_t k = at == ids + local_.size() || *at != id
                               ? -1
                               : owned_of_row_[static_cast<std::size_t>(at - ids)];
    if (k < 0)
      throw std::logic_error("a request for particle " + std::to_string(id) +
                             " reached a rank that does not own it");
    mine.push_back({static_cast<double>(k), received[t + 1], received[t + 2]});
  }
  return mine;
}

template class Decomposition<1>;
template class Decomposition<2>;
template class Decomposition<3>;

}  // namespace sph
