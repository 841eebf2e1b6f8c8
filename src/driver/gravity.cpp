// Self-gravity and particles in the driver (uniform root grid): the gravitating density, the root
// Poisson solve, accelerations, the gas source terms and the particle leapfrog.
//
// Time integration (second order, operator split, one Poisson solve per step). With g^n the
// acceleration of the state at t^n, a root step from t^n to t^n+1 = t^n + Δt is
//     kick ½Δt with g^n    (gas: ρv += ½Δt ρ g^n, E by the kinetic-energy change; particles: v)
//     hydro sweeps Δt; particles drift x += Δt v; migrate
//     solve for g^{n+1} from the new gas density and particle positions
//     kick ½Δt with g^{n+1}
// i.e. Strang splitting of the gravity source around the hydro operator, and for particles the
// kick–drift–kick leapfrog (symplectic, time reversible). The closing kick of one step and the
// opening kick of the next use the same field, so one solve per step suffices, and g is a pure
// function of the state at step boundaries: a restart recomputes it bit for bit.
//
// Energy: each kick changes E by exactly the change of the kinetic energy,
//     ΔE = (|m_new|² − |m_old|²) / (2ρ) = ½Δt g·(m_old + m_new),
// the source ρ v·g with v the average of the old and new velocities, so the internal energy is
// untouched by the gravity source (it cannot go negative there) and the momentum and energy
// updates agree. With gravity.energy_source = "mass_flux" the kicks change the momentum only and
// E takes, once per step after the closing solve, −F·∇φ̄ at every face (F the step's hydro mass
// flux, φ̄ = (φⁿ + φⁿ⁺¹)/2, split between the two cells by their masses): then Σ ΔE = −Σ_i φ̄_i Δρ_i = −ΔW for the
// root's symmetric Green's function, and K + U + W is conserved to round-off on the root level
// (flux_energy_source). The internal energy then takes the O(Δx²) difference of the two
// sources, which the dual-energy formalism keeps out of the pressure in cold, fast flows.
// On a hierarchy the coarse–fine faces are made consistent with refluxing (flux_energy_reflux):
// the uncovered coarse cell next to a finer level takes the source of the fine mass fluxes that
// crossed its face, with the fine cells' φ̄ of each sub-step inside and its own φ̄ outside, so the
// gas energy of the leaf cells changes by exactly −Σ φ̄ Δm over them (regression_evrard,
// EvrardAmr). The faces on open domain boundaries take no source (outflow() counts φ dm there).
// The kinetic form instead takes the face mass flux as the mean of the two cells' momenta, which
// differs from the Godunov flux at O(1) in shocks and at the singular centre of a collapse: its
// energy error is first order in Δx there (docs/gravity.md, Evrard).
//
// Refined levels (W-cycle): every level runs the same sequence in each of its own steps, the
// closing solve of level l using PoissonMG over all its patches with Dirichlet values in its
// ghost cells interpolated (space and time) from the parent potential, which was solved at the
// end of the parent's step, before the finer levels sub-cycle towards it. The source of level l
// is its own gas density (and particles); the parent's density under level l is replaced by the
// restriction only after its solve (as in ENZO, the coarse potential lags the restriction by one
// step). Periodic boxes remove the root's mean density on every level. The opening kick comes
// before the ghost fill (so ghosts and interiors agree whatever the tiling); the old state a
// parent saves for its children's time interpolation has that kick taken back out (t^n exactly).
//
// Particles take the steps of the level that owns them (ENZO's way). In each step of level l,
// t_n → t_n+1 = t_n + Δt_l, only level l's particles are advanced:
//     kick ½Δt_l with their stored g (gⁿ, from level l at t_n); drift Δt_l; level-local migration;
//     solve level l at t_n+1; interpolate g from level l; kick ½Δt_l
// so they are synchronised (x, v and g at one time) at the end of every step of their level.
// particle_time_[k] is that time for level k: inside the W-cycle the coarser levels' particles
// are ahead (at the end of their current step), the finer levels' behind (at t_n). The solve of
// level l deposits every particle at its position extrapolated to t_n+1 with its own x, v and g,
// x + (Δ/a)(v + ½Δ(g/a − Hv)), Δ = t_n+1 − t_k (a KDK predictor, third-order local error; the
// stored positions are saved and put back exactly), so the source of every solve is the mass at
// one time. A solve fills its level's ghost cells afterwards (g included), so its particles can
// read g at any later point of the W-cycle; each reads g only from a patch of its own level
// holding it (one ghost layer, TSC/CIC reach one cell: never an unfilled cell).
// Ownership. The drift's migration (Particles::assign_to_hierarchy with min_level = l and
// Search::NoFiner) moves a level-l particle to the sibling patch it entered, never to a finer
// level (those lag behind) and never touches coarser levels' particles. A particle that left
// every level-l patch (across the coarse–fine boundary, into the parent's nesting buffer or
// beyond) is caught up (catch_up_particle): its step is lengthened to end at T = particle_time_[k]
// of the finest coarser level k holding it (opening kick to (t_n + T)/2 with gⁿ, drift to T,
// closing kick with g of level k at T), still one KDK step, and level k owns it from then on. At
// the end of level_step(l), after the finer levels' sub-steps, restriction, refluxing and regrid,
// levels ≥ l are all at t_n+1: their particles go to the finest level ≥ l holding them and read
// g there (a particle promoted to a finer level starts its next step with that level's g).
// Time steps: a level's step obeys the particle Courant and free-fall limits of its own
// particles, and also of its finer levels' particles, whose positions its solve extrapolates and
// whose levels take its potential as Dirichlet values: particles.timestep = "levels" on its own
// mesh (Δx_l: the root is no longer held to the finest level's Δx; the finer levels sub-cycle),
// "root" (the default) on their own finer meshes (a particle-limited hierarchy then takes one
// step per level per root step, as when every particle took root steps). Sub-cycling costs
// accuracy for a particle near its level's coarse–fine boundary: the Dirichlet values are
// interpolated linearly in time from the parent's solves, an O(Δt_parent²) error that the two-body
// orbit crossing a refined region's edge shows (docs/gravity.md). Checkpoints are written at
// root-step boundaries, where every particle is synchronised at the root's time; a restart
// re-reads g from the restored fields (bit for bit: the same fills of the same fields).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/core/sum.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/hydro/fields.hpp"

namespace strata {

using namespace hydro;

namespace {
// The gravity field after the accelerations: ∂φ/∂t of the last step (multigrid_guess = "extrapolated").
constexpr int kPotentialRate = Simulation::kAcceleration + 3;
}  // namespace

void Simulation::setup_gravity() {
  const std::string bc = params_.get_string("gravity.boundary");
  // Cosmological code units have 4πG = 1 (cosmology/units.hpp).
  gravitational_constant_ = cosmology_ ? 0.25 / std::numbers::pi : params_.get_real("gravity.gravitational_constant");
  gravity_courant_ = params_.get_real("gravity.courant");
  gas_gravity_ = params_.get_bool("gravity.gas");
  flux_energy_ = gas_gravity_ && params_.get_string("gravity.energy_source") == "mass_flux";
  rebuild_energy_registers(1);
  gradient_order_ = params_.get_int("gravity.gradient_order") == 4 ? GradientOrder::Fourth : GradientOrder::Second;
  mg_options_.tolerance = params_.get_real("gravity.multigrid_tolerance");
  const std::string& guess = params_.get_string("gravity.multigrid_guess");
  mg_warm_start_ = guess != "zero";
  // Across inflow faces (whose rule is the problem's gas state) the potential's ghosts are copies.
  Geometry g = geometry_;
  for (auto& faces : g.boundary)
    for (Boundary& b : faces)
      if (b == Boundary::Inflow) b = Boundary::Outflow;
  const int width = gradient_order_ == GradientOrder::Fourth ? 2 : 1;
  std::vector<FieldInfo> fields = {{"potential", -1, "gravity.potential"}, {"poisson_source", -1, "gravity.density"},
                                   {"acceleration_x", 0, "gravity.acceleration"}, {"acceleration_y", 1, "gravity.acceleration"},
                                   {"acceleration_z", 2, "gravity.acceleration"}};
  // With multigrid_guess = "extrapolated", each level's ∂φ/∂t over its last step (kPotentialRate):
  // a field, so a rebuilt level takes it from the old level and the parent like φ itself, and
  // checkpoints carry it (a restart extrapolates as the run would have).
  if (guess == "extrapolated") fields.push_back({"potential_rate", -1, "gravity.potential"});
  gravity_ = std::make_unique<Hierarchy>(g, params_.get_int("amr.refinement_ratio"), std::move(fields), width,
                                         root().boxes(), comm_, &memory_);
  if (gravity_->level(0).owner() != root().owner()) throw std::logic_error("gravity: root patches distributed differently");
  try {
    const std::string& green = params_.get_string("gravity.green_function");
    const bool deconvolved = green == "deconvolved";
    // The kernel's window enters twice (deposit and interpolation): sinc^3 per axis for TSC, ^2 for CIC.
    const int window_power = deposit_kernel_ == gravity::DepositKernel::TSC ? 6 : 4;
    poisson_ = std::make_unique<PoissonFFT>(
        gravity_->level(0), bc == "isolated" ? PoissonFFT::Boundaries::Isolated : PoissonFFT::Boundaries::Periodic,
        deconvolved              ? PoissonFFT::Green::Deconvolved
        : green == "continuous" ? PoissonFFT::Green::Continuous
                                 : PoissonFFT::Green::DiscreteLaplacian,
        deconvolved ? window_power : 0);
  } catch (const std::invalid_argument& e) {
    params_.fail("gravity.boundary", e.what());
  }
  memory_.set("gravity.fft", poisson_->bytes());
  if (particles_) deposit_plan_ = std::make_unique<gravity::DepositPlan>(gravity_->level(0), deposit_kernel_);
  if (particles_) particle_time_.assign(static_cast<std::size_t>(regridder_.max_level() + 1), time_);
  update_gravity(0, 1.0, scale_factor(time_));
  sync_gravity_levels(1);
  if (particles_) particle_accelerations(0, true);
}

void Simulation::create_particles() {
  deposit_kernel_ = gravity::deposit_kernel_from_string(params_.get_string("particles.deposit"));
  particle_courant_ = params_.get_real("particles.courant");
  particle_level_steps_ = params_.get_string("particles.timestep") == "levels";
  particles_ = std::make_unique<Particles>();
  // g travels with its particle through migration (the next opening kick reads it).
  for (int d = 0; d < 3; ++d) accel_attribute_[static_cast<std::size_t>(d)] = particles_->add_attribute("acceleration_" + std::to_string(d));
  catch_up_attribute_ = particles_->add_attribute("catch_up");
  std::vector<ParticleInit> init;
  // A distributed set-up makes each rank's share (memory O(N / ranks)); otherwise the root adds
  // the one list every rank has. Migration then takes each particle to its owner.
  const bool distributed = problem_->distributed_particles();
  if (distributed) problem_->local_particles(init);
  else problem_->particles(init);
  if (distributed || comm_.root())
    for (const ParticleInit& p : init) particles_->add(p.id, p.mass, p.position, p.velocity);
  particles_->assign_to_hierarchy(*hierarchy_);
  memory_.set("particles", particles_->bytes());
  const std::int64_t total = distributed ? comm_.sum(static_cast<std::int64_t>(init.size())) : std::int64_t(init.size());
  log::info(log::format("particles: ", total, " (", gravity::to_string(deposit_kernel_), " deposit)"));
}

void Simulation::sync_gravity_levels(int from) {
  // Levels from, from+1, ... take the hydro levels' boxes (and so their owners); each new level's
  // potential is solved at once, parents first, all at the same time as the parent (alpha = 1).
  // A level whose patches did not change keeps its fields and its solver (a regrid changes the
  // finer levels only where their flags moved). Its ghost cells, though, came from its parent at
  // its last solve: when a coarser level was rebuilt they are refilled from the parent as it is
  // now (alpha = 1: every level from `from` up is at the parent's time), parents first. The
  // particle kernels read them until the level's next solve (particle_accelerations after the
  // regrid, the next opening kick), and a restart, which holds only the interiors, fills every
  // level's ghosts from its parent (restore_gravity): with stale ghosts a run restarted from a
  // checkpoint written right after such a regrid would not continue bit for bit.
  gravity_->truncate(std::min(gravity_->num_levels(), num_levels()));
  level_poisson_.resize(static_cast<std::size_t>(gravity_->num_levels()));
  bool coarser_rebuilt = false;  // a level from `from` up, coarser than l, was rebuilt
  for (int l = std::max(1, from); l < num_levels(); ++l) {
    const Level& h = hierarchy_->level(l);
    if (l < gravity_->num_levels() && gravity_->level(l).boxes() == h.boxes() && gravity_->level(l).owner() == h.owner()) {
      if (coarser_rebuilt) gravity_->fill_ghosts(l, 1.0);
      continue;
    }
    coarser_rebuilt = true;
    if (poisson_->boundaries() == PoissonFFT::Boundaries::Isolated)
      for (const Box& b : h.boxes())
        for (int d = 0; d < 3; ++d)
          if (geometry_.active(d) && (b.lo[d] == h.domain().lo[d] || b.hi[d] == h.domain().hi[d]))
            throw RuntimeFailure("isolated gravity: refined levels must keep away from the domain faces (level " +
                                 std::to_string(l) + " touches one)");
    // A rebuilt level starts from the old level's fields where it existed and the parent's,
    // interpolated, elsewhere: the first guess of its solve.
    if (mg_warm_start_) gravity_->regrid(l, h.boxes());
    else gravity_->set_level(l, gravity_->make_level(l, h.boxes()));
    if (gravity_->level(l).owner() != h.owner())
      throw std::logic_error("gravity: level " + std::to_string(l) + " distributed differently from the hydro level");
    level_poisson_.resize(std::max(level_poisson_.size(), static_cast<std::size_t>(l + 1)));
    {
      ScopedTimer t(timers_, "gravity_setup");
      level_poisson_[static_cast<std::size_t>(l)] = std::make_unique<PoissonMG>(gravity_->level(l), mg_options_);
    }
    const double t = clock_.time(l);
    update_gravity(l, 1.0, scale_factor(t), t);
  }
}

void Simulation::update_gravity(int l, double alpha, double a, double t_solve) {
  Level& glevel = gravity_->level(l);
  const Level& hlevel = hierarchy_->level(l);
  const std::vector<int>& local = glevel.local_patches();
  const bool isolated = poisson_->boundaries() == PoissonFFT::Boundaries::Isolated;
  {
    ScopedTimer t(timers_, "gravity_deposit");
    // Periodic: the root's FFT drops the mean (k = 0); the refined levels subtract the same mean.
    const double background = isolated ? problem_->background_density() : (l > 0 ? mean_source_ : 0.0);
    for (int p : local) {
      const FieldSet& u = hlevel.data(p);
      FieldSet& w = glevel.data(p);
      double* src = w.field(kPoissonSource);
      const double* rho = u.field(kDensity);
      for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
        src[w.layout().index(i, j, k)] = (gas_gravity_ ? rho[u.layout().index(i, j, k)] : 0.0) - background;
      });
    }
    // Each particle at its position extrapolated to the solve time t from t_k, the time its
    // level's particles are at (positions, velocities and g all at t_k): with Δ = t − t_k,
    //     x + (Δ / a) (v + ½ Δ (g / a − H v))      (a, H at the middle),
    // the Taylor series of the orbit to O(Δ³) (what a kick–drift over Δ gives), forwards for
    // the finer levels' particles, backwards for the coarser levels'. The stored positions are
    // kept exactly (saved and put back, not shifted back).
    std::array<std::vector<double>, 3> kept;
    bool shifted = false;
    if (particles_ && std::isfinite(t_solve)) {
      struct Shift {
        double span = 0, drift = 0, pull = 0, drag = 0;  // Δ, Δ/a, ½Δ/a, ½Δ H
      };
      std::vector<Shift> shift(particle_time_.size());
      for (std::size_t k = 0; k < particle_time_.size(); ++k) {
        const double span = t_solve - particle_time_[k];
        if (span == 0.0) continue;
        const double mid = 0.5 * (t_solve + particle_time_[k]), am = scale_factor(mid);
        shift[k] = {span, span / am, 0.5 * span / am, 0.5 * span * hubble_rate(mid)};
        shifted = true;
      }
      if (shifted) {
        for (int d = 0; d < 3; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          std::span<double> x = particles_->position(d);
          const std::span<const double> v = std::as_const(*particles_).velocity(d);
          const std::vector<double>& g = particle_accel_[ud];
          kept[ud].assign(x.begin(), x.end());
          for (std::size_t i = 0; i < x.size(); ++i) {
            const int k = particles_->level(i);
            if (k < 0 || static_cast<std::size_t>(k) >= shift.size()) continue;
            const Shift& s = shift[static_cast<std::size_t>(k)];
            if (s.span == 0.0) continue;
            const double gi = i < g.size() ? g[i] : 0.0;
            x[i] += s.drift * (v[i] + s.pull * gi - s.drag * v[i]);
          }
        }
      }
    }
    if (particles_ && l == 0) deposit_plan_->deposit(glevel, kPoissonSource, *particles_, gravity::DepositMode::Add);
    else if (particles_) {
      // The plan (patch look-ups, halo, fold) depends on the patches alone: kept while they stay.
      const auto ul = static_cast<std::size_t>(l);
      if (level_deposit_plans_.size() <= ul) level_deposit_plans_.resize(ul + 1);
      std::unique_ptr<gravity::DepositPlan>& plan = level_deposit_plans_[ul];
      if (!plan || !plan->matches(glevel)) plan = std::make_unique<gravity::DepositPlan>(glevel, deposit_kernel_);
      plan->deposit(glevel, kPoissonSource, *particles_, gravity::DepositMode::Add);
    }
    if (shifted)
      for (int d = 0; d < 3; ++d) {
        std::span<double> x = particles_->position(d);
        std::copy(kept[static_cast<std::size_t>(d)].begin(), kept[static_cast<std::size_t>(d)].end(), x.begin());
      }
    if (l == 0 && !isolated && regridder_.max_level() > 0) {
      // The mean in a fixed order (per patch, gathered in patch order): the same on any rank count.
      std::vector<double> per(static_cast<std::size_t>(glevel.num_patches()), 0.0);
      for (int p : local) {
        const FieldSet& w = glevel.data(p);
        CompensatedSum sum;
        for_each_cell(w.interior(), [&](Index i, Index j, Index k) { sum.add(w(kPoissonSource, i, j, k)); });
        per[static_cast<std::size_t>(p)] = sum.value();
      }
      comm_.gather_per_patch(per, glevel.owner());
      CompensatedSum total;
      for (double v : per) total.add(v);
      mean_source_ = total.value() / double(glevel.cells());
    }
  }
  {
    ScopedTimer t(timers_, "gravity_poisson");
    // ∇²φ = (4πG / a)(ρ − ρ̄): comoving density, comoving φ (DESIGN.md §1); a = 1 without cosmology.
    const double scale = 4.0 * std::numbers::pi * gravitational_constant_ / a;
    std::vector<const FieldSet*> rhs;
    std::vector<FieldSet*> phi;
    for (int p : local) {
      FieldSet& w = glevel.data(p);
      double* src = w.field(kPoissonSource);
      for_each_cell(w.interior(), [&](Index i, Index j, Index k) { src[w.layout().index(i, j, k)] *= scale; });
      rhs.push_back(&w);
      phi.push_back(&w);
    }
    // Extrapolation in time of the refined levels' first guesses (gravity.multigrid_guess =
    // "extrapolated"): over a step of level l, t_n → t_n+1 = t_solve, φ(t_n+1) ≈ φ(t_n) +
    // Δt ∂φ/∂t with the rate of the level's last step, (φ(t_n) − φ(t_n−1)) / Δt_n−1, an O(Δt²)
    // guess where φ itself is O(Δt). The root keeps its rate too (a new level's is interpolated
    // from its parent's). A solve at the level's own time (a rebuilt level's first) leaves it.
    const double span = gravity_->num_fields() > kPotentialRate && std::isfinite(t_solve) && clock_.size() > static_cast<std::size_t>(l)
                            ? t_solve - clock_.time(l)
                            : 0.0;
    if (l == 0) {
      ScopedTimer fft(timers_, "gravity_poisson_fft");
      if (span > 0.0)
        for (FieldSet* w : phi)
          for_each_cell(w->interior(), [&](Index i, Index j, Index k) { (*w)(kPotentialRate, i, j, k) = (*w)(kPotential, i, j, k); });
      poisson_->solve(rhs, kPoissonSource, phi, kPotential);
    } else {
      ScopedTimer mg(timers_, "gravity_poisson_mg");
      // Dirichlet values from the parent. The first guess is the level's potential of its last
      // solve (it is in every checkpoint, so a restart starts each solve from the same guess), or
      // zero with gravity.multigrid_guess = "zero".
      gravity_->fill_ghosts(l, alpha);
      if (!mg_warm_start_)
        for (FieldSet* w : phi)
          for_each_cell(w->interior(), [&](Index i, Index j, Index k) { (*w)(kPotential, i, j, k) = 0.0; });
      if (span > 0.0)
        // The guess φ + span ∂φ/∂t; the rate field keeps φ of the last solve meanwhile.
        for (FieldSet* w : phi) {
          double* f = w->field(kPotential);
          double* rate = w->field(kPotentialRate);
          for_each_cell(w->interior(), [&](Index i, Index j, Index k) {
            const Index n = w->layout().index(i, j, k);
            const double last = f[n];
            f[n] = last + span * rate[n];
            rate[n] = last;
          });
        }
      const PoissonMGResult r = level_poisson_[static_cast<std::size_t>(l)]->solve(rhs, kPoissonSource, phi, kPotential);
      ++mg_solves_;
      mg_iterations_ += r.iterations;
      mg_worst_residual_ = std::max(mg_worst_residual_, r.relative_residual);
      if (!r.converged)
        log::warning(log::format("gravity: level ", l, " multigrid stopped at relative residual ", r.relative_residual,
                                 " after ", r.iterations, " iterations"));
    }
    if (span > 0.0) {
      const double inv_span = 1.0 / span;
      for (FieldSet* w : phi) {
        const double* f = w->field(kPotential);
        double* rate = w->field(kPotentialRate);
        for_each_cell(w->interior(), [&](Index i, Index j, Index k) {
          const Index n = w->layout().index(i, j, k);
          rate[n] = (f[n] - rate[n]) * inv_span;
        });
      }
    }
  }
  {
    ScopedTimer t(timers_, "gravity_accel");
    if (l == 0) glevel.fill_ghosts();
    else gravity_->fill_ghosts(l, alpha);
    const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
    const std::array<double, 3> dx{glevel.dx(0), glevel.dx(1), glevel.dx(2)};
    for (int p : local) {
      FieldSet& w = glevel.data(p);
      if (isolated && l == 0) extrapolate_domain_ghosts(w, kPotential, glevel.domain(), active);
      compute_acceleration(w, kPotential, w, kAcceleration, dx, active, gradient_order_);
      if (l > 0 && gradient_order_ == GradientOrder::Fourth) coarse_fine_second_order(glevel, p, dx, active);
    }
    // The acceleration's ghosts, which the particle kernels of this level read until its next solve.
    if (particles_) {
      if (l == 0) glevel.fill_ghosts();
      else gravity_->fill_ghosts(l, alpha);
    }
  }
}

namespace {
// True when cell c of `level` (possibly outside the domain) lies in a patch or a periodic image of one.
bool covered(const Level& level, const std::vector<IntVect>& shifts, const IntVect& c) {
  for (const IntVect& s : shifts) {
    const IntVect q{c[0] + s[0], c[1] + s[1], c[2] + s[2]};
    for (const Box& b : level.boxes())
      if (b.contains(q)) return true;
  }
  return false;
}
}  // namespace

void Simulation::coarse_fine_second_order(const Level& level, int p, const std::array<double, 3>& dx,
                                          const std::array<bool, 3>& active) {
  // Only the first ghost layer beyond a coarse-fine face is a Dirichlet value of the fine solve;
  // the second is interpolated from the parent and disagrees with the fine solution at O(Δx²):
  // the fourth-order stencil of the cells next to such a face takes central second-order
  // differences instead, which read the first layer only.
  FieldSet& w = gravity_->level(level.index()).data(p);
  const Box& box = level.box(p);
  std::vector<IntVect> shifts;
  for (const IntVect& s : periodic_shifts(geometry_, level.domain())) shifts.push_back({-s[0], -s[1], -s[2]});
  for (int d = 0; d < 3; ++d) {
    if (!active[static_cast<std::size_t>(d)]) continue;
    for (int side = 0; side < 2; ++side) {
      Box layer = box;
      layer.lo[d] = layer.hi[d] = side == 0 ? box.lo[d] : box.hi[d];
      const Index step = side == 0 ? -1 : 1;
      for_each_cell(layer, [&](Index i, Index j, Index k) {
        IntVect far{i, j, k};
        far[d] += 2 * step;
        if (covered(level, shifts, far) || !level.domain().contains(far)) return;
        IntVect up{i, j, k}, down{i, j, k};
        up[d] += 1;
        down[d] -= 1;
        w(kAcceleration + d, i, j, k) =
            -(w(kPotential, up[0], up[1], up[2]) - w(kPotential, down[0], down[1], down[2])) / (2.0 * dx[static_cast<std::size_t>(d)]);
      });
    }
  }
}

namespace {
// ρv += dt ρ g and (with `energy`) E += (|ρv_new|² − |ρv_old|²) / (2ρ) on the interior of u, g from w.
void kick_gas(FieldSet& u, const FieldSet& w, double dt, const Geometry& geometry, bool energy) {
  const double* rho = u.field(kDensity);
  double* e = u.field(kEnergy);
  for (int d = 0; d < 3; ++d) {
    if (!geometry.active(d)) continue;
    double* m = u.field(momentum(d));
    const double* g = w.field(Simulation::kAcceleration + d);
    for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
      const Index n = u.layout().index(i, j, k);
      const double m_old = m[n];
      const double m_new = m_old + dt * rho[n] * g[w.layout().index(i, j, k)];
      m[n] = m_new;
      if (energy) e[n] += 0.5 * (m_new * m_new - m_old * m_old) / rho[n];
    });
  }
}
}  // namespace

void Simulation::gravity_kick(int l, double dt, double a) {
  // The comoving force per unit mass is −∇φ / a.
  if (!gas_gravity_) return;
  ScopedTimer t(timers_, "gravity_source");
  Level& hlevel = hierarchy_->level(l);
  for (int p : hlevel.local_patches()) kick_gas(hlevel.data(p), gravity_->level(l).data(p), dt / a, geometry_, !flux_energy_);
}

void Simulation::unkick_old_state(int l, double dt, double a) {
  // The old state of level l (what its finer levels interpolate from at their step times) is
  // saved after the opening kick; take that kick back out of it, so it is the state at t^n.
  if (!gas_gravity_) return;
  ScopedTimer t(timers_, "gravity_source");
  for (int p : hierarchy_->level(l).local_patches())
    kick_gas(hierarchy_->old_data(l, p), gravity_->level(l).data(p), -dt / a, geometry_, !flux_energy_);
}

void Simulation::keep_mass_flux(int l, int p, int dir, const Box& faces, const std::vector<double>& flux, double dt_flux) {
  // The sweep's face box is the patch interior with hi[dir] + 1; field 0 (the density) first.
  const std::vector<int>& local = hierarchy_->level(l).local_patches();
  const auto slot = static_cast<std::size_t>(std::find(local.begin(), local.end(), p) - local.begin());
  std::vector<double>& kept = step_mass_flux_[slot][static_cast<std::size_t>(dir)];
  const auto count = static_cast<std::size_t>(faces.cells());
  kept.resize(count);
  for (std::size_t n = 0; n < count; ++n) kept[n] = dt_flux * flux[n];
}

void Simulation::save_old_potential(int l) {
  const Level& glevel = gravity_->level(l);
  const std::vector<int>& local = glevel.local_patches();
  old_potential_.resize(local.size());
  for (std::size_t s = 0; s < local.size(); ++s) {
    const FieldSet& w = glevel.data(local[s]);
    old_potential_[s].assign(w.field(kPotential), w.field(kPotential) + w.field_size());
  }
}

void Simulation::save_step_density(int l) {
  const Level& hlevel = hierarchy_->level(l);
  const std::vector<int>& local = hlevel.local_patches();
  step_density_.resize(local.size());
  for (std::size_t s = 0; s < local.size(); ++s) {
    const FieldSet& u = hlevel.data(local[s]);
    step_density_[s].assign(u.field(kDensity), u.field(kDensity) + u.field_size());
  }
}

void Simulation::flux_energy_source(int l) {
  // E += S_d w_L / Δx_d and S_d w_R / Δx_d in the two cells L, R of every face, with the face's
  // source S = −F (φ̄_R − φ̄_L), F the mass through the face over the step, split in proportion
  // to the cells' masses at the step's start (w_L = ρ_L / (ρ_L + ρ_R), w_R = 1 − w_L): both
  // cells gain the same energy per unit mass, so a tenuous cell next to a dense one (the edge of
  // a collapsing sphere) is not charged half the work done on its neighbour's outflow, which
  // could leave its E negative. (Halves would be Athena++'s split; any split sums to the same.) Summed over cells this is −Σ_faces F Δφ̄ = −Σ_i φ̄_i Δρ_i = −ΔW for
  // a symmetric Green's function (ΔW = ½(ρ' − ρ)·G(ρ' + ρ)), so K + U + W is conserved on a
  // level solved as one problem (Jiang et al. 2013, ApJS 207, 26; Athena++'s self-gravity source).
  // Faces on open (non-periodic) domain faces take none: the mass through them leaves W with its
  // φ, which outflow() counts, and the energy it carries is the flux's (nothing to balance).
  // With finer levels the coarse–fine faces are put right at refluxing (flux_energy_reflux): the
  // faces' shares go to the energy registers.
  ScopedTimer t(timers_, "gravity_source");
  Level& hlevel = hierarchy_->level(l);
  const Level& glevel = gravity_->level(l);
  const std::vector<int>& local = hlevel.local_patches();
  const auto ul = static_cast<std::size_t>(l);
  FluxRegister* as_fine = l > 0 && ul < energy_registers_.size() ? energy_registers_[ul].get() : nullptr;
  FluxRegister* as_coarse = ul + 1 < energy_registers_.size() && l + 1 < num_levels() ? energy_registers_[ul + 1].get() : nullptr;
  const Box& domain = hlevel.domain();
  std::vector<double> shares;
  for (std::size_t s = 0; s < local.size(); ++s) {
    const int p = local[s];
    FieldSet& u = hlevel.data(p);
    const FieldSet& w = glevel.data(p);
    const double* phi_new = w.field(kPotential);
    const double* phi_old = old_potential_[s].data();
    const double* rho = step_density_[s].data();
    double* e = u.field(kEnergy);
    const Box& box = hlevel.box(p);
    const bool fine_faces = as_fine && as_fine->has_fine_faces(p);
    const bool coarse_faces = as_coarse && as_coarse->has_coarse_faces(p);
    for (int d = 0; d < 3; ++d) {
      if (!geometry_.active(d)) continue;
      const std::vector<double>& flux = step_mass_flux_[s][static_cast<std::size_t>(d)];
      Box faces = box;
      faces.hi[d] += 1;
      const auto count = static_cast<std::size_t>(faces.cells());
      if (flux.size() != count) throw std::logic_error("gravity: mass fluxes missing for the energy source");
      if (fine_faces || coarse_faces) shares.assign(5 * count, 0.0);
      const bool open = !geometry_.periodic(d);
      const ArrayLayout fl(faces, {0, 0, 0});
      const Index w_stride = w.layout().stride[d], u_stride = u.layout().stride[d];
      const double inv_dx = 1.0 / hlevel.dx(d);
      for_each_cell(faces, [&](Index i, Index j, Index k) {
        const IntVect at{i, j, k};
        const Index c = at[d];  // the face between cells c − 1 (L) and c (R)
        if (open && (c == domain.lo[d] || c == domain.hi[d] + 1)) return;
        const Index nr = w.layout().index(i, j, k), nl = nr - w_stride;
        const double right = 0.5 * (phi_old[nr] + phi_new[nr]);
        const double left = 0.5 * (phi_old[nl] + phi_new[nl]);
        const auto f_at = static_cast<std::size_t>(fl.index(i, j, k));
        const double f = flux[f_at];
        const double source = -f * (right - left);  // energy per unit area
        const Index ur = u.layout().index(i, j, k);
        const double rho_l = rho[ur - u_stride], rho_r = rho[ur];
        const double w_l = rho_l / (rho_l + rho_r);
        const double share_l = source * w_l, share_r = source - share_l;
        if (c > box.lo[d]) e[ur - u_stride] += share_l * inv_dx;
        if (c <= box.hi[d]) e[ur] += share_r * inv_dx;
        if (fine_faces || coarse_faces) {
          const bool inside_right = c == box.lo[d];  // the patch's cell of a face on its boundary
          shares[f_at] = share_l;
          shares[count + f_at] = share_r;
          shares[2 * count + f_at] = f;
          shares[3 * count + f_at] = f * (inside_right ? right : left);
          shares[4 * count + f_at] = inside_right ? share_r : share_l;
        }
      });
      if (coarse_faces) as_coarse->add_coarse(p, d, faces, shares.data(), 1.0);
      if (fine_faces) as_fine->add_fine(p, d, faces, shares.data(), 1.0);
    }
  }
}

void Simulation::flux_energy_reflux(int l) {
  // For the uncovered coarse cell a next to the fine region, the mass m = Σ F that crossed its face
  // from the fine cells b changed Σ ρφ by m φ̄_a − Σ F φ̄_b (φ̄_a over the coarse step, φ̄_b over
  // each fine sub-step: the terms of ΔW on either side). The face's source is minus that; the fine
  // cells took their shares of it in their sub-steps, so cell a takes the rest, in place of the
  // share of the coarse face it took in the coarse step. Summed over the hierarchy the source is
  // then −Σ φ̄ Δρ over the leaf cells with the refluxed (conservative) mass fluxes.
  ScopedTimer t(timers_, "gravity_source");
  FluxRegister& reg = *energy_registers_[static_cast<std::size_t>(l + 1)];
  reg.communicate();
  Level& level = hierarchy_->level(l);
  const double inv_volume = reg.inverse_coarse_volume();
  const std::vector<FluxRegister::Interface>& interfaces = reg.interfaces();
  for (std::size_t n = 0; n < interfaces.size(); ++n) {
    const FluxRegister::Interface& face = interfaces[n];
    if (!level.is_local(face.coarse_patch)) continue;
    FieldSet& u = level.data(face.coarse_patch);
    const FieldSet& now = gravity_->level(l).data(face.coarse_patch);
    const FieldSet& old = gravity_->old_data(l, face.coarse_patch);
    const FieldSet& coarse = reg.coarse_sum(static_cast<int>(n));
    const FieldSet& fine = reg.fine_sum_at_coarse(static_cast<int>(n));
    for_each_cell(face.cells, [&](Index i, Index j, Index k) {
      const double phi_a = 0.5 * (old(kPotential, i, j, k) + now(kPotential, i, j, k));
      const double mass = fine(2, i, j, k), mass_phi = fine(3, i, j, k);
      // Side 0: a below the fine region (F > 0 carries mass from a into it), its share of the
      // coarse face was the lower cell's; side 1: above.
      const double source = face.side == 0 ? mass * phi_a - mass_phi : mass_phi - mass * phi_a;
      const double taken = coarse(face.side == 0 ? 0 : 1, i, j, k);
      u(kEnergy, i, j, k) += (source - fine(4, i, j, k) - taken) * inv_volume;
    });
  }
}

void Simulation::rebuild_energy_registers(int from) {
  if (!flux_energy_) {
    energy_registers_.clear();
    return;
  }
  energy_registers_.resize(static_cast<std::size_t>(num_levels()));
  if (!energy_registers_.empty()) energy_registers_[0].reset();
  for (int l = std::max(1, from); l < num_levels(); ++l)
    energy_registers_[static_cast<std::size_t>(l)] =
        std::make_unique<FluxRegister>(hierarchy_->level(l - 1), hierarchy_->level(l), 5);
}

void Simulation::particle_accelerations(int from, bool fill) {
  // Each particle reads g from the level that owns it, with the deposit's kernel; g in the ghost
  // cells the kernel reaches comes from siblings and the parent (filled at the level's last solve,
  // or here).
  ScopedTimer t(timers_, "particle_accel");
  for (int l = from; l < gravity_->num_levels(); ++l) {
    if (fill && l == 0) gravity_->level(0).fill_ghosts();
    else if (fill) gravity_->fill_ghosts(l, 1.0);
    gravity::interpolate_acceleration(gravity_->level(l), kAcceleration, *particles_, particle_accel_, deposit_kernel_);
  }
  std::size_t bytes = 0;
  for (const auto& g : particle_accel_) bytes += g.capacity() * sizeof(double);
  memory_.set("particles.acceleration", bytes);
}

void Simulation::particle_kick(int l, double dt, double a, double hubble) {
  if (!particles_) return;
  ScopedTimer t(timers_, "particle_kick");
  particles_->kick(dt, particle_accel_, a, hubble * a, l);
}

void Simulation::migrate_particles(int min_level, Particles::Search search) {
  // After the drift migration of the finest level l, with the hierarchy as it was then (a regrid
  // of l that made no finer level leaves it so), a Search::Finest migration from l keeps the
  // coarser levels' particles where they are and finds each level-l particle still in its patch
  // (nothing moved it; the solve's extrapolated positions are put back exactly): every particle
  // stays on its rank, in its order. Every rank knows the layout, so all skip together.
  if (search == Particles::Search::Finest && placed_.level == min_level && min_level == hierarchy_->num_levels() - 1 &&
      static_cast<int>(placed_.boxes.size()) == hierarchy_->num_levels()) {
    bool same = true;
    for (int k = 0; k < hierarchy_->num_levels() && same; ++k) {
      const Level& level = hierarchy_->level(k);
      same = level.boxes() == placed_.boxes[static_cast<std::size_t>(k)] && level.owner() == placed_.owner[static_cast<std::size_t>(k)];
    }
    if (same) return;
  }
  placed_.level = -1;
  // g is lent to the particles as their attributes for the migration and taken back after it
  // (swaps, not copies: most migrations move no particle). The attributes hold g only meanwhile;
  // outside a migration they keep whatever buffer was swapped in, which nothing reads.
  const std::size_t n = particles_->size();
  for (std::size_t d = 0; d < 3; ++d) {
    particle_accel_[d].resize(n, 0.0);
    particles_->swap_attribute(accel_attribute_[d], particle_accel_[d]);
  }
  particles_->assign_to_hierarchy(*hierarchy_, min_level, search);
  for (std::size_t d = 0; d < 3; ++d) {
    particle_accel_[d].resize(particles_->size());
    particles_->swap_attribute(accel_attribute_[d], particle_accel_[d]);
  }
  memory_.set("particles", particles_->bytes());
}

void Simulation::catch_up_particle(std::size_t i, int l, double dt, double t_new,
                                   const std::vector<const PatchLocator*>& locators, const std::vector<CellMap>& maps) {
  // Particle i of level l left every level-l patch in its drift (t_new − dt → t_new). Its step is
  // lengthened to end at T = particle_time_[k] of the finest coarser level k whose patches hold
  // it (T ≥ t_new: the coarser levels are ahead): the opening kick (with g^n) is extended to
  // (t_n + T)/2 and the drift to T, so it stays one kick–drift–kick step, t_n → T; if the longer
  // drift takes it out of level k too, the next coarser level is tried. Its closing kick, from
  // (t_n + T)/2 to T with g of level k at T, follows the migration (drift_particles).
  const double t_n = t_new - dt;
  double kicked_to = t_new - 0.5 * dt, drifted_to = t_new;
  const std::array<double, 3> g{particle_accel_[0][i], particle_accel_[1][i], particle_accel_[2][i]};
  int k = l;
  while (k > 0) {
    --k;
    const double target = particle_time_[static_cast<std::size_t>(k)];
    const double kick_to = 0.5 * (t_n + target);
    if (kick_to > kicked_to) {
      const double mid = 0.5 * (kicked_to + kick_to), a = scale_factor(mid);
      particles_->kick_one(i, kick_to - kicked_to, g, a, hubble_rate(mid) * a);
      kicked_to = kick_to;
    }
    if (target > drifted_to) {
      particles_->drift_one(i, target - drifted_to, scale_factor(0.5 * (drifted_to + target)));
      drifted_to = target;
    }
    const std::array<double, 3> x = wrap_periodic(geometry_, particles_->position_of(i));
    const auto uk = static_cast<std::size_t>(k);
    if (locators[uk]->find(maps[uk].cell(x)) >= 0) break;
  }
  particles_->set_level(i, k);
  particles_->attribute(catch_up_attribute_)[i] = 1.0;
}

void Simulation::drift_particles(int l, double dt, double t_new, double a) {
  if (!particles_) return;
  {
    ScopedTimer t(timers_, "particle_drift");
    particles_->drift(dt, a, l);
  }
  particle_time_[static_cast<std::size_t>(l)] = t_new;
  placed_.level = -1;  // positions moved
  ScopedTimer t(timers_, "particle_migrate");
  // A level-l particle stays with level l (a sibling patch when it crossed into one) while it is
  // inside the level: its interpolation then reads the patch's cells and one ghost layer only.
  if (l > 0) {
    const Level& level = hierarchy_->level(l);
    const CellMap map(level);
    std::vector<const PatchLocator*> locators;  // the particles' cached ones, fetched when a particle is outside its patch
    std::vector<CellMap> maps;
    for (std::size_t i = 0; i < particles_->size(); ++i) {
      if (particles_->level(i) != l) continue;
      const std::array<double, 3> x = wrap_periodic(geometry_, particles_->position_of(i));
      const IntVect cell = map.cell(x);
      const int p = particles_->patch(i);
      if (p >= 0 && p < level.num_patches() && level.box(p).contains(cell)) continue;
      if (locators.empty())
        for (int k = 0; k <= l; ++k) {
          locators.push_back(&particles_->locator(hierarchy_->level(k)));
          maps.emplace_back(hierarchy_->level(k));
        }
      if (locators[static_cast<std::size_t>(l)]->find(cell) >= 0) continue;  // a sibling patch
      catch_up_particle(i, l, dt, t_new, locators, maps);
    }
  }
  migrate_particles(l, Particles::Search::NoFiner);
  if (l == hierarchy_->num_levels() - 1) {
    placed_.level = l;
    placed_.boxes.resize(static_cast<std::size_t>(l + 1));
    placed_.owner.resize(static_cast<std::size_t>(l + 1));
    for (int k = 0; k <= l; ++k) {
      placed_.boxes[static_cast<std::size_t>(k)] = hierarchy_->level(k).boxes();
      placed_.owner[static_cast<std::size_t>(k)] = hierarchy_->level(k).owner();
    }
  }
  // The caught-up particles' closing kicks, with g of their new level at its particle time (its
  // field was solved then, its ghosts filled). The flag travelled with each particle, and the
  // kicks (interpolation included) are local: a rank holding none has nothing to do, whatever
  // the other ranks caught (no collective here).
  std::span<double> flag = particles_->attribute(catch_up_attribute_);
  if (std::none_of(flag.begin(), flag.end(), [](double f) { return f != 0.0; })) return;
  const double t_n = t_new - dt;
  for (int k = 0; k < l; ++k) {
    bool any = false;
    for (std::size_t i = 0; i < particles_->size() && !any; ++i) any = flag[i] != 0.0 && particles_->level(i) == k;
    if (!any) continue;
    std::array<std::vector<double>, 3> g;
    gravity::interpolate_acceleration(gravity_->level(k), kAcceleration, *particles_, g, deposit_kernel_);
    const double target = particle_time_[static_cast<std::size_t>(k)];
    const double from = 0.5 * (t_n + target), mid = 0.5 * (from + target), ak = scale_factor(mid);
    for (std::size_t i = 0; i < particles_->size(); ++i) {
      if (flag[i] == 0.0 || particles_->level(i) != k) continue;
      const std::array<double, 3> gi{g[0][i], g[1][i], g[2][i]};
      particles_->kick_one(i, target - from, gi, ak, hubble_rate(mid) * ak);
      for (std::size_t d = 0; d < 3; ++d) particle_accel_[d][i] = gi[d];
      flag[i] = 0.0;
    }
  }
}

double Simulation::gravity_timestep(int l) const {
  // Δt ≤ C_g sqrt(Δx / |g|) with the largest |g| the gas cells of level l (when they feel
  // gravity) and the particles see; Δt ≤ C_p Δx / |v_d| for the particles.
  const Level& glevel = gravity_->level(l);
  double g2 = 0.0;
  if (gas_gravity_)
    for (int p : glevel.local_patches()) {
      const FieldSet& w = glevel.data(p);
      for_each_cell(w.interior(), [&](Index i, Index j, Index k) {
        const Index n = w.layout().index(i, j, k);
        double s = 0.0;
        for (int d = 0; d < 3; ++d) s += w.field(kAcceleration + d)[n] * w.field(kAcceleration + d)[n];
        g2 = std::max(g2, s);
      });
    }
  if (particles_)
    for (std::size_t i = 0; i < particles_->size(); ++i) {
      if (particles_->level(i) < l) continue;
      double s = 0.0;
      for (int d = 0; d < 3; ++d) s += particle_accel_[static_cast<std::size_t>(d)][i] * particle_accel_[static_cast<std::size_t>(d)][i];
      g2 = std::max(g2, s);
    }
  g2 = comm_.max(g2);
  double h = std::numeric_limits<double>::infinity();
  for (int d = 0; d < 3; ++d)
    if (geometry_.active(d)) h = std::min(h, glevel.dx(d));
  // Comoving: dx/dt = v/a and dv/dt = g/a, so a cell is crossed from rest in ~ a sqrt(Δx / |g|).
  const double a = scale_factor(clock_.size() == 0 ? time_ : clock_.time(l));
  double dt = g2 > 0.0 ? gravity_courant_ * a * std::sqrt(h / std::sqrt(g2)) : std::numeric_limits<double>::infinity();
  // Each level's particles take that level's steps. A step of level l also keeps the particles of
  // its finer levels within the limits: its solve deposits them at positions extrapolated over its
  // step, and its potential is their levels' boundary values (see the comment at the top). With
  // particles.timestep = "levels" on level l's mesh (Δx_l), with "root" on their own finer ones.
  if (particles_) {
    dt = std::min(dt, particles_->timestep(hierarchy_->level(l), particle_courant_, a, particle_level_steps_));
    if (!particle_level_steps_)
      for (int k = l + 1; k < num_levels(); ++k) dt = std::min(dt, particles_->timestep(hierarchy_->level(k), particle_courant_, a));
  }
  return dt;
}

void Simulation::restore_gravity(const io::SnapshotData& data, const std::string& checkpoint) {
  // The levels as the hydro levels now are, then every gravity field as it was written.
  gravity_->truncate(1);
  level_poisson_.resize(1);
  for (int l = 1; l < num_levels(); ++l) {
    gravity_->set_level(l, gravity_->make_level(l, hierarchy_->level(l).boxes()));
    level_poisson_.resize(static_cast<std::size_t>(l + 1));
    level_poisson_[static_cast<std::size_t>(l)] = std::make_unique<PoissonMG>(gravity_->level(l), mg_options_);
  }
  for (int l = 0; l < num_levels(); ++l) {
    const io::SnapshotLevel& level = data.levels[static_cast<std::size_t>(l)];
    Level& target = gravity_->level(l);
    for (int f = 0; f < gravity_->num_fields(); ++f) {
      const std::string name = "gravity_" + gravity_->fields()[static_cast<std::size_t>(f)].name;
      auto it = level.fields.find(name);
      if (it == level.fields.end() && f == kPotentialRate) {
        // A checkpoint of a run without the extrapolated guess: the first steps start from φ.
        for (int p : target.local_patches()) {
          FieldSet& w = target.data(p);
          std::fill(w.field(f), w.field(f) + w.field_size(), 0.0);
        }
        continue;
      }
      if (it == level.fields.end()) throw InputError(checkpoint + ": has no dataset " + name + " (a run without gravity?)");
      for (int p : target.local_patches()) io::copy_dataset(level, it->second, target.box(p), target.data(p), f);
    }
  }
  if (!particles_) return;
  if (!data.has_particles) throw InputError(checkpoint + ": has no /particles (a run without particles?)");
  // A checkpoint holds no value a run could not go on from: a non-finite one would stop the run
  // later with an internal error far from its cause.
  const std::pair<const char*, const std::vector<double>*> values[] = {
      {"mass", &data.particle_mass}, {"position", &data.particle_position}, {"velocity", &data.particle_velocity}};
  for (const auto& [name, v] : values) {
    const std::size_t per = v->size() / std::max<std::size_t>(data.particle_id.size(), 1);
    for (std::size_t i = 0; i < v->size(); ++i)
      if (!std::isfinite((*v)[i]))
        throw InputError(log::format(checkpoint, ": /particles/", name, " of particle ", data.particle_id[i / per], " is ",
                                     (*v)[i]));
  }
  particles_->clear();
  if (comm_.root())
    for (std::size_t i = 0; i < data.particle_id.size(); ++i)
      particles_->add(data.particle_id[i], data.particle_mass[i],
                      {data.particle_position[3 * i], data.particle_position[3 * i + 1], data.particle_position[3 * i + 2]},
                      {data.particle_velocity[3 * i], data.particle_velocity[3 * i + 1], data.particle_velocity[3 * i + 2]});
  particles_->assign_to_hierarchy(*hierarchy_);
  placed_.level = -1;
  memory_.set("particles", particles_->bytes());
  particle_time_.assign(static_cast<std::size_t>(regridder_.max_level() + 1), time_);
  particle_accelerations(0, true);
}

}  // namespace strata
