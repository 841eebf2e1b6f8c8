// The one data-exchange interface: a list of region copies between patches, executed as
// local copies where both patches live on this rank and as MPI messages otherwise.
#pragma once

#include <functional>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

// Copy the cells `region - shift` of patch `src` into the cells `region` of patch `dst`
// (shift is non-zero for periodic images).
struct CopyOp {
  int src = 0;
  int dst = 0;
  Box region;  // in the destination's index space
  IntVect shift{0, 0, 0};
};

// Resolves a patch number to its data on this rank (nullptr when not owned here).
using PatchLookup = std::function<FieldSet*(int patch)>;

// Executes the copies for fields [field_begin, field_end). Every rank passes the same op list
// (or at least every op it takes part in, in the same order as its peers).
void exchange(const std::vector<CopyOp>& ops, const std::vector<int>& owner, const PatchLookup& local,
              int field_begin, int field_end, const Comm& comm);

// The same between two patch sets (a fine level into a coarse one, flux-register buffers): op.src
// numbers a patch of the source set, op.dst one of the destination set, each with its own owners.
void exchange(const std::vector<CopyOp>& ops, const std::vector<int>& src_owner, const PatchLookup& src_local,
              const std::vector<int>& dst_owner, const PatchLookup& dst_local, int field_begin, int field_end,
              const Comm& comm);

// Accumulating exchange (added for the particle deposit): for every op, the cells `region - shift`
// of patch `src` are ADDED onto the cells `region` of patch `dst`, fields [field_begin,
// field_end); same CopyOp conventions, owners and lookup as exchange(). Typical use: ghost zones
// of a deposit folded back onto the interiors of the patches (or periodic images) they cover.
// Contract: no op's destination region may overlap any op's source region (e.g. sources are
// ghost cells, destinations interior cells), so the result does not depend on execution order
// between ops. Determinism: each destination cell receives its contributions in op-list order,
// whether the source is local or remote, so with a rank-independent op list the sums are
// bit-identical on any number of ranks.
void exchange_add(const std::vector<CopyOp>& ops, const std::vector<int>& owner, const PatchLookup& local,
                  int field_begin, int field_end, const Comm& comm);

}  // namespace strata
