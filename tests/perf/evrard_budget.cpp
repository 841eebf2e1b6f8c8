// The Evrard energy budget after every root step (docs/gravity.md, "Energies"; docs/accuracy.md):
// t, K, U = E - K, W = 1/2 sum (rho - rho_a) phi dV over the leaf cells, the gas energy and phi dm
// through the faces, the total, its relative change, the mass (grid + outflow) and the levels;
// at the end the largest relative change. Not a test: the figures of the docs' resolution study.
//   build/tests/perf/perf_evrard_budget [section.key=value ...] [stop=T]   (problem file evrard.toml)
#include <cmath>
#include <cstdio>
#include <vector>
#include <string>
#include "strata/driver/simulation.hpp"
#include "strata/hydro/fields.hpp"
#include "strata/parallel/comm.hpp"
#include <mpi.h>
#include <unistd.h>
using namespace strata;
struct En { double k=0,u=0,w=0,e=0,out_e=0,out_w=0,mass=0; int cells=0; double tot() const {return k+u+w+out_e+out_w;} };
static En energies(const Simulation& sim) {
  const double ambient = sim.problem().background_density();
  const Hierarchy& h = sim.hierarchy();
  En e;
  for (int l = 0; l < h.num_levels(); ++l) {
    const Level& level = h.level(l);
    const Level& g = *sim.gravity_level(l);
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    std::vector<Box> covers;
    if (l + 1 < h.num_levels()) for (const Box& b : h.level(l + 1).boxes()) covers.push_back(b.coarsened(h.refinement_ratio()));
    for (int p : level.local_patches()) {
      const FieldSet& u = level.data(p); const FieldSet& w = g.data(p);
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
        for (const Box& b : covers) if (b.contains(IntVect{i, j, k})) return;
        const double rho = u(hydro::kDensity, i, j, k);
        double m2 = 0; for (int d = 0; d < 3; ++d) m2 += u(hydro::momentum(d), i, j, k) * u(hydro::momentum(d), i, j, k);
        e.k += 0.5 * m2 / rho * volume; e.u += (u(hydro::kEnergy, i, j, k) - 0.5*m2/rho) * volume;
        e.w += 0.5 * (rho - ambient) * w(Simulation::kPotential, i, j, k) * volume; e.mass += rho*volume;
      });
    }
  }
  const Outflow o = sim.outflow(); e.out_e = o.energy; e.out_w = o.potential; e.mass += o.mass;
  return e;
}
int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  {
    std::vector<std::string> sets;
    double stop = 1.3;
    for (int i = 1; i < argc; ++i) { std::string a = argv[i]; if (a.rfind("stop=",0)==0) stop = std::stod(a.substr(5)); else sets.push_back(a); }
    sets.push_back("time.stop_time=" + std::to_string(stop));
    sets.push_back("output.times=[]"); sets.push_back("output.dir=\"/tmp/evrard_diag_" + std::to_string(getpid()) + "\"");
    sets.push_back("output.progress_interval=0");
    Params params = load_parameters(std::string(STRATA_SOURCE_DIR) + "/problems/gravity/evrard.toml", sets);
    Simulation sim(params, Comm::world());
    const En e0 = energies(sim);
    double worst = 0;
    std::printf("# t K U W out_e out_w total rel mass levels\n");
    std::printf("%.4f %.5f %.5f %.5f %.3e %.3e %.6f %+.4e %.9f %d\n", sim.time(), e0.k, e0.u, e0.w, e0.out_e, e0.out_w, e0.tot(), 0.0, e0.mass, sim.num_levels());
    while (sim.time() < stop) {
      sim.step();
      const En e = energies(sim);
      const double rel = (e.tot() - e0.tot()) / std::fabs(e0.tot());
      worst = std::max(worst, std::fabs(rel));
      std::printf("%.4f %.5f %.5f %.5f %.3e %.3e %.6f %+.4e %.9f %d\n", sim.time(), e.k, e.u, e.w, e.out_e, e.out_w, e.tot(), rel, e.mass, sim.num_levels());
      std::fflush(stdout);
    }
    std::printf("# worst %.4e wall %.1f s\n", worst, sim.wall_seconds_so_far());
  }
  MPI_Finalize();
}
