// CIC/TSC deposit of particle mass onto a level and interpolation back to the particles (see
// deposit.hpp for the method and the contracts).
#include "strata/gravity/deposit.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "strata/mesh/geometry.hpp"
#include "strata/parallel/exchange.hpp"

namespace strata::gravity {

DepositKernel deposit_kernel_from_string(const std::string& name) {
  if (name == "tsc") return DepositKernel::TSC;
  if (name == "cic") return DepositKernel::CIC;
  throw std::invalid_argument("unknown deposit kernel \"" + name + "\" (tsc, cic)");
}

const char* to_string(DepositKernel k) { return k == DepositKernel::TSC ? "tsc" : "cic"; }

KernelWeights1D kernel_weights(DepositKernel kernel, double s, Index cell) {
  KernelWeights1D k;
  // Offset of the particle from the centre of its own cell, in cells: within [−½, ½) but for a
  // position rounded onto the high face (cell_of puts it in the last cell), hence the clamps.
  const double u = s - (double(cell) + 0.5);
  if (kernel == DepositKernel::TSC) {
    const double t = std::clamp(u, -0.5, 0.5);
    const double left = 0.5 - t, right = 0.5 + t;
    k.first = cell - 1;
    k.count = 3;
    k.w[0] = 0.5 * left * left;
    k.w[1] = 0.75 - t * t;
    k.w[2] = 0.5 * right * right;
  } else {
    // The two cells whose centres bracket the particle: f is the offset from the left centre.
    double f = u;
    k.first = cell;
    if (f < 0.0) {
      k.first = cell - 1;
      f += 1.0;
    }
    f = std::clamp(f, 0.0, 1.0);
    k.count = 2;
    k.w[0] = 1.0 - f;
    k.w[1] = f;
  }
  return k;
}

namespace {

// Per-dimension weights of a particle at wrapped position x whose cell is `cell`; unused
// dimensions get their single cell with weight 1.
struct Weights3D {
  KernelWeights1D d[3];
};

Weights3D weights_at(const Level& level, DepositKernel kernel, const std::array<double, 3>& x, const IntVect& cell) {
  Weights3D w;
  const Geometry& g = level.geometry();
  for (int d = 0; d < 3; ++d) {
    if (!g.active(d)) {
      w.d[d].first = cell[d];
      continue;
    }
    const double s = (x[static_cast<std::size_t>(d)] - g.lo[static_cast<std::size_t>(d)]) / level.dx(d);
    w.d[d] = kernel_weights(kernel, s, cell[d]);
  }
  return w;
}

// A particle to deposit: the id orders the sum, the position is already wrapped.
struct Item {
  std::int64_t id;
  double mass;
  std::array<double, 3> x;
};
constexpr int kItemWords = 6;  // patch, id bits, mass, x[3] in a message

bool item_less(const Item& a, const Item& b) {
  return std::tie(a.id, a.x[0], a.x[1], a.x[2], a.mass) < std::tie(b.id, b.x[0], b.x[1], b.x[2], b.mass);
}

void check_ghosts(const Level& level, const ArrayLayout& layout, Index reach, const char* who) {
  for (int d = 0; d < 3; ++d)
    if (level.geometry().active(d) && layout.ghosts[d] < reach)
      throw std::invalid_argument(std::string(who) + ": the field needs at least one ghost cell per active dimension");
}

// Ghost cells of src's scratch (grown by `reach`) that are interior cells of dst or of one of its
// periodic images, as CopyOps src → dst in dst's index space. Destination-major, then source,
// then image, the order exchange_add sums in; only ops with an end on this rank are kept.
std::vector<CopyOp> fold_plan(const Level& level, const IntVect& reach) {
  std::vector<CopyOp> ops;
  const std::vector<IntVect> shifts = periodic_shifts(level.geometry(), level.domain());
  const int me = level.comm().rank();
  const auto& owner = level.owner();
  for (int dst = 0; dst < level.num_patches(); ++dst)
    for (int src = 0; src < level.num_patches(); ++src) {
      if (owner[static_cast<std::size_t>(dst)] != me && owner[static_cast<std::size_t>(src)] != me) continue;
      const Box grown = level.box(src).grown(reach);
      for (const IntVect& s : shifts) {
        if (src == dst && s == IntVect{0, 0, 0}) continue;
        const Box in_src = intersect(grown, level.box(dst).shifted(s));
        if (in_src.empty()) continue;
        ops.push_back({src, dst, in_src.shifted(IntVect{0, 0, 0} - s), IntVect{0, 0, 0} - s});
      }
    }
  return ops;
}

}  // namespace

void deposit(Level& level, int field, const Particles& particles, DepositKernel kernel, DepositMode mode) {
  if (field < 0 || field >= level.num_fields()) throw std::invalid_argument("gravity::deposit: no such field");
  const Geometry& g = level.geometry();
  const Comm& comm = level.comm();
  const int nranks = comm.size();
  const IntVect reach = g.ghosts(static_cast<int>(kernel_reach(kernel)));

  // Local slot of each patch held here.
  std::vector<int> slot(static_cast<std::size_t>(level.num_patches()), -1);
  const std::vector<int>& local = level.local_patches();
  for (std::size_t s = 0; s < local.size(); ++s) slot[static_cast<std::size_t>(local[s])] = static_cast<int>(s);

  // 1a. Which patch of this level each particle lies in; particles of patches held elsewhere are
  //     packed for their owner (patch, id, mass, x).
  const PatchLocator locator(level);
  std::vector<std::vector<Item>> items(local.size());
  std::vector<std::vector<double>> outgoing(static_cast<std::size_t>(nranks));
  for (std::size_t i = 0; i < particles.size(); ++i) {
    // A particle owned by a coarser level is not inside any patch of this one.
    if (particles.level(i) >= 0 && particles.level(i) < level.index()) continue;
    const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
    const int p = locator.find(cell_of(level, x));
    if (p < 0) continue;
    const Item item{particles.ids()[i], particles.masses()[i], x};
    const int s = slot[static_cast<std::size_t>(p)];
    if (s >= 0) {
      items[static_cast<std::size_t>(s)].push_back(item);
      continue;
    }
    std::vector<double>& out = outgoing[static_cast<std::size_t>(level.owner()[static_cast<std::size_t>(p)])];
    double id_bits;
    std::memcpy(&id_bits, &item.id, sizeof id_bits);
    out.insert(out.end(), {double(p), id_bits, item.mass, x[0], x[1], x[2]});
  }

  // 1b. One all-to-all of those (empty but for finer-level particles over remote coarse patches).
  if (nranks > 1) {
    std::vector<int> send_count(static_cast<std::size_t>(nranks)), recv_count(static_cast<std::size_t>(nranks));
    for (int r = 0; r < nranks; ++r) send_count[static_cast<std::size_t>(r)] = static_cast<int>(outgoing[static_cast<std::size_t>(r)].size());
    MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm.raw());
    std::vector<int> send_offset(static_cast<std::size_t>(nranks) + 1, 0), recv_offset(static_cast<std::size_t>(nranks) + 1, 0);
    std::partial_sum(send_count.begin(), send_count.end(), send_offset.begin() + 1);
    std::partial_sum(recv_count.begin(), recv_count.end(), recv_offset.begin() + 1);
    {
      std::vector<double> send(static_cast<std::size_t>(send_offset.back())), recv(static_cast<std::size_t>(recv_offset.back()));
      for (int r = 0; r < nranks; ++r)
        std::copy(outgoing[static_cast<std::size_t>(r)].begin(), outgoing[static_cast<std::size_t>(r)].end(),
                  send.begin() + send_offset[static_cast<std::size_t>(r)]);
      MPI_Alltoallv(send.data(), send_count.data(), send_offset.data(), MPI_DOUBLE, recv.data(), recv_count.data(),
                    recv_offset.data(), MPI_DOUBLE, comm.raw());
      for (std::size_t at = 0; at + kItemWords <= recv.size(); at += kItemWords) {
        Item item;
        const int p = static_cast<int>(recv[at]);
        std::memcpy(&item.id, &recv[at + 1], sizeof item.id);
        item.mass = recv[at + 2];
        item.x = {recv[at + 3], recv[at + 4], recv[at + 5]};
        const int s = slot[static_cast<std::size_t>(p)];
        if (s < 0) throw std::logic_error("gravity::deposit: received a particle for a patch not held here");
        items[static_cast<std::size_t>(s)].push_back(item);
      }
    }
  }

  // 1c. Per patch, in id order (already so after assign_to_hierarchy unless particles arrived),
  //     into the scratch grown by the kernel's reach.
  double volume = 1.0;
  for (int d = 0; d < 3; ++d) volume *= level.dx(d);
  const double inv_volume = 1.0 / volume;
  std::vector<FieldSet> scratch;
  scratch.reserve(local.size());
  for (std::size_t s = 0; s < local.size(); ++s) {
    scratch.emplace_back(level.box(local[s]), reach, 1);
    std::vector<Item>& list = items[s];
    if (!std::is_sorted(list.begin(), list.end(), item_less)) std::sort(list.begin(), list.end(), item_less);
    FieldSet& u = scratch.back();
    double* rho = u.field(0);
    const ArrayLayout& L = u.layout();
    for (const Item& item : list) {
      const Weights3D w = weights_at(level, kernel, item.x, cell_of(level, item.x));
      const double q = item.mass * inv_volume;
      for (int c2 = 0; c2 < w.d[2].count; ++c2) {
        const double wz = q * w.d[2].w[c2];
        for (int c1 = 0; c1 < w.d[1].count; ++c1) {
          const double wzy = wz * w.d[1].w[c1];
          double* row = rho + L.index(w.d[0].first, w.d[1].first + c1, w.d[2].first + c2);
          for (int c0 = 0; c0 < w.d[0].count; ++c0) row[c0] += wzy * w.d[0].w[c0];
        }
      }
    }
  }

  // 2. Fold the scratch ghosts onto the interiors they cover.
  const std::vector<CopyOp> plan = fold_plan(level, reach);
  exchange_add(
      plan, level.owner(),
      [&](int p) { return slot[static_cast<std::size_t>(p)] >= 0 ? &scratch[static_cast<std::size_t>(slot[static_cast<std::size_t>(p)])] : nullptr; },
      0, 1, comm);

  // 3. Into the target field's interior.
  for (std::size_t s = 0; s < local.size(); ++s) {
    FieldSet& target = level.data(local[s]);
    const FieldSet& u = scratch[s];
    const Box& box = level.box(local[s]);
    const Index n = box.length(0);
    double* t = target.field(field);
    const double* r = u.field(0);
    for (Index k = box.lo[2]; k <= box.hi[2]; ++k)
      for (Index j = box.lo[1]; j <= box.hi[1]; ++j) {
        double* trow = t + target.layout().index(box.lo[0], j, k);
        const double* rrow = r + u.layout().index(box.lo[0], j, k);
        if (mode == DepositMode::Replace)
          for (Index i = 0; i < n; ++i) trow[i] = rrow[i];
        else
          for (Index i = 0; i < n; ++i) trow[i] += rrow[i];
      }
  }
}

void interpolate_to_particles(const Level& level, int first_field, int n, const Particles& particles,
                              std::vector<std::vector<double>>& out, DepositKernel kernel) {
  if (first_field < 0 || n < 0 || first_field + n > level.num_fields())
    throw std::invalid_argument("gravity::interpolate_to_particles: no such fields");
  check_ghosts(level, ArrayLayout(Box{}, level.ghosts()), kernel_reach(kernel), "gravity::interpolate_to_particles");
  out.resize(static_cast<std::size_t>(n));
  for (auto& o : out) o.resize(particles.size(), 0.0);
  const Geometry& g = level.geometry();
  for (std::size_t i = 0; i < particles.size(); ++i) {
    if (particles.level(i) != level.index()) continue;
    const int p = particles.patch(i);
    const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
    const IntVect cell = cell_of(level, x);
    if (!level.is_local(p) || !level.box(p).contains(cell))
      throw std::logic_error("gravity::interpolate_to_particles: particle " + std::to_string(particles.ids()[i]) +
                             " has left its patch; call assign_to_hierarchy after drifting");
    const FieldSet& u = level.data(p);
    const ArrayLayout& L = u.layout();
    const Weights3D w = weights_at(level, kernel, x, cell);
    for (int c = 0; c < n; ++c) {
      const double* f = u.field(first_field + c);
      double sum = 0.0;
      for (int c2 = 0; c2 < w.d[2].count; ++c2) {
        double plane = 0.0;
        for (int c1 = 0; c1 < w.d[1].count; ++c1) {
          const double* row = f + L.index(w.d[0].first, w.d[1].first + c1, w.d[2].first + c2);
          double line = 0.0;
          for (int c0 = 0; c0 < w.d[0].count; ++c0) line += w.d[0].w[c0] * row[c0];
          plane += w.d[1].w[c1] * line;
        }
        sum += w.d[2].w[c2] * plane;
      }
      out[static_cast<std::size_t>(c)][i] = sum;
    }
  }
}

void interpolate_acceleration(const Level& level, int first_field, const Particles& particles,
                              std::array<std::vector<double>, 3>& g, DepositKernel kernel) {
  std::vector<std::vector<double>> out(3);
  for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(c)].swap(g[static_cast<std::size_t>(c)]);
  interpolate_to_particles(level, first_field, 3, particles, out, kernel);
  for (int c = 0; c < 3; ++c) g[static_cast<std::size_t>(c)].swap(out[static_cast<std::size_t>(c)]);
}

}  // namespace strata::gravity
