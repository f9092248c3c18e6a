#include "sph/parallel/communicator.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <utility>

#ifdef SPH_WITH_MPI
#include <mpi.h>
#endif

namespace sph {

#ifdef SPH_WITH_MPI

namespace {
// This process's rank and the number of ranks, once MPI has started (one
// process before).
std::pair<int, int> started() {
  int initialised = 0, rank = 0, size = 1;
  MPI_Initialized(&initialised);
  if (initialised) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  return {rank, size};
}
}  // namespace

const Communicator& Communicator::world() {
  static const Communicator world(started().first, started().second);
  return world;
}

bool Communicator::available() {
  return true;
}

std::string Communicator::library() {
  char text[MPI_MAX_LIBRARY_VERSION_STRING];
  int length = 0;
  if (MPI_Get_library_version(text, &length) != MPI_SUCCESS) return "unknown";
  const std::string version(text, static_cast<std::size_t>(length));
  return version.substr(0, version.find_first_of(",\n"));
}

double Communicator::min(double x) const {
  if (size_ == 1) return x;
  double out = 0;
  MPI_Allreduce(&x, &out, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return out;
}

double Communicator::max(double x) const {
  if (size_ == 1) return x;
  double out = 0;
  MPI_Allreduce(&x, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

std::int64_t Communicator::sum(std::int64_t x) const {
  if (size_ == 1) return x;
  std::int64_t out = 0;
  MPI_Allreduce(&x, &out, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  return out;
}

double Communicator::sum(double x) const {
  if (size_ == 1) return x;
  std::vector<int> counts;
  const std::vector<double> all = all_gather({x}, counts);
  return std::accumulate(all.begin(), all.end(), 0.0);  // in rank order on every rank
}

void Communicator::agree(const std::string& error, bool config) const {
  if (size_ == 1) {
    if (!error.empty()) throw AgreedError(error, config);
    return;
  }
  // The lowest failed rank (size_ when none), then its message.
  const int mine = error.empty() ? size_ : rank_;
  int first = size_;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == size_) return;
  int length = rank_ == first ? static_cast<int>(error.size()) : 0;
  int is_config = rank_ == first && config ? 1 : 0;
  MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
  MPI_Bcast(&is_config, 1, MPI_INT, first, MPI_COMM_WORLD);
  std::string text = rank_ == first ? error : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(text.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
  throw AgreedError(size_ > 1 && first != 0 ? "rank " + std::to_string(first) + ": " + text : text,
                    is_config != 0);
}

std::vector<double> Communicator::exchange(const std::vector<std::vector<double>>& to,
                                           std::vector<int>& counts) const {
  std::vector<int> send_counts(size_), send_offsets(size_), receive_offsets(size_);
  std::vector<double> send;
  for (int r = 0; r < size_; ++r) {
    send_offsets[r] = static_cast<int>(send.size());
    send_counts[r] = static_cast<int>(to[r].size());
    send.insert(send.end(), to[r].begin(), to[r].end());
  }
  counts.assign(size_, 0);
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int r = 0; r < size_; ++r) {
    receive_offsets[r] = total;
    total += counts[r];
  }
  std::vector<double> received(static_cast<std::size_t>(total));
  MPI_Alltoallv(send.data(), send_counts.data(), send_offsets.data(), MPI_DOUBLE, received.data(),
                counts.data(), receive_offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  return received;
}

std::vector<double> Communicator::all_gather(const std::vector<double>& mine,
                                             std::vector<int>& counts) const {
  const int n = static_cast<int>(mine.size());
  counts.assign(size_, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::vector<int> offsets(size_, 0);
  for (int r = 1; r < size_; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<double> all(static_cast<std::size_t>(offsets.back() + counts.back()));
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
  return all;
}

std::string Communicator::broadcast(const std::string& text) const {
  if (size_ == 1) return text;
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string out = rank_ == 0 ? text : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(out.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
  return out;
}

std::vector<double> Communicator::gather(const std::vector<double>& mine) const {
  if (size_ == 1) return mine;
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_, 0), offsets(size_, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  for (int r = 1; r < size_; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<double> all(rank_ == 0 ? static_cast<std::size_t>(offsets.back() + counts.back())
                                     : 0);
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, 0,
              MPI_COMM_WORLD);
  return all;
}

void Communicator::abort(const std::string& message) const {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  // OpenMP threads work inside a rank; only the main thread calls MPI.
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
}

MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

#else  // one process

const Communicator& Communicator::world() {
  static const Communicator world(0, 1);
  return world;
}

bool Communicator::available() {
  return false;
}

std::string Communicator::library() {
  return "none";
}
double Communicator::min(double x) const {
  return x;
}
double Communicator::max(double x) const {
  return x;
}
std::int64_t Communicator::sum(std::int64_t x) const {
  return x;
}
double Communicator::sum(double x) const {
  return x;
}

void Communicator::agree(const std::string& error, bool config) const {
  if (!error.empty()) throw AgreedError(error, config);
}

std::vector<double> Communicator::exchange(const std::vector<std::vector<double>>& to,
                                           std::vector<int>& counts) const {
  counts.assign(1, static_cast<int>(to[0].size()));
  return to[0];
}

std::vector<double> Communicator::all_gather(const std::vector<double>& mine,
                                             std::vector<int>& counts) const {
  counts.assign(1, static_cast<int>(mine.size()));
  return mine;
}

std::string Communicator::broadcast(const std::string& text) const {
  return text;
}

std::vector<double> Communicator::gather(const std::vector<double>& mine) const {
  return mine;
}

void Communicator::abort(const std::string& message) const {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  std::exit(1);
}

MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;

#endif

}  // namespace sph
