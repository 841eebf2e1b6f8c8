// What a run will do and what it skips (DESIGN.md §3: the driver composes only the operators a
// problem enables), and the per-operator profile of a finished run as JSON.
#pragma once

#include <string>
#include <vector>

#include "strata/core/params.hpp"

namespace strata {

class Simulation;

// Every operator the driver can time, in pipeline order (the names of the timing table).
const std::vector<std::string>& known_operators();

struct Pipeline {
  std::vector<std::string> runs;   // "hydro: ppm+hllc sweeps along x", ...
  std::vector<std::string> skips;  // "gravity: off — no deposit, no Poisson solve", ...
  std::vector<std::string> idle;   // operators of known_operators() this run never calls
};

// From validated parameters alone (as `strata check` sees them).
Pipeline describe_pipeline(const Params& params);

// Collective: every known operator with its call count (largest over ranks) and time (largest and
// mean over ranks), plus the run's totals, as one JSON object.
std::string profile_json(const Simulation& sim);

}  // namespace strata
