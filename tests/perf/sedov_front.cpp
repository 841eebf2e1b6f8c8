// Error against run time on the 2D Sedov-Taylor blast (cylindrical, E per unit length): for every
// reconstruction x Riemann solver and N, L1(density) against the similarity solution and the
// seconds of the evolution. Prints CSV for tools/accuracy_methods.py; a benchmark, not a test.
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "strata/core/log.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/problems/sedov_taylor.hpp"

using namespace strata;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  log::set_quiet(true);
  const std::string source = argc > 1 ? argv[1] : ".";
  const std::string out = (std::filesystem::temp_directory_path() / "strata_sedov_front").string();
  std::printf("case,reconstruction,riemann,N,l1_density,cpu_seconds\n");
  for (const char* recon : {"pcm", "plm", "ppm"})
    for (const char* solver : {"hll", "hllc", "two_shock", "exact"})
      for (int n : {64, 128, 192}) {
        Params params = load_parameters(
            source + "/problems/hydro/sedov2d.toml",
            {"domain.root_dims=[" + std::to_string(n) + ", " + std::to_string(n) + ", 1]",
             std::string("hydro.reconstruction=\"") + recon + "\"", std::string("hydro.riemann=\"") + solver + "\"",
             "output.dir=\"" + out + "\"", "output.progress_interval=0"});
        Simulation sim(params, Comm::world());
        const auto start = std::chrono::steady_clock::now();
        while (sim.time() < params.get_real("time.stop_time")) sim.step();
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const sedov_taylor::Blast blast(params.get_real("hydro.gamma"), 2);
        const double energy = params.get_real("problem.sedov.energy"), rho0 = params.get_real("problem.sedov.density");
        const auto centre = params.get_real_list("problem.sedov.centre");
        const Level& level = sim.root();
        double sum = 0;
        for (int p : level.local_patches())
          for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
            const double x = level.centre(0, i) - centre[0], y = level.centre(1, j) - centre[1];
            const double exact = blast.profile(std::sqrt(x * x + y * y), energy, rho0, sim.time()).density;
            sum += std::fabs(level.data(p)(0, i, j, k) - exact);
          });
        std::printf("sedov2d,%s,%s,%d,%.6e,%.4f\n", recon, solver, n, sum / double(level.cells()), seconds);
        std::fflush(stdout);
      }
  MPI_Finalize();
  return 0;
}
