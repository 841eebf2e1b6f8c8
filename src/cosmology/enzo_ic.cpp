// ENZO-format initial conditions (inits / MUSIC-ENZO HDF5 files): see include/strata/cosmology/enzo_ic.hpp.
#include "strata/cosmology/enzo_ic.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "cosmology/hdf5_reading.hpp"
#include "strata/core/error.hpp"

namespace strata::cosmology {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

using hdf5::Handle;
using Hdf5Quiet = hdf5::Quiet;

using hdf5::is_hdf5;

std::string list(const std::vector<std::int64_t>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ' ';
    s += std::to_string(v[i]);
  }
  return s;
}

// An integer attribute of the dataset, all its elements; nullopt when absent.
std::optional<std::vector<std::int64_t>> int_attribute(const std::string& path, const std::string& dataset, hid_t ds,
                                                       const char* name) {
  if (H5Aexists(ds, name) <= 0) return std::nullopt;
  Handle a(H5Aopen(ds, name, H5P_DEFAULT), H5Aclose);
  if (!a) fail(path, dataset + ": cannot open attribute " + name);
  Handle type(H5Aget_type(a.id), H5Tclose);
  if (!type || H5Tget_class(type.id) != H5T_INTEGER) fail(path, dataset + ": attribute " + name + " is not an integer");
  Handle space(H5Aget_space(a.id), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  if (n < 1 || n > 8) fail(path, dataset + ": attribute " + name + " has " + std::to_string(n) + " elements");
  std::vector<std::int64_t> v(static_cast<std::size_t>(n));
  if (H5Aread(a.id, H5T_NATIVE_INT64, v.data()) < 0) fail(path, dataset + ": cannot read attribute " + name);
  return v;
}

// One dataset as ENZO writes it: `components` components of either a grid (spatial rank 3,
// dims nx ny nz) or a particle list (spatial rank 1, dims N). The leading dimension of the
// dataset is the component count; a single component may also come without it.
struct Array {
  std::vector<std::int64_t> dims;  // spatial, x first (ENZO's order): nx ny nz, or N
  int components = 1;
  std::vector<double> data;        // component after component, each x fastest
  std::int64_t count() const {
    std::int64_t n = 1;
    for (auto d : dims) n *= d;
    return n;
  }
};

constexpr std::int64_t kMaxValues = std::int64_t(1) << 36;  // far beyond any IC a rank could hold

Array read_array(const std::string& dir, const std::string& file, int spatial_rank, int components, bool header_only) {
  const std::string path = (fs::path(dir) / file).string();
  const std::string name = fs::path(file).filename().string();  // the dataset is named like the file
  if (!fs::exists(path)) fail(path, "no such file");
  if (!fs::is_regular_file(path)) fail(path, "not a regular file");
  if (!is_hdf5(path)) fail(path, "not an HDF5 file (ENZO initial conditions are HDF5)");
  Hdf5Quiet quiet;
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f) fail(path, "cannot open as HDF5");
  if (H5Lexists(f.id, name.c_str(), H5P_DEFAULT) <= 0)
    fail(path, "no dataset " + name + " (ENZO writes one dataset named like its file)");
  Handle ds(H5Dopen2(f.id, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(path, "cannot open dataset " + name);
  {
    Handle type(H5Dget_type(ds.id), H5Tclose);
    if (!type || H5Tget_class(type.id) != H5T_FLOAT) fail(path, name + ": not a floating-point dataset");
  }
  Handle space(H5Dget_space(ds.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  if (rank != spatial_rank && rank != spatial_rank + 1)
    fail(path, name + ": has rank " + std::to_string(rank) + ", expected " + std::to_string(spatial_rank + 1) +
                   " (components, then " + (spatial_rank == 3 ? "nz ny nx" : "N") + ")");
  hsize_t h[8] = {0};
  H5Sget_simple_extent_dims(space.id, h, nullptr);
  Array a;
  a.components = rank == spatial_rank ? 1 : int(std::min<hsize_t>(h[0], 1000));
  const int first = rank - spatial_rank;
  for (int d = rank - 1; d >= first; --d) a.dims.push_back(std::int64_t(std::min<hsize_t>(h[d], hsize_t(kMaxValues))));
  std::vector<std::int64_t> shape;
  for (int d = 0; d < rank; ++d) shape.push_back(std::int64_t(std::min<hsize_t>(h[d], hsize_t(kMaxValues))));
  if (a.components != components || (first == 1 && h[0] != hsize_t(components)))
    fail(path, name + ": has shape [" + list(shape) + "], expected " + std::to_string(components) + " component" +
                   (components > 1 ? "s" : "") + " in the leading dimension");
  for (auto d : a.dims)
    if (d < 1) fail(path, name + ": has shape [" + list(shape) + "], an empty dimension");
  const double values = double(a.count()) * double(components);
  if (values > double(kMaxValues)) fail(path, name + ": has shape [" + list(shape) + "], too large");
  // A hostile shape must not become an allocation of terabytes: unfiltered data cannot be
  // larger than the file that holds it.
  {
    Handle dcpl(H5Dget_create_plist(ds.id), H5Pclose);
    hsize_t file_size = 0;
    H5Fget_filesize(f.id, &file_size);
    if (dcpl && H5Pget_nfilters(dcpl.id) == 0 && values * 4.0 > double(file_size))
      fail(path, name + ": has shape [" + list(shape) + "], more than the file's " + std::to_string(file_size) +
                     " bytes can hold (truncated or corrupted)");
  }
  // ENZO's attributes, where present, must describe the dataset.
  auto check = [&](const char* attr, const std::vector<std::int64_t>& expected) {
    const auto v = int_attribute(path, name, ds.id, attr);
    if (v && *v != expected)
      fail(path, name + ": attribute " + attr + " = " + list(*v) + " disagrees with the dataset's shape [" + list(shape) +
                     "] (expected " + list(expected) + ")");
  };
  check("Component_Rank", {components});
  check("Component_Size", {a.count()});
  check("Rank", {spatial_rank});
  check("Dimensions", a.dims);
  if (const auto start = int_attribute(path, name, ds.id, "TopGridStart"))
    for (auto s : *start)
      if (s != 0)
        fail(path, name + ": attribute TopGridStart = " + list(*start) +
                       ": a nested sub-grid file (enzo_ic reads top-grid files only)");
  if (header_only) return a;
  a.data.resize(static_cast<std::size_t>(values));
  if (H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0) fail(path, name + ": read error");
  return a;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(8);
  s << v;
  return s.str();
}

// Every value finite and within [lo, hi]; the first that is not is named with its index.
void check_range(const std::string& dir, const std::string& file, const std::vector<double>& v, double lo, double hi,
                 const char* what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!(v[i] >= lo && v[i] <= hi))
      fail((fs::path(dir) / file).string(), fs::path(file).filename().string() + ": value " + std::to_string(i) + " = " +
                                                number(v[i]) + " is not a " + what);
}

constexpr double kLargest = 1e30;

}  // namespace

std::array<std::int64_t, 3> read_enzo_grid_dims(const std::string& dir, const EnzoFileNames& names) {
  const Array a = read_array(dir, names.density, 3, 1, true);
  return {a.dims[0], a.dims[1], a.dims[2]};
}

EnzoIC read_enzo_ic(const std::string& dir, const EnzoFileNames& names, bool particles) {
  if (!fs::is_directory(dir)) fail(dir, "not a directory (problem.enzo_ic.dir names the directory of the ENZO files)");
  EnzoIC ic;
  ic.dir = dir;
  Array rho = read_array(dir, names.density, 3, 1, false);
  ic.grid.dims = {rho.dims[0], rho.dims[1], rho.dims[2]};
  check_range(dir, names.density, rho.data, 1e-300, kLargest, "positive, finite density");
  ic.grid.density = std::move(rho.data);
  const std::size_t cells = static_cast<std::size_t>(ic.grid.cells());

  auto same_grid = [&](const std::string& file, const Array& a) {
    if (a.dims != rho.dims)
      fail((fs::path(dir) / file).string(), fs::path(file).filename().string() + ": Dimensions " + list(a.dims) +
                                                " differ from " + names.density + "'s " + list(rho.dims));
  };
  if (names.velocity.size() == 1) {
    Array v = read_array(dir, names.velocity[0], 3, 3, false);
    same_grid(names.velocity[0], v);
    check_range(dir, names.velocity[0], v.data, -kLargest, kLargest, "finite velocity");
    for (std::size_t c = 0; c < 3; ++c)
      ic.grid.velocity[c].assign(v.data.begin() + std::ptrdiff_t(c * cells), v.data.begin() + std::ptrdiff_t((c + 1) * cells));
  } else if (names.velocity.size() == 3) {
    for (std::size_t c = 0; c < 3; ++c) {
      Array v = read_array(dir, names.velocity[c], 3, 1, false);
      same_grid(names.velocity[c], v);
      check_range(dir, names.velocity[c], v.data, -kLargest, kLargest, "finite velocity");
      ic.grid.velocity[c] = std::move(v.data);
    }
  } else {
    fail(dir, "the gas velocities are one file of 3 components or 3 files, not " + std::to_string(names.velocity.size()));
  }
  if (!particles) return ic;

  ic.has_particles = true;
  Array x = read_array(dir, names.particle_positions, 1, 3, false);
  Array u = read_array(dir, names.particle_velocities, 1, 3, false);
  const std::int64_t n = x.dims[0];
  if (u.dims[0] != n)
    fail((fs::path(dir) / names.particle_velocities).string(),
         names.particle_velocities + ": " + std::to_string(u.dims[0]) + " particles, but " + names.particle_positions +
             " has " + std::to_string(n));
  // Box units: [0, 1) as ENZO writes them; a little outside is wrapped, far outside is not box units.
  check_range(dir, names.particle_positions, x.data, -1.0, 2.0, "position in box units (-1 to 2)");
  check_range(dir, names.particle_velocities, u.data, -kLargest, kLargest, "finite velocity");
  const std::size_t np = static_cast<std::size_t>(n);
  ic.particles.position.resize(3 * np);
  ic.particles.velocity.resize(3 * np);
  for (std::size_t i = 0; i < np; ++i)
    for (std::size_t c = 0; c < 3; ++c) {
      ic.particles.position[3 * i + c] = x.data[c * np + i];
      ic.particles.velocity[3 * i + c] = u.data[c * np + i];
    }
  const std::string masses = (fs::path(dir) / names.particle_masses).string();
  if (!names.particle_masses.empty() && fs::exists(masses)) {
    Array m = read_array(dir, names.particle_masses, 1, 1, false);
    if (m.dims[0] != n)
      fail(masses, names.particle_masses + ": " + std::to_string(m.dims[0]) + " particles, but " +
                       names.particle_positions + " has " + std::to_string(n));
    check_range(dir, names.particle_masses, m.data, 1e-300, kLargest, "positive, finite mass");
    ic.particles.mass = std::move(m.data);
  } else if (n != ic.grid.cells()) {
    fail((fs::path(dir) / names.particle_positions).string(),
         names.particle_positions + ": " + std::to_string(n) + " particles but " + names.density + " has " +
             list(rho.dims) + " = " + std::to_string(ic.grid.cells()) +
             " cells; without a ParticleMasses file each particle has one cell's mass (ENZO's rule), so they must be equal");
  }
  return ic;
}

double enzo_time_unit_cgs(const Cosmology& cosmology, double zi) {
  const double rho = cosmology.omega_m() * critical_density_cgs(cosmology.h()) * std::pow(1.0 + zi, 3);
  return 1.0 / std::sqrt(4.0 * std::acos(-1.0) * kGravityCgs * rho);
}

double enzo_velocity_unit_cgs(const Cosmology& cosmology, double box_mpc_h, double zi) {
  const double length_at_zi = box_mpc_h * kMpcCm / cosmology.h() / (1.0 + zi);  // proper box at z_i
  return length_at_zi / enzo_time_unit_cgs(cosmology, zi);
}

EnzoConversion enzo_conversion(const Cosmology& cosmology, double box_mpc_h, double zi, const CodeUnits& u,
                               std::int64_t grid_cells) {
  EnzoConversion c;
  c.density = 1.0;
  c.position = 1.0;
  c.velocity = enzo_velocity_unit_cgs(cosmology, box_mpc_h, zi) / u.velocity;
  c.mass = 1.0 / double(grid_cells);
  return c;
}

void to_code_units(EnzoIC& ic, const EnzoConversion& c, double omega_cdm_fraction) {
  for (double& r : ic.grid.density) r *= c.density;
  for (auto& v : ic.grid.velocity)
    for (double& x : v) x *= c.velocity;
  if (!ic.has_particles) return;
  for (double& x : ic.particles.position) {
    x *= c.position;
    x -= std::floor(x);
    if (x >= 1.0) x = 0.0;  // −tiny wraps to 1 in double
  }
  for (double& v : ic.particles.velocity) v *= c.velocity;
  if (ic.particles.mass.empty())
    ic.particles.mass.assign(ic.particles.size(), omega_cdm_fraction * c.mass);
  else
    for (double& m : ic.particles.mass) m *= c.mass;
  for (const std::vector<double>* v : {&ic.grid.density, &ic.particles.velocity, &ic.particles.mass})
    for (double x : *v)
      if (!std::isfinite(x)) fail(ic.dir, "a value is not finite in Strata's code units");
}

std::map<std::string, std::string> read_enzo_parameters(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot read the ENZO parameter file");
  std::map<std::string, std::string> out;
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return std::string();
    return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
  };
  int lines = 0;
  for (std::string line; std::getline(in, line);) {
    if (++lines > 1000000) fail(path, "more than a million lines: not an ENZO parameter file");
    for (const char* comment : {"//", "#"}) {
      const auto at = line.find(comment);
      if (at != std::string::npos) line.erase(at);
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string name = trim(line.substr(0, eq));
    if (!name.empty()) out[name] = trim(line.substr(eq + 1));
  }
  return out;
}

std::vector<double> enzo_parameter_numbers(const std::map<std::string, std::string>& parameters, const std::string& file,
                                           const std::string& name) {
  const auto it = parameters.find(name);
  if (it == parameters.end()) fail(file, "no parameter " + name);
  std::istringstream s(it->second);
  std::vector<double> v;
  std::string word;
  while (s >> word) {
    char* end = nullptr;
    const double x = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(x)) fail(file, name + " = " + it->second + ": not a number");
    v.push_back(x);
  }
  if (v.empty()) fail(file, name + ": no value");
  return v;
}

}  // namespace strata::cosmology
