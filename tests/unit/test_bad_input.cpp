// Bad input stops before anything is written, with one line naming the file, line and key
// (or the path): every case of the foundation issue.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "strata/core/error.hpp"
#include "strata/driver/simulation.hpp"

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
  fs::path dir_;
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
