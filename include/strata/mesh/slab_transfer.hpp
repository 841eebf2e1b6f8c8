// Moving cell data between the patches of a level and a slab decomposition of its domain (the
// layout of distributed FFTs: each rank holds one box of the domain, the boxes tile it), one field
// at a time, with one MPI_Alltoallv per move; pieces between a rank's own patches and its own slab
// are copied directly. Used by the root FFT Poisson solver (gravity/poisson_fft) and by the
// cosmological initial conditions (problems/cosmological_box).
#pragma once

#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

class Level;

// One field of a rank's slab: cell (i, j, k) of `box` at data[(i − lo0) + stride_y (j − lo1) +
// stride_z (k − lo2)] (stride 1 along x; FFTW's padded rows are a larger stride_y).
struct SlabView {
  double* data = nullptr;
  Box box;
  Index stride_y = 0, stride_z = 0;
  double& at(Index i, Index j, Index k) const {
    return data[static_cast<std::size_t>((i - box.lo[0]) + stride_y * (j - box.lo[1]) + stride_z * (k - box.lo[2]))];
  }
};

// One field of a local patch: its array layout and data (interior cells are read / written).
struct PatchArray {
  const ArrayLayout* layout = nullptr;
  double* data = nullptr;
};
struct ConstPatchArray {
  const ArrayLayout* layout = nullptr;
  const double* data = nullptr;
};

class SlabTransfer {
 public:
  // Collective on level.comm(). `my_slab` is this rank's slab in the level's index space (may be
  // empty); every rank's slab is gathered. Only the level's boxes and owners are read (and the
  // plan kept: the transfer does not hold the level).
  SlabTransfer(const Level& level, const Box& my_slab);

  // Collective. `patches[s]` is the field of the s-th local patch (Level::local_patches() order).
  // Patch interiors → slab (cells of the slab covered by no patch are not written).
  void to_slab(const std::vector<ConstPatchArray>& patches, const SlabView& slab);
  // Slab → patch interiors (cells of the patches outside every slab are not written).
  void to_patches(const SlabView& slab, const std::vector<PatchArray>& patches);

  const Box& slab() const { return slab_; }

 private:
  struct Piece {
    int slot = 0;  // local patch slot (send / self side) or patch number (receive side)
    Box region;
    Index offset = 0;  // of its cells in the packed buffer
  };
  void slab_rows(const SlabView& slab, const Box& region, double* buffer, bool to_buffer) const;

  MPI_Comm comm_;
  Box slab_;
  std::vector<Box> local_boxes_;
  std::vector<Piece> send_, recv_, self_;
  std::vector<int> send_counts_, send_displs_, recv_counts_, recv_displs_;
  std::vector<double> send_buf_, recv_buf_;
};

}  // namespace strata
