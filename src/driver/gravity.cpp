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
// updates agree.
#include <cmath>
#include <limits>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/hydro/fields.hpp"

namespace strata {

using namespace hydro;

void Simulation::setup_gravity() {
  const std::string bc = params_.get_string("gravity.boundary");
  gravitational_constant_ = params_.get_real("gravity.gravitational_constant");
  gravity_courant_ = params_.get_real("gravity.courant");
  gas_gravity_ = params_.get_bool("gravity.gas");
  gradient_order_ = params_.get_int("gravity.gradient_order") == 4 ? GradientOrder::Fourth : GradientOrder::Second;
  const Level& r = root();
  // The same patches and owners as the root, so patch p of both is on the same rank; across
  // inflow faces (whose rule is the problem's gas state) the potential's ghosts are copies.
  Geometry g = geometry_;
  for (auto& faces : g.boundary)
    for (Boundary& b : faces)
      if (b == Boundary::Inflow) b = Boundary::Outflow;
  const int width = gradient_order_ == GradientOrder::Fourth ? 2 : 1;
  std::vector<FieldInfo> fields = {{"potential", -1}, {"poisson_source", -1}, {"acceleration_x", 0},
                                   {"acceleration_y", 1}, {"acceleration_z", 2}};
  gravity_ = std::make_unique<Level>(g, 0, r.ratio_to_root(), r.boxes(), r.owner(), g.ghosts(width), std::move(fields),
                                     r.comm());
  try {
    poisson_ = std::make_unique<PoissonFFT>(*gravity_, bc == "isolated" ? PoissonFFT::Boundaries::Isolated
                                                                         : PoissonFFT::Boundaries::Periodic);
  } catch (const std::invalid_argument& e) {
    params_.fail("gravity.boundary", e.what());
  }
  if (params_.get_bool("particles.enabled")) {
    deposit_kernel_ = gravity::deposit_kernel_from_string(params_.get_string("particles.deposit"));
    particle_courant_ = params_.get_real("particles.courant");
    particles_ = std::make_unique<Particles>();
    std::vector<ParticleInit> init;
    problem_->particles(init);
    if (comm_.root())
      for (const ParticleInit& p : init) particles_->add(p.id, p.mass, p.position, p.velocity);
    particles_->assign_to_hierarchy(*hierarchy_);
    deposit_plan_ = std::make_unique<gravity::DepositPlan>(*gravity_, deposit_kernel_);
    log::info(log::format("particles: ", init.size(), " (", gravity::to_string(deposit_kernel_), " deposit)"));
  }
  update_gravity();
}

void Simulation::update_gravity() {
  const std::vector<int>& local = gravity_->local_patches();
  {
    ScopedTimer t(timers_, "gravity_deposit");
    const double background = poisson_->boundaries() == PoissonFFT::Boundaries::Isolated ? problem_->background_density() : 0.0;
    for (int p : local) {
      const FieldSet& u = root().data(p);
      FieldSet& w = gravity_->data(p);
      double* src = w.field(kPoissonSource);
      const double* rho = u.field(kDensity);
      for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
        src[w.layout().index(i, j, k)] = gas_gravity_ ? rho[u.layout().index(i, j, k)] - background : 0.0;
      });
    }
    if (particles_) deposit_plan_->deposit(*gravity_, kPoissonSource, *particles_, gravity::DepositMode::Add);
  }
  {
    ScopedTimer t(timers_, "gravity_poisson");
    // Periodic: the solver drops the k = 0 mode, i.e. the mean density (Jeans swindle).
    const double scale = 4.0 * M_PI * gravitational_constant_;
    std::vector<const FieldSet*> rhs;
    std::vector<FieldSet*> phi;
    for (int p : local) {
      FieldSet& w = gravity_->data(p);
      double* src = w.field(kPoissonSource);
      for_each_cell(w.interior(), [&](Index i, Index j, Index k) { src[w.layout().index(i, j, k)] *= scale; });
      rhs.push_back(&w);
      phi.push_back(&w);
    }
    poisson_->solve(rhs, kPoissonSource, phi, kPotential);
  }
  {
    ScopedTimer t(timers_, "gravity_accel");
    gravity_->fill_ghosts();
    const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
    const std::array<double, 3> dx{gravity_->dx(0), gravity_->dx(1), gravity_->dx(2)};
    const bool isolated = poisson_->boundaries() == PoissonFFT::Boundaries::Isolated;
    for (int p : local) {
      FieldSet& w = gravity_->data(p);
      if (isolated) extrapolate_domain_ghosts(w, kPotential, gravity_->domain(), active);
      compute_acceleration(w, kPotential, w, kAcceleration, dx, active, gradient_order_);
    }
    if (particles_) {
      gravity_->fill_ghosts();  // g in the ghost cells the interpolation kernel reaches
      gravity::interpolate_acceleration(*gravity_, kAcceleration, *particles_, particle_accel_, deposit_kernel_);
    }
  }
}

void Simulation::gravity_kick(double dt) {
  if (gas_gravity_) {
    ScopedTimer t(timers_, "gravity_source");
    for (int p : root().local_patches()) {
      FieldSet& u = root().data(p);
      const FieldSet& w = gravity_->data(p);
      const double* rho = u.field(kDensity);
      double* e = u.field(kEnergy);
      for (int d = 0; d < 3; ++d) {
        if (!geometry_.active(d)) continue;
        double* m = u.field(momentum(d));
        const double* g = w.field(kAcceleration + d);
        for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
          const Index n = u.layout().index(i, j, k);
          const double m_old = m[n];
          const double m_new = m_old + dt * rho[n] * g[w.layout().index(i, j, k)];
          m[n] = m_new;
          e[n] += 0.5 * (m_new * m_new - m_old * m_old) / rho[n];
        });
      }
    }
  }
  if (particles_) {
    ScopedTimer t(timers_, "particle_kick");
    particles_->kick(dt, particle_accel_, 1.0, 0.0);
  }
}

void Simulation::drift_particles(double dt) {
  if (!particles_) return;
  {
    ScopedTimer t(timers_, "particle_drift");
    particles_->drift(dt, 1.0);
  }
  ScopedTimer t(timers_, "particle_migrate");
  particles_->assign_to_hierarchy(*hierarchy_);
}

double Simulation::gravity_timestep() const {
  // Δt ≤ C_g sqrt(Δx / |g|) with the largest |g| the gas cells (when they feel gravity) and the
  // particles see; Δt ≤ C_p Δx / |v_d| for the particles.
  double g2 = 0.0;
  if (gas_gravity_)
    for (int p : gravity_->local_patches()) {
      const FieldSet& w = gravity_->data(p);
      for_each_cell(w.interior(), [&](Index i, Index j, Index k) {
        const Index n = w.layout().index(i, j, k);
        double s = 0.0;
        for (int d = 0; d < 3; ++d) s += w.field(kAcceleration + d)[n] * w.field(kAcceleration + d)[n];
        g2 = std::max(g2, s);
      });
    }
  if (particles_)
    for (std::size_t i = 0; i < particles_->size(); ++i) {
      double s = 0.0;
      for (int d = 0; d < 3; ++d) s += particle_accel_[static_cast<std::size_t>(d)][i] * particle_accel_[static_cast<std::size_t>(d)][i];
      g2 = std::max(g2, s);
    }
  g2 = comm_.max(g2);
  double h = std::numeric_limits<double>::infinity();
  for (int d = 0; d < 3; ++d)
    if (geometry_.active(d)) h = std::min(h, gravity_->dx(d));
  double dt = g2 > 0.0 ? gravity_courant_ * std::sqrt(h / std::sqrt(g2)) : std::numeric_limits<double>::infinity();
  if (particles_) dt = std::min(dt, particles_->timestep(root(), particle_courant_, 1.0));
  return dt;
}

void Simulation::restore_particles(const io::SnapshotData& data, const std::string& checkpoint) {
  if (!particles_) return;
  if (!data.has_particles) throw InputError(checkpoint + ": has no /particles (a run without particles?)");
  particles_->clear();
  if (comm_.root())
    for (std::size_t i = 0; i < data.particle_id.size(); ++i)
      particles_->add(data.particle_id[i], data.particle_mass[i],
                      {data.particle_position[3 * i], data.particle_position[3 * i + 1], data.particle_position[3 * i + 2]},
                      {data.particle_velocity[3 * i], data.particle_velocity[3 * i + 1], data.particle_velocity[3 * i + 2]});
  particles_->assign_to_hierarchy(*hierarchy_);
}

}  // namespace strata
