// A periodic cosmological box: the linear matter field of the Eisenstein & Hu (1998) power
// spectrum normalised to σ8, realised as a Gaussian random field on the root grid, and Zel'dovich
// (1970) displacements (optionally 2LPT) for the dark-matter particles and the gas velocities, the
// standard set-up of P3M/AMR cosmology runs (Efstathiou et al. 1985; ENZO).
//
// Code units (cosmology/units.hpp): domain [0,1)³, mean total matter density 1. The field is made
// on the N³ root grid (cosmology/initial_conditions.hpp) at a = cosmology.initial_redshift, sample
// j at the centre of root cell j.
//   particles.enabled and gravity.gas (gas + dark matter):
//     gas density (Ω_b/Ω_m)(1 + δ), velocity v(q) at the cell centre q, one dark-matter particle per
//     root cell at x = q + ψ(q) (wrapped into [0,1)), velocity v(q), mass (1 − Ω_b/Ω_m)/N³;
//   particles.enabled and gravity.gas = false (dark matter only): the particles carry all the
//     matter (mass 1/N³); the gas is a uniform passive background of density Ω_b/Ω_m (1e-3 when
//     Ω_b = 0), at rest;
//   particles.enabled = false (gas only): the gas carries all the matter, density 1 + δ.
// v = factor1 ψ1 + factor2 ψ2 (peculiar, code units). Particle ids are the global cell index
// i + N (j + N k) of q. The gas temperature is problem.cosmological_box.initial_temperature, or
// by default (−1) the adiabatic estimate after thermal decoupling at z_dec = 200,
//   T = T_cmb (1 + z_dec) ((1 + z)/(1 + z_dec))²,  T_cmb = 2.7255 K
// (≈ 548 K ((1+z)/201)²; ENZO's CosmologySimulation uses 550 K ((1+z)/201)²);
// p = (γ − 1) ρ e with e = units.internal_energy(T, γ, μ).
// The state is known on this rank's root cells only (after prepare): refined levels at start-up
// are prolonged.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "strata/cosmology/initial_conditions.hpp"
#include "strata/cosmology/transfer.hpp"
#include "strata/mesh/slab_transfer.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

constexpr double kTcmb = 2.7255;
constexpr double kZDecoupling = 200.0;

// Fields kept per local root patch.
enum : int { kDelta = 0, kDispX = 1, kVelX = 4, kNumFields = 7 };

const CosmologyContext& require_cosmology(const ProblemContext& c) {
  if (c.cosmology == nullptr)
    c.params.fail("cosmology.enabled", "the cosmological_box problem needs cosmology.enabled = true");
  return *c.cosmology;
}

class CosmologicalBox final : public Problem {
 public:
  explicit CosmologicalBox(const ProblemContext& c) : cosmo_(require_cosmology(c)) {
    const std::string p = "problem.cosmological_box.";
    if (c.geometry.dimensionality() != 3) c.params.fail("domain.root_dims", "cosmological_box is 3D only");
    for (int d = 0; d < 3; ++d) {
      const auto& face = c.geometry.boundary[static_cast<std::size_t>(d)];
      if (face[0] != Boundary::Periodic || face[1] != Boundary::Periodic)
        c.params.fail(std::string("domain.boundary.") + "xyz"[d], "cosmological_box needs periodic boundaries");
    }
    n_ = c.geometry.root_dims[0];
    if (c.geometry.root_dims[1] != n_ || c.geometry.root_dims[2] != n_)
      c.params.fail("domain.root_dims", "cosmological_box needs a cubic root grid (N x N x N)");
    seed_ = static_cast<std::uint64_t>(c.params.get_int(p + "seed"));
    sigma8_ = c.params.get_real(p + "sigma8");
    n_s_ = c.params.get_real(p + "spectral_index");
    wiggles_ = c.params.get_string(p + "transfer") == "eisenstein_hu";
    lpt_order_ = static_cast<int>(c.params.get_int(p + "lpt_order"));
    sphere_cut_ = c.params.get_bool(p + "sphere_cut");
    fixed_amplitude_ = c.params.get_bool(p + "fixed_amplitude");
    inverted_ = c.params.get_bool(p + "inverted_phases");
    particles_ = c.params.get_bool("particles.enabled");
    gas_gravitates_ = c.params.get_bool("gravity.gas");
    gamma_ = c.gamma;

    const double a = cosmo_.initial_scale_factor;
    const double z = 1.0 / a - 1.0;
    double t = c.params.get_real(p + "initial_temperature");
    if (t < 0.0) {
      const double r = (1.0 + z) / (1.0 + kZDecoupling);
      t = kTcmb * (1.0 + kZDecoupling) * r * r;
    } else if (t == 0.0) {
      c.params.fail(p + "initial_temperature", "must be > 0 (or negative for the adiabatic estimate)");
    }
    temperature_ = t;
    energy_ = cosmo_.units.internal_energy(t, gamma_, cosmo_.mean_molecular_weight);
    const double fb = cosmo_.model.omega_b() / cosmo_.model.omega_m();
    const double cells = double(n_) * double(n_) * double(n_);
    if (!particles_) {
      gas_fraction_ = 1.0;
      particle_mass_ = 0.0;
    } else if (gas_gravitates_) {
      gas_fraction_ = fb;
      particle_mass_ = (1.0 - fb) / cells;
    } else {
      gas_fraction_ = 0.0;  // passive background
      background_ = fb > 0.0 ? fb : 1e-3;
      particle_mass_ = 1.0 / cells;
    }
  }

  void prepare(const Level& root, const Comm& comm) override {
    if (root.index() != 0 || root.domain() != Box{{0, 0, 0}, {n_ - 1, n_ - 1, n_ - 1}})
      throw std::invalid_argument("cosmological_box::prepare: needs the root level");
    const cosmology::LinearPower power(cosmo_.model, n_s_, sigma8_,
                                       wiggles_ ? cosmology::TransferModel::full : cosmology::TransferModel::no_wiggle);
    cosmology::IcOptions o;
    o.n = n_;
    o.box_mpc_h = cosmo_.box_mpc_h;
    o.seed = seed_;
    o.scale_factor = cosmo_.initial_scale_factor;
    o.lpt_order = lpt_order_;
    o.sphere_cut = sphere_cut_;
    o.fixed_amplitude = fixed_amplitude_;
    o.inverted = inverted_;
    o.hubble0 = cosmo_.units.hubble0;
    const cosmology::IcField field = cosmology::gaussian_random_field(power, o, comm.raw());

    dx_ = root.dx(0);
    boxes_.clear();
    data_.clear();
    for (int p : root.local_patches()) {
      boxes_.push_back(root.box(p));
      data_.emplace_back(root.box(p), IntVect{0, 0, 0}, kNumFields);
    }
    Box slab;
    if (field.z_count > 0) slab = Box{{0, 0, field.z_start}, {n_ - 1, n_ - 1, field.z_start + field.z_count - 1}};
    // The transfer runs on the level's communicator: it must be the one the field was made on.
    int same = MPI_UNEQUAL;
    MPI_Comm_compare(comm.raw(), root.comm().raw(), &same);
    if (same != MPI_IDENT && same != MPI_CONGRUENT)
      throw std::invalid_argument("cosmological_box::prepare: comm is not the root level's communicator");
    SlabTransfer transfer(root, slab);
    std::vector<double> values(field.size());
    for (int f = 0; f < kNumFields; ++f) {
      for (std::size_t c = 0; c < values.size(); ++c) {
        if (f == kDelta)
          values[c] = field.delta[c];
        else if (f < kVelX)
          values[c] = field.displacement(f - kDispX, c);
        else
          values[c] = field.velocity(f - kVelX, c);
      }
      const SlabView view{values.data(), slab, n_, n_ * n_};
      std::vector<PatchArray> arrays;
      for (FieldSet& s : data_) arrays.push_back({&s.layout(), s.field(f)});
      transfer.to_patches(view, arrays);
    }
  }

  bool samples_refined_levels() const override { return false; }
  bool distributed_particles() const override { return true; }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    GasState s;
    if (gas_fraction_ == 0.0) {
      s.density = background_;
      s.pressure = (gamma_ - 1.0) * s.density * energy_;
      return s;
    }
    if (std::abs(dx[0] - dx_) > 1e-9 * dx_)
      throw std::logic_error("cosmological_box: state() asked for a cell that is not a root cell");
    IntVect cell;
    for (int d = 0; d < 3; ++d) cell[d] = static_cast<Index>(std::floor(centre[static_cast<std::size_t>(d)] / dx_));
    const std::size_t p = find(cell);
    const FieldSet& u = data_[p];
    s.density = gas_fraction_ * (1.0 + u(kDelta, cell[0], cell[1], cell[2]));
    for (int d = 0; d < 3; ++d) s.velocity[static_cast<std::size_t>(d)] = u(kVelX + d, cell[0], cell[1], cell[2]);
    s.pressure = (gamma_ - 1.0) * s.density * energy_;
    return s;
  }

  void local_particles(std::vector<ParticleInit>& out) const override {
    if (!particles_) return;
    for (std::size_t p = 0; p < boxes_.size(); ++p) {
      const FieldSet& u = data_[p];
      for_each_cell(boxes_[p], [&](Index i, Index j, Index k) {
        ParticleInit q;
        q.id = i + n_ * (j + n_ * k);
        q.mass = particle_mass_;
        const Index c[3] = {i, j, k};
        for (int d = 0; d < 3; ++d) {
          const auto e = static_cast<std::size_t>(d);
          double x = (double(c[d]) + 0.5) * dx_ + u(kDispX + d, i, j, k);
          x -= std::floor(x);
          if (x >= 1.0) x = 0.0;  // a tiny negative x rounds to 1
          q.position[e] = x;
          q.velocity[e] = u(kVelX + d, i, j, k);
        }
        out.push_back(q);
      });
    }
  }

 private:
  std::size_t find(const IntVect& cell) const {
    if (last_ < boxes_.size() && boxes_[last_].contains(cell)) return last_;
    for (std::size_t p = 0; p < boxes_.size(); ++p)
      if (boxes_[p].contains(cell)) {
        last_ = p;
        return p;
      }
    throw std::logic_error(
        "cosmological_box: state() asked for a cell outside this rank's root patches (or before prepare)");
  }

  CosmologyContext cosmo_;
  Index n_ = 0;
  std::uint64_t seed_ = 0;
  double sigma8_ = 0.8, n_s_ = 1.0;
  bool wiggles_ = true, sphere_cut_ = false, particles_ = true, gas_gravitates_ = true;
  bool fixed_amplitude_ = false, inverted_ = false;
  int lpt_order_ = 1;
  double gamma_ = 5.0 / 3.0, temperature_ = 0, energy_ = 0;
  double gas_fraction_ = 0, background_ = 0, particle_mass_ = 0;
  double dx_ = 1;
  std::vector<Box> boxes_;
  std::vector<FieldSet> data_;
  mutable std::size_t last_ = 0;
};

const RegisterProblem registration({
    "cosmological_box",
    "periodic LCDM box: Gaussian random field of the Eisenstein & Hu (1998) spectrum, Zel'dovich (1970) / 2LPT "
    "displacements for particles and gas (Efstathiou et al. 1985)",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "seed",
                 ParamType::Int,
                 ParamValue{std::int64_t{12345}},
                 "seed of the random field (each mode's amplitude hashed from seed and wavenumber)",
                 -1,
                 {},
                 check_at_least(0.0)});
      s.declare({p + "sigma8",
                 ParamType::Real,
                 ParamValue{0.8},
                 "rms linear density contrast in 8 Mpc/h spheres today",
                 -1,
                 {},
                 check_greater(0.0)});
      s.declare({p + "spectral_index", ParamType::Real, ParamValue{1.0}, "n_s: primordial P(k) ~ k^n_s", -1, {}, {}});
      s.declare({p + "transfer",
                 ParamType::String,
                 ParamValue{std::string("eisenstein_hu")},
                 "transfer function: eisenstein_hu (EH98 with baryon wiggles) or no_wiggle",
                 -1,
                 {"eisenstein_hu", "no_wiggle"},
                 {}});
      s.declare({p + "lpt_order",
                 ParamType::Int,
                 ParamValue{std::int64_t{2}},
                 "order of Lagrangian perturbation theory: 1 (Zel'dovich) or 2 (2LPT)",
                 -1,
                 {},
                 check_range(1.0, 2.0)});
      s.declare({p + "initial_temperature",
                 ParamType::Real,
                 ParamValue{-1.0},
                 "gas temperature at the start in K; -1: T_cmb (1+z_dec) ((1+z)/(1+z_dec))^2 with z_dec = 200",
                 -1,
                 {},
                 {}});
      s.declare({p + "sphere_cut",
                 ParamType::Bool,
                 ParamValue{false},
                 "also zero the modes with |k| >= k_Nyquist (default: only the Nyquist planes)",
                 -1,
                 {},
                 {}});
      s.declare({p + "fixed_amplitude",
                 ParamType::Bool,
                 ParamValue{false},
                 "every mode's amplitude at its expectation sqrt(P(k)/V), random phase only (Angulo & Pontzen 2016)",
                 -1,
                 {},
                 {}});
      s.declare({p + "inverted_phases",
                 ParamType::Bool,
                 ParamValue{false},
                 "flip every mode's phase by pi (delta -> -delta): the partner of a paired run",
                 -1,
                 {},
                 {}});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<CosmologicalBox>(c); },
});

}  // namespace
}  // namespace strata
