// The declared parameters of the core sections (DESIGN.md §4) and the checks that involve
// several keys; generators add their own keys under [problem.<name>].
#include <algorithm>
#include <cmath>

#include "strata/core/error.hpp"
#include "strata/driver/simulation.hpp"

namespace strata {

namespace {
const std::vector<std::string> kBoundaries = {"periodic", "outflow", "reflecting", "inflow"};

ParamSpec spec(std::string key, ParamType type, std::optional<ParamValue> value, std::string doc, int length = -1,
               std::vector<std::string> choices = {}, ParamCheck check = {}) {
  return {std::move(key), type, std::move(value), std::move(doc), length, std::move(choices), std::move(check)};
}
}  // namespace

ParamSchema build_schema() {
  using T = ParamType;
  using V = ParamValue;
  ParamSchema s;
  s.declare(spec("problem.name", T::String, std::nullopt, "the problem generator (see `strata problems`)"));

  s.declare(spec("domain.lo", T::RealList, V{std::vector<double>{0, 0, 0}}, "lower corner of the domain", 3));
  s.declare(spec("domain.hi", T::RealList, V{std::vector<double>{1, 1, 1}}, "upper corner of the domain", 3));
  s.declare(spec("domain.root_dims", T::IntList, std::nullopt,
                 "root-grid cells per dimension (1 in unused dimensions)", 3, {}, check_at_least(1)));
  for (const char* d : {"x", "y", "z"})
    s.declare(spec(std::string("domain.boundary.") + d, T::StringList,
                   V{std::vector<std::string>{"periodic", "periodic"}},
                   std::string("boundary conditions at the low and high ") + d + " faces", 2, kBoundaries));

  s.declare(spec("mesh.max_patch_size", T::Int, V{std::int64_t{64}}, "largest patch side, in cells", -1, {},
                 check_at_least(1)));
  s.declare(spec("mesh.blocking_factor", T::Int, V{std::int64_t{4}},
                 "patch sides are multiples of this (cells); root_dims must be too", -1, {}, check_at_least(1)));

  s.declare(spec("time.stop_time", T::Real, V{1.0}, "stop when the time reaches this (code units)", -1, {},
                 check_at_least(0.0)));
  s.declare(spec("time.max_cycles", T::Int, V{std::int64_t{1000000000}}, "stop after this many root steps", -1, {},
                 check_at_least(0)));
  s.declare(spec("time.cfl", T::Real, V{0.8}, "Courant number of the hydro time step", -1, {},
                 [](const ParamValue& v) -> std::string {
                   const double c = std::holds_alternative<double>(v) ? std::get<double>(v) : double(std::get<std::int64_t>(v));
                   return (c > 0.0 && c <= 1.0) ? "" : "must be in (0, 1]";
                 }));

  s.declare(spec("hydro.enabled", T::Bool, V{true},
                 "evolve the gas (false: particles only — no gas fields, sweeps, ghost fill, flux registers or gas "
                 "time-step limit; needs particles, gravity.gas = false, a uniform grid and no other hydro key nor time.cfl)"));
  s.declare(spec("hydro.gamma", T::Real, V{5.0 / 3.0}, "adiabatic index of the ideal gas", -1, {}, check_greater(1.0)));
  s.declare(spec("hydro.reconstruction", T::String, V{std::string("ppm")}, "spatial reconstruction (PPM: Colella & Woodward 1984)", -1,
                 {"pcm", "plm", "ppm"}));
  s.declare(spec("hydro.limiter", T::String, V{std::string("mc")}, "slope limiter of PLM (PPM always uses mc)", -1,
                 {"minmod", "van_leer", "mc"}));
  s.declare(spec("hydro.characteristic", T::Bool, V{true},
                 "PLM: limit and trace in characteristic variables (false: primitive MUSCL-Hancock)"));
  s.declare(spec("hydro.ppm_flattening", T::Bool, V{true},
                 "PPM: flatten toward first order near strong shocks (CW84); ENZO leaves it off for cosmology"));
  s.declare(spec("hydro.ppm_flattening_omega2", T::Real, V{2.0},
                 "PPM: slope of the flattening coefficient f = min(1, w2 (r - 0.75)) in the pressure-jump ratio r; "
                 "2 flattens a captured shock at most to f = 0.5, CW84's 10 fully (point-deposited blasts)",
                 -1, {}, check_greater(0.0)));
  s.declare(spec("hydro.ppm_steepening", T::Bool, V{true},
                 "PPM: steepen the density profile at contact discontinuities (CW84 eqs. 1.14-1.17); ENZO's "
                 "PPMSteepeningParameter, 0 in its cosmology runs"));
  s.declare(spec("hydro.riemann", T::String, V{std::string("hllc")},
                 "Riemann solver (two_shock: ENZO's, with HLLC's flux where its two shock curves have no root)", -1,
                 {"hll", "hllc", "exact", "two_shock"}));

  s.declare(spec("hydro.dual_energy", T::Bool, V{false},
                 "evolve ρe beside E and take the pressure from it where E is dominated by kinetic energy"));
  s.declare(spec("hydro.dual_energy_eta", T::Real, V{1e-3},
                 "dual energy: use ρe where (E − ρv²/2) < η E (Bryan et al. 1995)", -1, {}, check_range(0.0, 1.0)));
  s.declare(spec("hydro.dual_energy_eta2", T::Real, V{0.0},
                 "dual energy: reset ρe from E only where ρe_from_E >= η2 × the largest E of the cell and its neighbours "
                 "(Bryan et al. 1995, ENZO: 0.1, as the cosmology problems use; 0: off)", -1, {}, check_range(0.0, 1.0)));
  s.declare(spec("hydro.internal_energy_budget", T::Bool, V{false},
                 "dual energy: tally every change of ρe that no face flux explains (the p dV source, the resets from "
                 "E, floors, refused corrections) over the composite grid, and report ρe's budget at the end of the run"));
  s.declare(spec("hydro.density_floor", T::Real, V{0.0}, "smallest density allowed (0: off); every use is counted",
                 -1, {}, check_at_least(0.0)));
  s.declare(spec("hydro.pressure_floor", T::Real, V{0.0}, "smallest pressure allowed (0: off); every use is counted",
                 -1, {}, check_at_least(0.0)));

  s.declare(spec("amr.max_level", T::Int, V{std::int64_t{0}}, "finest refinement level (0: a uniform grid, no flagging or regridding)",
                 -1, {}, check_range(0.0, 12.0)));
  s.declare(spec("amr.refinement_ratio", T::Int, V{std::int64_t{2}}, "refinement ratio between consecutive levels (2 or 4)",
                 -1, {}, [](const ParamValue& v) -> std::string {
                   const std::int64_t r = std::get<std::int64_t>(v);
                   return (r == 2 || r == 4) ? "" : "must be 2 or 4";
                 }));
  s.declare(spec("amr.regrid_interval", T::Int, V{std::int64_t{4}},
                 "rebuild the finer levels every this many steps of a level", -1, {}, check_at_least(1)));
  s.declare(spec("amr.flag_buffer", T::Int, V{std::int64_t{2}},
                 "flags are grown by this many cells of the flagged level before clustering", -1, {}, check_at_least(0)));
  s.declare(spec("amr.efficiency", T::Real, V{0.7},
                 "Berger-Rigoutsos: accept a patch once this fraction of its cells is flagged", -1, {}, check_range(0.05, 1.0)));
  s.declare(spec("amr.criteria.slope.fields", T::StringList, V{std::vector<std::string>{"density"}},
                 "fields whose relative slope flags cells", -1, {"density", "pressure"}));
  s.declare(spec("amr.criteria.slope.threshold", T::RealList, V{std::vector<double>{}},
                 "relative slope 0.5|q(i+1)-q(i-1)|/|q(i)| above which a cell is flagged, per level (last repeats; empty: off)",
                 -1, {}, check_greater(0.0)));
  s.declare(spec("amr.criteria.shock.threshold", T::RealList, V{std::vector<double>{}},
                 "pressure jump |p(i+1)-p(i-1)|/min(p(i+-1)) with converging flow above which a cell is flagged, per level "
                 "(empty: off)", -1, {}, check_greater(0.0)));
  s.declare(spec("amr.criteria.overdensity.gas", T::RealList, V{std::vector<double>{}},
                 "flag when the gas mass of a cell exceeds this times the mean density times the root cell volume "
                 "(times ratio^(level*exponent)), per level (empty: off)", -1, {}, check_greater(0.0)));
  s.declare(spec("amr.criteria.overdensity.particles", T::RealList, V{std::vector<double>{}},
                 "flag when the particle mass of a cell (CIC deposit) exceeds this times the mean particle density "
                 "times the root cell volume (times ratio^(level*exponent)), per level (empty: off; needs particles)",
                 -1, {}, check_greater(0.0)));
  s.declare(spec("amr.criteria.overdensity.exponent", T::Real, V{0.0},
                 "level exponent of the mass threshold (ENZO's MinimumMassForRefinementLevelExponent; < 0: super-Lagrangian)"));
  s.declare(spec("amr.criteria.jeans.cells", T::RealList, V{std::vector<double>{}},
                 "flag when the Jeans length spans fewer than this many cells, per level (empty: off)", -1, {},
                 check_greater(0.0)));
  s.declare(spec("amr.criteria.region.boxes", T::RealList, V{std::vector<double>{}},
                 "static refinement: 6 numbers per level (lo x y z, hi x y z); level l flags the cells inside its box",
                 -1, {}, {}));
  s.declare(spec("gravity.gravitational_constant", T::Real, V{1.0}, "Newton's constant in code units", -1, {},
                 check_greater(0.0)));
  s.declare(spec("gravity.enabled", T::Bool, V{false},
                 "self-gravity: solve Poisson's equation for gas + particles every root step (FFT on the root grid)"));
  s.declare(spec("gravity.boundary", T::String, V{std::string("periodic")},
                 "potential boundary: periodic (mean density removed; needs periodic domain faces) or isolated "
                 "(zero padding, Hockney & Eastwood 1988; needs non-periodic faces and cubic cells)", -1,
                 {"periodic", "isolated"}));
  s.declare(spec("gravity.green_function", T::String, V{std::string("discrete")},
                 "periodic root solve: discrete (inverse of the finite-difference Laplacian, the operator of the "
                 "multigrid levels), continuous (-1/k^2, nothing divided out, ENZO's root choice; with gas and "
                 "refined levels the root's operator then differs from the multigrid levels' 7-point one, as in "
                 "ENZO) or deconvolved (-1/k^2 divided by the particle kernel's window squared, the "
                 "particle-mesh choice; particles only: gravity.gas = false, uniform grid)", -1,
                 {"discrete", "continuous", "deconvolved"}));
  s.declare(spec("gravity.gradient_order", T::Int, V{std::int64_t{2}},
                 "order of the finite-difference acceleration g = -grad(phi) (2 or 4)", -1, {},
                 [](const ParamValue& v) -> std::string {
                   const std::int64_t r = std::get<std::int64_t>(v);
                   return (r == 2 || r == 4) ? "" : "must be 2 or 4";
                 }));
  s.declare(spec("gravity.courant", T::Real, V{0.3}, "gravity time step: dt <= courant * sqrt(dx / max|g|)", -1, {},
                 check_range(1e-6, 10.0)));
  s.declare(spec("gravity.multigrid_tolerance", T::Real, V{1e-10},
                 "refined levels: stop the multigrid solve at this relative residual |b - A phi| / |b|", -1, {},
                 check_range(1e-14, 1e-2)));
  s.declare(spec("gravity.multigrid_guess", T::String, V{std::string("previous")},
                 "refined levels: the solve's first guess, the level's last potential (a rebuilt level's from the old "
                 "level and its parent), that potential extrapolated in time with its rate over the level's last step, "
                 "or zero (a cold start)", -1, {"previous", "extrapolated", "zero"}));
  s.declare(spec("gravity.energy_source", T::String, V{std::string("kinetic")},
                 "gas energy source of gravity: kinetic (E changes by the kick's kinetic energy change, rho v.g at "
                 "cell centres) or mass_flux (-F.grad(phi) at the faces with the hydro mass fluxes F and phi averaged "
                 "over the step: K + U + W conserved to round-off on the root level; on refined levels the coarse-fine "
                 "faces take the refluxed fine fluxes, so the gas energy changes by -sum(phi dm) over the leaf cells)",
                 -1, {"kinetic", "mass_flux"}));
  s.declare(spec("gravity.gas", T::Bool, V{true},
                 "the gas gravitates and feels gravity (false: only particles do; the gas is a passive background)"));
  s.declare(spec("particles.enabled", T::Bool, V{false},
                 "collisionless particles (kick-drift-kick leapfrog in the gravitational field; needs gravity.enabled)"));
  s.declare(spec("particles.deposit", T::String, V{std::string("tsc")},
                 "mass assignment and force interpolation kernel (one kernel both ways: no self-force)", -1,
                 {"tsc", "cic"}));
  s.declare(spec("particles.courant", T::Real, V{0.5}, "particle time step: dt <= courant * dx / max|v_d|", -1, {},
                 check_range(1e-6, 1.0)));
  s.declare(spec("particles.timestep", T::String, V{std::string("root")},
                 "the particle limits of a level's step (each level's particles take that level's steps): "
                 "\"root\" - its own and every finer level's particles, each on its own mesh (a particle-limited "
                 "hierarchy steps as one); \"levels\" - its own particles and its finer levels' on its own mesh "
                 "(finer levels sub-cycle; see docs/gravity.md)",
                 -1, {"root", "levels"}));

  s.declare(spec("cosmology.enabled", T::Bool, V{false},
                 "comoving evolution in an expanding background (DESIGN.md §1): code units from the box, a(t) from "
                 "the Friedmann equation, expansion terms in hydro, particles and gravity"));
  s.declare(spec("cosmology.omega_matter", T::Real, V{0.3}, "matter density today over the critical density", -1, {},
                 check_greater(0.0)));
  s.declare(spec("cosmology.omega_lambda", T::Real, V{0.7}, "cosmological-constant density today over the critical density",
                 -1, {}, check_at_least(0.0)));
  s.declare(spec("cosmology.omega_baryon", T::Real, V{0.04}, "baryon density today over the critical density (<= omega_matter)",
                 -1, {}, check_at_least(0.0)));
  s.declare(spec("cosmology.hubble", T::Real, V{0.7}, "h: the Hubble constant today in units of 100 km/s/Mpc", -1, {},
                 check_greater(0.0)));
  s.declare(spec("cosmology.box_size", T::Real, V{1.0}, "comoving side of the box (the domain) in Mpc/h", -1, {},
                 check_greater(0.0)));
  s.declare(spec("cosmology.initial_redshift", T::Real, V{50.0}, "redshift at the start of the run", -1, {},
                 check_at_least(0.0)));
  s.declare(spec("cosmology.max_expansion", T::Real, V{0.01}, "time step: the scale factor grows by at most this fraction",
                 -1, {}, check_range(1e-6, 0.5)));
  s.declare(spec("cosmology.mean_molecular_weight", T::Real, V{0.6},
                 "mean molecular weight mu of the gas (temperatures: T = (gamma-1) mu m_H e / k_B)", -1, {},
                 check_greater(0.0)));
  s.declare(spec("time.stop_redshift", T::Real, V{0.0},
                 "cosmology: stop at this redshift (0: today; time.stop_time is not used then)", -1, {},
                 check_at_least(0.0)));
  s.declare(spec("output.redshifts", T::RealList, V{std::vector<double>{}},
                 "cosmology: write a snapshot at each of these redshifts", -1, {}, check_at_least(0.0)));
  s.declare(spec("output.dir", T::String, V{std::string("output")}, "directory for snapshots"));
  s.declare(spec("output.times", T::RealList, V{std::vector<double>{}}, "write a snapshot at each of these times", -1,
                 {}, check_at_least(0.0)));
  s.declare(spec("output.interval", T::Int, V{std::int64_t{0}}, "write a snapshot every this many cycles (0: off)", -1,
                 {}, check_at_least(0)));
  s.declare(spec("output.checkpoint_interval", T::Int, V{std::int64_t{0}},
                 "write a checkpoint every this many cycles (0: off)", -1, {}, check_at_least(0)));
  s.declare(spec("output.checkpoint_minutes", T::Real, V{0.0},
                 "write a checkpoint every this many wall-clock minutes (0: off)", -1, {}, check_at_least(0.0)));
  s.declare(spec("output.keep_checkpoints", T::Int, V{std::int64_t{2}}, "how many of the newest checkpoints to keep",
                 -1, {}, check_at_least(1)));
  s.declare(spec("output.progress_interval", T::Int, V{std::int64_t{1}},
                 "print a progress line every this many cycles (0: none)", -1, {}, check_at_least(0)));

  s.declare(spec("units.length_cm", T::Real, V{1.0}, "one code length unit in cm", -1, {}, check_greater(0.0)));
  s.declare(spec("units.mass_g", T::Real, V{1.0}, "one code mass unit in g", -1, {}, check_greater(0.0)));
  s.declare(spec("units.time_s", T::Real, V{1.0}, "one code time unit in s", -1, {}, check_greater(0.0)));

  for (const ProblemInfo& p : ProblemRegistry::instance().all()) p.declare(s, "problem." + p.name + ".");
  return s;
}

Params load_parameters(const std::string& path, const std::vector<std::string>& overrides) {
  static const ParamSchema schema = build_schema();
  Params params = Params::load(path, schema, overrides);

  const std::string name = params.get_string("problem.name");
  const ProblemInfo* info = ProblemRegistry::instance().find(name);
  if (!info) {
    std::string known;
    for (const std::string& n : ProblemRegistry::instance().names()) known += (known.empty() ? "" : ", ") + n;
    params.fail("problem.name", "unknown problem \"" + name + "\" (known: " + known + ")");
  }
  // Keys of a generator other than the chosen one are a mistake, not something to ignore.
  const std::string own = "problem." + name + ".";
  for (const std::string& key : params.given_keys())
    if (key.rfind("problem.", 0) == 0 && key != "problem.name" && key.rfind(own, 0) != 0)
      params.fail(key, "belongs to another generator (problem.name = \"" + name + "\")");

  const auto lo = params.get_real_list("domain.lo");
  const auto hi = params.get_real_list("domain.hi");
  const auto dims = params.get_int_list("domain.root_dims");
  const std::int64_t blocking = params.get_int("mesh.blocking_factor");
  const char* axis[3] = {"x", "y", "z"};
  for (std::size_t d = 0; d < 3; ++d) {
    if (!(hi[d] > lo[d]) || !std::isfinite(hi[d] - lo[d]))
      params.fail("domain.hi", std::string("the domain has zero or negative width along ") + axis[d]);
    if (dims[d] > 1 && dims[d] % std::min<std::int64_t>(blocking, dims[d]) != 0)
      params.fail("domain.root_dims", std::string("root_dims along ") + axis[d] + " (" + std::to_string(dims[d]) +
                                          ") is not a multiple of mesh.blocking_factor (" + std::to_string(blocking) + ")");
    const std::string bkey = std::string("domain.boundary.") + axis[d];
    const auto b = params.get_string_list(bkey);
    if ((b[0] == "periodic") != (b[1] == "periodic"))
      params.fail(bkey, "periodic must be set on both faces or neither");
  }
  const auto regions = params.get_real_list("amr.criteria.region.boxes");
  if (regions.size() % 6 != 0)
    params.fail("amr.criteria.region.boxes", "needs 6 numbers per level (lo x y z, hi x y z), has " +
                                                 std::to_string(regions.size()));
  for (std::size_t r = 0; r + 5 < regions.size(); r += 6)
    for (std::size_t d = 0; d < 3; ++d)
      if (!(regions[r + 3 + d] > regions[r + d]))
        params.fail("amr.criteria.region.boxes", "box " + std::to_string(r / 6) + " has hi <= lo along " + axis[d]);
  if (params.get_int("amr.max_level") > 0) {
    const std::int64_t ratio = params.get_int("amr.refinement_ratio");
    if (params.get_int("mesh.max_patch_size") < 2 * ratio)
      params.fail("mesh.max_patch_size", "must be at least twice amr.refinement_ratio with AMR on");
  }
  if (params.get_int("mesh.max_patch_size") < blocking)
    params.fail("mesh.max_patch_size", "must be at least mesh.blocking_factor");

  // Gravity and particles: the potential's boundary must match the domain's faces.
  if (params.get_bool("particles.enabled") && !params.get_bool("gravity.enabled"))
    params.fail("particles.enabled", "particles move only in a gravitational field: set gravity.enabled = true");
  if (params.get_bool("gravity.enabled")) {
    const std::string gb = params.get_string("gravity.boundary");
    for (std::size_t d = 0; d < 3; ++d) {
      if (dims[d] <= 1) continue;
      const std::string bkey = std::string("domain.boundary.") + axis[d];
      const bool periodic = params.get_string_list(bkey)[0] == "periodic";
      if (gb == "periodic" && !periodic)
        params.fail("gravity.boundary", std::string("periodic gravity needs periodic domain faces; ") + bkey +
                                            " is not periodic (use gravity.boundary = \"isolated\")");
      if (gb == "isolated" && periodic)
        params.fail("gravity.boundary", std::string("isolated gravity needs non-periodic domain faces; ") + bkey +
                                            " is periodic (use gravity.boundary = \"periodic\")");
    }
    if (gb == "isolated") {
      double h = 0.0;
      for (std::size_t d = 0; d < 3; ++d) {
        if (dims[d] <= 1) continue;
        const double dx = (hi[d] - lo[d]) / double(dims[d]);
        if (h > 0.0 && std::fabs(dx - h) > 1e-12 * h)
          params.fail("domain.root_dims", "isolated gravity needs cubic cells (equal dx along the active dimensions)");
        h = dx;
      }
    }
    if (!params.get_real_list("amr.criteria.overdensity.particles").empty() && !params.get_bool("particles.enabled"))
      params.fail("amr.criteria.overdensity.particles", "needs particles.enabled = true");
    if (!params.get_bool("gravity.gas") && !params.get_bool("particles.enabled"))
      params.fail("gravity.gas", "with gravity.gas = false only particles gravitate: set particles.enabled = true");
    if (params.get_string("gravity.green_function") == "continuous" && gb != "periodic")
      params.fail("gravity.green_function", "continuous needs gravity.boundary = \"periodic\"");
    if (params.get_string("gravity.green_function") == "deconvolved") {
      if (gb != "periodic")
        params.fail("gravity.green_function", "deconvolved needs gravity.boundary = \"periodic\"");
      if (params.get_bool("gravity.gas"))
        params.fail("gravity.green_function",
                    "deconvolved divides out the particle kernel: only particles may gravitate (gravity.gas = false)");
      if (params.get_int("amr.max_level") > 0)
        params.fail("gravity.green_function",
                    "deconvolved is not the multigrid levels' operator: use it on a uniform grid (amr.max_level = 0)");
    }
  }
  if (params.get_bool("hydro.internal_energy_budget") && !params.get_bool("hydro.dual_energy"))
    params.fail("hydro.internal_energy_budget", "tallies the sources of ρe, which only dual energy evolves (hydro.dual_energy = true)");
  if (!params.get_bool("hydro.enabled")) {
    // Particles only: nothing may need the gas.
    if (!params.get_bool("particles.enabled"))
      params.fail("hydro.enabled", "without the gas there is nothing to evolve: set particles.enabled = true");
    if (params.get_bool("gravity.gas"))
      params.fail("hydro.enabled", "the gas gravitates and feels gravity (gravity.gas = true): it must be evolved");
    if (params.get_int("amr.max_level") > 0)
      params.fail("hydro.enabled", "a particles-only run is a uniform grid (amr.max_level = 0)");
    for (const std::string& key : params.given_keys())
      if ((key.rfind("hydro.", 0) == 0 && key != "hydro.enabled") || key == "time.cfl")
        params.fail(key, "configures the gas, which hydro.enabled = false does not evolve; leave it out");
    for (int d = 0; d < 3; ++d) {
      const std::string bkey = std::string("domain.boundary.") + axis[d];
      for (const std::string& b : params.get_string_list(bkey))
        if (b == "inflow") params.fail(bkey, "an inflow boundary feeds the gas, which hydro.enabled = false does not evolve");
    }
  }
  if (params.get_bool("cosmology.enabled")) {
    if (params.get_real("cosmology.omega_baryon") > params.get_real("cosmology.omega_matter"))
      params.fail("cosmology.omega_baryon", "exceeds cosmology.omega_matter");
    for (std::size_t d = 0; d < 3; ++d)
      if (dims[d] > 1 && (lo[d] != 0.0 || hi[d] != 1.0))
        params.fail("domain.hi", std::string("a cosmological box is the unit cube in code units (domain.lo = 0, domain.hi = 1 "
                                             "along ") + axis[d] + "); its size is cosmology.box_size");
    if (params.get_bool("gravity.enabled") && params.given("gravity.gravitational_constant"))
      params.fail("gravity.gravitational_constant", "is fixed by the cosmological code units (4 pi G = 1); leave it out");
    const double zi = params.get_real("cosmology.initial_redshift");
    if (params.get_real("time.stop_redshift") > zi)
      params.fail("time.stop_redshift", "lies before cosmology.initial_redshift");
    for (double z : params.get_real_list("output.redshifts"))
      if (z > zi) params.fail("output.redshifts", "a redshift lies before cosmology.initial_redshift");
    if (params.given("time.stop_time"))
      params.fail("time.stop_time", "a cosmological run stops at time.stop_redshift (the time is set by the redshift)");
  } else {
    for (const char* key : {"time.stop_redshift", "output.redshifts"})
      if (params.given(key)) params.fail(key, "needs cosmology.enabled = true");
  }
  return params;
}

}  // namespace strata
