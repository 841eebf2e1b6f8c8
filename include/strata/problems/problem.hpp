// Problem generators: each registers itself by name with its parameters (declared with docs and
// defaults) and sets up the initial gas state; adding a problem touches its own file only.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "strata/core/params.hpp"
#include "strata/cosmology/friedmann.hpp"
#include "strata/cosmology/units.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

// Primitive gas state of one cell (cell average).
struct GasState {
  double density = 1.0;
  std::array<double, 3> velocity{0, 0, 0};
  double pressure = 1.0;
  std::array<double, 4> scalars{0, 0, 0, 0};  // specific values (per unit mass) of the problem's scalars
};

// One initial particle (particles.enabled): a unique id, its mass, position and velocity.
struct ParticleInit {
  std::int64_t id = 0;
  double mass = 0.0;
  std::array<double, 3> position{0, 0, 0};
  std::array<double, 3> velocity{0, 0, 0};
};

// The background of a comoving run (cosmology.enabled), as the driver evolves it. Code units
// (cosmology/units.hpp): the comoving box is the domain, the mean matter density is 1, 4πG = 1;
// velocities are peculiar, v = a dx/dt, in box lengths per time unit.
struct CosmologyContext {
  cosmology::Cosmology model;
  cosmology::CodeUnits units;
  double box_mpc_h = 1.0;           // comoving side of the box (the domain, one code length), Mpc/h
  double initial_scale_factor = 1;  // a at the start, 1/(1 + cosmology.initial_redshift)
  double mean_molecular_weight = 0.6;
};

struct ProblemContext {
  const Params& params;
  const Geometry& geometry;
  double gamma;
  const CosmologyContext* cosmology = nullptr;  // null unless cosmology.enabled
};

class Problem {
 public:
  virtual ~Problem() = default;
  // Cell average of the state in the cell with this centre and size.
  virtual GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const = 0;
  // Names of the passive scalars the problem advects (at most 4), e.g. a dye; default none.
  virtual std::vector<std::string> scalars() const { return {}; }
  // Problem-defined inflow: whether this problem defines ghost values across "inflow" faces.
  virtual bool has_inflow() const { return false; }
  // The state of the ghost cell with this centre across face (dim, side: 0 low, 1 high) at
  // `time`; returning false fills that cell by reflection instead (a wall, as along part of the
  // lower face of the double Mach reflection).
  virtual bool inflow(const std::array<double, 3>& /*centre*/, double /*time*/, int /*dim*/, int /*side*/,
                      GasState& /*out*/) const {
    return false;
  }
  // Initial particles (read only when particles.enabled): appended to `out`, ids unique. The same
  // list on every rank (the driver adds them once and distributes them). Default none.
  virtual void particles(std::vector<ParticleInit>& /*out*/) const {}
  // Isolated gravity: a uniform density that does not gravitate (subtracted from the gas density
  // before the solve), e.g. the tenuous medium around an isolated object. Default 0. Periodic
  // gravity ignores it: the mean of the total density is always removed (the Jeans swindle).
  virtual double background_density() const { return 0.0; }

  // Set-ups that are not a function of position alone (a random field made by a distributed FFT,
  // a particle file deposited onto the grid): called once, collectively on every rank, with the
  // root level (its boxes and owners final, its data not yet set) before any state() or
  // local_particles() call. A problem keeps what it needs for this rank's root patches. Default
  // nothing.
  virtual void prepare(const Level& /*root*/, const Comm& /*comm*/) {}
  // Whether state() may be asked for cells of refined levels at start-up. A problem that knows
  // its state on this rank's root cells only (after prepare) returns false, and the initial
  // refined levels are then prolonged from their parents. Default true.
  virtual bool samples_refined_levels() const { return true; }
  // Distributed particle set-ups (memory O(N / ranks)): when true, the driver calls
  // local_particles on every rank instead of particles() once, and every rank appends its own
  // share (any share: the driver migrates them to their owners); ids unique across ranks.
  virtual bool distributed_particles() const { return false; }
  virtual void local_particles(std::vector<ParticleInit>& /*out*/) const {}
};

struct ProblemInfo {
  std::string name;
  std::string doc;  // one line: what it is and the paper it follows
  // Declares the generator's keys, all under "problem.<name>.".
  std::function<void(ParamSchema&, const std::string& prefix)> declare;
  std::function<std::unique_ptr<Problem>(const ProblemContext&)> create;
};

class ProblemRegistry {
 public:
  static ProblemRegistry& instance();
  void add(ProblemInfo info);
  const ProblemInfo* find(const std::string& name) const;
  std::vector<std::string> names() const;  // sorted
  const std::vector<ProblemInfo>& all() const { return problems_; }

 private:
  std::vector<ProblemInfo> problems_;
};

// Registers a generator from a static initialiser in its own translation unit.
struct RegisterProblem {
  explicit RegisterProblem(ProblemInfo info) { ProblemRegistry::instance().add(std::move(info)); }
};

// Common parameter checks of problem states.
std::string check_state_triplet(const ParamValue& v);  // [density, velocity, pressure]: density, pressure > 0

}  // namespace strata
