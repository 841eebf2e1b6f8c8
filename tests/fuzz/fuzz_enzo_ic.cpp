// libFuzzer harness for the ENZO initial-condition reader (cosmology/enzo_ic.hpp): the input
// describes a set of ENZO files, which are written with the HDF5 API and read back with
// read_enzo_ic, then converted to code units; only strata::InputError may come out, every value
// that comes back must be finite, positions in [0, 1), and no HDF5 object may stay open. The
// input's tail is also read as an ENZO parameter file.
//
// Structured, not raw bytes: an ENZO IC file is HDF5, whose bytes libhdf5 parses, and Debian's
// HDF5 1.10.8 crashes inside H5Aexists on corrupted object headers (fuzz_gadget.cpp). So the
// input chooses, per file, what the reader itself must judge: whether the file and its dataset
// exist (and under which name), the dataset's rank, shape and type (float64, float32 or an
// integer), each ENZO attribute (present, right or perturbed: Component_Rank, Component_Size,
// Rank, Dimensions, TopGridStart) and the values (raw 64-bit patterns: NaN, infinities, huge,
// negative), and whether ParticleMasses exists.
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/cosmology/enzo_ic.hpp"

namespace fs = std::filesystem;
using namespace strata;

namespace {

fs::path scratch;

struct Input {
  const std::uint8_t* data;
  std::size_t size, at = 0;
  std::uint8_t byte() { return at < size ? data[at++] : 0; }
  double value() {
    // Mostly ordinary values, sometimes raw bit patterns.
    const std::uint8_t kind = byte();
    if (kind < 200) return (double(kind) - 100.0) * 1e-3 + double(byte()) * 1e-5;
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits = (bits << 8) | byte();
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
};

// One file: `grid` (spatial rank 3) or particles (spatial rank 1), `components` wanted.
void write_file(Input& in, const fs::path& dir, const std::string& name, bool grid, int components, int n) {
  const std::uint8_t mode = in.byte();
  if (mode % 16 == 0) return;  // absent
  const fs::path path = dir / name;
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) std::abort();
  std::vector<hsize_t> shape;
  const std::uint8_t perturb = in.byte();
  const int comps = (perturb & 1) ? int(in.byte() % 5) : components;
  int dims[3] = {n, n, n};
  if (perturb & 2)
    for (int& d : dims) d = int(in.byte() % 6);
  const std::int64_t particles = std::int64_t(n) * n * n + ((perturb & 4) ? int(in.byte() % 5) - 2 : 0);
  const bool leading = !(perturb & 8) || comps != 1;
  if (leading) shape.push_back(hsize_t(comps));
  if (grid)
    for (int d = 2; d >= 0; --d) shape.push_back(hsize_t(dims[d]));
  else
    shape.push_back(hsize_t(std::max<std::int64_t>(particles, 0)));
  if (perturb & 16) shape.push_back(hsize_t(in.byte() % 3));  // a rank too many
  hsize_t count = 1;
  for (auto s : shape) count *= s;
  const hid_t type = (perturb & 32) ? H5T_NATIVE_FLOAT : (perturb & 64) ? H5T_NATIVE_INT32 : H5T_IEEE_F64BE;
  const hid_t space = H5Screate_simple(int(shape.size()), shape.data(), nullptr);
  const std::string dataset = (mode % 16 == 1) ? "Other" : name;
  const hid_t ds = H5Dcreate2(f, dataset.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<double> values(count);
  for (hsize_t i = 0; i < count; ++i) {
    // Positions near their lattice site, other values small, unless the input says otherwise.
    const double v = in.value();
    values[i] = (!grid && name == "ParticlePositions" && std::fabs(v) < 1) ? std::fabs(v) : v;
    if (grid && name == "GridDensity" && std::fabs(v) < 1) values[i] = 0.1 + std::fabs(v);
  }
  if (count) H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  auto attr = [&](const char* a, std::vector<std::int64_t> v) {
    const std::uint8_t c = in.byte();
    if (c % 8 == 0) return;                    // absent
    if (c % 8 == 1 && !v.empty()) v[0] += 1;   // perturbed
    if (c % 8 == 2) v.push_back(1);            // one element too many
    const hsize_t k = v.size();
    const hid_t as = H5Screate_simple(1, &k, nullptr);
    const hid_t at = H5Acreate2(ds, a, (c % 8 == 3) ? H5T_NATIVE_DOUBLE : H5T_STD_I64BE, as, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> dv(v.begin(), v.end());
    if (c % 8 == 3)
      H5Awrite(at, H5T_NATIVE_DOUBLE, dv.data());
    else
      H5Awrite(at, H5T_NATIVE_INT64, v.data());
    H5Aclose(at);
    H5Sclose(as);
  };
  const std::int64_t per = grid ? std::int64_t(dims[0]) * dims[1] * dims[2] : particles;
  attr("Component_Rank", {comps});
  attr("Component_Size", {per});
  attr("Rank", {grid ? 3 : 1});
  attr("Dimensions", grid ? std::vector<std::int64_t>{dims[0], dims[1], dims[2]} : std::vector<std::int64_t>{particles});
  attr("TopGridStart", {0, 0, 0});
  H5Dclose(ds);
  H5Sclose(space);
  H5Fclose(f);
}

void check(const std::vector<double>& v, bool position) {
  for (double x : v)
    if (!std::isfinite(x) || (position && !(x >= 0.0 && x < 1.0))) {
      std::fprintf(stderr, "fuzz_enzo_ic: a value %g was read without an error\n", x);
      std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  scratch = fs::temp_directory_path() / ("strata_fuzz_enzo_ic_" + std::to_string(::getpid()));
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(scratch, ec);
  });
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the writer's own complaints (a zero dimension) are not findings
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::error_code ec;
  fs::remove_all(scratch, ec);
  fs::create_directories(scratch);
  Input in{data, size};
  const int n = 1 + in.byte() % 3;
  write_file(in, scratch, "GridDensity", true, 1, n);
  write_file(in, scratch, "GridVelocities", true, 3, n);
  write_file(in, scratch, "ParticlePositions", false, 3, n);
  write_file(in, scratch, "ParticleVelocities", false, 3, n);
  if (in.byte() & 1) write_file(in, scratch, "ParticleMasses", false, 1, n);
  try {
    cosmology::EnzoIC ic = cosmology::read_enzo_ic(scratch.string(), {}, true);
    const cosmology::Cosmology model(0.268, 0.732, 0.0441, 0.704);
    const auto u = cosmology::code_units(model, 32.0);
    cosmology::to_code_units(ic, cosmology::enzo_conversion(model, 32.0, 50.0, u, ic.grid.cells()), 0.83);
    check(ic.grid.density, false);
    for (const auto& v : ic.grid.velocity) check(v, false);
    check(ic.particles.position, true);
    check(ic.particles.velocity, false);
    check(ic.particles.mass, false);
  } catch (const InputError&) {
  }
  // The rest of the input as an ENZO parameter file.
  const fs::path parameters = scratch / "parameters.enzo";
  {
    std::ofstream out(parameters, std::ios::binary);
    if (in.at < size) out.write(reinterpret_cast<const char*>(data + in.at), std::streamsize(size - in.at));
  }
  try {
    const auto p = cosmology::read_enzo_parameters(parameters.string());
    for (const char* name : {"CosmologyOmegaMatterNow", "TopGridDimensions", "CosmologyInitialRedshift"}) {
      try {
        for (double x : cosmology::enzo_parameter_numbers(p, parameters.string(), name))
          if (!std::isfinite(x)) std::abort();
      } catch (const InputError&) {
      }
    }
  } catch (const InputError&) {
  }
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open != 0) {
    std::fprintf(stderr, "fuzz_enzo_ic: %zd HDF5 objects left open after read_enzo_ic\n", open);
    std::abort();
  }
  return 0;
}
