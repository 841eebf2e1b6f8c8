// Patches ↔ slabs (see slab_transfer.hpp).
#include "strata/mesh/slab_transfer.hpp"

#include <cstring>
#include <stdexcept>

#include "strata/mesh/level.hpp"

namespace strata {

namespace {

int as_count(Index n) {
  if (n > Index(2147483647)) throw std::length_error("SlabTransfer: message too large for MPI counts");
  return static_cast<int>(n);
}

// Rows of `region` between a field with layout `a` and a packed buffer (x fastest).
void pack_region(const ArrayLayout& a, const double* field, const Box& region, double* buffer) {
  const Index nx = region.length(0);
  for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
    for (Index j = region.lo[1]; j <= region.hi[1]; ++j, buffer += nx)
      std::memcpy(buffer, field + a.index(region.lo[0], j, k), static_cast<std::size_t>(nx) * sizeof(double));
}
void unpack_region(const ArrayLayout& a, double* field, const Box& region, const double* buffer) {
  const Index nx = region.length(0);
  for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
    for (Index j = region.lo[1]; j <= region.hi[1]; ++j, buffer += nx)
      std::memcpy(field + a.index(region.lo[0], j, k), buffer, static_cast<std::size_t>(nx) * sizeof(double));
}

}  // namespace

SlabTransfer::SlabTransfer(const Level& level, const Box& my_slab) : comm_(level.comm().raw()), slab_(my_slab) {
  const Comm& comm = level.comm();
  const int nranks = comm.size(), me = comm.rank();
  std::vector<std::int64_t> mine(6);
  for (int d = 0; d < 3; ++d) {
    mine[static_cast<std::size_t>(d)] = my_slab.empty() ? 0 : my_slab.lo[d];
    mine[static_cast<std::size_t>(3 + d)] = my_slab.empty() ? -1 : my_slab.hi[d];
  }
  const std::vector<std::int64_t> all = comm.all_gather(mine);
  auto slab_of = [&](int r) {
    const auto o = static_cast<std::size_t>(6 * r);
    return Box{{all[o], all[o + 1], all[o + 2]}, {all[o + 3], all[o + 4], all[o + 5]}};
  };
  const std::vector<int>& local = level.local_patches();
  for (int p : local) local_boxes_.push_back(level.box(p));
  send_counts_.assign(static_cast<std::size_t>(nranks), 0);
  recv_counts_.assign(static_cast<std::size_t>(nranks), 0);
  for (int r = 0; r < nranks; ++r) {
    // Both sides list the pieces between a patch and a slab in increasing patch number.
    const Box their_slab = slab_of(r);
    Index count = 0;
    for (std::size_t s = 0; s < local.size(); ++s) {
      const Box region = intersect(local_boxes_[s], their_slab);
      if (region.empty()) continue;
      if (r == me) {
        self_.push_back({static_cast<int>(s), region, 0});
        continue;
      }
      send_.push_back({static_cast<int>(s), region, 0});
      count += region.cells();
    }
    send_counts_[static_cast<std::size_t>(r)] = as_count(count);
    count = 0;
    for (int p = 0; p < level.num_patches(); ++p) {
      if (level.owner()[static_cast<std::size_t>(p)] != r || r == me) continue;
      const Box region = intersect(level.box(p), slab_);
      if (region.empty()) continue;
      recv_.push_back({p, region, 0});
      count += region.cells();
    }
    recv_counts_[static_cast<std::size_t>(r)] = as_count(count);
  }
  send_displs_.assign(static_cast<std::size_t>(nranks), 0);
  recv_displs_.assign(static_cast<std::size_t>(nranks), 0);
  for (int r = 1; r < nranks; ++r) {
    const auto u = static_cast<std::size_t>(r);
    send_displs_[u] = send_displs_[u - 1] + send_counts_[u - 1];
    recv_displs_[u] = recv_displs_[u - 1] + recv_counts_[u - 1];
  }
  Index offset = 0;
  for (Piece& piece : send_) {
    piece.offset = offset;
    offset += piece.region.cells();
  }
  offset = 0;
  for (Piece& piece : recv_) {
    piece.offset = offset;
    offset += piece.region.cells();
  }
  send_buf_.resize(static_cast<std::size_t>(send_displs_.back() + send_counts_.back()));
  recv_buf_.resize(static_cast<std::size_t>(recv_displs_.back() + recv_counts_.back()));
}

void SlabTransfer::slab_rows(const SlabView& slab, const Box& region, double* buffer, bool to_buffer) const {
  const Index nx = region.length(0);
  const auto row_bytes = static_cast<std::size_t>(nx) * sizeof(double);
  for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
    for (Index j = region.lo[1]; j <= region.hi[1]; ++j, buffer += nx) {
      double* row = &slab.at(region.lo[0], j, k);
      if (to_buffer)
        std::memcpy(buffer, row, row_bytes);
      else
        std::memcpy(row, buffer, row_bytes);
    }
}

void SlabTransfer::to_slab(const std::vector<ConstPatchArray>& patches, const SlabView& slab) {
  if (patches.size() != local_boxes_.size())
    throw std::invalid_argument("SlabTransfer::to_slab: one array per local patch");
  for (const Piece& piece : send_) {
    const ConstPatchArray& f = patches[static_cast<std::size_t>(piece.slot)];
    pack_region(*f.layout, f.data, piece.region, send_buf_.data() + piece.offset);
  }
  Comm(comm_).count_all_to_all(send_counts_.data(), sizeof(double));
  MPI_Alltoallv(send_buf_.data(), send_counts_.data(), send_displs_.data(), MPI_DOUBLE, recv_buf_.data(),
                recv_counts_.data(), recv_displs_.data(), MPI_DOUBLE, comm_);
  for (const Piece& piece : recv_) slab_rows(slab, piece.region, recv_buf_.data() + piece.offset, false);
  for (const Piece& piece : self_) {
    const ConstPatchArray& f = patches[static_cast<std::size_t>(piece.slot)];
    const Index nx = piece.region.length(0);
    for (Index k = piece.region.lo[2]; k <= piece.region.hi[2]; ++k)
      for (Index j = piece.region.lo[1]; j <= piece.region.hi[1]; ++j)
        std::memcpy(&slab.at(piece.region.lo[0], j, k), f.data + f.layout->index(piece.region.lo[0], j, k),
                    static_cast<std::size_t>(nx) * sizeof(double));
  }
}

void SlabTransfer::to_patches(const SlabView& slab, const std::vector<PatchArray>& patches) {
  if (patches.size() != local_boxes_.size())
    throw std::invalid_argument("SlabTransfer::to_patches: one array per local patch");
  for (const Piece& piece : recv_) slab_rows(slab, piece.region, recv_buf_.data() + piece.offset, true);
  Comm(comm_).count_all_to_all(recv_counts_.data(), sizeof(double));
  MPI_Alltoallv(recv_buf_.data(), recv_counts_.data(), recv_displs_.data(), MPI_DOUBLE, send_buf_.data(),
                send_counts_.data(), send_displs_.data(), MPI_DOUBLE, comm_);
  for (const Piece& piece : send_) {
    const PatchArray& f = patches[static_cast<std::size_t>(piece.slot)];
    unpack_region(*f.layout, f.data, piece.region, send_buf_.data() + piece.offset);
  }
  for (const Piece& piece : self_) {
    const PatchArray& f = patches[static_cast<std::size_t>(piece.slot)];
    const Index nx = piece.region.length(0);
    for (Index k = piece.region.lo[2]; k <= piece.region.hi[2]; ++k)
      for (Index j = piece.region.lo[1]; j <= piece.region.hi[1]; ++j)
        std::memcpy(f.data + f.layout->index(piece.region.lo[0], j, k), &slab.at(piece.region.lo[0], j, k),
                    static_cast<std::size_t>(nx) * sizeof(double));
  }
}

}  // namespace strata
