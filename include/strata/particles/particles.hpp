// Dark-matter (collisionless) particles: structure-of-arrays storage per rank, ownership by the
// finest patch of a hierarchy that contains each particle, migration between ranks, and the
// pieces of the kick-drift-kick leapfrog in comoving form (DESIGN.md §1, §2 "Particles"):
//
//     dx/dt = v / a,     dv/dt = −(ȧ/a) v + g / a,     g = −∇φ.
//
// Storage: every rank holds the particles owned by its patches, in one Particles object (not one
// per patch), sorted by id after each assign_to_hierarchy. Each particle records the level and
// patch that own it (the finest patch containing its cell), so a level's operators select "its"
// particles without a search. Positions are in the domain's coordinates (Geometry::lo/hi),
// velocities are peculiar velocities (v = a dx/dt in comoving form; with a = 1 plain velocities).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/mesh/level.hpp"

namespace strata {

// The out-of-line part of wrap_periodic (some coordinate outside the domain).
std::array<double, 3> wrap_periodic_slow(const Geometry& geometry, std::array<double, 3> x);

// Position mapped into the domain across periodic faces (active, periodic dimensions only): the
// result lies in [lo, hi). Other dimensions are returned unchanged. A pure function of the input,
// so every rank wraps a particle the same way.
inline std::array<double, 3> wrap_periodic(const Geometry& geometry, const std::array<double, 3>& x) {
  for (std::size_t d = 0; d < 3; ++d)
    if (!(x[d] >= geometry.lo[d] && x[d] < geometry.hi[d]) && geometry.active(int(d)) && geometry.periodic(int(d)))
      return wrap_periodic_slow(geometry, x);
  return x;
}

// The map from positions to the cells of one level, with its constants computed once:
// cell units s_d = (x_d − lo_d) · (1/Δx_d) in active dimensions (0 in unused ones), and the cell
// floor(s). A position inside the domain whose units round up onto the high face is put in the
// last cell, so every x in [lo, hi) has a cell of the domain. Every piece of the particle code
// (migration, deposit, interpolation) maps through this one rule, so they agree on every cell.
class CellMap {
 public:
  explicit CellMap(const Level& level) {
    const Geometry& g = level.geometry();
    for (int d = 0; d < 3; ++d) {
      const auto s = static_cast<std::size_t>(d);
      active_[s] = g.active(d);
      lo_[s] = g.lo[s];
      hi_[s] = g.hi[s];
      inv_dx_[s] = 1.0 / level.dx(d);
      last_[d] = level.domain().hi[d];
    }
  }
  std::array<double, 3> units(const std::array<double, 3>& x) const {
    std::array<double, 3> s{0.0, 0.0, 0.0};
    for (std::size_t d = 0; d < 3; ++d)
      if (active_[d]) s[d] = (x[d] - lo_[d]) * inv_dx_[d];
    return s;
  }
  // The cell of position x (already wrapped), given its units s = units(x).
  IntVect cell(const std::array<double, 3>& x, const std::array<double, 3>& s) const {
    IntVect c{0, 0, 0};
    for (int d = 0; d < 3; ++d) {
      const auto k = static_cast<std::size_t>(d);
      if (!active_[k]) continue;
      c[d] = static_cast<Index>(std::floor(s[k]));
      if (x[k] < hi_[k] && c[d] > last_[d]) c[d] = last_[d];
    }
    return c;
  }
  IntVect cell(const std::array<double, 3>& x) const { return cell(x, units(x)); }

 private:
  std::array<bool, 3> active_{};
  std::array<double, 3> lo_{}, hi_{}, inv_dx_{};
  IntVect last_;
};

// The cell of `level` holding position x (already wrapped); see CellMap (build one for loops).
inline IntVect cell_of(const Level& level, const std::array<double, 3>& x) { return CellMap(level).cell(x); }

// Finds the patch of one level holding a cell: a uniform grid of bins over the level's domain,
// each listing the patches that intersect it, so a look-up checks a handful of boxes.
class PatchLocator {
 public:
  explicit PatchLocator(const Level& level);
  // Any boxes over the cells of `domain` (they may overlap and reach beyond it; only cells of the
  // domain are looked up).
  PatchLocator(std::vector<Box> boxes, const Box& domain);
  // The lowest-numbered box containing `cell` (for a level: the patch), or −1 (in none).
  int find(const IntVect& cell) const;
  // True when this locator was built from exactly these boxes over this domain, so a new one
  // built from them would answer every find the same: what a cache checks before reusing it.
  bool built_for(const std::vector<Box>& boxes, const Box& domain) const { return domain_ == domain && boxes_ == boxes; }

 private:
  std::vector<Box> boxes_;  // a copy: the locator may outlive the level
  Box domain_;
  IntVect bins_{1, 1, 1};   // bins per dimension
  IntVect width_{1, 1, 1};  // cells per bin per dimension
  std::vector<std::int32_t> start_;    // CSR: patches of bin b are list_[start_[b] .. start_[b+1])
  std::vector<std::int32_t> list_;
};

// The PatchLocator of each level of a hierarchy, kept from one call to the next. Building one
// bins every box over up to 2^18 bins, while a level's boxes change only when it is regridded
// (migration runs several times per step of every level): each get compares the level's boxes
// and domain with those its locator was built from, cheap beside a rebuild, and rebuilds only on
// a difference. A locator depends on nothing else, so a reused one answers as a new one would.
class PatchLocatorCache {
 public:
  // The locator of `level`'s patches, by level index. The reference stays valid while the cache
  // lives (a deque: entries for other levels never move it); a later get for the same index may
  // rebuild the locator it refers to.
  const PatchLocator& get(const Level& level);
  // Forgets the levels from `levels` on (a hierarchy that lost its finer levels).
  void truncate(int levels) {
    if (static_cast<std::size_t>(levels) < locators_.size()) locators_.resize(static_cast<std::size_t>(levels));
  }

 private:
  std::deque<std::optional<PatchLocator>> locators_;  // by level index; empty until first asked for
};

// What one assign_to_hierarchy did on this rank.
struct MigrationStats {
  std::int64_t sent = 0;      // particles sent to other ranks
  std::int64_t received = 0;  // particles received from other ranks
  std::int64_t removed = 0;   // particles that left the domain through an outflow or inflow face
};

class Particles {
 public:
  Particles() = default;

  std::size_t size() const { return id_.size(); }
  bool empty() const { return id_.empty(); }
  // Bytes the per-particle arrays hold (their capacities): what a MemoryLedger is told.
  std::size_t bytes() const {
    std::size_t n = id_.capacity() * sizeof(std::int64_t) + mass_.capacity() * sizeof(double) +
                    (level_.capacity() + patch_.capacity()) * sizeof(int);
    for (int d = 0; d < 3; ++d) n += (x_[static_cast<std::size_t>(d)].capacity() + v_[static_cast<std::size_t>(d)].capacity()) * sizeof(double);
    for (const auto& a : attr_) n += a.capacity() * sizeof(double);
    return n;
  }
  void reserve(std::size_t n);
  void clear();
  // Appends one particle (extra attributes zero, not assigned to any patch); returns its index.
  std::size_t add(std::int64_t id, double mass, const std::array<double, 3>& x, const std::array<double, 3>& v);

  // The arrays, one value per particle (spans: values may change, sizes only through add/clear,
  // so the arrays stay parallel; a span is invalidated by add, reserve, clear, add_attribute and
  // assign_to_hierarchy). Ids should be unique: they fix the order of every sum over particles
  // (the deposit) and of the storage after migration.
  std::span<std::int64_t> ids() { return id_; }
  std::span<const std::int64_t> ids() const { return id_; }
  std::span<double> masses() { return mass_; }
  std::span<const double> masses() const { return mass_; }
  std::span<double> position(int d) { return x_[static_cast<std::size_t>(d)]; }
  std::span<const double> position(int d) const { return x_[static_cast<std::size_t>(d)]; }
  std::span<double> velocity(int d) { return v_[static_cast<std::size_t>(d)]; }
  std::span<const double> velocity(int d) const { return v_[static_cast<std::size_t>(d)]; }
  std::array<double, 3> position_of(std::size_t i) const { return {x_[0][i], x_[1][i], x_[2][i]}; }

  // Extra named per-particle attributes (doubles), carried through migration. add_attribute
  // throws std::invalid_argument for a name already present; existing particles get 0.
  int add_attribute(const std::string& name);
  int attribute_index(const std::string& name) const;  // −1 when absent
  int num_attributes() const { return static_cast<int>(attr_names_.size()); }
  const std::vector<std::string>& attribute_names() const { return attr_names_; }
  std::span<double> attribute(int a) { return attr_[static_cast<std::size_t>(a)]; }
  std::span<const double> attribute(int a) const { return attr_[static_cast<std::size_t>(a)]; }
  std::span<double> attribute(const std::string& name);  // throws std::out_of_range when absent
  std::span<const double> attribute(const std::string& name) const;
  // Exchanges the values of attribute a with `values` (one per particle, else
  // std::invalid_argument), without copying either: for a caller that keeps a per-particle array
  // of its own and lends it to assign_to_hierarchy to be carried along.
  void swap_attribute(int a, std::vector<double>& values);

  // Owner of particle i from the last assign_to_hierarchy: its level and patch there (−1 before
  // the first assignment and for particles added since).
  int level(std::size_t i) const { return level_[i]; }
  int patch(std::size_t i) const { return patch_[i]; }

  // Collective over the hierarchy's communicator. Every particle (of every rank) is
  //  1. mapped back into the domain: wrapped across periodic faces; mirrored across reflecting
  //     faces (the normal velocity flips sign); removed beyond outflow and inflow faces;
  //  2. assigned to the finest level whose patches contain its cell, and that patch;
  //  3. sent to the rank owning that patch (one sparse all-to-all, Comm::exchange_blocks, with
  //     the attributes: a message only where particles change rank);
  // and each rank's particles are then sorted by id (ties, which unique ids never have, by
  // position), so the storage and every later id-ordered sum are the same on any rank count.
  // Particles outside every patch cannot happen for a hierarchy whose root tiles the domain.
  // Message sizes are MPI ints: at most 2^31 doubles (about 2·10^8 particles) per rank pair.
  //
  // Level steps (the W-cycle) reassign part of the hierarchy only:
  //  - min_level > 0: particles owned by a level below min_level (with a patch) keep it
  //    (they are only sent to that patch's owner, normally where they are already); particles of
  //    levels ≥ min_level (and unassigned ones) take the finest level ≥ min_level containing
  //    them, or a coarser one when none does;
  //  - Search::NoFiner: a particle already owned by level k is not promoted above k (the finest
  //    level ≤ k containing it): what a level-local migration after a drift needs.
  enum class Search { Finest, NoFiner };
  MigrationStats assign_to_hierarchy(const Hierarchy& hierarchy, int min_level = 0, Search search = Search::Finest);
  // The patch look-up of `level` that assign_to_hierarchy uses, kept between calls (rebuilt when
  // the level's boxes or domain changed); see PatchLocatorCache for how long the reference lasts.
  const PatchLocator& locator(const Level& level) { return locators_.get(level); }
  // Hands particle i to level `level` (no patch yet): the next assign_to_hierarchy with
  // Search::NoFiner looks its patch up from that level down, whatever min_level.
  void set_level(std::size_t i, int level) {
    level_[i] = level;
    patch_[i] = -1;
  }

  // Kick: v ← solution of dv/dt = −(ȧ/a)v + g/a over dt with a, ȧ and g held fixed, i.e.
  //     v ← v e^{−H dt} + (g/a) (1 − e^{−H dt}) / H,    H = ȧ/a
  // (exact integrating factor for the expansion drag; pass a, ȧ at the middle of the kick for a
  // second-order step). With ȧ = 0 it is v ← v + g dt / a, and with a = 1 exactly v ← v + g dt.
  // g[d][i] is the acceleration −∇φ at particle i (see interpolate_to_particles). `level` ≥ 0
  // restricts the kick to the particles owned by that level (the W-cycle kicks level by level);
  // −1 kicks all. Throws std::invalid_argument when g has the wrong size or a ≤ 0.
  void kick(double dt, const std::array<std::vector<double>, 3>& g, double a, double adot, int level = -1);
  // The same kick and drift for particle i alone, with its acceleration g.
  void kick_one(std::size_t i, double dt, const std::array<double, 3>& g, double a, double adot);
  void drift_one(std::size_t i, double dt, double a);

  // Drift: x ← x + v dt / a (a at the middle of the drift for second order). Positions may leave
  // their patch or the domain; assign_to_hierarchy brings them back and to their new owner.
  void drift(double dt, double a, int level = -1);

  // Collective over level.comm(): the particle time-step limit of level `level`,
  //     Δt = C_p a min_d (Δx_d / max_i |v_d,i|)
  // over the active dimensions and the particles owned by that level (after assignment), or with
  // finer_too by that level and every finer one; +infinity when they are all at rest or there
  // are none.
  double timestep(const Level& level, double courant, double a, bool finer_too = false) const;

 private:
  void resize(std::size_t n);
  // Keeps particle order[k] at position k, for k < order.size() (drops the others).
  void permute(const std::vector<std::size_t>& order);

  std::vector<std::int64_t> id_;
  std::vector<double> mass_;
  std::array<std::vector<double>, 3> x_, v_;
  std::vector<std::string> attr_names_;
  std::vector<std::vector<double>> attr_;
  std::vector<int> level_, patch_;
  PatchLocatorCache locators_;  // not particle data (a copy carries it along: still right, see its get)
};

}  // namespace strata
