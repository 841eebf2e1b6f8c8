// The GADGET reader (cosmology/gadget.hpp) and the gadget_ic generator: synthetic files in every
// supported layout (format 1 and 2, both byte orders, float32/float64, 32/64-bit ids, a 2-file
// set, HDF5 written with the HDF5 C API) read back exactly; truncated, corrupted and inconsistent
// files give one-line errors naming the file; the reference GADGET-4 snapshot's counts, header
// and total mass in code units; the generator's deposit conserves mass, momentum and thermal
// energy and does not depend on the root level's tiling; its parameter cross-checks.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "not_run.hpp"
#include "particle_fixtures.hpp"
#include "strata/core/error.hpp"
#include "strata/cosmology/gadget.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/mesh/level.hpp"
#include "strata/problems/problem.hpp"

using namespace strata;
using namespace strata::cosmology;
namespace fs = std::filesystem;

namespace {

// The GADGET-4 reference run beside the checkout, or STRATA_SPH_REFERENCE (as tools/test_tools.py).
const std::string kReference = std::getenv("STRATA_SPH_REFERENCE") != nullptr
                                   ? std::string(std::getenv("STRATA_SPH_REFERENCE")) + "/"
                                   : std::string(STRATA_SOURCE_DIR) + "/../shared/reference/sph/lcdm_gas/";

// ---------------------------------------------------------------------------------------------
// A synthetic snapshot: values exactly representable in float32, so every layout reads back exactly.
struct Synthetic {
  std::array<std::uint64_t, 6> count{};  // this file
  std::array<std::uint64_t, 6> total{};  // NumPart_Total (set = count for one file)
  std::array<double, 6> mass_table{};
  double time = 0.125, redshift = 7.0, box = 50000.0, omega0 = 0.3, omega_lambda = 0.7, h = 0.7;
  int num_files = 1;
  std::vector<double> pos, vel, masses, u;  // masses: of the types with mass_table 0, in type order
  std::vector<std::int64_t> ids;
  std::uint64_t n() const {
    std::uint64_t s = 0;
    for (auto c : count) s += c;
    return s;
  }
};

// `counts` per type; types with a non-zero `table` entry share that mass. `first_id` offsets ids.
Synthetic make(std::array<std::uint64_t, 6> counts, std::array<double, 6> table, std::int64_t first_id = 1,
               std::int64_t id_scale = 1) {
  Synthetic s;
  s.count = counts;
  s.total = counts;
  s.mass_table = table;
  const std::uint64_t n = s.n();
  for (std::uint64_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      s.pos.push_back(double((first_id + std::int64_t(i)) * 37 % 4000) * 12.5 + 0.25 * d);
      s.vel.push_back(double(std::int64_t(i * 13 + std::uint64_t(d)) % 200 - 100) * 1.5);
    }
    s.ids.push_back((first_id + std::int64_t(i)) * id_scale);
  }
  for (int t = 0; t < 6; ++t)
    if (table[t] == 0.0)
      for (std::uint64_t i = 0; i < counts[t]; ++i) s.masses.push_back(0.5 + 0.125 * double(i % 16) + t);
  for (std::uint64_t i = 0; i < counts[0]; ++i) s.u.push_back(10.0 + 0.5 * double(i));
  return s;
}

// ---------------------------------------------------------------------------------------------
// Binary writer (format 1 and 2).
struct BinaryOptions {
  int format = 1;
  bool big_endian = false;
  bool doubles = false;
  bool id64 = false;
};

class Bytes {
 public:
  explicit Bytes(bool swap) : swap_(swap) {}
  template <class T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    data.insert(data.end(), b, b + sizeof(T));
  }
  std::vector<unsigned char> data;

 private:
  bool swap_;
};

bool swap_for(bool big_endian) { return big_endian != (std::endian::native == std::endian::big); }

void write_binary(const std::string& path, const Synthetic& s, const BinaryOptions& o) {
  const bool swap = swap_for(o.big_endian);
  std::ofstream out(path, std::ios::binary);
  auto record = [&](const std::string& label, const Bytes& b) {
    if (o.format == 2) {
      Bytes l(swap);
      for (int i = 0; i < 4; ++i) l.data.push_back(static_cast<unsigned char>(i < int(label.size()) ? label[std::size_t(i)] : ' '));
      l.put<std::uint32_t>(std::uint32_t(b.data.size() + 8));
      Bytes m(swap);
      m.put<std::uint32_t>(8);
      out.write(reinterpret_cast<const char*>(m.data.data()), 4);
      out.write(reinterpret_cast<const char*>(l.data.data()), 8);
      out.write(reinterpret_cast<const char*>(m.data.data()), 4);
    }
    Bytes m(swap);
    m.put<std::uint32_t>(std::uint32_t(b.data.size()));
    out.write(reinterpret_cast<const char*>(m.data.data()), 4);
    out.write(reinterpret_cast<const char*>(b.data.data()), std::streamsize(b.data.size()));
    out.write(reinterpret_cast<const char*>(m.data.data()), 4);
  };
  Bytes h(swap);
  for (int t = 0; t < 6; ++t) h.put<std::int32_t>(std::int32_t(s.count[t]));
  for (int t = 0; t < 6; ++t) h.put<double>(s.mass_table[t]);
  h.put<double>(s.time);
  h.put<double>(s.redshift);
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(0);
  for (int t = 0; t < 6; ++t) h.put<std::uint32_t>(std::uint32_t(s.total[t] & 0xffffffffu));
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(s.num_files);
  h.put<double>(s.box);
  h.put<double>(s.omega0);
  h.put<double>(s.omega_lambda);
  h.put<double>(s.h);
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(0);
  for (int t = 0; t < 6; ++t) h.put<std::uint32_t>(std::uint32_t(s.total[t] >> 32));
  h.put<std::int32_t>(0);
  h.data.resize(256, 0);
  record("HEAD", h);
  auto reals = [&](const std::vector<double>& v) {
    Bytes b(swap);
    for (double x : v) o.doubles ? b.put<double>(x) : b.put<float>(float(x));
    return b;
  };
  record("POS", reals(s.pos));
  record("VEL", reals(s.vel));
  Bytes ids(swap);
  for (auto id : s.ids) o.id64 ? ids.put<std::uint64_t>(std::uint64_t(id)) : ids.put<std::uint32_t>(std::uint32_t(id));
  record("ID", ids);
  if (!s.masses.empty()) record("MASS", reals(s.masses));
  if (s.count[0] > 0) record("U", reals(s.u));
  if (o.format == 2) record("RHO", reals(std::vector<double>(s.count[0], 1.0)));  // an unknown block is skipped
}

// ---------------------------------------------------------------------------------------------
// HDF5 writer (GADGET-4 layout: float32 data, uint32 ids; omega_in_header = GADGET-2/3 layout).
struct Hdf5Options {
  bool omega_in_header = false;
  int ntypes = 6;
  bool units = true;
  bool drop_velocities = false;
};

void attr(hid_t loc, const char* name, hid_t type, const void* data, hsize_t n) {
  hid_t space = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, data);
  H5Aclose(a);
  H5Sclose(space);
}
void attr(hid_t loc, const char* name, double v) { attr(loc, name, H5T_NATIVE_DOUBLE, &v, 0); }

void dataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* data, hsize_t rows, hsize_t cols) {
  hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  hid_t d = H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(space);
}

void write_hdf5(const std::string& path, const Synthetic& s, const Hdf5Options& o = {}) {
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t h = H5Gcreate2(f, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t nt = hsize_t(o.ntypes);
  std::vector<std::uint32_t> this_file(s.count.begin(), s.count.begin() + o.ntypes);
  std::vector<std::uint64_t> total(s.total.begin(), s.total.begin() + o.ntypes);
  attr(h, "NumPart_ThisFile", H5T_NATIVE_UINT32, this_file.data(), nt);
  attr(h, "NumPart_Total", H5T_NATIVE_UINT64, total.data(), nt);
  attr(h, "MassTable", H5T_NATIVE_DOUBLE, s.mass_table.data(), nt);
  attr(h, "Time", s.time);
  attr(h, "Redshift", s.redshift);
  attr(h, "BoxSize", s.box);
  const int files = s.num_files;
  attr(h, "NumFilesPerSnapshot", H5T_NATIVE_INT, &files, 0);
  hid_t p = H5Gcreate2(f, "Parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hid_t omega_loc = o.omega_in_header ? h : p;
  attr(omega_loc, "Omega0", s.omega0);
  attr(omega_loc, "OmegaLambda", s.omega_lambda);
  attr(omega_loc, "HubbleParam", s.h);
  if (o.units) {
    attr(p, "UnitLength_in_cm", 3.085678e24);  // Mpc/h, not the default
    attr(p, "UnitMass_in_g", 1.989e43);
    attr(p, "UnitVelocity_in_cm_per_s", 1e5);
  }
  H5Gclose(p);
  H5Gclose(h);
  std::uint64_t first = 0, first_mass = 0;
  for (int t = 0; t < 6; ++t) {
    const std::uint64_t n = s.count[t];
    if (n == 0) continue;
    const std::string g = "PartType" + std::to_string(t);
    hid_t grp = H5Gcreate2(f, g.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    dataset(grp, "Coordinates", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, s.pos.data() + 3 * first, n, 3);
    if (!o.drop_velocities) dataset(grp, "Velocities", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, s.vel.data() + 3 * first, n, 3);
    dataset(grp, "ParticleIDs", H5T_STD_U32LE, H5T_NATIVE_INT64, s.ids.data() + first, n, 1);
    if (s.mass_table[t] == 0.0) {
      dataset(grp, "Masses", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, s.masses.data() + first_mass, n, 1);
      first_mass += n;
    }
    if (t == 0) dataset(grp, "InternalEnergy", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, s.u.data(), n, 1);
    H5Gclose(grp);
    first += n;
  }
  H5Fclose(f);
}

// ---------------------------------------------------------------------------------------------
// The expected reading of one synthetic file: gas, then types 1–5 merged.
void expect_matches(const GadgetSnapshot& r, const Synthetic& s) {
  EXPECT_DOUBLE_EQ(r.header.time, s.time);
  EXPECT_DOUBLE_EQ(r.header.redshift, s.redshift);
  EXPECT_DOUBLE_EQ(r.header.box_size, s.box);
  EXPECT_DOUBLE_EQ(r.header.omega0, s.omega0);
  EXPECT_DOUBLE_EQ(r.header.omega_lambda, s.omega_lambda);
  EXPECT_DOUBLE_EQ(r.header.hubble_param, s.h);
  for (int t = 0; t < 6; ++t) EXPECT_EQ(r.header.count[t], s.total[t]) << "type " << t;
  ASSERT_EQ(r.gas.size(), s.count[0]);
  std::uint64_t others = 0;
  for (int t = 1; t < 6; ++t) others += s.count[t];
  ASSERT_EQ(r.collisionless.size(), others);
  std::uint64_t first_mass = 0;
  std::uint64_t i = 0;
  for (int t = 0; t < 6; ++t) {
    for (std::uint64_t q = 0; q < s.count[t]; ++q, ++i) {
      const GadgetSpecies& sp = t == 0 ? r.gas : r.collisionless;
      const std::size_t j = t == 0 ? q : std::size_t(i - s.count[0]);
      for (int d = 0; d < 3; ++d) {
        ASSERT_EQ(sp.position[3 * j + std::size_t(d)], s.pos[3 * i + std::size_t(d)]) << "particle " << i;
        ASSERT_EQ(sp.velocity[3 * j + std::size_t(d)], s.vel[3 * i + std::size_t(d)]) << "particle " << i;
      }
      ASSERT_EQ(sp.id[j], s.ids[i]);
      const double m = s.mass_table[t] != 0.0 ? s.mass_table[t] : s.masses[first_mass + q];
      ASSERT_EQ(sp.mass[j], m) << "particle " << i;
      if (t == 0) {
        ASSERT_EQ(r.gas.internal_energy[q], s.u[q]);
      }
    }
    if (s.mass_table[t] == 0.0) first_mass += s.count[t];
  }
}

// Runs f, which must throw InputError with a one-line message containing every one of `parts`.
template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError (wanted: " << parts[0] << ")";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    for (const std::string& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "\"" << p << "\" not in: " << m;
  }
}

class Gadget : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("strata_gadget_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

const std::array<std::uint64_t, 6> kCounts = {5, 7, 0, 0, 3, 0};
const std::array<double, 6> kTable = {0.0, 2.5, 0.0, 0.0, 0.0, 0.0};

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_F(Gadget, BinaryFormatsReadBackExactly) {
  for (int format : {1, 2})
    for (bool big : {false, true})
      for (bool doubles : {false, true})
        for (bool id64 : {false, true}) {
          SCOPED_TRACE("format " + std::to_string(format) + (big ? " big" : " little") + "-endian" +
                       (doubles ? " float64" : " float32") + (id64 ? " 64-bit ids" : " 32-bit ids"));
          Synthetic s = make(kCounts, kTable, 1, id64 ? (std::int64_t(1) << 33) : 1);
          const std::string file = path("snap_" + std::to_string(format) + std::to_string(big) + std::to_string(doubles) + std::to_string(id64));
          write_binary(file, s, {format, big, doubles, id64});
          const GadgetSnapshot r = read_gadget(file);
          EXPECT_EQ(r.header.format, format == 1 ? GadgetFormat::Format1 : GadgetFormat::Format2);
          EXPECT_EQ(r.header.big_endian, big);
          EXPECT_FALSE(r.header.units_from_file);
          EXPECT_DOUBLE_EQ(r.header.unit_length_cm, 3.085678e21);
          expect_matches(r, s);
          const GadgetHeader h = read_gadget_header(file);
          EXPECT_EQ(h.count, r.header.count);
          EXPECT_DOUBLE_EQ(h.time, s.time);
        }
}

TEST_F(Gadget, DarkMatterOnlyFileWithoutMassOrEnergyBlocks) {
  const Synthetic s = make({0, 9, 0, 0, 0, 0}, {0, 3.0, 0, 0, 0, 0});
  write_binary(path("dm"), s, {1, false, false, false});
  const GadgetSnapshot r = read_gadget(path("dm"));
  EXPECT_EQ(r.gas.size(), 0u);
  expect_matches(r, s);
}

TEST_F(Gadget, TwoFileSetIsConcatenatedPerType) {
  Synthetic a = make({3, 4, 0, 0, 2, 0}, kTable, 1);
  Synthetic b = make({2, 5, 0, 0, 1, 0}, kTable, 100);
  for (Synthetic* s : {&a, &b}) {
    s->num_files = 2;
    s->total = {5, 9, 0, 0, 3, 0};
  }
  write_binary(path("set.0"), a, {2, true, false, false});
  write_binary(path("set.1"), b, {2, true, false, false});
  for (const std::string& name : {path("set"), path("set.0")}) {
    const GadgetSnapshot r = read_gadget(name);
    ASSERT_EQ(r.gas.size(), 5u);
    ASSERT_EQ(r.collisionless.size(), 12u);
    // Gas: a's 3 then b's 2; collisionless: type 1 of a, of b, then type 4 of a, of b.
    EXPECT_EQ(r.gas.id, (std::vector<std::int64_t>{1, 2, 3, 100, 101}));
    EXPECT_EQ(r.collisionless.id, (std::vector<std::int64_t>{4, 5, 6, 7, 102, 103, 104, 105, 106, 8, 9, 107}));
    EXPECT_EQ(r.gas.internal_energy, (std::vector<double>{10, 10.5, 11, 10, 10.5}));
    EXPECT_EQ(r.collisionless.mass[0], 2.5);
    EXPECT_EQ(r.collisionless.mass[9], a.masses[3]);   // a's first type-4 mass (after its 3 gas masses)
    EXPECT_EQ(r.collisionless.mass[11], b.masses[2]);  // b's type-4 mass
    EXPECT_EQ(r.collisionless.position[3 * 4], b.pos[3 * 2]);  // b's first type-1 particle
  }
  // A set with a file missing, and with files that do not add up to NumPart_Total.
  fs::remove(path("set.1"));
  expect_input_error([&] { read_gadget(path("set")); }, {path("set.1"), "no such file"});
  b.count = {2, 4, 0, 0, 1, 0};
  b.pos.resize(3 * 7);
  b.vel.resize(3 * 7);
  b.ids.resize(7);
  b.masses.resize(3);
  write_binary(path("set.1"), b, {2, true, false, false});
  expect_input_error([&] { read_gadget(path("set")); }, {path("set.0"), "type 1", "8 particles", "NumPart_Total says 9"});
  // A multi-file header in a file not named as a set.
  fs::copy_file(path("set.0"), path("lonely"));
  expect_input_error([&] { read_gadget(path("lonely")); }, {path("lonely"), "NumFilesPerSnapshot = 2"});
}

TEST_F(Gadget, Hdf5ReadsBackExactly) {
  {
    SCOPED_TRACE("GADGET-4 layout: NTYPES = 2 attribute arrays, cosmology and units in Parameters");
    Synthetic s = make({6, 8, 0, 0, 0, 0}, {0, 4.25, 0, 0, 0, 0});
    write_hdf5(path("g4.hdf5"), s, {false, 2, true, false});
    const GadgetSnapshot r = read_gadget(path("g4.hdf5"));
    EXPECT_EQ(r.header.format, GadgetFormat::Hdf5);
    EXPECT_TRUE(r.header.units_from_file);
    EXPECT_DOUBLE_EQ(r.header.unit_length_cm, 3.085678e24);
    EXPECT_DOUBLE_EQ(box_size_mpc_h(r.header), 50000.0 * 3.085678e24 / 3.0856775814913673e24);
    expect_matches(r, s);
  }
  {
    SCOPED_TRACE("GADGET-2/3 layout: 6 types, cosmology in the Header, default units");
    Synthetic s = make(kCounts, kTable);
    write_hdf5(path("g2.hdf5"), s, {true, 6, false, false});
    const GadgetSnapshot r = read_gadget(path("g2.hdf5"));
    EXPECT_FALSE(r.header.units_from_file);
    EXPECT_DOUBLE_EQ(r.header.unit_mass_g, 1.989e43);
    expect_matches(r, s);
  }
  {
    SCOPED_TRACE("a 2-file HDF5 set named base.0.hdf5");
    Synthetic a = make({2, 3, 0, 0, 0, 0}, {0, 1.5, 0, 0, 0, 0}, 1);
    Synthetic b = make({1, 2, 0, 0, 0, 0}, {0, 1.5, 0, 0, 0, 0}, 50);
    for (Synthetic* s : {&a, &b}) {
      s->num_files = 2;
      s->total = {3, 5, 0, 0, 0, 0};
    }
    write_hdf5(path("h.0.hdf5"), a);
    write_hdf5(path("h.1.hdf5"), b);
    for (const std::string& name : {path("h.0.hdf5"), path("h")}) {
      const GadgetSnapshot r = read_gadget(name);
      EXPECT_EQ(r.gas.id, (std::vector<std::int64_t>{1, 2, 50}));
      EXPECT_EQ(r.collisionless.id, (std::vector<std::int64_t>{3, 4, 5, 51, 52}));
    }
  }
}

TEST_F(Gadget, BrokenFilesGiveOneLineErrors) {
  const Synthetic s = make(kCounts, kTable);
  expect_input_error([&] { read_gadget(path("absent")); }, {path("absent"), "no such file"});
  {
    std::ofstream(path("text")) << "this is not a snapshot\n";
    expect_input_error([&] { read_gadget(path("text")); }, {path("text"), "unknown format"});
  }
  write_binary(path("good"), s, {1, false, false, false});
  const auto size = fs::file_size(path("good"));
  {
    fs::copy_file(path("good"), path("truncated"));
    fs::resize_file(path("truncated"), size - 10);
    expect_input_error([&] { read_gadget(path("truncated")); }, {path("truncated"), "truncated record"});
  }
  {
    fs::copy_file(path("good"), path("marker"));
    std::fstream f(path("marker"), std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(4 + 256);  // the header's trailing marker
    const std::uint32_t bad = 255;
    f.write(reinterpret_cast<const char*>(&bad), 4);
    f.close();
    expect_input_error([&] { read_gadget(path("marker")); }, {path("marker"), "inconsistent record markers", "256", "255"});
  }
  {
    Synthetic wrong = s;
    wrong.total[1] = 8;  // NumPart_Total disagrees with the file's count
    write_binary(path("counts"), wrong, {1, false, false, false});
    expect_input_error([&] { read_gadget(path("counts")); }, {path("counts"), "type 1", "NumPart_Total says 8"});
  }
  {
    Synthetic wrong = s;
    wrong.pos.resize(wrong.pos.size() - 3);  // one position short
    write_binary(path("short_pos"), wrong, {2, false, true, false});
    expect_input_error([&] { read_gadget(path("short_pos")); }, {path("short_pos"), "POS block"});
  }
  {
    Synthetic wrong = s;
    wrong.masses.clear();  // no MASS block although types 0 and 4 need one (format 1: U is read as MASS)
    wrong.u.clear();
    wrong.count[0] = 0;
    wrong.total[0] = 0;
    wrong.pos.erase(wrong.pos.begin(), wrong.pos.begin() + 15);
    wrong.vel.erase(wrong.vel.begin(), wrong.vel.begin() + 15);
    wrong.ids.erase(wrong.ids.begin(), wrong.ids.begin() + 5);
    write_binary(path("no_mass"), wrong, {2, false, false, false});
    expect_input_error([&] { read_gadget(path("no_mass")); }, {path("no_mass"), "no MASS block"});
  }
  {
    write_hdf5(path("novel.hdf5"), s, {false, 6, true, true});
    expect_input_error([&] { read_gadget(path("novel.hdf5")); }, {path("novel.hdf5"), "missing dataset PartType0/Velocities"});
  }
  {
    // HDF5 without a Header group.
    hid_t f = H5Fcreate(path("empty.hdf5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
    expect_input_error([&] { read_gadget(path("empty.hdf5")); }, {path("empty.hdf5"), "no Header group"});
  }
}

TEST_F(Gadget, CodeUnitConversion) {
  // One particle of the mean mass of a 1-particle box: code mass 1 when the file's units agree
  // with Strata's constants (here: the mass computed from Strata's G and Mpc).
  const Cosmology model(0.3, 0.7, 0.04, 0.7);
  const CodeUnits u = code_units(model, 50.0);
  GadgetHeader h;
  h.time = 0.25;
  h.hubble_param = 0.7;
  h.box_size = 50000.0;
  h.unit_length_cm = kMpcCm / 1000.0;
  const GadgetConversion c = code_conversion(h, u);
  EXPECT_DOUBLE_EQ(c.position, 1.0 / 50000.0);
  EXPECT_NEAR(c.mass * (u.mass * 0.7 / h.unit_mass_g), 1.0, 1e-14);
  // w = 100 km/s at a = 1/4 is a peculiar 50 km/s.
  EXPECT_NEAR(100.0 * c.velocity * u.velocity, 50.0e5, 1e-6);
  EXPECT_NEAR(c.energy * u.energy, 1e10, 1e-3);
  EXPECT_NEAR(box_size_mpc_h(h), 50.0, 1e-12);
}

TEST_F(Gadget, ReferenceSnapshot) {
  const std::string file = kReference + "snapshot_z10_start.hdf5";
  STRATA_REQUIRE_INPUT(file);
  GadgetSnapshot s = read_gadget(file);
  EXPECT_EQ(s.header.format, GadgetFormat::Hdf5);
  EXPECT_EQ(s.gas.size(), 32768u);
  EXPECT_EQ(s.collisionless.size(), 32768u);
  EXPECT_EQ(s.gas.internal_energy.size(), 32768u);
  EXPECT_NEAR(s.header.time, 0.090909091, 1e-9);
  EXPECT_NEAR(s.header.redshift, 10.0, 1e-7);
  EXPECT_DOUBLE_EQ(s.header.box_size, 50000.0);
  EXPECT_DOUBLE_EQ(s.header.omega0, 0.3);
  EXPECT_DOUBLE_EQ(s.header.omega_lambda, 0.7);
  EXPECT_DOUBLE_EQ(s.header.hubble_param, 0.7);
  EXPECT_DOUBLE_EQ(s.header.omega_baryon, 0.04);
  EXPECT_TRUE(s.header.units_from_file);
  EXPECT_NEAR(box_size_mpc_h(s.header), 50.0, 1e-5);
  EXPECT_NEAR(s.collisionless.mass[0], 27.52057189, 1e-7);
  EXPECT_NEAR(s.gas.mass[0], 4.233934, 1e-6);
  EXPECT_NEAR(s.gas.internal_energy[0], 10.1529, 1e-3);

  const CodeUnits u = code_units(Cosmology(0.3, 0.7, 0.04, 0.7), 50.0);
  to_code_units(s, u);
  double gas = 0, dm = 0;
  for (double m : s.gas.mass) gas += m;
  for (double m : s.collisionless.mass) dm += m;
  std::printf("reference snapshot: total mass in code units %.8f (gas %.8f, dark matter %.8f)\n", gas + dm, gas, dm);
  EXPECT_NEAR(gas + dm, 1.0, 1e-3);  // 1.000075: GADGET's G = 6.6738e-8 against CODATA 6.67430e-8
  EXPECT_NEAR(gas / (gas + dm), 0.04 / 0.3, 1e-6);
  for (double x : s.gas.position) ASSERT_TRUE(x >= 0.0 && x < 1.0);
  // 1000 K with mu = 1.2195 at gamma = 5/3.
  EXPECT_NEAR(u.temperature(s.gas.internal_energy[0], 5.0 / 3.0, 1.2195), 1000.0, 1.0);

  const GadgetSnapshot ic = read_gadget(kReference + "ic_lcdm_gas_dm32_z10_ngenic.hdf5");
  EXPECT_EQ(ic.gas.size(), 0u);
  EXPECT_EQ(ic.collisionless.size(), 32768u);
  EXPECT_NEAR(ic.collisionless.mass[0], 31.75450602, 1e-7);
}

// ---------------------------------------------------------------------------------------------
// The generator.
namespace {

struct GenSetup {
  Params params;
  Geometry geometry;
  CosmologyContext cosmology;
};

std::string toml_for(const std::string& file, const std::string& extra_problem = "", const std::string& extra = "",
                     int n = 16) {
  const std::string dims = std::to_string(n);
  return "[problem]\nname = \"gadget_ic\"\n[problem.gadget_ic]\nfile = \"" + file + "\"\n" + extra_problem +
         "[domain]\nroot_dims = [" + dims + ", " + dims + ", " + dims + "]\n"
         "[cosmology]\nenabled = true\nomega_matter = 0.3\nomega_lambda = 0.7\nomega_baryon = 0.04\nhubble = 0.7\n"
         "box_size = 50.0\ninitial_redshift = 7.0\nmean_molecular_weight = 1.2195\n" + extra;
}

GenSetup setup(const std::string& toml, const std::string& source) {
  static const ParamSchema schema = build_schema();
  Params p = Params::parse(toml, source, schema);
  Geometry g;
  const auto dims = p.get_int_list("domain.root_dims");
  g.root_dims = {dims[0], dims[1], dims[2]};
  for (auto& f : g.boundary) f = {Boundary::Periodic, Boundary::Periodic};
  CosmologyContext c{Cosmology(p.get_real("cosmology.omega_matter"), p.get_real("cosmology.omega_lambda"),
                               p.get_real("cosmology.omega_baryon"), p.get_real("cosmology.hubble")),
                     {}, p.get_real("cosmology.box_size"), 1.0 / (1.0 + p.get_real("cosmology.initial_redshift")),
                     p.get_real("cosmology.mean_molecular_weight")};
  c.units = code_units(c.model, c.box_mpc_h);
  return {std::move(p), g, c};
}

std::unique_ptr<Problem> create(const GenSetup& s, bool cosmology = true) {
  const ProblemContext ctx{s.params, s.geometry, 5.0 / 3.0, cosmology ? &s.cosmology : nullptr};
  return ProblemRegistry::instance().find("gadget_ic")->create(ctx);
}

// Random gas in a 50 Mpc/h box (kpc/h), a = 1/8, masses such that the gas fraction is Ω_b/Ω_m.
Synthetic random_box(std::uint64_t gas, std::uint64_t dm) {
  Synthetic s;
  s.count = {gas, dm, 0, 0, 0, 0};
  s.total = s.count;
  const double total_mass = 1000.0;
  s.mass_table = {0.0, total_mass * (1.0 - 0.04 / 0.3) / double(dm), 0, 0, 0, 0};
  for (std::uint64_t i = 0; i < gas + dm; ++i) {
    for (std::uint64_t d = 0; d < 3; ++d) {
      s.pos.push_back(50000.0 * test::uniform01(i, d));
      s.vel.push_back(300.0 * (test::uniform01(i, 3 + d) - 0.5));
    }
    s.ids.push_back(std::int64_t(i) + 1);
  }
  // Gas masses vary by ±50 % about the mean, normalised to the baryon share.
  double sum = 0;
  for (std::uint64_t i = 0; i < gas; ++i) sum += (s.masses.emplace_back(0.5 + test::uniform01(i, 7)));
  for (double& m : s.masses) m *= total_mass * (0.04 / 0.3) / sum;
  for (std::uint64_t i = 0; i < gas; ++i) s.u.push_back(10.0 + 1000.0 * test::uniform01(i, 8));
  s.pos[0] = 0.0;             // on the low periodic face
  s.pos[4] = 50000.0 * 0.75;  // on a patch face
  return s;
}

struct DepositTotals {
  double mass = 0, px = 0, py = 0, pz = 0, thermal = 0;
};

// Builds a root level of `tile`-cell patches, prepares, and sums the states over its cells.
DepositTotals run_deposit(const GenSetup& s, Problem& problem, Index tile, std::vector<GasState>* cells = nullptr) {
  const Comm comm = Comm::world();
  const std::vector<Box> tiles = tile_box(s.geometry.root_box(), tile, 4);
  std::vector<int> owner(tiles.size());
  for (std::size_t p = 0; p < tiles.size(); ++p) owner[p] = int(p) % comm.size();
  Level level(s.geometry, 0, {1, 1, 1}, tiles, owner, s.geometry.ghosts(2), {{"q", -1}}, comm);
  problem.prepare(level, comm);
  const double volume = level.dx(0) * level.dx(1) * level.dx(2);
  DepositTotals t;
  if (cells) cells->assign(std::size_t(level.domain().cells()), GasState{});
  const Index n = s.geometry.root_dims[0];
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      const GasState g = problem.state({level.centre(0, i), level.centre(1, j), level.centre(2, k)},
                                       {level.dx(0), level.dx(1), level.dx(2)});
      t.mass += g.density * volume;
      t.px += g.density * g.velocity[0] * volume;
      t.py += g.density * g.velocity[1] * volume;
      t.pz += g.density * g.velocity[2] * volume;
      t.thermal += g.pressure / (2.0 / 3.0) * volume;
      if (cells) (*cells)[std::size_t(i + n * (j + n * k))] = g;
    });
  std::vector<double> v = {t.mass, t.px, t.py, t.pz, t.thermal};
  comm.sum(v);
  return {v[0], v[1], v[2], v[3], v[4]};
}

}  // namespace

TEST_F(Gadget, GeneratorDepositConservesAndIsTilingIndependent) {
  const Synthetic box = random_box(3000, 500);
  write_hdf5(path("box.hdf5"), box, {false, 2, false, false});
  // The particles' totals in code units, from the reader.
  GadgetSnapshot snap = read_gadget(path("box.hdf5"));
  const GenSetup s0 = setup(toml_for(path("box.hdf5")), path("box.toml"));
  to_code_units(snap, s0.cosmology.units);
  DepositTotals want;
  for (std::size_t q = 0; q < snap.gas.size(); ++q) {
    const double m = snap.gas.mass[q];
    want.mass += m;
    want.px += m * snap.gas.velocity[3 * q];
    want.py += m * snap.gas.velocity[3 * q + 1];
    want.pz += m * snap.gas.velocity[3 * q + 2];
    want.thermal += m * snap.gas.internal_energy[q];
  }
  for (const std::string kernel : {"tsc", "cic", "tsc smoothing = 2.5", "cic smoothing = 1.5"}) {
    SCOPED_TRACE(kernel);
    const std::string name = kernel.substr(0, 3), smoothing = kernel.size() > 3 ? kernel.substr(4) + "\n" : "";
    const GenSetup s = setup(toml_for(path("box.hdf5"), "deposit = \"" + name + "\"\n" + smoothing, "", 8),
                          path("box.toml"));
    std::vector<GasState> a, b;
    auto pa = create(s);
    const DepositTotals t = run_deposit(s, *pa, 8, &a);
    auto pb = create(s);
    run_deposit(s, *pb, 4, &b);
    double worst = 0;
    for (auto [got, ref] : {std::pair{t.mass, want.mass}, {t.px, want.px}, {t.py, want.py}, {t.pz, want.pz},
                            {t.thermal, want.thermal}})
      worst = std::max(worst, std::fabs(got - ref) / std::max(std::fabs(ref), 1e-300));
    std::printf("%s deposit: relative conservation error (mass, momentum, thermal energy) <= %.2e\n", kernel.c_str(), worst);
    EXPECT_LT(worst, 1e-12);
    EXPECT_GT(std::fabs(want.px), 1e-6 * want.mass);  // a non-trivial momentum was tested
    if (Comm::world().size() == 1) {
      for (std::size_t c = 0; c < a.size(); ++c) {
        ASSERT_EQ(a[c].density, b[c].density) << "cell " << c;
        ASSERT_EQ(a[c].velocity, b[c].velocity) << "cell " << c;
        ASSERT_EQ(a[c].pressure, b[c].pressure) << "cell " << c;
      }
    }
  }
  // The collisionless particles: every one exactly once over the ranks, in code units.
  auto p = create(s0);
  run_deposit(s0, *p, 8);
  std::vector<ParticleInit> mine;
  ASSERT_TRUE(p->distributed_particles());
  EXPECT_FALSE(p->samples_refined_levels());
  p->local_particles(mine);
  EXPECT_EQ(Comm::world().sum(std::int64_t(mine.size())), 500);
  if (!mine.empty()) {
    const std::size_t q = std::size_t(mine[0].id - 1) - 3000;
    EXPECT_DOUBLE_EQ(mine[0].mass, snap.collisionless.mass[q]);
    EXPECT_DOUBLE_EQ(mine[0].position[1], snap.collisionless.position[3 * q + 1]);
    EXPECT_DOUBLE_EQ(mine[0].velocity[2], snap.collisionless.velocity[3 * q + 2]);
  }
  double total = want.mass;
  for (double m : snap.collisionless.mass) total += m;
  EXPECT_NEAR(total, 1000.0 * 1.989e43 / 0.7 / s0.cosmology.units.mass, 1e-9 * total);
}

TEST_F(Gadget, GeneratorTemperatureGasFreeFileAndEmptyCells) {
  const Synthetic box = random_box(3000, 500);
  write_hdf5(path("box.hdf5"), box, {false, 2, false, false});
  {
    // A fixed temperature: every cell has p / ρ = (γ−1) u(T).
    const GenSetup s = setup(toml_for(path("box.hdf5"), "temperature = 2000.0\n", "", 8), path("box.toml"));
    auto p = create(s);
    std::vector<GasState> cells;
    run_deposit(s, *p, 8, &cells);
    const double e = s.cosmology.units.internal_energy(2000.0, 5.0 / 3.0, 1.2195);
    if (Comm::world().size() == 1) {
      for (const GasState& g : cells) ASSERT_NEAR(g.pressure / g.density, (2.0 / 3.0) * e, 1e-12 * e);
    }
  }
  {
    // No gas in the file: a uniform background of density Ω_b/Ω_m at 100 K.
    Synthetic dm = make({0, 8, 0, 0, 0, 0}, {0, 3.0, 0, 0, 0, 0});
    dm.redshift = 7.0;
    write_binary(path("dm"), dm, {1, false, false, false});
    const GenSetup s = setup(toml_for(path("dm")), path("dm.toml"));
    auto p = create(s);
    std::vector<GasState> cells;
    run_deposit(s, *p, 8, &cells);
    const GasState g = p->state({0.5, 0.5, 0.5}, {1.0 / 16, 1.0 / 16, 1.0 / 16});
    EXPECT_DOUBLE_EQ(g.density, 0.04 / 0.3);
    EXPECT_NEAR(s.cosmology.units.temperature(g.pressure / g.density / (2.0 / 3.0), 5.0 / 3.0, 1.2195), 100.0, 1e-9);
    std::vector<ParticleInit> all;
    p->particles(all);
    ASSERT_EQ(all.size(), 8u);
    EXPECT_DOUBLE_EQ(all[3].mass, 3.0 * 1.989e43 / 0.7 / s.cosmology.units.mass);
  }
  {
    // 20 gas particles cannot fill 16^3 cells.
    const Synthetic sparse = random_box(20, 10);
    write_hdf5(path("sparse.hdf5"), sparse, {false, 2, false, false});
    const GenSetup s = setup(toml_for(path("sparse.hdf5")), path("sparse.toml"));
    auto p = create(s);
    expect_input_error([&] { run_deposit(s, *p, 8); }, {path("sparse.hdf5"), "receive no gas mass", "finer"});
  }
}

TEST_F(Gadget, GeneratorChecksParameters) {
  const Synthetic box = random_box(3000, 500);
  write_hdf5(path("box.hdf5"), box, {false, 2, false, false});
  {
    // Relative to the parameter file's directory.
    fs::create_directories(dir_ / "sub");
    fs::copy_file(path("box.hdf5"), dir_ / "sub" / "ic.hdf5");
    const GenSetup s = setup(toml_for("sub/ic.hdf5"), path("run.toml"));
    EXPECT_NO_THROW(create(s));
    const GenSetup missing = setup(toml_for("sub/none.hdf5"), path("run.toml"));
    expect_input_error([&] { create(missing); }, {(dir_ / "sub" / "none.hdf5").string(), "no such file"});
  }
  const GenSetup s = setup(toml_for(path("box.hdf5")), path("box.toml"));
  expect_input_error([&] { create(s, false); }, {"cosmology.enabled"});
  struct Case {
    std::string set, key, mine, theirs;
  };
  for (const Case& c : {Case{"omega_matter = 0.31\n", "cosmology.omega_matter", "0.31", "0.3"},
                        Case{"omega_lambda = 0.69\n", "cosmology.omega_lambda", "0.69", "0.7"},
                        Case{"hubble = 0.71\n", "cosmology.hubble", "0.71", "0.7"},
                        Case{"initial_redshift = 7.01\n", "cosmology.initial_redshift", "7.01", "7"}}) {
    std::string toml = toml_for(path("box.hdf5"));
    const std::string key = c.key.substr(c.key.find('.') + 1);
    toml.replace(toml.find(key + " = "), toml.find('\n', toml.find(key + " = ")) - toml.find(key + " = ") + 1, c.set);
    expect_input_error([&] { create(setup(toml, path("x.toml"))); }, {c.key, c.mine, c.theirs, path("box.hdf5")});
  }
  {
    std::string toml = toml_for(path("box.hdf5"));
    toml.replace(toml.find("box_size = 50.0"), 15, "box_size = 25.0");
    expect_input_error([&] { create(setup(toml, path("x.toml"))); }, {"cosmology.box_size", "25", "50", "BoxSize"});
  }
  {
    // The gas fraction of the file against omega_baryon / omega_matter.
    std::string toml = toml_for(path("box.hdf5"));
    toml.replace(toml.find("omega_baryon = 0.04"), 19, "omega_baryon = 0.05");
    const GenSetup wrong = setup(toml, path("x.toml"));
    auto p = create(wrong);
    expect_input_error([&] { run_deposit(wrong, *p, 8); }, {"cosmology.omega_baryon", "mass fraction"});
  }
}

TEST_F(Gadget, ReferenceProblemFiles) {
  const std::string file = kReference + "snapshot_z10_start.hdf5";
  STRATA_REQUIRE_INPUT(file);
  for (const char* name : {"lcdm_gas.toml", "lcdm_gas64.toml"}) {
    SCOPED_TRACE(name);
    // The problem files name the reference relative to problems/cosmology/ of a checkout in /work/<name>/.
    const std::string toml_path = std::string(STRATA_SOURCE_DIR) + "/problems/cosmology/" + name;
    std::ifstream in(toml_path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(load_parameters(toml_path, {}));  // the driver's own checks of the file
    const GenSetup s = setup(text, toml_path);
    auto p = create(s);
    const DepositTotals t = run_deposit(s, *p, 16);  // no empty cells: 64^3 needs smoothing = 2
    std::printf("%s: gas mass on the grid %.10f (code units)\n", name, t.mass);
    EXPECT_NEAR(t.mass, 0.04 / 0.3, 1e-3);
    std::vector<ParticleInit> dm;
    p->local_particles(dm);
    EXPECT_EQ(Comm::world().sum(std::int64_t(dm.size())), 32768);
  }
}

// Placement: a lattice of unit-mass gas particles at the cell centres (TSC's partition of unity
// gives every cell mass 1) plus one particle of mass 2 at a chosen off-centre point near the low
// z face, moving along x: each cell's mass, velocity and pressure against TSC weights computed
// here independently (W(d) = 3/4 − d² for d < 1/2, (3/2 − d)²/2 for d < 3/2, minimum image).
TEST_F(Gadget, GeneratorPlacesGasWhereTheParticlesAre) {
  const int n = 8;
  const double cell = 50000.0 / n;
  const std::array<double, 3> at = {2.3, 5.6, 0.2};  // in cells
  Synthetic s;
  s.count = {std::uint64_t(n * n * n + 1), 1, 0, 0, 0, 0};
  s.total = s.count;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        for (double c : {i + 0.5, j + 0.5, k + 0.5}) s.pos.push_back(c * cell);
        for (int d = 0; d < 3; ++d) s.vel.push_back(0.0);
        s.masses.push_back(1.0);
        s.u.push_back(10.0);
      }
  for (double c : at) s.pos.push_back(float(c * cell));
  s.vel.insert(s.vel.end(), {100.0, 0.0, 0.0});
  s.masses.push_back(2.0);
  s.u.push_back(1000.0);
  const double gas = double(n * n * n) + 2.0;
  s.mass_table = {0.0, gas * (0.3 - 0.04) / 0.04, 0, 0, 0, 0};  // gas fraction Ω_b/Ω_m
  for (int d = 0; d < 3; ++d) {
    s.pos.push_back(100.0);
    s.vel.push_back(0.0);
  }
  for (std::uint64_t i = 0; i < s.count[0] + 1; ++i) s.ids.push_back(std::int64_t(i) + 1);
  write_hdf5(path("lattice.hdf5"), s, {false, 2, false, false});

  for (const double smoothing : {1.0, 2.0}) {
    SCOPED_TRACE("smoothing " + std::to_string(smoothing));
    const GenSetup g = setup(toml_for(path("lattice.hdf5"), "smoothing = " + std::to_string(smoothing) + "\n", "", n),
                             path("lattice.toml"));
    auto problem = create(g);
    std::vector<GasState> cells;
    run_deposit(g, *problem, 4, &cells);
    if (Comm::world().size() != 1) GTEST_SKIP() << "the per-cell comparison runs on one rank";

    GadgetHeader h = read_gadget_header(path("lattice.hdf5"));
    const GadgetConversion c = code_conversion(h, g.cosmology.units);
    const double position[3] = {double(float(at[0] * cell)) / cell, double(float(at[1] * cell)) / cell,
                                double(float(at[2] * cell)) / cell};
    // TSC of width `smoothing` at the cell centres, normalised over the axis (n > the support).
    auto raw = [&](int d, int index) {
      double dist = std::fabs(index + 0.5 - position[d]);
      dist = std::min(dist, n - dist) / smoothing;
      return dist < 0.5 ? 0.75 - dist * dist : dist < 1.5 ? 0.5 * (1.5 - dist) * (1.5 - dist) : 0.0;
    };
    auto tsc = [&](int d, int index) {
      double sum = 0;
      for (int i = 0; i < n; ++i) sum += raw(d, i);
      return raw(d, index) / sum;
    };
    const double volume = 1.0 / (n * n * n), vx = 100.0 * c.velocity;
    int touched = 0;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double w = tsc(0, i) * tsc(1, j) * tsc(2, k);
          touched += w > 0.0;
          const GasState& got = cells[std::size_t(i + n * (j + n * k))];
          const double mass = (1.0 + 2.0 * w) * c.mass;
          ASSERT_NEAR(got.density, mass / volume, 1e-12 * mass / volume) << i << " " << j << " " << k;
          ASSERT_NEAR(got.velocity[0], 2.0 * w * vx / (1.0 + 2.0 * w), 1e-12 * std::fabs(vx)) << i << " " << j << " " << k;
          ASSERT_EQ(got.velocity[1], 0.0);
          ASSERT_EQ(got.velocity[2], 0.0);
          const double thermal = (10.0 + 2.0 * w * 1000.0) * c.mass * c.energy;
          ASSERT_NEAR(got.pressure, (2.0 / 3.0) * thermal / volume, 1e-12 * thermal / volume) << i << " " << j << " " << k;
        }
    EXPECT_EQ(touched, smoothing == 1.0 ? 27 : 216);
    // The cell holding the particle, and its periodic neighbour across the low z face.
    EXPECT_GT(cells[std::size_t(2 + n * (5 + n * 0))].density, cells[std::size_t(2 + n * (5 + n * 7))].density);
    EXPECT_GT(cells[std::size_t(2 + n * (5 + n * 7))].density, 1.0 * c.mass / volume * (1 + 1e-3));
  }
}

// Hostile GADGET files through the whole set-up of a run (parameters, generator, initial state,
// particles): a missing, truncated, corrupted or inconsistent file stops with one line that names
// it; so does any single corrupted byte, or the set-up succeeds; nothing else may come out.
TEST_F(Gadget, HostileFilesStopTheRunWithOneLine) {
  const Synthetic good = random_box(3000, 500);
  auto params_for = [&](const std::string& file) {
    const std::string toml = path("run.toml");
    std::ofstream(toml) << toml_for(file, "", "[gravity]\nenabled = true\n[particles]\nenabled = true\n[output]\ndir = \"" +
                                                   path("out") + "\"\n", 8);
    return load_parameters(toml, {});
  };
  // The error of setting up the run on `file` ("" when it sets up).
  auto error_of = [&](const std::string& file) -> std::string {
    try {
      Simulation sim(params_for(file), Comm::world());
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << "not one line: " << m;
      EXPECT_NE(m.find(file), std::string::npos) << "does not name " << file << ": " << m;
      return m;
    }
    return "";
  };
  auto expect_error = [&](const std::string& file, const std::string& what) {
    const std::string m = error_of(file);
    EXPECT_NE(m.find(what), std::string::npos) << "\"" << what << "\" not in: \"" << m << "\"";
  };
  write_binary(path("good"), good, {1, false, false, false});
  EXPECT_EQ(error_of(path("good")), "");  // the fixture's sanity
  expect_error(path("absent"), "no such file");
  {
    fs::copy_file(path("good"), path("truncated"));
    fs::resize_file(path("truncated"), fs::file_size(path("good")) / 2);
    expect_error(path("truncated"), "truncated record");
  }
  for (const auto& [name, value, what] :
       {std::tuple<const char*, double, const char*>{"nan_position", std::nan(""), "position"},
        {"inf_velocity", HUGE_VAL, "velocity"},
        {"huge_position", 1e300, "position"}}) {
    Synthetic bad = good;
    (std::string(name).find("velocity") != std::string::npos ? bad.vel : bad.pos)[3 * 3100 + 1] = value;
    write_binary(path(name), bad, {1, false, true, false});
    expect_error(path(name), std::string("type 1 particle 100 (id ") + std::to_string(good.ids[3100]) + "): " + what);
  }
  {
    Synthetic bad = good;
    bad.masses[17] = -bad.masses[17];
    write_binary(path("negative_mass"), bad, {2, false, false, false});
    expect_error(path("negative_mass"), "type 0 particle 17");
    bad = good;
    bad.u[5] = -1.0;
    write_binary(path("negative_u"), bad, {2, true, false, false});
    expect_error(path("negative_u"), "internal energy");
    bad = good;
    bad.time = 0.5;  // a = 1/2 but z = 7
    write_binary(path("time"), bad, {1, false, false, false});
    expect_error(path("time"), "is not the scale factor 1/(1 + z)");
  }
  {
    write_hdf5(path("good.hdf5"), good, {false, 2, false, false});
    EXPECT_EQ(error_of(path("good.hdf5")), "");
    fs::copy_file(path("good.hdf5"), path("truncated.hdf5"));
    fs::resize_file(path("truncated.hdf5"), fs::file_size(path("good.hdf5")) - 4096);
    EXPECT_NE(error_of(path("truncated.hdf5")), "");
  }
  // Single corrupted bytes of the binary file, spread over the header and every block.
  std::ifstream in(path("good"), std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  int refused = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<char> b = bytes;
    const std::size_t at = std::size_t(test::uniform01(std::uint64_t(trial), 11) * double(b.size()));
    b[at] = char(b[at] ^ char(1 + int(255 * test::uniform01(std::uint64_t(trial), 12))));
    std::ofstream(path("flipped"), std::ios::binary | std::ios::trunc).write(b.data(), std::streamsize(b.size()));
    if (!error_of(path("flipped")).empty()) ++refused;
  }
  std::printf("single corrupted bytes: %d of 60 refused with one line, the rest set up\n", refused);
  EXPECT_GT(refused, 0);
}
