// Initial conditions from a GADGET snapshot or IC file (cosmology/gadget.hpp reads format 1, 2
// and HDF5), so that Strata starts from exactly the state a GADGET run starts from.
//
// Gas (type 0): every gas particle's mass m, momentum m v and thermal energy m u are deposited
// onto the root cells with the TSC (or CIC) kernel of the particle deposit (gravity/deposit.hpp),
// periodically wrapped; a cell's state is then ρ = Σm / V, v = Σmv / Σm, p = (γ−1) Σmu / V, so
// the grid's total mass, momentum and thermal energy equal the particles' to round-off, and the
// result does not depend on how the root level is tiled (each cell sums its particles in file
// order). u is the file's InternalEnergy, or that of problem.gadget_ic.temperature (K, with
// cosmology.mean_molecular_weight) when that is >= 0. On a grid finer than the gas particles,
// problem.gadget_ic.smoothing = h > 1 stretches the kernel to h cells (sampled at the cell centres
// and normalised per particle, so conservation stays exact; h ≈ the mean particle spacing in
// cells, like the SPH kernel's own smoothing). A root cell that still receives no gas mass is an
// error (the grid is finer than the gas particles can fill): no rule here invents that gas.
// Collisionless particles (types 1–5, merged: the dark matter) become Strata particles with
// their own masses. A file without gas gives a uniform gas background of density Ω_b/Ω_m at the
// temperature of `temperature` (100 K when −1), at rest; the particles keep the masses of the
// file (a DM-only IC whose particles carry all of Ω_m then has a mean total density 1 + Ω_b/Ω_m:
// the uniform part does not gravitate in a periodic box, but the mass budget is the file's).
//
// Units (cosmology/units.hpp): positions / BoxSize, peculiar velocity v = w sqrt(a) (GADGET's
// w = sqrt(a) dx/dt), masses in grams m UnitMass/h, energies u UnitVelocity², each over the
// Strata code unit. The file's header must agree with [cosmology] (omega_matter, omega_lambda,
// hubble, box_size, initial_redshift; and, when the file has gas, omega_baryon with its gas mass
// fraction) to 1e-4 relative (1e-3 for the mass fraction: float32 masses).
//
// Parallel set-up: prepare() reads the whole file on every rank (O(N) memory and time per rank,
// fine for the small boxes this is for; a distributed reader would read a 1/ranks slab each),
// keeps the collisionless particles with index % ranks == rank (the driver migrates them to
// their owners) and deposits all gas particles onto this rank's own root patches only.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <stdexcept>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/cosmology/gadget.hpp"
#include "strata/gravity/deposit.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;
using cosmology::GadgetHeader;
using cosmology::GadgetSnapshot;

// Relative paths are relative to the parameter file's directory.
std::string resolve(const std::string& file, const std::string& source) {
  fs::path p(file);
  if (p.is_absolute() || source.empty()) return p.lexically_normal().string();
  const fs::path dir = fs::path(source).parent_path();
  return (dir / p).lexically_normal().string();
}

std::string number(double v) { return log::format(std::setprecision(10), v); }

bool close(double a, double b, double rel) { return std::fabs(a - b) <= rel * std::max(std::fabs(a), std::fabs(b)); }

// Cells of one dimension of the widest deposit stencil (TSC stretched to smoothing 4: ±6 cells).
constexpr int kMaxStencil = 16;

class GadgetIC final : public Problem {
 public:
  explicit GadgetIC(const ProblemContext& c) : gamma_(c.gamma) {
    const Params& P = c.params;
    const std::string p = "problem.gadget_ic.";
    if (!c.cosmology) P.fail("cosmology.enabled", "gadget_ic starts a comoving run: set cosmology.enabled = true");
    if (c.geometry.dimensionality() != 3) P.fail("domain.root_dims", "gadget_ic needs a 3D domain");
    const char* axis[3] = {"x", "y", "z"};
    for (int d = 0; d < 3; ++d)
      if (!c.geometry.periodic(d))
        P.fail(std::string("domain.boundary.") + axis[d], "gadget_ic needs a periodic box");
    const std::string given = P.get_string(p + "file");
    if (given.empty()) P.fail(p + "file", "name the GADGET snapshot or IC file");
    file_ = resolve(given, P.source());
    kernel_ = P.get_string(p + "deposit") == "cic" ? gravity::DepositKernel::CIC : gravity::DepositKernel::TSC;
    temperature_ = P.get_real(p + "temperature");
    smoothing_ = P.get_real(p + "smoothing");
    units_ = c.cosmology->units;
    mu_ = c.cosmology->mean_molecular_weight;
    omega_m_ = P.get_real("cosmology.omega_matter");
    omega_b_ = P.get_real("cosmology.omega_baryon");
    baryon_where_ = P.where("cosmology.omega_baryon");

    header_ = cosmology::read_gadget_header(file_);
    const GadgetHeader& h = header_;
    auto check = [&](const std::string& key, double file_value, const std::string& what) {
      const double mine = P.get_real(key);
      if (!close(mine, file_value, 1e-4))
        P.fail(key, number(mine) + " differs from " + file_ + "'s " + what + " " + number(file_value));
    };
    check("cosmology.omega_matter", h.omega0, "Omega0");
    check("cosmology.omega_lambda", h.omega_lambda, "OmegaLambda");
    check("cosmology.hubble", h.hubble_param, "HubbleParam");
    check("cosmology.box_size", cosmology::box_size_mpc_h(h), "BoxSize (Mpc/h)");
    if (h.omega_baryon >= 0.0) check("cosmology.omega_baryon", h.omega_baryon, "OmegaBaryon");
    // The redshift through 1 + z (= 1/a): relative agreement also when z is near 0.
    const double zi = P.get_real("cosmology.initial_redshift");
    if (!close(1.0 + zi, 1.0 + h.redshift, 1e-4))
      P.fail("cosmology.initial_redshift", number(zi) + " differs from " + file_ + "'s Redshift " + number(h.redshift));
    if (h.count[0] > 0 && temperature_ < 0.0 && h.entropy_instead_of_u)
      P.fail(p + "temperature", file_ + " holds entropies, not internal energies (flag_entropy_instead_u): give a temperature");
    has_gas_ = h.count[0] > 0;
  }

  void prepare(const Level& root, const Comm& comm) override {
    GadgetSnapshot s = cosmology::read_gadget(file_);
    cosmology::to_code_units(s, units_);
    double gas_mass = 0, other_mass = 0;
    for (double m : s.gas.mass) gas_mass += m;
    for (double m : s.collisionless.mass) other_mass += m;
    log::info(log::format("gadget_ic: ", file_, " (", cosmology::to_string(s.header.format), "): ", s.gas.size(),
                          " gas and ", s.collisionless.size(), " collisionless particles at z = ", s.header.redshift,
                          ", total mass ", std::setprecision(8), gas_mass + other_mass, " (code units; gas ",
                          gas_mass, ")"));
    if (has_gas_) {
      const double fraction = gas_mass / (gas_mass + other_mass);
      if (!close(fraction, omega_b_ / omega_m_, 1e-3))
        throw InputError(baryon_where_ + ": cosmology.omega_baryon: omega_baryon/omega_matter = " +
                         number(omega_b_ / omega_m_) + " but the gas of " + file_ + " is a mass fraction " + number(fraction));
      if (temperature_ < 0.0 && s.gas.internal_energy.size() != s.gas.size())
        throw InputError(file_ + ": " + std::to_string(s.gas.size()) +
                         " gas particles but no internal energies (U / InternalEnergy): set problem.gadget_ic.temperature");
    }
    const std::size_t ranks = static_cast<std::size_t>(comm.size()), rank = static_cast<std::size_t>(comm.rank());
    share_.clear();
    for (std::size_t i = rank; i < s.collisionless.size(); i += ranks) share_.push_back(particle(s, i));

    root_dx_ = {root.dx(0), root.dx(1), root.dx(2)};
    lo_ = root.geometry().lo;
    domain_ = root.domain();
    patches_.clear();
    for (int p : root.local_patches()) patches_.push_back(Deposit(root.box(p)));
    if (!has_gas_) return;
    const double u_fixed = temperature_ >= 0.0 ? units_.internal_energy(temperature_, gamma_, mu_) : 0.0;
    std::vector<double> u = temperature_ >= 0.0 ? std::vector<double>(s.gas.size(), u_fixed) : s.gas.internal_energy;
    deposit_gas(s.gas.position, s.gas.velocity, s.gas.mass, u);

    std::int64_t empty = 0, cells = 0;
    for (const Deposit& d : patches_)
      for (double m : d.mass) {
        empty += m > 0.0 ? 0 : 1;
        ++cells;
      }
    empty = comm.sum(empty);
    cells = comm.sum(cells);
    if (empty > 0)
      throw InputError(file_ + ": " + std::to_string(empty) + " of " + std::to_string(cells) +
                       " root cells receive no gas mass: the grid is finer than the gas particles can fill (use a "
                       "coarser root grid or a wider problem.gadget_ic.smoothing" +
                       (kernel_ == gravity::DepositKernel::CIC ? std::string(", or deposit = \"tsc\")") : ")"));
  }

  // Deposits gas particles (code units; positions in [0, 1)) onto this rank's root patches.
  void deposit_gas(const std::vector<double>& x, const std::vector<double>& v, const std::vector<double>& m,
                   const std::vector<double>& u) {
    const std::size_t n = m.size();
    for (std::size_t q = 0; q < n; ++q) {
      Stencil k[3];
      for (int d = 0; d < 3; ++d)
        k[d] = stencil((x[3 * q + std::size_t(d)] - lo_[std::size_t(d)]) / root_dx_[std::size_t(d)], domain_.length(d));
      const double mq = m[q], ex = mq * u[q];
      const double px = mq * v[3 * q], py = mq * v[3 * q + 1], pz = mq * v[3 * q + 2];
      for (Deposit& dep : patches_) {
        const Box& b = dep.box;
        for (int c2 = 0; c2 < k[2].count; ++c2) {
          const Index kk = k[2].cell[c2];
          if (kk < b.lo[2] || kk > b.hi[2]) continue;
          for (int c1 = 0; c1 < k[1].count; ++c1) {
            const Index jj = k[1].cell[c1];
            if (jj < b.lo[1] || jj > b.hi[1]) continue;
            const double w21 = k[2].w[c2] * k[1].w[c1];
            for (int c0 = 0; c0 < k[0].count; ++c0) {
              const Index ii = k[0].cell[c0];
              if (ii < b.lo[0] || ii > b.hi[0]) continue;
              const double w = w21 * k[0].w[c0];
              const std::size_t at = dep.index(ii, jj, kk);
              dep.mass[at] += w * mq;
              dep.px[at] += w * px;
              dep.py[at] += w * py;
              dep.pz[at] += w * pz;
              dep.eint[at] += w * ex;
            }
          }
        }
      }
    }
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>&) const override {
    GasState g;
    if (!has_gas_) {
      g.density = omega_b_ / omega_m_;
      const double t = temperature_ >= 0.0 ? temperature_ : 100.0;
      g.pressure = (gamma_ - 1.0) * g.density * units_.internal_energy(t, gamma_, mu_);
      return g;
    }
    // The root cell containing the centre (a finer cell gets its root cell's state).
    IntVect c;
    for (int d = 0; d < 3; ++d)
      c[d] = std::clamp<Index>(Index(std::floor((centre[std::size_t(d)] - lo_[std::size_t(d)]) / root_dx_[std::size_t(d)])),
                               0, domain_.length(d) - 1);
    for (const Deposit& dep : patches_) {
      if (!dep.box.contains(c)) continue;
      const std::size_t at = dep.index(c[0], c[1], c[2]);
      const double volume = root_dx_[0] * root_dx_[1] * root_dx_[2];
      const double mass = dep.mass[at];
      g.density = mass / volume;
      g.velocity = {dep.px[at] / mass, dep.py[at] / mass, dep.pz[at] / mass};
      g.pressure = (gamma_ - 1.0) * dep.eint[at] / volume;
      return g;
    }
    throw std::logic_error("gadget_ic: state() asked for a cell outside this rank's root patches (prepare() first)");
  }

  bool samples_refined_levels() const override { return false; }
  bool distributed_particles() const override { return true; }
  void local_particles(std::vector<ParticleInit>& out) const override {
    out.insert(out.end(), share_.begin(), share_.end());
  }
  // The non-distributed path: every collisionless particle, the same on every rank.
  void particles(std::vector<ParticleInit>& out) const override {
    GadgetSnapshot s = cosmology::read_gadget(file_);
    cosmology::to_code_units(s, units_);
    for (std::size_t i = 0; i < s.collisionless.size(); ++i) out.push_back(particle(s, i));
  }

 private:
  struct Deposit {
    Box box;
    std::vector<double> mass, px, py, pz, eint;
    explicit Deposit(const Box& b) : box(b) {
      const std::size_t n = static_cast<std::size_t>(b.cells());
      for (auto* f : {&mass, &px, &py, &pz, &eint}) f->assign(n, 0.0);
    }
    std::size_t index(Index i, Index j, Index k) const {
      return static_cast<std::size_t>((i - box.lo[0]) + box.length(0) * ((j - box.lo[1]) + box.length(1) * (k - box.lo[2])));
    }
  };

  // One dimension of the deposit kernel at cell coordinate s (cells from the domain's lo) on a
  // periodic axis of `cells` cells: the cells (wrapped) and their weights, which sum to 1.
  // smoothing 1: exactly the particle deposit's TSC/CIC (gravity/deposit.hpp). smoothing h > 1:
  // the same kernel shape stretched to h cells (support ±1.5h for TSC, ±h for CIC) sampled at the
  // cell centres, W((c − s)/h), and normalised to sum 1 (so conservation stays exact).
  struct Stencil {
    int count = 0;
    Index cell[kMaxStencil];
    double w[kMaxStencil];
  };
  Stencil stencil(double s, Index cells) const {
    Stencil out;
    auto wrap = [cells](Index i) { return ((i % cells) + cells) % cells; };
    if (smoothing_ == 1.0) {
      const Index c = std::clamp<Index>(Index(std::floor(s)), 0, cells - 1);
      const gravity::KernelWeights1D k = gravity::kernel_weights(kernel_, s, c);
      out.count = k.count;
      for (int a = 0; a < k.count; ++a) {
        out.cell[a] = wrap(k.first + a);
        out.w[a] = k.w[a];
      }
      return out;
    }
    const bool tsc = kernel_ == gravity::DepositKernel::TSC;
    const double reach = (tsc ? 1.5 : 1.0) * smoothing_;
    const Index first = Index(std::floor(s - reach - 0.5)), last = Index(std::floor(s + reach - 0.5)) + 1;
    double sum = 0.0;
    for (Index j = first; j <= last && out.count < kMaxStencil; ++j) {
      const double d = std::fabs(double(j) + 0.5 - s) / smoothing_;
      const double w = tsc ? (d < 0.5 ? 0.75 - d * d : d < 1.5 ? 0.5 * (1.5 - d) * (1.5 - d) : 0.0)
                           : std::max(0.0, 1.0 - d);
      if (w <= 0.0) continue;
      out.cell[out.count] = wrap(j);
      out.w[out.count++] = w;
      sum += w;
    }
    for (int a = 0; a < out.count; ++a) out.w[a] /= sum;
    return out;
  }

  static ParticleInit particle(const GadgetSnapshot& s, std::size_t i) {
    ParticleInit q;
    q.id = s.collisionless.id[i];
    q.mass = s.collisionless.mass[i];
    for (std::size_t d = 0; d < 3; ++d) {
      q.position[d] = s.collisionless.position[3 * i + d];
      q.velocity[d] = s.collisionless.velocity[3 * i + d];
    }
    return q;
  }

  double gamma_;
  std::string file_;
  gravity::DepositKernel kernel_ = gravity::DepositKernel::TSC;
  double temperature_ = -1;
  double smoothing_ = 1.0;
  cosmology::CodeUnits units_;
  double mu_ = 0.6, omega_m_ = 0.3, omega_b_ = 0.04;
  std::string baryon_where_;
  GadgetHeader header_;
  bool has_gas_ = false;

  std::array<double, 3> root_dx_{1, 1, 1}, lo_{0, 0, 0};
  Box domain_;
  std::vector<Deposit> patches_;
  std::vector<ParticleInit> share_;
};

const RegisterProblem registration({
    "gadget_ic",
    "a cosmological box from a GADGET snapshot / IC file (format 1, 2 or HDF5): gas deposited with TSC or CIC, collisionless "
    "particles as dark matter",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "file", ParamType::String, ParamValue{std::string()},
                 "the GADGET file (a multi-file set as name or name.0); relative to the parameter file's directory", -1,
                 {}, {}});
      s.declare({p + "deposit", ParamType::String, ParamValue{std::string("tsc")},
                 "kernel that puts the gas particles' mass, momentum and energy on the root grid", -1, {"tsc", "cic"},
                 {}});
      s.declare({p + "smoothing", ParamType::Real, ParamValue{1.0},
                 "width of the gas deposit kernel in root cells (1: plain TSC/CIC; on a grid finer than the gas "
                 "particles, about their mean spacing in cells, e.g. 2 for 32^3 particles on 64^3 cells)", -1, {},
                 check_range(1.0, 4.0)});
      s.declare({p + "temperature", ParamType::Real, ParamValue{-1.0},
                 "gas temperature in K (with cosmology.mean_molecular_weight); -1: the file's InternalEnergy (100 K "
                 "for a file without gas)", -1, {},
                 [](const ParamValue& v) -> std::string {
                   const double t = std::holds_alternative<double>(v) ? std::get<double>(v) : double(std::get<std::int64_t>(v));
                   return (t == -1.0 || t >= 0.0) ? "" : "must be -1 (from the file) or >= 0";
                 }});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<GadgetIC>(c); },
});

}  // namespace
}  // namespace strata
