// The MPI communicator wrapper: start-up/shut-down and the few collectives the code needs,
// so no other layer calls MPI directly except through the exchange interface.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

namespace strata {

class ExactSum;

// Initialises MPI (if nobody has) for the lifetime of the object, and finalises what it started.
//   Start::now          MPI_Init at once (tests, tools).
//   Start::when_needed  for a process started by a launcher (mpirun, srun: PMIx/PMI variables in the
//                       environment), at once; otherwise (a serial `strata run`) only when a
//                       communicator is first handed to MPI or a library (Comm::raw(): FFTW, hypre,
//                       MPI-IO, messages). Until then a Comm is one rank and its collectives are the
//                       identity, so a serial hydro run never pays Open MPI's start-up; when MPI does
//                       start, it starts as an isolated singleton (no daemon).
class MpiSession {
 public:
  enum class Start { now, when_needed };
  MpiSession(int* argc, char*** argv, Start start = Start::now);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  // Whether MPI is running (initialised and not finalised).
  static bool running();
  // Starts MPI now if a when_needed session deferred it (no-op otherwise).
  static void ensure();
  // Whether this process was started by an MPI launcher (its environment says so).
  static bool launched();
};

// What this rank has handed to MPI for other ranks since the start, counted where the code calls MPI:
// point-to-point messages (ghost exchanges, coarse-fine fills, flux registers), the non-empty blocks
// of all-to-all redistributions (particles, deposits, FFT slabs) and their payload bytes, and the
// collectives called. Messages inside FFTW and hypre are theirs and are not counted.
struct Traffic {
  std::int64_t messages = 0;
  std::int64_t bytes = 0;
  std::int64_t collectives = 0;
};
Traffic& traffic();

class Comm {
 public:
  Comm() : comm_(MPI_COMM_WORLD) {}
  explicit Comm(MPI_Comm c) : comm_(c) {}
  static Comm world() { return Comm(MPI_COMM_WORLD); }

  // The communicator for a call into MPI or an MPI library: starts a deferred MPI first.
  MPI_Comm raw() const {
    MpiSession::ensure();
    return comm_;
  }
  // Whether two wrappers name the same communicator (never starts MPI).
  bool same_as(const Comm& other) const { return comm_ == other.comm_; }
  int rank() const;
  int size() const;
  bool root() const { return rank() == 0; }

  double min(double v) const;
  double max(double v) const;
  double sum(double v) const;
  std::int64_t sum(std::int64_t v) const;
  std::int64_t max(std::int64_t v) const;
  // Element-wise sums, in place. Reduction order is fixed by MPI for a given rank count only;
  // callers that need decomposition-independent sums reduce per-patch values in patch order.
  void sum(std::vector<double>& values) const;
  void sum(std::vector<std::int64_t>& values) const;
  // The exact sum over ranks of every rank's accumulator, in place: the same bits on any number of
  // ranks and any order of reduction (one reduction of ExactSum::kWords words).
  void sum(ExactSum& value) const;
  // Gather one double per patch owned here into the global per-patch array (owner fills its slots).
  void gather_per_patch(std::vector<double>& values, const std::vector<int>& owner) const;
  // Every rank's values, concatenated in rank order, on every rank.
  std::vector<std::int64_t> all_gather(const std::vector<std::int64_t>& mine) const;
  std::vector<double> all_gather(const std::vector<double>& mine) const;
  bool any(bool v) const;
  void barrier() const;
  std::string broadcast(const std::string& s, int from = 0) const;
  // A sparse all-to-all of doubles: send[offset[r] .. offset[r] + count[r]) goes to rank r (this
  // rank's own block must be empty; count has size() entries), and the blocks received are
  // returned concatenated in rank order, as MPI_Alltoallv would put them. One MPI_Alltoall of the
  // counts, then a message only per non-empty block: an MPI_Alltoallv synchronises every pair of
  // ranks even when every block is empty, the usual case of a particle migration, and on a loaded
  // machine each synchronisation costs about a scheduler time slice. Counts are MPI ints.
  std::vector<double> exchange_blocks(const std::vector<double>& send, const std::vector<int>& count) const;
  // Counts, in traffic(), one all-to-all whose per-rank send counts (of elements of `bytes_each`) are
  // `counts` (this rank's own block is not traffic).
  void count_all_to_all(const int* counts, std::size_t bytes_each) const;

 private:
  MPI_Comm comm_;
};

}  // namespace strata
