// MPI start-up and collectives (see comm.hpp).
#include "strata/parallel/comm.hpp"

#include "strata/core/exact_sum.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace strata {

namespace {
bool g_deferred = false;  // a when_needed session has not started MPI yet
bool g_owned = false;     // a session started MPI (it finalises it)
bool g_running = false;   // cached: MPI initialised and not finalised

bool query_running() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  return initialised && !finalised;
}
}  // namespace

bool MpiSession::launched() {
  // Open MPI (mpirun, and srun through PMIx), MPICH/Hydra and Intel MPI (PMI).
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return true;
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv, Start start) {
  if (query_running()) {
    g_running = true;
    return;
  }
  if (start == Start::when_needed && !launched()) {
    g_deferred = true;
    return;
  }
  MPI_Init(argc, argv);
  g_owned = g_running = true;
}
MpiSession::~MpiSession() {
  g_deferred = false;
  if (g_owned && query_running()) MPI_Finalize();
  g_owned = g_running = false;
}

bool MpiSession::running() {
  if (g_running) return true;
  if (g_deferred) return false;  // nobody else starts MPI in a process whose session deferred it
  return g_running = query_running();
}

void MpiSession::ensure() {
  if (!g_deferred || running()) return;
  g_deferred = false;
  ::setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);  // no orted daemon for a singleton (a user's setting wins)
  MPI_Init(nullptr, nullptr);
  g_owned = g_running = true;
}

Traffic& traffic() {
  static Traffic t;
  return t;
}

void Comm::count_all_to_all(const int* counts, std::size_t bytes_each) const {
  const int me = rank(), n = size();
  Traffic& t = traffic();
  ++t.collectives;
  for (int r = 0; r < n; ++r)
    if (r != me && counts[r] > 0) {
      ++t.messages;
      t.bytes += static_cast<std::int64_t>(counts[r]) * static_cast<std::int64_t>(bytes_each);
    }
}

std::vector<double> Comm::exchange_blocks(const std::vector<double>& send, const std::vector<int>& count) const {
  const int n = size(), me = rank();
  if (count.size() != static_cast<std::size_t>(n) || count[static_cast<std::size_t>(me)] != 0)
    throw std::invalid_argument("Comm::exchange_blocks: one count per rank, none for this rank");
  std::size_t sent = 0;
  for (int c : count) sent += static_cast<std::size_t>(std::max(c, 0));
  if (sent > send.size()) throw std::invalid_argument("Comm::exchange_blocks: counts beyond the send buffer");
  if (n == 1) return {};
  std::vector<int> recv_count(static_cast<std::size_t>(n), 0);
  Traffic& t = traffic();
  ++t.collectives;
  MPI_Alltoall(count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, raw());
  std::size_t total = 0;
  for (int c : recv_count) total += static_cast<std::size_t>(c);
  std::vector<double> recv(total);
  std::vector<MPI_Request> requests;
  constexpr int kTag = 7311;
  std::size_t at = 0;
  for (int r = 0; r < n; ++r) {
    const int c = recv_count[static_cast<std::size_t>(r)];
    if (c > 0) {
      requests.emplace_back();
      MPI_Irecv(recv.data() + at, c, MPI_DOUBLE, r, kTag, comm_, &requests.back());
    }
    at += static_cast<std::size_t>(c);
  }
  at = 0;
  for (int r = 0; r < n; ++r) {
    const int c = count[static_cast<std::size_t>(r)];
    if (c > 0) {
      ++t.messages;
      t.bytes += static_cast<std::int64_t>(c) * static_cast<std::int64_t>(sizeof(double));
      requests.emplace_back();
      MPI_Isend(send.data() + at, c, MPI_DOUBLE, r, kTag, comm_, &requests.back());
    }
    at += static_cast<std::size_t>(c);
  }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  return recv;
}

int Comm::rank() const {
  if (!MpiSession::running()) return 0;
  int r = 0;
  MPI_Comm_rank(comm_, &r);
  return r;
}
int Comm::size() const {
  if (!MpiSession::running()) return 1;
  int s = 1;
  MPI_Comm_size(comm_, &s);
  return s;
}
double Comm::min(double v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return r;
}
double Comm::max(double v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return r;
}
double Comm::sum(double v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  double r = v;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, comm_);
  return r;
}
std::int64_t Comm::sum(std::int64_t v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  std::int64_t r = v;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_SUM, comm_);
  return r;
}
std::int64_t Comm::max(std::int64_t v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  std::int64_t r = v;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_MAX, comm_);
  return r;
}
void Comm::sum(std::vector<double>& values) const {
  if (!MpiSession::running()) return;
  ++traffic().collectives;
  if (values.empty()) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, comm_);
}
void Comm::sum(std::vector<std::int64_t>& values) const {
  if (!MpiSession::running()) return;
  ++traffic().collectives;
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
  if (!MpiSession::running()) return;
  ++traffic().collectives;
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
  traffic().collectives += 2;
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
  if (!MpiSession::running()) return mine;
  return all_gather_values(mine, MPI_INT64_T, comm_, size());
}
std::vector<double> Comm::all_gather(const std::vector<double>& mine) const {
  if (!MpiSession::running()) return mine;
  return all_gather_values(mine, MPI_DOUBLE, comm_, size());
}
bool Comm::any(bool v) const {
  if (!MpiSession::running()) return v;
  ++traffic().collectives;
  int in = v ? 1 : 0, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, comm_);
  return out != 0;
}
void Comm::barrier() const {
  if (!MpiSession::running()) return;
  ++traffic().collectives;
  MPI_Barrier(comm_);
}
std::string Comm::broadcast(const std::string& s, int from) const {
  if (!MpiSession::running()) return s;
  traffic().collectives += 2;
  long long n = static_cast<long long>(s.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, from, comm_);
  std::string r = s;
  r.resize(static_cast<std::size_t>(n));
  if (n > 0) MPI_Bcast(r.data(), static_cast<int>(n), MPI_CHAR, from, comm_);
  return r;
}

}  // namespace strata
