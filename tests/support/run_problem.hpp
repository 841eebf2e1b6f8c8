// Test helpers: run a problem file in process with overrides into a fresh temporary output
// directory, and compare a 1D run with the exact Riemann solution.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "strata/driver/simulation.hpp"
#include "strata/hydro/fields.hpp"
#include "strata/hydro/riemann/exact.hpp"

namespace strata::test {

inline std::string problem_path(const std::string& relative) { return std::string(STRATA_SOURCE_DIR) + "/" + relative; }

inline std::string temp_output(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("strata_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p.string();
}

// A fresh, existing temporary directory for one test.
inline std::filesystem::path temp_dir(const std::string& name) {
  const std::filesystem::path p = temp_output(name);
  std::filesystem::create_directories(p);
  return p;
}

// The parameters of a test run: the file with the test's overrides, then those of STRATA_TEST_SET
// (overrides separated by ';', e.g. 'hydro.reconstruction="plm"'), which exists to show that a
// limit turns red when the physics is made worse (docs/testing.md); it is printed when used.
inline Params load_test_parameters(const std::string& relative, std::vector<std::string> sets) {
  if (const char* injected = std::getenv("STRATA_TEST_SET"); injected != nullptr && *injected != '\0') {
    std::string all = injected;
    for (std::size_t start = 0; start <= all.size();) {
      const std::size_t end = std::min(all.find(';', start), all.size());
      if (end > start) sets.push_back(all.substr(start, end - start));
      start = end + 1;
    }
    std::printf("[ STRATA_TEST_SET ] %s\n", injected);
  }
  return load_parameters(problem_path(relative), sets);
}

// Runs to the end (including the final snapshot) and returns the finished simulation.
inline std::unique_ptr<Simulation> run_problem(const std::string& relative, std::vector<std::string> sets,
                                               const std::string& name) {
  sets.push_back("output.dir=\"" + temp_output(name) + "\"");
  sets.push_back("output.progress_interval=0");
  Params params = load_test_parameters(relative, sets);
  auto sim = std::make_unique<Simulation>(params, Comm::world());
  sim->run();
  return sim;
}

// Calls f(level, patch, i, j, k) for every cell of the composite solution held on this rank (each
// level's cells not covered by the next finer level), level by level, patch by patch.
template <class F>
void for_each_leaf_cell(const Simulation& sim, F&& f) {
  const Hierarchy& h = sim.hierarchy();
  for (int l = 0; l < h.num_levels(); ++l) {
    const Level& level = h.level(l);
    std::vector<Box> covers;
    if (l + 1 < h.num_levels())
      for (const Box& b : h.level(l + 1).boxes()) covers.push_back(b.coarsened(h.refinement_ratio()));
    for (int p : level.local_patches())
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
        for (const Box& b : covers)
          if (b.contains(IntVect{i, j, k})) return;
        f(level, p, i, j, k);
      });
  }
}

// Calls f(level, u, i, j, k, volume_fraction) for every cell of the composite solution held on this
// rank (for_each_leaf_cell); volume_fraction is the cell's share of the domain (1 / root cells,
// divided by the refinement of its level).
template <class F>
void for_each_composite_cell(const Simulation& sim, F&& f) {
  const double root_cells = double(sim.hierarchy().level(0).cells());
  for_each_leaf_cell(sim, [&](const Level& level, int p, Index i, Index j, Index k) {
    const IntVect r = level.ratio_to_root();
    f(level, level.data(p), i, j, k, 1.0 / (root_cells * double(r[0] * r[1] * r[2])));
  });
}

// L1 norm of (density − exact) at cell centres over the whole 1D domain, volume-weighted over the
// composite solution (collective).
inline double shock_tube_l1_density(const Simulation& sim, const hydro::Prim& left, const hydro::Prim& right,
                                    double gamma, double x0) {
  const hydro::StarState star = hydro::exact_star(left, right, gamma);
  auto error = [&](const Level& level, const FieldSet& u, Index i, Index j, Index k) {
    const double x = level.centre(0, i);
    const double exact = hydro::exact_sample(left, right, gamma, star, (x - x0) / sim.time()).density;
    return std::fabs(u(hydro::kDensity, i, j, k) - exact);
  };
  if (sim.num_levels() == 1) {
    const Level& level = sim.root();
    double sum = 0.0;
    for (int p : level.local_patches())
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) { sum += error(level, level.data(p), i, j, k); });
    return Comm::world().sum(sum) / double(level.cells());
  }
  double sum = 0.0;
  for_each_composite_cell(sim, [&](const Level& level, const FieldSet& u, Index i, Index j, Index k, double w) {
    sum += w * error(level, u, i, j, k);
  });
  return Comm::world().sum(sum);
}

}  // namespace strata::test

namespace strata::test {

// A copy of the density of every local patch, to compare a later state with this one.
inline std::vector<std::vector<double>> local_density(const Simulation& sim) {
  std::vector<std::vector<double>> out;
  const Level& level = sim.root();
  for (int p : level.local_patches()) {
    std::vector<double> d;
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) { d.push_back(level.data(p)(hydro::kDensity, i, j, k)); });
    out.push_back(std::move(d));
  }
  return out;
}

// Mean |ρ − ρ_ref| over the level, with ρ_ref from local_density (collective).
inline double l1_density_against(const Simulation& sim, const std::vector<std::vector<double>>& reference) {
  const Level& level = sim.root();
  double sum = 0;
  std::size_t slot = 0;
  for (int p : level.local_patches()) {
    std::size_t at = 0;
    const auto& ref = reference[slot++];
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      sum += std::fabs(level.data(p)(hydro::kDensity, i, j, k) - ref[at++]);
    });
  }
  return Comm::world().sum(sum) / double(level.cells());
}

// Runs a periodic problem whose exact solution at the stop time equals its initial state and
// returns the L1 density error.
inline double periodic_return_l1(const std::string& relative, std::vector<std::string> sets, const std::string& name) {
  sets.push_back("output.dir=\"" + temp_output(name) + "\"");
  sets.push_back("output.progress_interval=0");
  Params params = load_test_parameters(relative, sets);
  Simulation sim(params, Comm::world());
  const auto initial = local_density(sim);
  sim.run();
  return l1_density_against(sim, initial);
}

}  // namespace strata::test
