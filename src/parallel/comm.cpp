// MPI start-up and collectives (see comm.hpp).
#include "strata/parallel/comm.hpp"

#include "strata/core/exact_sum.hpp"

namespace strata {

MpiSession::MpiSession(int* argc, char*** argv) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    MPI_Init(argc, argv);
    owns_ = true;
  }
}
MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (owns_ && !finalised) MPI_Finalize();
}

int Comm::rank() const {
  int r = 0;
  MPI_Comm_rank(comm_, &r);
  return r;
}
int Comm::size() const {
  int s = 1;
  MPI_Comm_size(comm_, &s);
  return s;
}
double Comm::min(double v) const {
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return r;
}
double Comm::max(double v) const {
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return r;
}
double Comm::sum(double v) const {
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, comm_);
  return r;
}
std::int64_t Comm::sum(std::int64_t v) const {
  std::int64_t r = v;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_SUM, comm_);
  return r;
}
std::int64_t Comm::max(std::int64_t v) const {
  std::int64_t r = v;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_MAX, comm_);
  return r;
}
void Comm::sum(std::vector<double>& values) const {
  if (values.empty()) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, comm_);
}
void Comm::sum(std::vector<std::int64_t>& values) const {
  if (values.empty()) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_INT64_T, MPI_SUM, comm_);
}
namespace {
void add_exact_sums(void* in, void* inout, int* len, MPI_Datatype*) {
  ExactSum::add_words(static_cast<const std::int64_t*>(in), static_cast<std::int64_t*>(inout), *len / ExactSum::kWords);
}
}  // namespace

void Comm::sum(ExactSum& value) const {
  static const MPI_Op op = [] {
    MPI_Op o;
    MPI_Op_create(&add_exact_sums, 1, &o);  // integer additions: commutative and associative
    return o;
  }();
  value.normalise();
  MPI_Allreduce(MPI_IN_PLACE, value.words(), ExactSum::kWords, MPI_INT64_T, op, comm_);
}

void Comm::gather_per_patch(std::vector<double>& values, const std::vector<int>& owner) const {
  // Each slot is non-zero on its owner only, so the sum is exact whatever the order.
  const int me = rank();
  for (std::size_t p = 0; p < values.size(); ++p)
    if (owner[p] != me) values[p] = 0.0;
  sum(values);
}
namespace {
template <class T>
std::vector<T> all_gather_values(const std::vector<T>& mine, MPI_Datatype type, MPI_Comm comm, int n) {
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(n)), offsets(static_cast<std::size_t>(n), 0);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  int total = 0;
  for (int r = 0; r < n; ++r) {
    offsets[static_cast<std::size_t>(r)] = total;
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<T> all(static_cast<std::size_t>(total));
  if (total > 0) MPI_Allgatherv(mine.data(), count, type, all.data(), counts.data(), offsets.data(), type, comm);
  return all;
}
}  // namespace
std::vector<std::int64_t> Comm::all_gather(const std::vector<std::int64_t>& mine) const {
  return all_gather_values(mine, MPI_INT64_T, comm_, size());
}
std::vector<double> Comm::all_gather(const std::vector<double>& mine) const {
  return all_gather_values(mine, MPI_DOUBLE, comm_, size());
}
bool Comm::any(bool v) const {
  int in = v ? 1 : 0, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, comm_);
  return out != 0;
}
void Comm::barrier() const { MPI_Barrier(comm_); }
std::string Comm::broadcast(const std::string& s, int from) const {
  long long n = static_cast<long long>(s.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, from, comm_);
  std::string r = s;
  r.resize(static_cast<std::size_t>(n));
  if (n > 0) MPI_Bcast(r.data(), static_cast<int>(n), MPI_CHAR, from, comm_);
  return r;
}

}  // namespace strata
