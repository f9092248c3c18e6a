// The processes of a run and what they say to each other. A build with
// SPH_MPI=ON talks over MPI_COMM_WORLD; the default build has one process and
// every operation below is the identity, so the serial code needs no MPI.
//
// Errors: a rank that fails must not leave the others waiting in a
// collective. Every rank calls agree() at the same points; a rank that has
// failed calls it once with its message, and all ranks learn the message of
// the lowest failed rank (and throw it as an AgreedError, which no rank
// agrees again).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace sph {

// An error every rank knows about (so none must be told again).
class AgreedError : public std::runtime_error {
 public:
  AgreedError(const std::string& what, bool config) : std::runtime_error(what), config_(config) {}
  bool config() const { return config_; }  // bad input (exit 2) rather than a failed run

 private:
  bool config_;
};

class Communicator {
 public:
  // MPI_COMM_WORLD (after MpiSession started MPI), or the one process.
  static const Communicator& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }

  double min(double x) const;
  double max(double x) const;
  std::int64_t sum(std::int64_t x) const;
  double sum(double x) const;  // in rank order; not bitwise the serial sum

  // Every rank passes its error ("" for none). Returns "" when no rank
  // failed; otherwise throws AgreedError with the lowest failed rank's
  // message (config: that error was bad input).
  void agree(const std::string& error, bool config = false) const;

  // to[r] goes to rank r; returns what every rank sent here, in rank order,
  // and (counts) how many words came from each.
  std::vector<double> exchange(const std::vector<std::vector<double>>& to,
                               std::vector<int>& counts) const;
  // Every rank's words, in rank order, on every rank.
  std::vector<double> all_gather(const std::vector<double>& mine, std::vector<int>& counts) const;
  // Rank 0's text, on every rank.
  std::string broadcast(const std::string& text) const;
  // Every rank's words, in rank order, on rank 0 (empty elsewhere).
  std::vector<double> gather(const std::vector<double>& mine) const;

  // Ends every rank at once (exit 1) after printing `message`: for a failure
  // the other ranks cannot know about and would wait for.
  [[noreturn]] void abort(const std::string& message) const;

  // Whether this build can run on more than one process.
  static bool available();
  // The MPI library's own name and version (first line), or "none".
  static std::string library();

 private:
  Communicator(int rank, int size) : rank_(rank), size_(size) {}
  int rank_ = 0, size_ = 1;
};

// Starts MPI for the life of main() (MPI build), or does nothing.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

}  // namespace sph
