// The strata command line: run, check, problems, info, compare, doc (DESIGN.md §4).
#include <cfenv>
#include <mpi.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/pipeline.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/io/snapshot.hpp"
#include "strata/parallel/comm.hpp"

using namespace strata;

namespace {

const char* kUsage =
    "usage: strata run PROBLEM.toml [--set section.key=value ...] [--output DIR] [--restart CHECKPOINT]\n"
    "                  [--walltime HH:MM:SS] [--quiet] [--profile]\n"
    "       strata check PROBLEM.toml [--set section.key=value ...]\n"
    "       strata problems\n"
    "       strata info SNAPSHOT.h5\n"
    "       strata compare A.h5 B.h5 [--tolerance X | --relative X]\n"
    "       strata doc parameters\n";

struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::vector<std::string> sets;
  std::string output;
  double tolerance = 0.0;
  double relative = -1.0;  // --relative: per field, |a − b| over the field's largest |a|
  bool quiet = false;
  bool profile = false;
  std::string restart;
  double walltime = 0.0;
};

double parse_walltime(const std::string& text) {
  int h = 0, m = 0, sec = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d:%d:%d%c", &h, &m, &sec, &extra) != 3 || h < 0 || m < 0 || m > 59 || sec < 0 ||
      sec > 59)
    throw InputError("--walltime " + text + ": expected HH:MM:SS");
  return 3600.0 * h + 60.0 * m + sec;
}

Args parse_args(int argc, char** argv) {
  Args a;
  if (argc < 2) throw InputError(std::string("no command given\n") + kUsage);
  a.command = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&](const char* what) -> std::string {
      if (i + 1 >= argc) throw InputError(s + ": expects " + what);
      return argv[++i];
    };
    if (s == "--set") a.sets.push_back(next("section.key=value"));
    else if (s.rfind("--set=", 0) == 0) a.sets.push_back(s.substr(6));
    else if (s == "--output") a.output = next("a directory");
    else if (s == "--tolerance") a.tolerance = std::stod(next("a number"));
    else if (s == "--relative") a.relative = std::stod(next("a number"));
    else if (s == "--quiet") a.quiet = true;
    else if (s == "--profile") a.profile = true;
    else if (s == "--restart") a.restart = next("a checkpoint file");
    else if (s == "--walltime") a.walltime = parse_walltime(next("HH:MM:SS"));
    else if (s.rfind("--", 0) == 0) throw InputError(s + ": unknown option\n" + kUsage);
    else a.positional.push_back(s);
  }
  return a;
}

std::vector<std::string> overrides(const Args& a) {
  std::vector<std::string> o = a.sets;
  if (!a.output.empty()) o.push_back("output.dir=\"" + a.output + "\"");
  return o;
}

void need(const Args& a, std::size_t n, const char* what) {
  if (a.positional.size() != n) throw InputError(std::string("strata ") + a.command + ": expects " + what);
}

int cmd_run(const Args& a, const Comm& comm) {
  need(a, 1, "one parameter file");
  // A batch system's warning signals: write a checkpoint at the end of the cycle and stop (also
  // when they arrive during set-up).
  std::signal(SIGTERM, request_stop);
  std::signal(SIGUSR1, request_stop);
  Params params = load_parameters(a.positional[0], overrides(a));
  Simulation sim(params, comm);
  if (!a.restart.empty()) sim.restart(a.restart);
  if (a.walltime > 0) sim.set_walltime(a.walltime);
  sim.run();
  if (a.profile) {
    // Every operator's calls and times, next to the snapshots.
    const std::string json = profile_json(sim);
    if (comm.root()) {
      const std::string path = (std::filesystem::path(params.get_string("output.dir")) / "profile.json").string();
      std::ofstream out(path);
      out << json;
      if (!out) throw InputError(path + ": cannot write the profile");
      log::info("wrote " + path);
    }
  }
  return 0;
}

int cmd_check(const Args& a) {
  need(a, 1, "one parameter file");
  Params params = load_parameters(a.positional[0], overrides(a));
  const Pipeline pipeline = describe_pipeline(params);
  std::cout << "# " << a.positional[0] << ": valid\n# pipeline, runs:\n";
  for (const std::string& r : pipeline.runs) std::cout << "#   " << r << "\n";
  std::cout << "# skips:\n";
  for (const std::string& r : pipeline.skips) std::cout << "#   " << r << "\n";
  std::string never;
  for (const std::string& k : pipeline.unallocated) never += (never.empty() ? "" : ", ") + k;
  std::cout << "# never allocated: " << (never.empty() ? "(every kind may be)" : never) << "\n";
  std::string idle;
  for (const std::string& k : pipeline.idle) idle += (idle.empty() ? "" : ", ") + k;
  std::cout << "# never called: " << (idle.empty() ? "(none)" : idle) << "\n";
  std::cout << "# resolved parameters:\n" << params.resolved_toml();
  return 0;
}

int cmd_problems() {
  const ParamSchema schema = build_schema();
  for (const ProblemInfo& p : ProblemRegistry::instance().all()) {
    std::cout << p.name << " — " << p.doc << "\n";
    const std::string prefix = "problem." + p.name + ".";
    for (const ParamSpec& s : schema.specs())
      if (s.key.rfind(prefix, 0) == 0)
        std::cout << "    " << s.key.substr(prefix.size()) << " (" << type_name(s.type) << ", default "
                  << (s.default_value ? to_string(*s.default_value) : "required") << "): " << s.doc << "\n";
  }
  return 0;
}

int cmd_info(const Args& a) {
  need(a, 1, "one snapshot file");
  const io::SnapshotData s = io::read_snapshot(a.positional[0]);
  std::printf("%s: Strata snapshot, format %d\n", a.positional[0].c_str(), s.format_version);
  std::printf("  problem %s, %dD, time %.9g, cycle %lld, redshift %.6g, gamma %.6g\n", s.info.problem.c_str(),
              s.dimensionality, s.info.time, (long long)s.info.cycle, s.info.redshift, s.info.gamma);
  const auto& g = s.info.geometry;
  std::printf("  domain [%g, %g] x [%g, %g] x [%g, %g], root %lld x %lld x %lld\n", g.lo[0], g.hi[0], g.lo[1], g.hi[1],
              g.lo[2], g.hi[2], (long long)g.root_dims[0], (long long)g.root_dims[1], (long long)g.root_dims[2]);
  for (std::size_t l = 0; l < s.levels.size(); ++l) {
    const auto& L = s.levels[l];
    std::printf("  level %zu: %zu patches, %lld cells, dx %g\n", l, L.boxes.size(), (long long)L.offsets.back(), L.dx[0]);
    for (const auto& [name, v] : L.fields) {
      double lo = INFINITY, hi = -INFINITY, sum = 0;
      for (double x : v) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
        sum += x;
      }
      std::printf("    %-18s min %-14.6g max %-14.6g mean %.6g\n", name.c_str(), lo, hi, v.empty() ? 0.0 : sum / double(v.size()));
    }
  }
  if (s.has_particles) {
    double mass = 0;
    for (double m : s.particle_mass) mass += m;
    std::printf("  particles: %zu, total mass %.9g\n", s.particle_id.size(), mass);
  }
  return 0;
}

// Cell-by-cell comparison of two snapshots, independent of how the levels are cut into patches.
int cmd_compare(const Args& a) {
  need(a, 2, "two snapshot files");
  const io::SnapshotData x = io::read_snapshot(a.positional[0]);
  const io::SnapshotData y = io::read_snapshot(a.positional[1]);
  if (x.levels.size() != y.levels.size()) {
    std::printf("different: %zu levels against %zu\n", x.levels.size(), y.levels.size());
    return 1;
  }
  // The measure: |a − b|, or with --relative |a − b| / (the largest |a| of that field or particle
  // attribute over the first file), so every field is held to the same relative precision.
  const bool relative = a.relative >= 0.0;
  const double limit = relative ? a.relative : a.tolerance;
  const auto largest = [](const std::vector<double>& v, std::size_t stride = 1, std::size_t offset = 0) {
    double m = 0.0;
    for (std::size_t n = offset; n < v.size(); n += stride) m = std::max(m, std::fabs(v[n]));
    return m > 0.0 ? m : 1.0;
  };
  double worst = 0.0;
  std::string worst_where;
  bool structure_differs = false;
  for (std::size_t l = 0; l < x.levels.size(); ++l) {
    const auto& lx = x.levels[l];
    const auto& ly = y.levels[l];
    // Map each cell of y to its value by global index.
    std::map<std::tuple<Index, Index, Index>, std::size_t> where_y;
    for (std::size_t p = 0; p < ly.boxes.size(); ++p) {
      std::size_t at = static_cast<std::size_t>(ly.offsets[p]);
      for_each_cell(ly.boxes[p], [&](Index i, Index j, Index k) { where_y[{i, j, k}] = at++; });
    }
    if (static_cast<std::int64_t>(where_y.size()) != lx.offsets.back()) structure_differs = true;
    for (const auto& [name, vx] : lx.fields) {
      auto it = ly.fields.find(name);
      if (it == ly.fields.end()) {
        std::printf("different: field %s missing from %s\n", name.c_str(), a.positional[1].c_str());
        return 1;
      }
      const auto& vy = it->second;
      const double scale = relative ? largest(vx) : 1.0;
      for (std::size_t p = 0; p < lx.boxes.size() && !structure_differs; ++p) {
        std::size_t at = static_cast<std::size_t>(lx.offsets[p]);
        for_each_cell(lx.boxes[p], [&](Index i, Index j, Index k) {
          auto c = where_y.find({i, j, k});
          if (c == where_y.end()) {
            structure_differs = true;
            return;
          }
          const double d = std::fabs(vx[at] - vy[c->second]) / scale;
          if (d > worst || (std::isnan(d) && worst == worst)) {
            worst = std::isnan(d) ? NAN : d;
            worst_where = name + " level " + std::to_string(l) + " cell (" + std::to_string(i) + "," +
                          std::to_string(j) + "," + std::to_string(k) + ")";
          }
          ++at;
        });
      }
    }
  }
  if (structure_differs) {
    std::printf("different: the levels cover different cells\n");
    return 1;
  }
  // Particles, by id (both files store them sorted by id).
  if (x.has_particles != y.has_particles || x.particle_id != y.particle_id) {
    std::printf("different: the particles (presence, count or ids) differ\n");
    return 1;
  }
  const double mass_scale = relative ? largest(x.particle_mass) : 1.0;
  double position_scale[3] = {1.0, 1.0, 1.0}, velocity_scale[3] = {1.0, 1.0, 1.0};
  for (std::size_t d = 0; d < 3 && relative; ++d) {
    position_scale[d] = largest(x.particle_position, 3, d);
    velocity_scale[d] = largest(x.particle_velocity, 3, d);
  }
  for (std::size_t i = 0; i < x.particle_id.size(); ++i) {
    auto check = [&](const char* what, double u, double v, double scale) {
      const double d = std::fabs(u - v) / scale;
      if (d > worst || (std::isnan(d) && worst == worst)) {
        worst = std::isnan(d) ? NAN : d;
        worst_where = std::string("particle ") + std::to_string(x.particle_id[i]) + " " + what;
      }
    };
    check("mass", x.particle_mass[i], y.particle_mass[i], mass_scale);
    for (std::size_t d = 0; d < 3; ++d) {
      check("position", x.particle_position[3 * i + d], y.particle_position[3 * i + d], position_scale[d]);
      check("velocity", x.particle_velocity[3 * i + d], y.particle_velocity[3 * i + d], velocity_scale[d]);
    }
  }
  const char* what = relative ? "relative difference" : "|difference|";
  if (!(worst <= limit)) {
    std::printf("different: max %s %.17g at %s\n", what, worst, worst_where.c_str());
    return 1;
  }
  std::printf("same: max %s %.3g (tolerance %.3g)\n", what, worst, limit);
  return 0;
}

int cmd_doc(const Args& a) {
  need(a, 1, "what to document (parameters)");
  if (a.positional[0] != "parameters") throw InputError("strata doc: only `parameters` is known");
  std::cout << build_schema().markdown()
            << "\n---\nGenerated by `strata doc parameters` from the declared parameters; a test checks that this "
               "file matches the program.\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A serial run without a launcher starts MPI only if something needs it (gravity, particles):
  // a hydro run then costs no Open MPI start-up.
  MpiSession mpi(&argc, &argv, MpiSession::Start::when_needed);
  // STRATA_FPE=1 traps invalid operations and divisions by zero (for a debugger's backtrace).
  if (const char* fpe = std::getenv("STRATA_FPE"); fpe && std::string(fpe) == "1") feenableexcept(FE_INVALID | FE_DIVBYZERO);
  const Comm comm = Comm::world();
  log::set_rank(comm.rank());
  int status = 0;
  try {
    const Args a = parse_args(argc, argv);
    log::set_quiet(a.quiet);
    if (a.command == "run") status = cmd_run(a, comm);
    else if (comm.rank() != 0) status = 0;  // the other commands are serial
    else if (a.command == "check") status = cmd_check(a);
    else if (a.command == "problems") status = cmd_problems();
    else if (a.command == "info") status = cmd_info(a);
    else if (a.command == "compare") status = cmd_compare(a);
    else if (a.command == "doc") status = cmd_doc(a);
    else if (a.command == "--help" || a.command == "-h" || a.command == "help") std::cout << kUsage;
    else throw InputError("unknown command \"" + a.command + "\"\n" + kUsage);
  } catch (const InputError& e) {
    if (comm.rank() == 0) std::fprintf(stderr, "error: %s\n", e.what());
    status = 2;
  } catch (const RuntimeFailure& e) {
    if (comm.rank() == 0) std::fprintf(stderr, "error: %s\n", e.what());
    status = 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    status = 4;
  }
  // Every rank reaches the same validation errors, so exit together; a failure on one rank
  // only (e.g. during a run) aborts the job.
  if (status == 3 || status == 4) {
    if (comm.size() > 1) MPI_Abort(comm.raw(), status);
  }
  return status;
}
