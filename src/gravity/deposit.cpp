// CIC/TSC deposit of particle mass onto a level and interpolation back to the particles (see
// deposit.hpp for the method and the contracts).
#include "strata/gravity/deposit.hpp"


#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "strata/mesh/geometry.hpp"
#include "strata/parallel/exchange.hpp"

namespace strata::gravity {

DepositKernel deposit_kernel_from_string(const std::string& name) {
  if (name == "tsc") return DepositKernel::TSC;
  if (name == "cic") return DepositKernel::CIC;
  throw std::invalid_argument("unknown deposit kernel \"" + name + "\" (tsc, cic)");
}

const char* to_string(DepositKernel k) { return k == DepositKernel::TSC ? "tsc" : "cic"; }

namespace {

// Per-dimension weights of a particle at wrapped position x whose cell is `cell`; unused
// dimensions get their single cell with weight 1.
struct Weights3D {
  KernelWeights1D d[3];
};

Weights3D weights_of(const Geometry& g, DepositKernel kernel, const std::array<double, 3>& s, const IntVect& cell) {
  Weights3D w;
  for (int d = 0; d < 3; ++d) {
    if (!g.active(d)) {
      w.d[d].first = cell[d];
      continue;
    }
    w.d[d] = kernel_weights(kernel, s[static_cast<std::size_t>(d)], cell[d]);
  }
  return w;
}

// The cells of one particle's cloud in a patch's flat array: up to 3 x 3 rows along x, each
// with the product of its y and z weights, and the x weights shared by all rows. Deposit and
// interpolation both walk this one structure, so one is the transpose of the other.
struct Stencil {
  int rows = 0;
  int nx = 1;
  Index offset[9] = {};
  double row_weight[9] = {};
  double wx[3] = {1.0, 0.0, 0.0};
};

Stencil make_stencil(const Weights3D& w, const ArrayLayout& layout) {
  Stencil st;
  st.nx = w.d[0].count;
  for (int c = 0; c < 3; ++c) st.wx[c] = w.d[0].w[c];
  for (int c2 = 0; c2 < w.d[2].count; ++c2)
    for (int c1 = 0; c1 < w.d[1].count; ++c1) {
      st.offset[st.rows] = layout.index(w.d[0].first, w.d[1].first + c1, w.d[2].first + c2);
      st.row_weight[st.rows] = w.d[2].w[c2] * w.d[1].w[c1];
      ++st.rows;
    }
  return st;
}

// rho[cell] += q W(cell) over the cloud (NX: the x extent, fixed for the compiler).
template <int NX>
void scatter(const Stencil& st, double q, double* rho) {
  for (int r = 0; r < st.rows; ++r) {
    double* row = rho + st.offset[r];
    const double qr = q * st.row_weight[r];
    for (int i = 0; i < NX; ++i) row[i] += qr * st.wx[i];
  }
}
void scatter(const Stencil& st, double q, double* rho) {
  switch (st.nx) {
    case 3: scatter<3>(st, q, rho); break;
    case 2: scatter<2>(st, q, rho); break;
    default: scatter<1>(st, q, rho); break;
  }
}

// Σ W(cell) f[cell] over the cloud.
template <int NX>
double gather(const Stencil& st, const double* f) {
  double sum = 0.0;
  for (int r = 0; r < st.rows; ++r) {
    const double* row = f + st.offset[r];
    double line = 0.0;
    for (int i = 0; i < NX; ++i) line += st.wx[i] * row[i];
    sum += st.row_weight[r] * line;
  }
  return sum;
}
double gather(const Stencil& st, const double* f) {
  switch (st.nx) {
    case 3: return gather<3>(st, f);
    case 2: return gather<2>(st, f);
    default: return gather<1>(st, f);
  }
}

// A particle to deposit through the slow path (sent from another rank, or reaching the patch from
// outside it): position in cell units and cell, both in the frame of the patch it is deposited
// into (a periodic image of the particle when it reaches the patch across a periodic face).
struct Item {
  std::int64_t id;
  double mass;
  std::array<double, 3> s;
  IntVect cell;
};
constexpr int kItemWords = 9;  // patch, id bits, mass, s[3], cell[3] in a message

bool item_less(const Item& a, const Item& b) {
  return std::tie(a.id, a.s[0], a.s[1], a.s[2], a.mass) < std::tie(b.id, b.s[0], b.s[1], b.s[2], b.mass);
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

namespace {
// The boxes of a level grown by `reach` and their periodic images that meet the domain, patch by
// patch (so the lowest-numbered box containing a cell belongs to the lowest-numbered patch), with
// the patch and image shift of each.
struct Halo {
  std::vector<Box> boxes;
  std::vector<int> patch;
  std::vector<IntVect> shift;
};
Halo halo_boxes(const Level& level, const IntVect& reach) {
  Halo h;
  const std::vector<IntVect> shifts = periodic_shifts(level.geometry(), level.domain());
  for (int q = 0; q < level.num_patches(); ++q)
    for (const IntVect& s : shifts) {
      const Box b = level.box(q).grown(reach).shifted(s);
      if (!b.intersects(level.domain())) continue;
      h.boxes.push_back(b);
      h.patch.push_back(q);
      h.shift.push_back(s);
    }
  return h;
}
}  // namespace

DepositPlan::DepositPlan(const Level& level, DepositKernel kernel)
    : kernel_(kernel), boxes_(level.boxes()), owner_(level.owner()), locator_(level),
      halo_({}, level.domain()),
      fold_(fold_plan(level, level.geometry().ghosts(2 * static_cast<int>(kernel_reach(kernel))))) {
  Halo h = halo_boxes(level, level.geometry().ghosts(static_cast<int>(kernel_reach(kernel))));
  // The blocks: root cells (ratio_to_root cells of this level), coarsened by 2 until at most
  // 2^21 of them (a 256 KB bitmap).
  const Box& domain = level.domain();
  for (int d = 0; d < 3; ++d) block_[d] = std::max<Index>(1, level.ratio_to_root()[d]);
  auto count_blocks = [&] {
    for (int d = 0; d < 3; ++d) blocks_[d] = (domain.length(d) + block_[d] - 1) / block_[d];
    return blocks_[0] * blocks_[1] * blocks_[2];
  };
  while (count_blocks() > (Index(1) << 21))
    for (int d = 0; d < 3; ++d)
      if (blocks_[d] > 1) block_[d] *= 2;
  near_.assign(static_cast<std::size_t>((count_blocks() + 63) / 64), 0);
  for (const Box& whole : h.boxes) {  // each patch's grown box (and images) holds the patch itself
    const Box b = intersect(whole, domain);
    if (b.empty()) continue;
    IntVect lo, hi;
    for (int d = 0; d < 3; ++d) {
      lo[d] = (b.lo[d] - domain.lo[d]) / block_[d];
      hi[d] = (b.hi[d] - domain.lo[d]) / block_[d];
    }
    for (Index k = lo[2]; k <= hi[2]; ++k)
      for (Index j = lo[1]; j <= hi[1]; ++j)
        for (Index i = lo[0]; i <= hi[0]; ++i) {
          const auto n = static_cast<std::size_t>(i + blocks_[0] * (j + blocks_[1] * k));
          near_[n / 64] |= std::uint64_t(1) << (n % 64);
        }
  }
  halo_ = PatchLocator(std::move(h.boxes), level.domain());
  halo_patch_ = std::move(h.patch);
  halo_shift_ = std::move(h.shift);
}

bool DepositPlan::near(const IntVect& cell, const Box& domain) const {
  if (!domain.contains(cell)) return false;
  const Index i = (cell[0] - domain.lo[0]) / block_[0];
  const Index j = (cell[1] - domain.lo[1]) / block_[1];
  const Index k = (cell[2] - domain.lo[2]) / block_[2];
  const auto n = static_cast<std::size_t>(i + blocks_[0] * (j + blocks_[1] * k));
  return (near_[n / 64] >> (n % 64)) & 1;
}

bool DepositPlan::matches(const Level& level) const {
  return level.num_patches() == static_cast<int>(boxes_.size()) && level.owner() == owner_ &&
         std::equal(boxes_.begin(), boxes_.end(), level.boxes().begin());
}

void deposit(Level& level, int field, const Particles& particles, DepositKernel kernel, DepositMode mode) {
  DepositPlan(level, kernel).deposit(level, field, particles, mode);
}

void DepositPlan::deposit(Level& level, int field, const Particles& particles, DepositMode mode) const {
  if (field < 0 || field >= level.num_fields()) throw std::invalid_argument("gravity::deposit: no such field");
  if (!matches(level)) throw std::invalid_argument("gravity::DepositPlan: the level's patches have changed");
  const DepositKernel kernel = kernel_;
  const PatchLocator& locator = locator_;
  const Geometry& g = level.geometry();
  const CellMap map(level);
  const Box& domain = level.domain();
  const Comm& comm = level.comm();
  const int nranks = comm.size();
  // The scratch ghosts: the reach of a cloud centred up to one reach outside the patch.
  const IntVect reach = g.ghosts(2 * static_cast<int>(kernel_reach(kernel)));

  // Local slot of each patch held here.
  std::vector<int> slot(static_cast<std::size_t>(level.num_patches()), -1);
  const std::vector<int>& local = level.local_patches();
  for (std::size_t s = 0; s < local.size(); ++s) slot[static_cast<std::size_t>(local[s])] = static_cast<int>(s);

  // 1a. Which patch of this level each particle's cloud goes to: the patch holding its cell, else
  //     (outside the level) the lowest-numbered patch whose grown box or image holds it. Particles
  //     for patches held here are listed; the others are packed for the patch's owner.
  std::vector<std::vector<std::size_t>> mine(local.size());  // held here, inside the patch
  std::vector<std::vector<Item>> items(local.size());         // sent here, or reaching in from outside
  std::vector<std::vector<double>> outgoing(static_cast<std::size_t>(nranks));
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
    std::array<double, 3> su = map.units(x);
    IntVect cell = map.cell(x, su);
    // The patch of the last assignment when it still holds the cell (boxes are disjoint, so it
    // is then the only one), else a look-up.
    int p = particles.level(i) == level.index() ? particles.patch(i) : -1;
    if (p < 0 || p >= level.num_patches() || !level.box(p).contains(cell)) {
      if (!near(cell, domain)) continue;  // in no patch and no halo: both look-ups would fail
      p = locator.find(cell);
    }
    const bool inside = p >= 0;
    if (!inside) {
      // Outside the level: its cloud may still reach a patch across the coarse-fine boundary.
      const int h = halo_.find(cell);
      if (h < 0) continue;
      p = halo_patch_[static_cast<std::size_t>(h)];
      // Into the patch's frame: the image of the particle next to the patch itself.
      const IntVect& shift = halo_shift_[static_cast<std::size_t>(h)];
      for (int d = 0; d < 3; ++d) {
        su[static_cast<std::size_t>(d)] -= double(shift[d]);
        cell[d] -= shift[d];
      }
    }
    const int s = slot[static_cast<std::size_t>(p)];
    if (s >= 0 && inside) {
      mine[static_cast<std::size_t>(s)].push_back(i);
      continue;
    }
    const Item item{particles.ids()[i], particles.masses()[i], su, cell};
    if (s >= 0) {
      items[static_cast<std::size_t>(s)].push_back(item);
      continue;
    }
    std::vector<double>& out = outgoing[static_cast<std::size_t>(level.owner()[static_cast<std::size_t>(p)])];
    double id_bits;
    std::memcpy(&id_bits, &item.id, sizeof id_bits);
    out.insert(out.end(), {double(p), id_bits, item.mass, su[0], su[1], su[2], double(cell[0]), double(cell[1]),
                           double(cell[2])});
  }

  // 1b. One sparse all-to-all of those (Comm::exchange_blocks: messages only for particles over
  //     patches owned by another rank, usually none).
  if (nranks > 1) {
    std::vector<int> send_count(static_cast<std::size_t>(nranks));
    std::vector<double> send;
    for (int r = 0; r < nranks; ++r) {
      send_count[static_cast<std::size_t>(r)] = static_cast<int>(outgoing[static_cast<std::size_t>(r)].size());
      send.insert(send.end(), outgoing[static_cast<std::size_t>(r)].begin(), outgoing[static_cast<std::size_t>(r)].end());
    }
    const std::vector<double> recv = comm.exchange_blocks(send, send_count);
    for (std::size_t at = 0; at + kItemWords <= recv.size(); at += kItemWords) {
      Item item;
      const int p = static_cast<int>(recv[at]);
      std::memcpy(&item.id, &recv[at + 1], sizeof item.id);
      item.mass = recv[at + 2];
      item.s = {recv[at + 3], recv[at + 4], recv[at + 5]};
      item.cell = {Index(recv[at + 6]), Index(recv[at + 7]), Index(recv[at + 8])};
      const int s = slot[static_cast<std::size_t>(p)];
      if (s < 0) throw std::logic_error("gravity::deposit: received a particle for a patch not held here");
      items[static_cast<std::size_t>(s)].push_back(item);
    }
  }

  // 1c. Per patch, in id order (already so after assign_to_hierarchy unless particles arrived),
  //     into the scratch grown by twice the kernel's reach.
  double volume = 1.0;
  for (int d = 0; d < 3; ++d) volume *= level.dx(d);
  const double inv_volume = 1.0 / volume;
  std::vector<FieldSet> scratch;
  scratch.reserve(local.size());
  auto before = [&](std::size_t a, std::size_t b) {  // the order of item_less, on the arrays
    const auto& id = particles.ids();
    const auto &x = particles.position(0), &y = particles.position(1), &z = particles.position(2);
    const auto& m = particles.masses();
    return std::tie(id[a], x[a], y[a], z[a], m[a]) < std::tie(id[b], x[b], y[b], z[b], m[b]);
  };
  for (std::size_t s = 0; s < local.size(); ++s) {
    scratch.emplace_back(level.box(local[s]), reach, 1);
    double* rho = scratch.back().field(0);
    const ArrayLayout& L = scratch.back().layout();
    std::vector<std::size_t>& held = mine[s];
    std::vector<Item>& other = items[s];
    if (other.empty()) {
      // The usual case: straight from the arrays (sorted by id after assign_to_hierarchy).
      if (!std::is_sorted(held.begin(), held.end(), before)) std::sort(held.begin(), held.end(), before);
      for (std::size_t i : held) {
        const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
        const std::array<double, 3> su = map.units(x);
        scatter(make_stencil(weights_of(g, kernel, su, map.cell(x, su)), L), particles.masses()[i] * inv_volume, rho);
      }
    } else {
      // Some came from other ranks or from outside: one list of all, in id order.
      for (std::size_t i : held) {
        const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
        const std::array<double, 3> su = map.units(x);
        other.push_back({particles.ids()[i], particles.masses()[i], su, map.cell(x, su)});
      }
      std::sort(other.begin(), other.end(), item_less);
      for (const Item& item : other)
        scatter(make_stencil(weights_of(g, kernel, item.s, item.cell), L), item.mass * inv_volume, rho);
    }
  }

  // 2. Fold the scratch ghosts onto the interiors they cover.
  exchange_add(
      fold_, level.owner(),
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

namespace {
// The interpolation of n fields to one particle with the TSC kernel in 3D, written out: the
// weights of kernel_weights, the rows of make_stencil and per field the sums of gather<3>, each
// with the same operations in the same order (so the same bits as the generic path), without the
// generic path's calls and switches and with each row read as three contiguous values (the
// compiler vectorised the generic gather across the nine rows into three 8-wide gathers per field,
// which cost most of the time).
void gather_tsc3(const std::array<double, 3>& su, const IntVect& cell, const ArrayLayout& layout,
                 const double* const* fields, int n, double* out) {
  KernelWeights1D w[3];
  for (int d = 0; d < 3; ++d) w[d] = kernel_weights(DepositKernel::TSC, su[static_cast<std::size_t>(d)], cell[d]);
  const Index base = layout.index(cell[0] - 1, cell[1] - 1, cell[2] - 1);
  Index offset[9];
  double row_weight[9];
  for (int c2 = 0, r = 0; c2 < 3; ++c2)
    for (int c1 = 0; c1 < 3; ++c1, ++r) {
      offset[r] = base + c1 * layout.stride[1] + c2 * layout.stride[2];
      row_weight[r] = w[2].w[c2] * w[1].w[c1];
    }
  for (int c = 0; c < n; ++c) {
    const double* f = fields[c];
    double sum = 0.0;
    for (int r = 0; r < 9; ++r) {
      const double* row = f + offset[r];
      double line = 0.0;
      line += w[0].w[0] * row[0];
      line += w[0].w[1] * row[1];
      line += w[0].w[2] * row[2];
      sum += row_weight[r] * line;
    }
    out[c] = sum;
  }
}
}  // namespace

void interpolate_to_particles(const Level& level, int first_field, int n, const Particles& particles,
                              std::vector<std::vector<double>>& out, DepositKernel kernel) {
  if (first_field < 0 || n < 0 || first_field + n > level.num_fields())
    throw std::invalid_argument("gravity::interpolate_to_particles: no such fields");
  check_ghosts(level, ArrayLayout(Box{}, level.ghosts()), kernel_reach(kernel), "gravity::interpolate_to_particles");
  out.resize(static_cast<std::size_t>(n));
  for (auto& o : out) o.resize(particles.size(), 0.0);
  const Geometry& g = level.geometry();
  const CellMap map(level);
  const int me = level.index();
  const int npatches = level.num_patches();
  // The level's particles patch by patch (in storage order within a patch): a patch's fields then
  // stay in cache while its particles read them, where storage (id) order jumps between patches
  // (at z = 0 in box32 the level's particles had lost their lattice order). Each particle's
  // values do not depend on the order it is visited in.
  auto left_patch = [&](std::size_t i) {
    return std::logic_error("gravity::interpolate_to_particles: particle " + std::to_string(particles.ids()[i]) +
                            " has left its patch; call assign_to_hierarchy after drifting");
  };
  std::vector<std::int32_t> start(static_cast<std::size_t>(npatches) + 2, 0);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    if (particles.level(i) != me) continue;
    const int p = particles.patch(i);
    if (p < 0 || p >= npatches || !level.is_local(p))
      throw left_patch(i);
    ++start[static_cast<std::size_t>(p) + 2];
  }
  for (std::size_t q = 2; q < start.size(); ++q) start[q] += start[q - 1];
  std::vector<std::uint32_t> order(static_cast<std::size_t>(start.back()));
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (particles.level(i) == me) order[static_cast<std::size_t>(start[static_cast<std::size_t>(particles.patch(i)) + 1]++)] = static_cast<std::uint32_t>(i);

  std::vector<const double*> fields(static_cast<std::size_t>(n));
  std::vector<double> values(static_cast<std::size_t>(n));
  const bool tsc3 = kernel == DepositKernel::TSC && g.active(0) && g.active(1) && g.active(2);
  for (int p : level.local_patches()) {
    const std::size_t first = static_cast<std::size_t>(start[static_cast<std::size_t>(p)]);
    const std::size_t last = static_cast<std::size_t>(start[static_cast<std::size_t>(p) + 1]);
    if (first == last) continue;
    const FieldSet& u = level.data(p);
    const Box& box = level.box(p);
    for (int c = 0; c < n; ++c) fields[static_cast<std::size_t>(c)] = u.field(first_field + c);
    for (std::size_t at = first; at < last; ++at) {
      const std::size_t i = order[at];
      const std::array<double, 3> x = wrap_periodic(g, particles.position_of(i));
      const std::array<double, 3> su = map.units(x);
      const IntVect cell = map.cell(x, su);
      if (!box.contains(cell))
        throw left_patch(i);
      if (tsc3) {
        gather_tsc3(su, cell, u.layout(), fields.data(), n, values.data());
        for (int c = 0; c < n; ++c) out[static_cast<std::size_t>(c)][i] = values[static_cast<std::size_t>(c)];
        continue;
      }
      const Stencil st = make_stencil(weights_of(g, kernel, su, cell), u.layout());
      for (int c = 0; c < n; ++c) out[static_cast<std::size_t>(c)][i] = gather(st, fields[static_cast<std::size_t>(c)]);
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
