// The simulation: set-up from the parameters, the run loop (steps, outputs and checkpoints when
// due, the end-of-run report), the state check, and the bookkeeping of conserved totals, outflow,
// guards and the ρe budget. The level step is in level_step.cpp, the regrid in regrid.cpp, the
// files in output.cpp, gravity in gravity.cpp, refluxing in reflux.cpp.
#include "strata/driver/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <limits>
#include <optional>
#include <tuple>

#include "strata/core/error.hpp"
#include "strata/core/sum.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/pipeline.hpp"
#include "strata/driver/report.hpp"
#include "strata/parallel/distribution.hpp"

namespace strata {

using namespace hydro;

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
}  // namespace

void request_stop(int signal_number) { g_stop_signal = signal_number; }

Simulation::Simulation(const Params& params, const Comm& comm) : params_(params), comm_(comm) {
  start_wall_ = wall_seconds();
  const auto lo = params_.get_real_list("domain.lo");
  const auto hi = params_.get_real_list("domain.hi");
  const auto dims = params_.get_int_list("domain.root_dims");
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const auto sd = static_cast<std::size_t>(d);
    geometry_.lo[sd] = lo[sd];
    geometry_.hi[sd] = hi[sd];
    geometry_.root_dims[d] = dims[sd];
    const auto b = params_.get_string_list(std::string("domain.boundary.") + axis[d]);
    geometry_.boundary[sd] = {boundary_from_string(b[0]), boundary_from_string(b[1])};
  }

  hydro_config_.gamma = params_.get_real("hydro.gamma");
  hydro_config_.reconstruction = reconstruction_from_string(params_.get_string("hydro.reconstruction"));
  hydro_config_.riemann = riemann_from_string(params_.get_string("hydro.riemann"));
  hydro_config_.limiter = limiter_from_string(params_.get_string("hydro.limiter"));
  hydro_config_.characteristic = params_.get_bool("hydro.characteristic");
  hydro_config_.ppm_flattening = params_.get_bool("hydro.ppm_flattening");
  hydro_config_.ppm_flattening_omega2 = params_.get_real("hydro.ppm_flattening_omega2");
  hydro_config_.ppm_steepening = params_.get_bool("hydro.ppm_steepening");
  hydro_config_.fields.dual_energy = params_.get_bool("hydro.dual_energy");
  hydro_config_.dual_energy_eta = params_.get_real("hydro.dual_energy_eta");
  hydro_config_.dual_energy_eta2 = params_.get_real("hydro.dual_energy_eta2");
  hydro_config_.density_floor = params_.get_real("hydro.density_floor");
  hydro_config_.pressure_floor = params_.get_real("hydro.pressure_floor");
  internal_energy_budget_ = params_.get_bool("hydro.internal_energy_budget");

  if (params_.get_bool("cosmology.enabled")) {
    // Code units from the box (cosmology/units.hpp): 4πG = 1, ρ̄_matter = 1, a = 1 today.
    try {
      const cosmology::Cosmology model(params_.get_real("cosmology.omega_matter"), params_.get_real("cosmology.omega_lambda"),
                                       params_.get_real("cosmology.omega_baryon"), params_.get_real("cosmology.hubble"));
      const double box = params_.get_real("cosmology.box_size");
      cosmology_ = std::make_unique<CosmologyContext>(
          CosmologyContext{model, cosmology::code_units(model, box), box, 1.0 / (1.0 + params_.get_real("cosmology.initial_redshift")),
                           params_.get_real("cosmology.mean_molecular_weight")});
    } catch (const InputError& e) {
      params_.fail("cosmology.omega_lambda", e.what());
    }
    max_expansion_ = params_.get_real("cosmology.max_expansion");
  }
  const ProblemInfo* info = ProblemRegistry::instance().find(params_.get_string("problem.name"));
  problem_ = info->create(ProblemContext{params_, geometry_, hydro_config_.gamma, cosmology_.get()});
  hydro_config_.fields.scalars = problem_->scalars();
  // Particles only (hydro.enabled = false): no solver, no gas fields, nothing of the gas runs.
  hydro_enabled_ = params_.get_bool("hydro.enabled");
  if (hydro_enabled_) hydro_ = std::make_unique<HydroSolver>(hydro_config_);
  else if (!hydro_config_.fields.scalars.empty())
    params_.fail("hydro.enabled", "problem " + info->name + " advects passive scalars with the gas, which would not be evolved");
  for (int d = 0; d < 3; ++d)
    for (int side = 0; side < 2; ++side)
      if (geometry_.boundary[static_cast<std::size_t>(d)][static_cast<std::size_t>(side)] == Boundary::Inflow &&
          !problem_->has_inflow())
        params_.fail(std::string("domain.boundary.") + axis[d],
                     "inflow needs a problem that defines its inflow state; " + info->name + " does not");

  stop_time_ = params_.get_real("time.stop_time");
  max_cycles_ = params_.get_int("time.max_cycles");
  cfl_ = params_.get_real("time.cfl");
  std::vector<double> output_times = params_.get_real_list("output.times");
  if (cosmology_) {
    // Times are code times since the big bang: t = H0 t(a) / H0_code.
    const auto time_at = [this](double z) { return cosmology_->model.age(1.0 / (1.0 + z)) / cosmology_->units.hubble0; };
    time_ = time_at(params_.get_real("cosmology.initial_redshift"));
    stop_time_ = time_at(params_.get_real("time.stop_redshift"));
    for (double z : params_.get_real_list("output.redshifts")) output_times.push_back(time_at(z));
  }
  start_time_ = time_;
  outputs_ = Outputs(params_, std::move(output_times));
  progress_interval_ = params_.get_int("output.progress_interval");
  regridder_ = Regridder(params_, hydro_config_, cosmology_ != nullptr, hydro_ ? hydro_->ghosts() : 0);

  // Everything above can still fail on bad input; only now is anything written.
  io::ensure_output_dir(outputs_.dir(), comm_);
  initialise();
}

Simulation::~Simulation() = default;

void Simulation::initialise() {
  // "initialise" is the mesh, the initial state and the particles; the first gravity solve is
  // counted under the gravity operators it runs (so no time is counted twice).
  std::optional<ScopedTimer> t;
  t.emplace(timers_, "initialise");
  const Box domain = geometry_.root_box();
  // Tiles of at most mesh.max_patch_size; halved while there are fewer tiles than ranks, so every
  // rank has work (the solution does not depend on the tiling).
  const Index blocking = params_.get_int("mesh.blocking_factor");
  Index max_patch = params_.get_int("mesh.max_patch_size");
  std::vector<Box> tiles = tile_box(domain, max_patch, blocking);
  while (static_cast<int>(tiles.size()) < comm_.size() && max_patch / 2 >= blocking) {
    max_patch /= 2;
    tiles = tile_box(domain, max_patch, blocking);
  }

  // Each field's bytes go to the ledger under its kind (memory_kinds(): the ghost cells under
  // "hydro.ghosts", old states under "hydro.old_state").
  // Without the gas the hierarchy has no fields: only the patches gravity and particles live on.
  std::vector<FieldInfo> fields;
  if (hydro_enabled_) {
    fields = {{"density", -1, "hydro.state"}, {"momentum_x", 0, "hydro.state"}, {"momentum_y", 1, "hydro.state"},
              {"momentum_z", 2, "hydro.state"}, {"energy", -1, "hydro.state"}};
    if (hydro_config_.fields.dual_energy) fields.push_back({"internal_energy_density", -1, "hydro.dual_energy"});
    for (const std::string& name : hydro_config_.fields.scalars) fields.push_back({name + "_density", -1, "hydro.scalars"});
  }
  const Index ratio = params_.get_int("amr.refinement_ratio");
  const Index ghost_width = hydro_ ? hydro_->ghosts() : 0;
  hierarchy_ = std::make_unique<Hierarchy>(geometry_, ratio, std::move(fields), ghost_width, std::move(tiles), comm_,
                                           &memory_);
  if (regridder_.max_level() > 0)
    hierarchy_->set_prolong_fix([this](const FieldSet& coarse, FieldSet& fine, const Box& region, const IntVect& r) {
      prolong_fallbacks_ += keep_positive(coarse, fine, region, r);
    });
  problem_->prepare(root(), comm_);
  if (hydro_enabled_) set_initial_state(root());
  clock_.reset(1, time_);

  // Particles exist before the first flagging (the particle overdensity criterion reads them).
  if (params_.get_bool("particles.enabled")) create_particles();
  if (regridder_.max_level() > 0) {
    // The means of the overdensity criteria from the root level's cells and particles.
    regridder_.measure_means(*hierarchy_, totals().mass, particles_.get(), comm_, &memory_);
    // The initial hierarchy: flag level k, cluster, set the new level k+1 from the problem (or,
    // for a problem that knows only its root cells, by prolongation from level k), repeat.
    const Regridder::Hooks hooks = regrid_hooks();
    for (int k = 0; k < regridder_.max_level(); ++k) {
      std::vector<Box> boxes = regridder_.refined_boxes(*hierarchy_, k, hooks, comm_, timers_, memory_);
      if (boxes.empty()) break;
      if (problem_->samples_refined_levels()) {
        hierarchy_->set_level(k + 1, hierarchy_->make_level(k + 1, std::move(boxes)));
        set_initial_state(hierarchy_->level(k + 1));
      } else {
        hierarchy_->regrid(k + 1, std::move(boxes), {});
      }
      if (particles_) {
        particles_->assign_to_hierarchy(*hierarchy_);
        memory_.set("particles", particles_->bytes());
      }
      clock_.add_level(time_);
    }
    // The coarse cells under finer ones hold the average of their fine cells.
    for (int k = hierarchy_->num_levels() - 1; k >= 1; --k) hierarchy_->restrict_to_parent(k);
    rebuild_registers(1);
  }
  t.reset();
  if (params_.get_bool("gravity.enabled")) setup_gravity();  // nothing of gravity exists otherwise
  std::string levels;
  for (int l = 0; l < num_levels(); ++l)
    levels += (l ? ", " : "") + std::to_string(hierarchy_->level(l).num_patches()) + " patches / " +
              std::to_string(hierarchy_->level(l).cells()) + " cells";
  log::info(log::format("strata: problem ", params_.get_string("problem.name"), ", ", geometry_.dimensionality(), "D, root ",
                        geometry_.root_dims[0], "x", geometry_.root_dims[1], "x", geometry_.root_dims[2], ", ",
                        num_levels(), " level(s) (", levels, ") on ", comm_.size(), " rank(s), ",
                        hydro_ ? std::string(to_string(hydro_config_.reconstruction)) + "+" + to_string(hydro_config_.riemann)
                               : std::string("particles only (no gas)")));
}

void Simulation::set_initial_state(Level& level) {
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      const std::array<double, 3> c{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
      const GasState s = problem_->state(c, dx);
      set_conserved(u, u.layout().index(i, j, k), s);
    });
  }
}

long long Simulation::keep_positive(const FieldSet& coarse, FieldSet& fine, const Box& region, const IntVect& r) const {
  // The limited linear profiles keep ρ and E within their coarse neighbourhoods but not E − ρv²/2:
  // in cold, fast flow a fine cell can come out with negative internal energy. Its whole coarse
  // cell then takes the coarse value (piecewise constant: conservative, and as valid as the parent).
  const HydroConfig& c = hydro_config_;
  const int ie = c.fields.internal_energy();
  std::vector<IntVect> bad;
  for_each_cell(region, [&](Index i, Index j, Index k) {
    const Index n = fine.layout().index(i, j, k);
    const double rho = fine.field(kDensity)[n];
    const double e = specific_internal_energy(rho, fine.field(kMomentumX)[n], fine.field(kMomentumY)[n],
                                              fine.field(kMomentumZ)[n], fine.field(kEnergy)[n],
                                              ie >= 0 ? fine.field(ie)[n] : 0.0, c.fields.dual_energy, c.dual_energy_eta);
    if (!(rho > 0.0) || !(e > 0.0)) {
      const IntVect cell{floor_div(i, r[0]), floor_div(j, r[1]), floor_div(k, r[2])};
      if (bad.empty() || !(bad.back() == cell)) bad.push_back(cell);
    }
  });
  long long replaced = 0;
  std::sort(bad.begin(), bad.end(), [](const IntVect& a, const IntVect& b) {
    return std::make_tuple(a[2], a[1], a[0]) < std::make_tuple(b[2], b[1], b[0]);
  });
  bad.erase(std::unique(bad.begin(), bad.end(), [](const IntVect& a, const IntVect& b) { return a == b; }), bad.end());
  for (const IntVect& cell : bad) {
    const Box children = intersect(Box{cell, cell}.refined(r), region);
    for (int f = 0; f < fine.num_fields(); ++f) {
      const double v = coarse(f, cell[0], cell[1], cell[2]);
      for_each_cell(children, [&](Index i, Index j, Index k) { fine(f, i, j, k) = v; });
    }
    replaced += children.cells();
  }
  return replaced;
}

double Simulation::scale_factor(double t) const {
  if (!cosmology_) return 1.0;
  return cosmology_->model.scale_factor(t * cosmology_->units.hubble0);
}

double Simulation::hubble_rate(double t) const {
  if (!cosmology_) return 0.0;
  return cosmology_->units.hubble0 * cosmology_->model.E(scale_factor(t));
}

void Simulation::rebuild_registers(int from) {
  // A register holds the sums of its coarse level's current step: only those of changed levels
  // may be rebuilt (a regrid of the levels above `base` happens while level base-1 is mid-step).
  registers_.resize(static_cast<std::size_t>(num_levels()));
  registers_[0].reset();
  for (int l = std::max(1, from); l < num_levels(); ++l) {
    registers_[static_cast<std::size_t>(l)] =
        std::make_unique<FluxRegister>(hierarchy_->level(l - 1), hierarchy_->level(l), hierarchy_->num_fields());
    registers_[static_cast<std::size_t>(l)]->claim_memory(&memory_, "hydro.flux_registers");
  }
  rebuild_energy_registers(from);
}

void Simulation::set_conserved(FieldSet& u, Index n, const GasState& s) const {
  const double gm1 = hydro_config_.gamma - 1.0;
  u.field(kDensity)[n] = s.density;
  double kinetic = 0;
  for (int d = 0; d < 3; ++d) {
    const double v = s.velocity[static_cast<std::size_t>(d)];
    u.field(momentum(d))[n] = s.density * v;
    kinetic += 0.5 * s.density * v * v;
  }
  u.field(kEnergy)[n] = s.pressure / gm1 + kinetic;
  if (hydro_config_.fields.dual_energy) u.field(hydro_config_.fields.internal_energy())[n] = s.pressure / gm1;
  for (std::size_t q = 0; q < hydro_config_.fields.scalars.size(); ++q)
    u.field(hydro_config_.fields.first_scalar() + static_cast<int>(q))[n] = s.density * s.scalars[q];
}

void Simulation::fill_inflow(const Level& level, double t, FieldSet& u, int dim, int side, const Box& region) const {
  const Box& domain = level.domain();
  for_each_cell(region, [&](Index i, Index j, Index k) {
    const std::array<double, 3> c{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
    const Index n = u.layout().index(i, j, k);
    GasState s;
    if (problem_->inflow(c, t, dim, side, s)) {
      set_conserved(u, n, s);
      return;
    }
    IntVect m{i, j, k};
    m[dim] = side == 0 ? 2 * domain.lo[dim] - 1 - m[dim] : 2 * domain.hi[dim] + 1 - m[dim];
    const Index src = u.layout().index(m[0], m[1], m[2]);
    for (int f = 0; f < u.num_fields(); ++f) u.field(f)[n] = (f == momentum(dim) ? -1.0 : 1.0) * u.field(f)[src];
  });
}

void Simulation::check_state() {
  if (!hydro_) return;  // particles only: no gas state to check
  std::string message;
  for (int l = 0; l < num_levels() && message.empty(); ++l) {
    const Level& level = hierarchy_->level(l);
    for (int p : level.local_patches()) {
      const BadCell bad = find_bad_cell(level.data(p), hydro_config_);
      if (bad.found) {
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "bad state at t = %.9g (cycle %lld), level %d, patch %d, cell (%lld,%lld,%lld): density %.6g, "
                      "pressure %.6g, velocity (%.6g, %.6g, %.6g)",
                      clock_.size() == 0 ? time_ : clock_.time(l), cycle_, l, p,
                      (long long)bad.cell[0], (long long)bad.cell[1], (long long)bad.cell[2], bad.density, bad.pressure,
                      bad.velocity[0], bad.velocity[1], bad.velocity[2]);
        message = buf;
        break;
      }
    }
  }
  if (comm_.any(!message.empty())) {
    if (!message.empty()) log::error(message);
    // Keep what there is for the post-mortem.
    const std::string path = outputs_.write_failure(snapshot_info(), levels(), output_variables(), comm_, particles_.get());
    throw RuntimeFailure(message.empty() ? "bad state on another rank (see its message); wrote " + path
                                         : message + "; wrote " + path);
  }
}

bool Simulation::touches_open_face(int l, int p) const {
  const Level& level = hierarchy_->level(l);
  const Box& box = level.box(p);
  for (int d = 0; d < 3; ++d) {
    if (!geometry_.active(d) || geometry_.periodic(d)) continue;
    if (box.lo[d] == level.domain().lo[d] || box.hi[d] == level.domain().hi[d]) return true;
  }
  return false;
}

void Simulation::count_outflow(int l, int p, int dir, const Box& faces, const std::vector<double>& flux, double dt_flux) {
  if (geometry_.periodic(dir)) return;
  const Level& level = hierarchy_->level(l);
  const Box& box = level.box(p);
  const ArrayLayout fl(faces, {0, 0, 0});
  const Index stride = faces.cells();
  double area = dt_flux;
  for (int d = 0; d < 3; ++d)
    if (d != dir && geometry_.active(d)) area *= level.dx(d);
  const FieldSet* phi = gravity_ ? &gravity_->level(l).data(p) : nullptr;
  for (int side = 0; side < 2; ++side) {
    const Index edge = side == 0 ? level.domain().lo[dir] : level.domain().hi[dir];
    if ((side == 0 ? box.lo[dir] : box.hi[dir]) != edge) continue;
    Box cells = box;  // the boundary layer of cells; the face is on its outer side
    cells.lo[dir] = cells.hi[dir] = edge;
    // The finer level's boxes over this layer (the finer level counts those faces itself).
    std::vector<Box> covers;
    if (l + 1 < num_levels())
      for (const Box& b : hierarchy_->level(l + 1).boxes()) {
        const Box c = b.coarsened(hierarchy_->refinement_ratio());
        if (c.intersects(cells)) covers.push_back(c);
      }
    const double sign = side == 0 ? -1.0 : 1.0;
    const Index to_face = side == 0 ? 0 : 1;
    for_each_cell(cells, [&](Index i, Index j, Index k) {
      for (const Box& b : covers)
        if (b.contains(IntVect{i, j, k})) return;
      IntVect f{i, j, k};
      f[dir] += to_face;
      const Index n = fl.index(f[0], f[1], f[2]);
      const double w = sign * area;
      const double dm = w * flux[static_cast<std::size_t>(hydro::kDensity * stride + n)];
      outflow_.mass += dm;
      for (int d = 0; d < 3; ++d) outflow_.momentum[d] += w * flux[static_cast<std::size_t>(hydro::momentum(d) * stride + n)];
      outflow_.energy += w * flux[static_cast<std::size_t>(hydro::kEnergy * stride + n)];
      if (phi) outflow_.potential += dm * (*phi)(kPotential, i, j, k);
    });
  }
}

Outflow Simulation::outflow() const {
  std::vector<double> v{outflow_.mass, outflow_.momentum[0], outflow_.momentum[1], outflow_.momentum[2], outflow_.energy,
                        outflow_.potential};
  comm_.sum(v);
  Outflow o;
  o.mass = v[0];
  for (std::size_t d = 0; d < 3; ++d) o.momentum[d] = v[1 + d];
  o.energy = v[4];
  o.potential = v[5];
  return o;
}

std::vector<GuardReport> Simulation::guards() const {
  std::vector<GuardReport> out;
  const auto changed = [&](const char* name, const char* unit, long long count, const GuardChange& c) {
    GuardReport g{name, unit, false, count};
    std::vector<double> v{c.mass.value(), c.momentum[0].value(), c.momentum[1].value(), c.momentum[2].value(),
                          c.energy.value()};
    comm_.sum(v);
    g.mass = v[0];
    for (std::size_t d = 0; d < 3; ++d) g.momentum[d] = v[1 + d];
    g.energy = v[4];
    out.push_back(g);
  };
  const auto conservative = [&](const char* name, const char* unit, long long count) {
    out.push_back(GuardReport{name, unit, true, count});
  };
  changed("floors", "cell updates", floor_cells_, floor_change_);
  changed("reflux_reverts", "coarse face corrections", comm_.sum(static_cast<std::int64_t>(reflux_reverts_)),
          reflux_revert_change_);
  conservative("reflux_moves", "coarse cells", comm_.sum(static_cast<std::int64_t>(reflux_moves_)));
  conservative("flux_correction", "faces", comm_.sum(static_cast<std::int64_t>(scratch_.fallback_faces)));
  conservative("prolong_fallbacks", "fine cells", comm_.sum(static_cast<std::int64_t>(prolong_fallbacks_)));
  conservative("internal_energy_fixes", "cell updates",
               comm_.sum(static_cast<std::int64_t>(scratch_.internal_energy_fixes)));
  return out;
}

Totals Simulation::totals() const {
  // Per patch, the sum over its cells not covered by the next finer level, in cell order; gathered
  // per patch and summed in level and patch order (the same on any number of ranks).
  const int nf = hierarchy_->num_fields();
  if (nf == 0) return Totals{};  // particles only: no gas
  std::vector<CompensatedSum> total(static_cast<std::size_t>(nf));
  for (int l = 0; l < num_levels(); ++l) {
    const Level& level = hierarchy_->level(l);
    const int np = level.num_patches();
    std::vector<std::vector<double>> per(static_cast<std::size_t>(nf), std::vector<double>(static_cast<std::size_t>(np), 0.0));
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    for (int p : level.local_patches()) {
      const FieldSet& u = level.data(p);
      const std::vector<std::uint8_t> skip = covered_cells(l, p);
      for (int f = 0; f < nf; ++f) {
        CompensatedSum s;
        const double* v = u.field(f);
        for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
          const Index n = u.layout().index(i, j, k);
          if (!skip[static_cast<std::size_t>(n)]) s.add(v[n]);
        });
        per[static_cast<std::size_t>(f)][static_cast<std::size_t>(p)] = s.value() * volume;
      }
    }
    for (int f = 0; f < nf; ++f) {
      comm_.gather_per_patch(per[static_cast<std::size_t>(f)], level.owner());
      for (double v : per[static_cast<std::size_t>(f)]) total[static_cast<std::size_t>(f)].add(v);
    }
  }
  Totals t;
  for (int f = 0; f < nf; ++f) t.fields.push_back(total[static_cast<std::size_t>(f)].value());
  t.mass = t.fields[0];
  for (int d = 0; d < 3; ++d) t.momentum[d] = t.fields[static_cast<std::size_t>(1 + d)];
  t.energy = t.fields[4];
  return t;
}

std::vector<std::uint8_t> Simulation::covered_cells(int l, int p) const {
  const Level& level = hierarchy_->level(l);
  const FieldSet& u = level.data(p);
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(u.field_size()), 0);
  if (l + 1 >= num_levels()) return mask;
  for (const Box& fine : hierarchy_->level(l + 1).boxes()) {
    const Box b = fine.coarsened(hierarchy_->refinement_ratio());
    if (!b.intersects(level.box(p))) continue;
    for_each_cell(intersect(b, level.box(p)),
                  [&](Index i, Index j, Index k) { mask[static_cast<std::size_t>(u.layout().index(i, j, k))] = 1; });
  }
  return mask;
}

void Simulation::tally_internal_energy(int l, const FieldSet& u, const std::vector<std::uint8_t>& covered,
                                       const std::vector<double>& before, int dir, const Box* faces, const double* flux,
                                       double dt_dx) {
  const Level& level = hierarchy_->level(l);
  const int ie = hydro_config_.fields.internal_energy();
  const double* e = u.field(ie);
  // The flux of ρe on the faces (FieldSet order, x fastest: HydroSolver's capture layout).
  const double* f = flux ? flux + static_cast<Index>(ie) * faces->cells() : nullptr;
  const ArrayLayout fl = faces ? ArrayLayout(*faces, {0, 0, 0}) : ArrayLayout(u.interior(), {0, 0, 0});
  const Index up = faces ? fl.stride[dir] : 0;
  CompensatedSum sum;
  for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
    const Index n = u.layout().index(i, j, k);
    if (covered[static_cast<std::size_t>(n)]) return;
    double change = e[n] - before[static_cast<std::size_t>(n)];
    if (f) {
      const Index m = fl.index(i, j, k);
      change += dt_dx * (f[m + up] - f[m]);
    }
    sum.add(change);
  });
  internal_energy_sources_.add(sum.value() * level.dx(0) * level.dx(1) * level.dx(2));
}

double Simulation::internal_energy_sources() const { return comm_.sum(internal_energy_sources_.value()); }

std::vector<const Level*> Simulation::levels() const {
  std::vector<const Level*> v;
  for (int l = 0; l < num_levels(); ++l) v.push_back(&hierarchy_->level(l));
  return v;
}

void Simulation::run() {
  const Totals start = totals();
  if (outputs_.pass(time_)) write_output();
  outputs_.start_clock();
  double slowest_cycle = 0.0;
  while (time_ < stop_time_ && cycle_ < max_cycles_) {
    // The time step of each cycle checks the state the previous one left (see signal_rate).
    const double cycle_start = wall_seconds();
    step();
    slowest_cycle = std::max(slowest_cycle, wall_seconds() - cycle_start);
    // A signal, or a wall-time limit too close for two more cycles and a checkpoint: stop cleanly.
    const bool out_of_time = walltime_ > 0 && wall_seconds() - start_wall_ + 3.0 * slowest_cycle + 5.0 > walltime_;
    if (comm_.any(g_stop_signal != 0 || out_of_time)) {
      if (time_ < stop_time_ && cycle_ < max_cycles_) {
        check_state();
        write_checkpoint();
        log::warning(log::format("stopped at cycle ", cycle_, " (", out_of_time ? "wall-time limit" : "signal",
                                 "); continue with: strata run ", params_.source(), " --restart ", outputs_.last_checkpoint()));
        stopped_early_ = true;
        log::info(timing_table());
        return;
      }
    }
    if (outputs_.checkpoint_due(cycle_, comm_) && time_ < stop_time_ && cycle_ < max_cycles_) {
      check_state();
      write_checkpoint();
    }
    bool write = outputs_.pass(time_);
    if (outputs_.interval_due(cycle_)) write = true;
    if (write && !(time_ >= stop_time_ || cycle_ >= max_cycles_)) {
      check_state();
      write_output();
    }
  }
  if (hydro_) {
    ScopedTimer t(timers_, "state_check");
    check_state();
  }
  write_output();
  RunSummary summary;
  summary.gas = hydro_ != nullptr;
  summary.start = start;
  summary.end = totals();
  if (internal_energy_budget_) {
    summary.internal_energy = hydro_config_.fields.internal_energy();
    summary.internal_energy_sources = internal_energy_sources();
  }
  summary.mg_solves = mg_solves_;
  summary.mg_iterations = mg_iterations_;
  summary.mg_worst_residual = mg_worst_residual_;
  summary.guards = guards();
  summary.reflux_skips = comm_.sum(static_cast<std::int64_t>(reflux_skips_));
  log_run_summary(summary);
  log::info(timing_table());
  log::info(memory_table());
}

std::string Simulation::memory_table() const {
  Index cells = 0;
  for (int l = 0; l < num_levels(); ++l) cells += hierarchy_->level(l).cells();
  return strata::memory_table(memory_, comm_, cells);
}

std::string Simulation::timing_table() const {
  return strata::timing_table(timers_, comm_, wall_seconds() - start_wall_, cycle_, cell_updates_);
}

}  // namespace strata
