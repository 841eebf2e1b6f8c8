// Bad input stops before anything is written, with one line naming the file, line and key
// (or the path): every case of the foundation issue.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

#include "strata/core/error.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/io/snapshot.hpp"

using namespace strata;
namespace fs = std::filesystem;

namespace {

const char* kGood = R"([problem]
name = "shock_tube"
[problem.shock_tube]
left = [1.0, 0.0, 1.0]
right = [0.125, 0.0, 0.1]
[domain]
root_dims = [64, 1, 1]
boundary.x = ["outflow", "outflow"]
[time]
stop_time = 0.01
[hydro]
gamma = 1.4
[output]
dir = "OUT"
)";

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("strata_bad_input_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes `text` (OUT replaced by a fresh output path) and returns the error of setting up a run.
  std::string error_of(std::string text, const std::vector<std::string>& sets = {}) {
    const std::string out = (dir_ / "out").string();
    for (std::size_t at; (at = text.find("OUT")) != std::string::npos;) text.replace(at, 3, out);
    const std::string path = (dir_ / "problem.toml").string();
    std::ofstream(path) << text;
    try {
      Params p = load_parameters(path, sets);
      Simulation sim(p, Comm::world());
    } catch (const InputError& e) {
      EXPECT_FALSE(fs::exists(out)) << "output written despite the error";
      const std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << "not one line: " << m;
      return m.rfind(path, 0) == 0 ? "FILE" + m.substr(path.size()) : m;
    }
    return "no error";
  }
  std::string with(const std::string& from, const std::string& to) {
    std::string t = kGood;
    t.replace(t.find(from), from.size(), to);
    return t;
  }
  // A parameter file of its own for `text` (OUT replaced by an output folder of its own).
  std::string write(const std::string& text) {
    const std::string path = (dir_ / ("p" + std::to_string(files_++) + ".toml")).string();
    std::string t = text;
    t.replace(t.find("OUT"), 3, (dir_ / ("out" + std::to_string(files_))).string());
    std::ofstream(path) << t;
    return path;
  }
  // The checkpoint after one step of the run of `text`.
  std::string checkpoint_of(const std::string& text) {
    Simulation sim(load_parameters(write(text), {}), Comm::world());
    sim.step();
    sim.write_checkpoint();
    return sim.last_checkpoint();
  }
  // The error of restarting the run of `text` from `checkpoint` and running it to its end, less
  // the checkpoint's path (checked to come first), or "no error".
  std::string restart_error(const std::string& text, const std::vector<std::string>& sets, const std::string& checkpoint) {
    try {
      Simulation sim(load_parameters(write(text), sets), Comm::world());
      sim.restart(checkpoint);
      sim.run();
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << "not one line: " << m;
      EXPECT_EQ(m.rfind(checkpoint + ": ", 0), 0u) << "does not name the checkpoint first: " << m;
      return m.substr(std::min(m.size(), checkpoint.size() + 2));
    }
    return std::string("no error");
  }
  // A copy of `checkpoint` changed by `edit` (given the file, open for writing) and sealed again
  // (a new checksum header): a hand-made file that passes the integrity check, so only the
  // restart's own checks can refuse it.
  std::string tampered(const std::string& checkpoint, const std::function<void(hid_t)>& edit) {
    const std::string path = (dir_ / ("tampered" + std::to_string(files_++) + ".h5")).string();
    fs::copy_file(checkpoint, path);
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(file, 0) << path;
    edit(file);
    H5Fclose(file);
    EXPECT_TRUE(io::seal_snapshot(path)) << path;
    return path;
  }
  // The same with the checkpoint state KEY (an attribute of /checkpoint) set to `value`.
  std::string tampered(const std::string& checkpoint, const std::string& key, double value) {
    return tampered(checkpoint, [&](hid_t file) {
      const hid_t group = H5Gopen2(file, "checkpoint", H5P_DEFAULT);
      const hid_t attr = H5Aopen(group, key.c_str(), H5P_DEFAULT);
      EXPECT_GE(attr, 0) << "the checkpoint has no state " << key;
      EXPECT_GE(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), 0) << key;
      H5Aclose(attr);
      H5Gclose(group);
    });
  }
  fs::path dir_;
  int files_ = 0;
};

}  // namespace

TEST_F(BadInput, GivenTheGoodFile_ThenThereIsNoError) {
  // Sanity check of the fixture: the good file sets up (and creates its output directory).
  EXPECT_EQ(error_of(kGood), "no error");
}

TEST_F(BadInput, UnknownKey) {
  EXPECT_EQ(error_of(with("[time]\n", "[time]\nfrobnicate = 3\n")), "FILE:10: time.frobnicate: unknown key");
}

TEST_F(BadInput, MisspeltKeySuggestsTheClosestName) {
  EXPECT_EQ(error_of(with("gamma = 1.4", "gama = 1.4")),
            "FILE:12: hydro.gama: unknown key (did you mean hydro.gamma?)");
}

TEST_F(BadInput, WrongType) {
  EXPECT_EQ(error_of(with("stop_time = 0.01", "stop_time = \"soon\"")).substr(0, 27), "FILE:10: time.stop_time: ex");
}

TEST_F(BadInput, GammaNotAboveOne) {
  EXPECT_EQ(error_of(with("gamma = 1.4", "gamma = 1.0")), "FILE:12: hydro.gamma: must be > 1 (got 1)");
}

TEST_F(BadInput, NonPositiveDensityOrPressureInAState) {
  EXPECT_EQ(error_of(with("left = [1.0, 0.0, 1.0]", "left = [-1.0, 0.0, 1.0]")).substr(0, 48),
            "FILE:4: problem.shock_tube.left: density must be");
  EXPECT_EQ(error_of(with("right = [0.125, 0.0, 0.1]", "right = [0.125, 0.0, 0.0]")).substr(0, 50),
            "FILE:5: problem.shock_tube.right: pressure must be");
}

TEST_F(BadInput, RootDimsBelowOneOrZeroWidthDomain) {
  EXPECT_EQ(error_of(with("root_dims = [64, 1, 1]", "root_dims = [64, 0, 1]")).substr(0, 31),
            "FILE:7: domain.root_dims: every");
  EXPECT_EQ(error_of(with("[domain]\n", "[domain]\nlo = [0.0, 0.0, 0.0]\nhi = [0.0, 1.0, 1.0]\n")),
            "FILE:8: domain.hi: the domain has zero or negative width along x");
}

TEST_F(BadInput, UnknownProblemListsTheKnownOnes) {
  const std::string m = error_of(with("name = \"shock_tube\"", "name = \"shok_tube\""));
  EXPECT_EQ(m.substr(0, 50), "FILE:2: problem.name: unknown problem \"shok_tube\" ");
  EXPECT_NE(m.find("blast"), std::string::npos);
  EXPECT_NE(m.find("shock_tube"), std::string::npos);
}

TEST_F(BadInput, UnknownBoundaryType) {
  EXPECT_EQ(error_of(with("[\"outflow\", \"outflow\"]", "[\"outflow\", \"sticky\"]")).substr(0, 55),
            "FILE:8: domain.boundary.x: unknown value \"sticky\" in el");
}

TEST_F(BadInput, OutputDirectoryThatCannotBeCreated) {
  const std::string blocker = (dir_ / "a_file").string();
  std::ofstream(blocker) << "x";
  const std::string bad = blocker + "/sub";
  std::string t = kGood;
  t.replace(t.find("dir = \"OUT\""), 11, "dir = \"" + bad + "\"");
  const std::string m = error_of(t);
  const std::string expected = bad + ": cannot create output directory (";
  EXPECT_EQ(m.substr(0, expected.size()), expected);
}

TEST_F(BadInput, NotValidToml) {
  EXPECT_EQ(error_of(with("stop_time = 0.01", "stop_time = = 0.01")).substr(0, 26), "FILE:10:13: invalid TOML: ");
}

TEST_F(BadInput, OverrideOfAnUnknownKey) {
  EXPECT_EQ(error_of(kGood, {"hydro.gama=1.4"}), "--set hydro.gama: unknown key (did you mean hydro.gamma?)");
}

TEST_F(BadInput, KeysOfAnotherGenerator) {
  EXPECT_EQ(error_of(with("[domain]\n", "[problem.blast]\nradius = 0.2\n[domain]\n")),
            "FILE:7: problem.blast.radius: belongs to another generator (problem.name = \"shock_tube\")");
}

TEST_F(BadInput, RootDimsNotDivisibleByTheBlockingFactor) {
  EXPECT_EQ(error_of(with("root_dims = [64, 1, 1]", "root_dims = [66, 1, 1]")),
            "FILE:7: domain.root_dims: root_dims along x (66) is not a multiple of mesh.blocking_factor (4)");
}

TEST_F(BadInput, DeconvolvedGreensFunctionWithIsolatedGravity) {
  EXPECT_EQ(error_of(kGood, {"gravity.enabled=true", "gravity.boundary=\"isolated\"",
                             "gravity.green_function=\"deconvolved\""}),
            "--set gravity.green_function: deconvolved needs gravity.boundary = \"periodic\"");
}

TEST_F(BadInput, ContinuousGreensFunctionWithIsolatedGravity) {
  EXPECT_EQ(error_of(kGood, {"gravity.enabled=true", "gravity.boundary=\"isolated\"",
                             "gravity.green_function=\"continuous\""}),
            "--set gravity.green_function: continuous needs gravity.boundary = \"periodic\"");
}

// A checkpoint restarted with other physics in the parameter file gets one line naming the
// checkpoint and what differs; it never continues silently with the other physics.
TEST_F(BadInput, CheckpointRestartedWithOtherPhysics) {
  std::string statik = kGood;
  statik.replace(statik.find("stop_time = 0.01\n"), 17, "max_cycles = 3\n");
  const std::string comoving = statik + "[cosmology]\nenabled = true\ninitial_redshift = 10.0\n";
  const std::string statik_cp = checkpoint_of(statik), comoving_cp = checkpoint_of(comoving);
  // The fixture's sanity: each restarts with its own parameter file.
  EXPECT_EQ(restart_error(statik, {}, statik_cp), "no error");
  EXPECT_EQ(restart_error(comoving, {}, comoving_cp), "no error");
  EXPECT_EQ(restart_error(comoving, {}, statik_cp),
            "written by a run with cosmology off; the parameter file has cosmology.enabled = true");
  EXPECT_EQ(restart_error(statik, {}, comoving_cp),
            "written by a run with cosmology on; the parameter file has cosmology.enabled = false");
  EXPECT_EQ(restart_error(comoving, {"cosmology.omega_matter=0.25", "cosmology.omega_lambda=0.75"}, comoving_cp),
            "written with cosmology.omega_matter = 0.29999999999999999; the parameter file has 0.25");
  EXPECT_EQ(restart_error(comoving, {"cosmology.box_size=10.0"}, comoving_cp).substr(0, 31), "written with cosmology.box_size");
  EXPECT_EQ(restart_error(statik, {"hydro.gamma=1.6"}, statik_cp),
            "written with hydro.gamma = 1.3999999999999999; the parameter file has 1.6000000000000001");
  EXPECT_EQ(restart_error(statik, {"hydro.dual_energy=true"}, statik_cp),
            "has no dataset conserved_internal_energy_density (a run with other fields?)");
  std::string dual = statik;
  dual.replace(dual.find("gamma = 1.4"), 11, "gamma = 1.4\ndual_energy = true");
  EXPECT_EQ(restart_error(statik, {}, checkpoint_of(dual)),
            "evolves the field internal_energy_density, which this run does not (hydro.dual_energy or the problem's "
            "scalars differ)");
}

// A checkpoint whose state values no run can have written (sealed again, so they pass the checksum)
// is refused in one line naming the checkpoint and the key; before, the restart converted them to
// integers unchecked (undefined behaviour for NaN or 1e300) and ran on.
TEST_F(BadInput, CheckpointWithImpossibleStateValues) {
  std::string statik = kGood;
  statik.replace(statik.find("stop_time = 0.01\n"), 17, "max_cycles = 3\n");
  const std::string cp = checkpoint_of(statik);
  // The fixture's sanity: sealed again untouched, or with a counter changed to another whole
  // number, the checkpoint restarts.
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, [](hid_t) {})), "no error");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "regrids", 5.0)), "no error");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "time", inf)), "checkpoint state time = inf is not finite");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "cycle", nan)), "checkpoint state cycle = nan is not finite");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "checkpoint_count", 1e300)),
            "checkpoint state checkpoint_count = 1.0000000000000001e+300 is not a whole number from 0 to 2147483647");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "output_count", -1.0)),
            "checkpoint state output_count = -1 is not a whole number from 0 to 2147483647");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "next_output_time", 0.5)),
            "checkpoint state next_output_time = 0.5 is not a whole number from 0 to 9007199254740992");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "level_steps_0", 1e19)),
            "checkpoint state level_steps_0 = 1e+19 is not a whole number from 0 to 9007199254740992");
  EXPECT_EQ(restart_error(statik, {}, tampered(cp, "mean_density", nan)), "checkpoint state mean_density = nan is not finite");
}

// The same for the particles of a checkpoint: a non-finite mass, position or velocity is refused
// naming the particle; before, a NaN position stopped the restart with "error: internal:
// Particles: particle 1 has a non-finite position", naming no file.
TEST_F(BadInput, CheckpointWithNonFiniteParticles) {
  std::ifstream in(std::string(STRATA_SOURCE_DIR) + "/problems/gravity/two_body.toml");
  std::string two_body(std::istreambuf_iterator<char>(in), {});
  two_body.replace(two_body.find("dir = \"output/two_body\""), 24, "dir = \"OUT\"");
  two_body.replace(two_body.find("[time]\n"), 7, "[time]\nmax_cycles = 2\n");
  const std::string cp = checkpoint_of(two_body);
  // Element `at` of dataset /particles/NAME set to `v`.
  auto particle = [&](const char* name, std::size_t at, double v) {
    return tampered(cp, [=](hid_t file) {
      const hid_t set = H5Dopen2(file, (std::string("particles/") + name).c_str(), H5P_DEFAULT);
      ASSERT_GE(set, 0) << name;
      const hid_t space = H5Dget_space(set);
      std::vector<double> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
      H5Sclose(space);
      ASSERT_LT(at, values.size());
      H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
      values[at] = v;
      EXPECT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
      H5Dclose(set);
    });
  };
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  // The fixture's sanity: a finite change restarts.
  EXPECT_EQ(restart_error(two_body, {}, particle("velocity", 0, 0.25)), "no error");
  EXPECT_EQ(restart_error(two_body, {}, particle("position", 0, nan)), "/particles/position of particle 0 is nan");
  EXPECT_EQ(restart_error(two_body, {}, particle("velocity", 5, -inf)), "/particles/velocity of particle 1 is -inf");
  EXPECT_EQ(restart_error(two_body, {}, particle("mass", 1, inf)), "/particles/mass of particle 1 is inf");
}
