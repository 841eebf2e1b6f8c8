// Region copies between patches: local memcpy-style copies or MPI point-to-point messages,
// one message per peer rank, packed in op order so sender and receiver agree on the layout.
#include "strata/parallel/exchange.hpp"

#include <map>

namespace strata {

namespace {
template <class F>
void for_each_row(const Box& region, F&& f) {
  for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
    for (Index j = region.lo[1]; j <= region.hi[1]; ++j) f(j, k);
}

void pack(const FieldSet& src, const Box& src_region, int f0, int f1, std::vector<double>& buffer) {
  const Index n = src_region.length(0);
  for (int f = f0; f < f1; ++f) {
    const double* field = src.field(f);
    for_each_row(src_region, [&](Index j, Index k) {
      const double* row = field + src.layout().index(src_region.lo[0], j, k);
      buffer.insert(buffer.end(), row, row + n);
    });
  }
}

std::size_t unpack(FieldSet& dst, const Box& region, int f0, int f1, const double* buffer) {
  const Index n = region.length(0);
  std::size_t used = 0;
  for (int f = f0; f < f1; ++f) {
    double* field = dst.field(f);
    for_each_row(region, [&](Index j, Index k) {
      double* row = field + dst.layout().index(region.lo[0], j, k);
      for (Index i = 0; i < n; ++i) row[i] = buffer[used + static_cast<std::size_t>(i)];
      used += static_cast<std::size_t>(n);
    });
  }
  return used;
}

// Non-blocking receives into `recv` and sends of `send`, one message per peer; wait on the result.
std::vector<MPI_Request> post_messages(std::map<int, std::vector<double>>& send, std::map<int, std::vector<double>>& recv,
                                       int tag, const Comm& comm) {
  std::vector<MPI_Request> requests;
  requests.reserve(send.size() + recv.size());
  for (auto& [peer, buffer] : recv) {
    requests.emplace_back();
    MPI_Irecv(buffer.data(), static_cast<int>(buffer.size()), MPI_DOUBLE, peer, tag, comm.raw(), &requests.back());
  }
  for (auto& [peer, buffer] : send) {
    ++traffic().messages;
    traffic().bytes += static_cast<std::int64_t>(buffer.size() * sizeof(double));
    requests.emplace_back();
    MPI_Isend(buffer.data(), static_cast<int>(buffer.size()), MPI_DOUBLE, peer, tag, comm.raw(), &requests.back());
  }
  return requests;
}

void copy_local(const FieldSet& src, FieldSet& dst, const CopyOp& op, int f0, int f1) {
  const Box src_region = op.region.shifted(IntVect{0, 0, 0} - op.shift);
  const Index n = op.region.length(0);
  for (int f = f0; f < f1; ++f) {
    const double* sfield = src.field(f);
    double* dfield = dst.field(f);
    for (Index k = op.region.lo[2]; k <= op.region.hi[2]; ++k)
      for (Index j = op.region.lo[1]; j <= op.region.hi[1]; ++j) {
        const double* s = sfield + src.layout().index(src_region.lo[0], j - op.shift[1], k - op.shift[2]);
        double* d = dfield + dst.layout().index(op.region.lo[0], j, k);
        for (Index i = 0; i < n; ++i) d[i] = s[i];
      }
  }
}
}  // namespace

void exchange(const std::vector<CopyOp>& ops, const std::vector<int>& owner, const PatchLookup& local,
              int field_begin, int field_end, const Comm& comm) {
  exchange(ops, owner, local, owner, local, field_begin, field_end, comm);
}

void exchange(const std::vector<CopyOp>& ops, const std::vector<int>& src_owner, const PatchLookup& src_local,
              const std::vector<int>& dst_owner, const PatchLookup& dst_local, int field_begin, int field_end,
              const Comm& comm) {
  const int me = comm.rank();
  const int nf = field_end - field_begin;
  std::map<int, std::vector<double>> send, recv;
  std::map<int, std::vector<const CopyOp*>> recv_ops;

  for (const CopyOp& op : ops) {
    const int so = src_owner[static_cast<std::size_t>(op.src)];
    const int dO = dst_owner[static_cast<std::size_t>(op.dst)];
    if (so == me && dO != me) {
      pack(*src_local(op.src), op.region.shifted(IntVect{0, 0, 0} - op.shift), field_begin, field_end, send[dO]);
    } else if (dO == me && so != me) {
      recv_ops[so].push_back(&op);
      recv[so].resize(recv[so].size() + static_cast<std::size_t>(op.region.cells() * nf));
    }
  }

  std::vector<MPI_Request> requests = post_messages(send, recv, 7301, comm);

  for (const CopyOp& op : ops)
    if (src_owner[static_cast<std::size_t>(op.src)] == me && dst_owner[static_cast<std::size_t>(op.dst)] == me)
      copy_local(*src_local(op.src), *dst_local(op.dst), op, field_begin, field_end);

  if (!requests.empty()) MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);

  for (auto& [peer, list] : recv_ops) {
    const double* buffer = recv[peer].data();
    std::size_t at = 0;
    for (const CopyOp* op : list) at += unpack(*dst_local(op->dst), op->region, field_begin, field_end, buffer + at);
  }
}

// exchange_add: messages are packed per peer in op order as above; after they arrive, the ops are
// applied in list order (local ones straight from the source patch, remote ones from the next
// slice of their peer's buffer), so every destination cell sums in the same order on any rank count.
void exchange_add(const std::vector<CopyOp>& ops, const std::vector<int>& owner, const PatchLookup& local,
                  int field_begin, int field_end, const Comm& comm) {
  const int me = comm.rank();
  const int nf = field_end - field_begin;
  std::map<int, std::vector<double>> send, recv;
  for (const CopyOp& op : ops) {
    const int so = owner[static_cast<std::size_t>(op.src)];
    const int dO = owner[static_cast<std::size_t>(op.dst)];
    if (so == me && dO != me) {
      pack(*local(op.src), op.region.shifted(IntVect{0, 0, 0} - op.shift), field_begin, field_end, send[dO]);
    } else if (dO == me && so != me) {
      recv[so].resize(recv[so].size() + static_cast<std::size_t>(op.region.cells() * nf));
    }
  }
  std::vector<MPI_Request> requests = post_messages(send, recv, 7302, comm);
  if (!requests.empty()) MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);

  std::map<int, std::size_t> cursor;
  for (const CopyOp& op : ops) {
    const int so = owner[static_cast<std::size_t>(op.src)];
    if (owner[static_cast<std::size_t>(op.dst)] != me) continue;
    FieldSet& dst = *local(op.dst);
    const Index n = op.region.length(0);
    if (so == me) {
      const FieldSet& src = *local(op.src);
      for (int f = field_begin; f < field_end; ++f) {
        const double* sfield = src.field(f);
        double* dfield = dst.field(f);
        for_each_row(op.region, [&](Index j, Index k) {
          const double* s = sfield + src.layout().index(op.region.lo[0] - op.shift[0], j - op.shift[1], k - op.shift[2]);
          double* d = dfield + dst.layout().index(op.region.lo[0], j, k);
          for (Index i = 0; i < n; ++i) d[i] += s[i];
        });
      }
    } else {
      const double* buffer = recv[so].data() + cursor[so];
      std::size_t used = 0;
      for (int f = field_begin; f < field_end; ++f) {
        double* dfield = dst.field(f);
        for_each_row(op.region, [&](Index j, Index k) {
          double* d = dfield + dst.layout().index(op.region.lo[0], j, k);
          for (Index i = 0; i < n; ++i) d[i] += buffer[used + static_cast<std::size_t>(i)];
          used += static_cast<std::size_t>(n);
        });
      }
      cursor[so] += used;
    }
  }
}

}  // namespace strata
