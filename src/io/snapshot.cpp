// Snapshot format v1 with parallel HDF5: collective dataset writes, one hyperslab per patch,
// temporary name then rename; a serial reader that checks the file before trusting it.
#include "strata/io/snapshot.hpp"

#include <hdf5.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <algorithm>
#include <bit>

#include "strata/core/error.hpp"

namespace strata::io {

namespace {
// The root attributes of a comoving run, written and read by the same table.
struct CosmologyAttribute {
  const char* name;
  double SnapshotInfo::*value;
};
constexpr CosmologyAttribute kCosmologyAttributes[] = {
    {"omega_matter", &SnapshotInfo::omega_matter},     {"omega_lambda", &SnapshotInfo::omega_lambda},
    {"omega_baryon", &SnapshotInfo::omega_baryon},     {"hubble", &SnapshotInfo::hubble},
    {"box_size_mpc_h", &SnapshotInfo::box_size_mpc_h}, {"mean_molecular_weight", &SnapshotInfo::mean_molecular_weight},
};
}  // namespace

namespace {

// RAII for HDF5 identifiers.
struct H5Id {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H5Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~H5Id() {
    if (id >= 0 && close) close(id);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  operator hid_t() const { return id; }
};

void check(herr_t status, const std::string& path, const char* what) {
  if (status < 0) throw InputError(path + ": HDF5 error while " + what);
}

void attr_double(hid_t obj, const char* name, const double* v, hsize_t n) {
  H5Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, H5T_NATIVE_DOUBLE, v);
}
void attr_int(hid_t obj, const char* name, const std::int64_t* v, hsize_t n) {
  H5Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, H5T_NATIVE_INT64, v);
}
void attr_scalar(hid_t obj, const char* name, double v) {
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
}
void attr_scalar_int(hid_t obj, const char* name, std::int64_t v) {
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, H5T_NATIVE_INT64, &v);
}
// Fixed-length UTF-8 strings: their size is part of the type, so a reader can bound it before
// reading (HDF5 1.10 trusts the lengths stored with variable-length strings; a hostile file can
// make it read far out of bounds, found by tests/fuzz).
void attr_string(hid_t obj, const char* name, const std::string& s) {
  H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, std::max<std::size_t>(s.size(), 1));
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string padded = s.empty() ? std::string(1, '\0') : s;
  H5Awrite(a, type, padded.data());
}

// Write a dataset collectively: rank 0 provides all of `data` (small metadata tables).
void write_small(hid_t group, const char* name, hid_t type, const std::vector<hsize_t>& dims, const void* data,
                 bool root, hid_t xfer) {
  H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  H5Id set(H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  H5Id mem(H5Screate_simple(1, &total, nullptr), H5Sclose);
  H5Id file(H5Dget_space(set), H5Sclose);
  if (!root || total == 0) {
    H5Sselect_none(mem);
    H5Sselect_none(file);
  }
  H5Dwrite(set, type, mem, file, xfer, data);
}

}  // namespace

namespace {
// A Strata header in the HDF5 user block: the file's size and a checksum of everything after the
// block. Readers check it before HDF5 parses anything, so a truncated or corrupted file is refused
// with a clear message instead of reaching HDF5 1.10's parser, which fuzzing showed can read out
// of bounds or after free on corrupted object headers. h5py and other HDF5 readers skip the block.
constexpr hsize_t kHeaderBytes = 512;
constexpr const char* kHeaderMagic = "strata-snapshot";

std::uint64_t fnv1a(std::istream& in, std::uint64_t& bytes) {
  std::uint64_t h = 1469598103934665603ULL;
  // Not zero-filled, and small: zeroing (and faulting in) a large buffer cost a short run more
  // than the whole hash of its snapshot.
  constexpr std::size_t kChunk = 1 << 16;
  const std::unique_ptr<char[]> buffer(new char[kChunk]);
  bytes = 0;
  while (in) {
    in.read(buffer.get(), static_cast<std::streamsize>(kChunk));
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      h ^= static_cast<unsigned char>(buffer[static_cast<std::size_t>(i)]);
      h *= 1099511628211ULL;
    }
    bytes += static_cast<std::uint64_t>(n);
  }
  return h;
}

void verify_header(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char header[kHeaderBytes + 1] = {};
  f.read(header, kHeaderBytes);
  if (f.gcount() != static_cast<std::streamsize>(kHeaderBytes) || std::strncmp(header, kHeaderMagic, 15) != 0)
    throw InputError(path + ": not a Strata snapshot or checkpoint (no Strata header)");
  int version = 0;
  unsigned long long size = 0, expected = 0;
  if (std::sscanf(header, "strata-snapshot format=%d size=%llu fnv1a64=%llx", &version, &size, &expected) != 3)
    throw InputError(path + ": damaged Strata header");
  if (version != kFormatVersion)
    throw InputError(path + ": snapshot format version " + std::to_string(version) +
                     " is not supported (this build reads version " + std::to_string(kFormatVersion) + ")");
  std::uint64_t bytes = 0;
  const std::uint64_t h = fnv1a(f, bytes);
  if (bytes + kHeaderBytes != size)
    throw InputError(path + ": truncated (" + std::to_string(bytes + kHeaderBytes) + " of " + std::to_string(size) +
                     " bytes)");
  if (h != expected) throw InputError(path + ": corrupted (checksum mismatch)");
}
}  // namespace

bool seal_snapshot(const std::string& file) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) return false;
  f.seekg(static_cast<std::streamoff>(kHeaderBytes));
  std::uint64_t bytes = 0;
  const std::uint64_t h = fnv1a(f, bytes);
  f.clear();
  char header[kHeaderBytes] = {};
  std::snprintf(header, sizeof header, "%s format=%d size=%llu fnv1a64=%016llx\n", kHeaderMagic, kFormatVersion,
                static_cast<unsigned long long>(bytes + kHeaderBytes), static_cast<unsigned long long>(h));
  f.seekp(0);
  f.write(header, sizeof header);
  f.flush();
  return static_cast<bool>(f);
}

void ensure_output_dir(const std::string& dir, const Comm& comm) {
  std::string problem;
  if (comm.root()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec && !std::filesystem::is_directory(dir)) {
      problem = dir + ": cannot create output directory (" + ec.message() + ")";
    } else {
      const std::string probe = (std::filesystem::path(dir) / ".strata_write_test").string();
      std::ofstream f(probe);
      if (!f || !(f << "ok") || !(f.flush())) {
        problem = dir + ": output directory is not writable";
      }
      f.close();
      std::filesystem::remove(probe, ec);
    }
  }
  problem = comm.broadcast(problem);
  if (!problem.empty()) throw InputError(problem);
}

namespace {
// Every rank's particles on rank 0, sorted by id: id, mass, x[3], v[3] per particle (the doubles
// carried bit for bit through the integer gather).
struct GatheredParticles {
  std::vector<std::int64_t> id;
  std::vector<double> mass, position, velocity;
};
GatheredParticles gather_particles(const Particles& particles, const Comm& comm) {
  std::vector<std::int64_t> mine;
  mine.reserve(particles.size() * 8);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    mine.push_back(particles.ids()[i]);
    mine.push_back(std::bit_cast<std::int64_t>(particles.masses()[i]));
    for (int d = 0; d < 3; ++d) mine.push_back(std::bit_cast<std::int64_t>(particles.position(d)[i]));
    for (int d = 0; d < 3; ++d) mine.push_back(std::bit_cast<std::int64_t>(particles.velocity(d)[i]));
  }
  const std::vector<std::int64_t> all = comm.all_gather(mine);
  const std::size_t n = all.size() / 8;
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[8 * a] < all[8 * b]; });
  GatheredParticles g;
  for (std::size_t q : order) {
    const std::int64_t* r = all.data() + 8 * q;
    g.id.push_back(r[0]);
    g.mass.push_back(std::bit_cast<double>(r[1]));
    for (int d = 0; d < 3; ++d) g.position.push_back(std::bit_cast<double>(r[2 + d]));
    for (int d = 0; d < 3; ++d) g.velocity.push_back(std::bit_cast<double>(r[5 + d]));
  }
  return g;
}
}  // namespace

namespace {
// Disk space: HDF5 1.10.8 reports a write that runs out of space but cannot close the file
// afterwards (its metadata flush fails again, and MPI_Finalize then crashes inside H5F__close_cb:
// seen on a full tmpfs). So the space a snapshot needs is checked before the file is created, and
// a full disk is an error that names the path while the earlier outputs stay as they were.
// Estimate: every value of every dataset, the parameter text, and 64 KiB plus 2 KiB per dataset
// for HDF5's headers (a small snapshot uses about 12 KiB beyond its values).
void check_space(const std::string& path, const std::vector<const Level*>& levels, std::size_t variables,
                 std::int64_t particles, const std::string& parameters, const Comm& comm) {
  double bytes = 65536.0 + double(parameters.size()) + 64.0 * double(particles) + 8192.0;
  for (const Level* level : levels)
    bytes += 8.0 * double(level->cells()) * double(variables) + 56.0 * double(level->num_patches()) +
             2048.0 * double(variables + 2);
  std::string problem;
  if (comm.root()) {
    const std::string dir = std::filesystem::path(path).parent_path().empty()
                                ? std::string(".")
                                : std::filesystem::path(path).parent_path().string();
    struct statvfs fs {};
    if (::statvfs(dir.c_str(), &fs) == 0) {
      const double available = double(fs.f_bavail) * double(fs.f_frsize);
      if (available < bytes)
        problem = path + ": not enough disk space (the file needs about " + std::to_string(std::llround(bytes / 1024)) +
                  " KiB, " + std::to_string(std::llround(available / 1024)) + " KiB are free)";
    }
  }
  problem = comm.broadcast(problem);
  if (!problem.empty()) throw InputError(problem);
}
}  // namespace

void write_snapshot(const std::string& path, const SnapshotInfo& info, const std::vector<const Level*>& levels,
                    const std::vector<OutputVariable>& variables, const Comm& comm, const Particles* particles) {
  const std::string tmp = path + ".tmp";
  const bool root = comm.root();
  check_space(path, levels, variables.size(), particles ? comm.sum(static_cast<std::int64_t>(particles->size())) : 0,
              info.parameters, comm);
  // One rank writes through the POSIX driver (no MPI-IO, and no MPI start-up in a serial run);
  // several write collectively through MPI-IO. The files are the same to a reader.
  const bool parallel = comm.size() > 1;
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (parallel) H5Pset_fapl_mpio(fapl, comm.raw(), MPI_INFO_NULL);
  hid_t fid = -1;
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_userblock(fcpl, kHeaderBytes);
  H5E_BEGIN_TRY { fid = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, fapl); }
  H5E_END_TRY;
  if (comm.any(fid < 0)) {
    if (fid >= 0) H5Fclose(fid);
    throw InputError(tmp + ": cannot create snapshot file");
  }
  {
    H5Id file(fid, H5Fclose);
    H5Id xfer(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
    if (parallel) H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE);

    const Geometry& g = info.geometry;
    attr_string(file, "code", "strata");
    attr_scalar_int(file, "format_version", kFormatVersion);
    attr_scalar(file, "time", info.time);
    attr_scalar_int(file, "cycle", info.cycle);
    attr_scalar(file, "scale_factor", info.scale_factor);
    attr_scalar(file, "redshift", info.redshift);
    attr_scalar_int(file, "dimensionality", g.dimensionality());
    attr_scalar(file, "gamma", info.gamma);
    attr_string(file, "problem", info.problem);
    attr_string(file, "parameters", info.parameters);
    attr_scalar(file, "length_unit_cm", info.length_unit_cm);
    attr_scalar(file, "mass_unit_g", info.mass_unit_g);
    attr_scalar(file, "time_unit_s", info.time_unit_s);
    if (info.cosmology)
      for (const CosmologyAttribute& a : kCosmologyAttributes) attr_scalar(file, a.name, info.*a.value);
    attr_double(file, "domain_lo", g.lo.data(), 3);
    attr_double(file, "domain_hi", g.hi.data(), 3);
    const std::int64_t dims[3] = {g.root_dims[0], g.root_dims[1], g.root_dims[2]};
    attr_int(file, "root_dims", dims, 3);
    const std::int64_t periodic[3] = {g.periodic(0), g.periodic(1), g.periodic(2)};
    attr_int(file, "periodic", periodic, 3);

    H5Id lv(H5Gcreate2(file, "levels", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    attr_scalar_int(lv, "count", static_cast<std::int64_t>(levels.size()));
    attr_scalar_int(lv, "refinement_ratio", info.refinement_ratio);
    if (!info.checkpoint_state.empty()) {
      H5Id cp(H5Gcreate2(file, "checkpoint", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      for (const auto& [name, value] : info.checkpoint_state) attr_scalar(cp, name.c_str(), value);
    }
    if (!info.outflow.empty()) {
      H5Id out(H5Gcreate2(file, "outflow", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      for (const auto& [name, value] : info.outflow) attr_scalar(out, name.c_str(), value);
    }

    for (std::size_t l = 0; l < levels.size(); ++l) {
      const Level& level = *levels[l];
      H5Id grp(H5Gcreate2(lv, std::to_string(l).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      const double dx[3] = {level.dx(0), level.dx(1), level.dx(2)};
      attr_double(grp, "dx", dx, 3);
      const std::size_t np = static_cast<std::size_t>(level.num_patches());
      std::vector<std::int64_t> boxes(np * 6), offsets(np + 1, 0);
      for (std::size_t p = 0; p < np; ++p) {
        const Box& b = level.box(static_cast<int>(p));
        for (int d = 0; d < 3; ++d) {
          boxes[p * 6 + static_cast<std::size_t>(d)] = b.lo[d];
          boxes[p * 6 + 3 + static_cast<std::size_t>(d)] = b.hi[d];
        }
        offsets[p + 1] = offsets[p] + b.cells();
      }
      write_small(grp, "boxes", H5T_NATIVE_INT64, {np, 2, 3}, boxes.data(), root, xfer);
      write_small(grp, "offsets", H5T_NATIVE_INT64, {np + 1}, offsets.data(), root, xfer);

      // This rank's cells: its patches one after another, in patch order.
      const hsize_t ncells = static_cast<hsize_t>(offsets[np]);
      hsize_t nlocal = 0;
      for (int p : level.local_patches()) nlocal += static_cast<hsize_t>(level.box(p).cells());
      std::vector<double> buffer(nlocal);
      H5Id filespace(H5Screate_simple(1, &ncells, nullptr), H5Sclose);
      H5Sselect_none(filespace);
      for (int p : level.local_patches()) {
        const hsize_t start = static_cast<hsize_t>(offsets[static_cast<std::size_t>(p)]);
        const hsize_t count = static_cast<hsize_t>(level.box(p).cells());
        H5Sselect_hyperslab(filespace, H5S_SELECT_OR, &start, nullptr, &count, nullptr);
      }
      const hsize_t memcount = std::max<hsize_t>(nlocal, 1);
      H5Id memspace(H5Screate_simple(1, &memcount, nullptr), H5Sclose);
      if (nlocal == 0) H5Sselect_none(memspace);
      for (const OutputVariable& var : variables) {
        std::size_t at = 0;
        for (int p : level.local_patches()) {
          if (var.fill_at) var.fill_at(level, p, buffer.data() + at);
          else var.fill(level.data(p), buffer.data() + at);
          at += static_cast<std::size_t>(level.box(p).cells());
        }
        H5Id space(H5Screate_simple(1, &ncells, nullptr), H5Sclose);
        H5Id set(H5Dcreate2(grp, var.name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose);
        check(H5Dwrite(set, H5T_NATIVE_DOUBLE, memspace, filespace, xfer, nlocal ? buffer.data() : nullptr), tmp,
              "writing a field");
      }
    }
    if (particles) {
      const GatheredParticles g = gather_particles(*particles, comm);
      const hsize_t n = static_cast<hsize_t>(g.id.size());
      H5Id pg(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      attr_scalar_int(pg, "count", static_cast<std::int64_t>(n));
      write_small(pg, "id", H5T_NATIVE_INT64, {n}, g.id.data(), root, xfer);
      write_small(pg, "mass", H5T_NATIVE_DOUBLE, {n}, g.mass.data(), root, xfer);
      write_small(pg, "position", H5T_NATIVE_DOUBLE, {n, 3}, g.position.data(), root, xfer);
      write_small(pg, "velocity", H5T_NATIVE_DOUBLE, {n, 3}, g.velocity.data(), root, xfer);
    }
    H5Fflush(file, H5F_SCOPE_GLOBAL);
  }
  comm.barrier();
  std::string problem;
  if (root) {
    std::error_code ec;
    if (!seal_snapshot(tmp)) problem = tmp + ": cannot write the checksum header";
    if (problem.empty()) std::filesystem::rename(tmp, path, ec);
    if (ec) problem = path + ": cannot rename the finished snapshot (" + ec.message() + ")";
  }
  problem = comm.broadcast(problem);
  if (!problem.empty()) throw InputError(problem);
}

void prune_checkpoints(const std::string& dir, int keep, const Comm& comm) {
  if (comm.root()) {
    // checkpoint_<number>.h5 (4 digits, more after checkpoint 9999), oldest first by number. (The
    // name test used to ask for 19 characters where checkpoint_NNNN.h5 has 18: nothing was pruned.)
    std::vector<std::pair<long long, std::string>> files;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      const std::string prefix = "checkpoint_", suffix = ".h5";
      if (name.size() <= prefix.size() + suffix.size() || name.size() > prefix.size() + suffix.size() + 18 ||
          name.rfind(prefix, 0) != 0 || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
      if (!std::all_of(number.begin(), number.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
      files.emplace_back(std::stoll(number), entry.path().string());
    }
    std::sort(files.begin(), files.end());
    for (std::size_t n = 0; n + static_cast<std::size_t>(keep) < files.size(); ++n) std::filesystem::remove(files[n].second, ec);
  }
  comm.barrier();
}

namespace {
bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

// A hostile file can give a "scalar" attribute many elements: H5Aread would write past &v.
void check_single(hid_t attr, const char* name, const std::string& path) {
  H5Id space(H5Aget_space(attr), H5Sclose);
  if (space.id < 0 || H5Sget_simple_extent_npoints(space) != 1)
    throw InputError(path + ": attribute " + name + " is not a single value");
}

double read_attr_double(hid_t obj, const char* name, const std::string& path) {
  if (!has_attr(obj, name)) throw InputError(path + ": missing attribute " + name);
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  check_single(a, name, path);
  double v = 0;
  check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), path, name);
  return v;
}
std::int64_t read_attr_int(hid_t obj, const char* name, const std::string& path) {
  if (!has_attr(obj, name)) throw InputError(path + ": missing attribute " + name);
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  check_single(a, name, path);
  std::int64_t v = 0;
  check(H5Aread(a, H5T_NATIVE_INT64, &v), path, name);
  return v;
}
template <class T>
void read_attr_array(hid_t obj, const char* name, hid_t type, T* out, std::size_t n, const std::string& path) {
  if (!has_attr(obj, name)) throw InputError(path + ": missing attribute " + name);
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  H5Id space(H5Aget_space(a), H5Sclose);
  if (static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) != n)
    throw InputError(path + ": attribute " + name + " has the wrong size");
  check(H5Aread(a, type, out), path, name);
}
std::string read_attr_string(hid_t obj, const char* name, const std::string& path) {
  if (!has_attr(obj, name)) throw InputError(path + ": missing attribute " + name);
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  H5Id ftype(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(ftype) != H5T_STRING) throw InputError(path + ": attribute " + name + " is not a string");
  check_single(a, name, path);
  if (H5Tis_variable_str(ftype) != 0)
    throw InputError(path + ": attribute " + name + " is a variable-length string (Strata writes fixed-length ones)");
  const std::size_t n = H5Tget_size(ftype);
  if (n == 0 || n > (std::size_t{64} << 20)) throw InputError(path + ": attribute " + name + " has an implausible size");
  std::string s(n, '\0');
  check(H5Aread(a, ftype, s.data()), path, name);
  return s.substr(0, s.find('\0'));
}
template <class T>
std::vector<T> read_dataset(hid_t group, const char* name, hid_t type, const std::string& path) {
  if (H5Lexists(group, name, H5P_DEFAULT) <= 0) throw InputError(path + ": missing dataset " + name);
  H5Id set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
  if (set.id < 0) throw InputError(path + ": cannot open dataset " + name);
  H5Id space(H5Dget_space(set), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  H5Id ftype(H5Dget_type(set), H5Tclose);
  const H5T_class_t cls = H5Tget_class(ftype);
  if (n < 0 || (cls != H5T_INTEGER && cls != H5T_FLOAT)) throw InputError(path + ": dataset " + name + " is not numeric");
  hsize_t file_size = 0;
  H5Fget_filesize(group, &file_size);
  if (static_cast<hsize_t>(n) > file_size / std::max<std::size_t>(H5Tget_size(ftype), 1) &&
      static_cast<hsize_t>(n) > H5Dget_storage_size(set))
    throw InputError(path + ": dataset " + name + " claims more values than the file holds");
  std::vector<T> v(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (n > 0) check(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), path, name);
  return v;
}
}  // namespace

void copy_dataset(const SnapshotLevel& level, const std::vector<double>& values, const Box& box, FieldSet& u,
                  int field) {
  for (std::size_t q = 0; q < level.boxes.size(); ++q) {
    const Box overlap = intersect(level.boxes[q], box);
    if (overlap.empty()) continue;
    const Box& src = level.boxes[q];
    for_each_cell(overlap, [&](Index i, Index j, Index k) {
      const Index at = level.offsets[q] + (i - src.lo[0]) + src.length(0) * ((j - src.lo[1]) + src.length(1) * (k - src.lo[2]));
      u(field, i, j, k) = values[static_cast<std::size_t>(at)];
    });
  }
}

SnapshotData read_snapshot(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  verify_header(path);
  SnapshotData out;
  hid_t fid = -1;
  H5E_BEGIN_TRY {
    if (H5Fis_hdf5(path.c_str()) > 0) fid = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  }
  H5E_END_TRY;
  if (fid < 0) throw InputError(path + ": not an HDF5 file (or truncated)");
  H5Id file(fid, H5Fclose);
  herr_t (*old_func)(hid_t, void*) = nullptr;
  void* old_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  struct Restore {
    herr_t (*f)(hid_t, void*);
    void* d;
    ~Restore() { H5Eset_auto2(H5E_DEFAULT, f, d); }
  } restore{old_func, old_data};

  if (!has_attr(file, "code") || read_attr_string(file, "code", path) != "strata")
    throw InputError(path + ": not a Strata snapshot (no code=\"strata\" attribute)");
  out.format_version = static_cast<int>(read_attr_int(file, "format_version", path));
  if (out.format_version != kFormatVersion)
    throw InputError(path + ": snapshot format version " + std::to_string(out.format_version) +
                     " is not supported (this build reads version " + std::to_string(kFormatVersion) + ")");
  SnapshotInfo& info = out.info;
  info.time = read_attr_double(file, "time", path);
  info.cycle = read_attr_int(file, "cycle", path);
  info.scale_factor = read_attr_double(file, "scale_factor", path);
  info.redshift = read_attr_double(file, "redshift", path);
  info.gamma = read_attr_double(file, "gamma", path);
  info.problem = read_attr_string(file, "problem", path);
  info.parameters = read_attr_string(file, "parameters", path);
  info.length_unit_cm = read_attr_double(file, "length_unit_cm", path);
  info.mass_unit_g = read_attr_double(file, "mass_unit_g", path);
  info.time_unit_s = read_attr_double(file, "time_unit_s", path);
  info.cosmology = has_attr(file, "omega_matter");
  if (info.cosmology)
    for (const CosmologyAttribute& a : kCosmologyAttributes) info.*a.value = read_attr_double(file, a.name, path);
  out.dimensionality = static_cast<int>(read_attr_int(file, "dimensionality", path));
  read_attr_array(file, "domain_lo", H5T_NATIVE_DOUBLE, info.geometry.lo.data(), 3, path);
  read_attr_array(file, "domain_hi", H5T_NATIVE_DOUBLE, info.geometry.hi.data(), 3, path);
  std::int64_t dims[3], periodic[3];
  read_attr_array(file, "root_dims", H5T_NATIVE_INT64, dims, 3, path);
  read_attr_array(file, "periodic", H5T_NATIVE_INT64, periodic, 3, path);
  for (int d = 0; d < 3; ++d) {
    info.geometry.root_dims[d] = dims[d];
    const Boundary b = periodic[d] ? Boundary::Periodic : Boundary::Outflow;
    info.geometry.boundary[static_cast<std::size_t>(d)] = {b, b};
  }

  // Every attribute of an optional group, read as doubles by name (the group absent: nothing).
  auto read_group_attrs = [&](const char* group, std::map<std::string, double>& into) {
    if (H5Lexists(file, group, H5P_DEFAULT) <= 0) return;
    H5Id g(H5Gopen2(file, group, H5P_DEFAULT), H5Gclose);
    H5O_info_t oinfo;
    H5Oget_info(g, &oinfo);
    for (hsize_t a = 0; a < oinfo.num_attrs; ++a) {
      H5Id attr(H5Aopen_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, a, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
      char name[256];
      H5Aget_name(attr, sizeof name, name);
      into[name] = read_attr_double(g, name, path);
    }
  };
  read_group_attrs("checkpoint", info.checkpoint_state);
  read_group_attrs("outflow", info.outflow);
  if (H5Lexists(file, "levels", H5P_DEFAULT) <= 0) throw InputError(path + ": missing group /levels");
  H5Id lv(H5Gopen2(file, "levels", H5P_DEFAULT), H5Gclose);
  const std::int64_t count = read_attr_int(lv, "count", path);
  info.refinement_ratio = static_cast<int>(read_attr_int(lv, "refinement_ratio", path));
  if (count < 1 || count > 64) throw InputError(path + ": implausible level count " + std::to_string(count));
  for (std::int64_t l = 0; l < count; ++l) {
    const std::string name = std::to_string(l);
    if (H5Lexists(lv, name.c_str(), H5P_DEFAULT) <= 0) throw InputError(path + ": missing group /levels/" + name);
    H5Id grp(H5Gopen2(lv, name.c_str(), H5P_DEFAULT), H5Gclose);
    SnapshotLevel level;
    read_attr_array(grp, "dx", H5T_NATIVE_DOUBLE, level.dx.data(), 3, path);
    const auto boxes = read_dataset<std::int64_t>(grp, "boxes", H5T_NATIVE_INT64, path);
    level.offsets = read_dataset<std::int64_t>(grp, "offsets", H5T_NATIVE_INT64, path);
    if (boxes.size() % 6 != 0 || level.offsets.size() != boxes.size() / 6 + 1)
      throw InputError(path + ": /levels/" + name + ": boxes and offsets disagree");
    for (std::size_t p = 0; p < boxes.size() / 6; ++p) {
      Box b{{boxes[p * 6], boxes[p * 6 + 1], boxes[p * 6 + 2]}, {boxes[p * 6 + 3], boxes[p * 6 + 4], boxes[p * 6 + 5]}};
      constexpr std::int64_t kMaxIndex = std::int64_t{1} << 40;
      bool sane = level.offsets[0] == 0 && level.offsets[p] >= 0 && level.offsets[p + 1] >= level.offsets[p];
      double volume = 1.0;
      for (int d = 0; d < 3; ++d) {
        sane = sane && b.lo[d] > -kMaxIndex && b.lo[d] < kMaxIndex && b.hi[d] > -kMaxIndex && b.hi[d] < kMaxIndex;
        volume *= std::max(0.0, double(b.hi[d]) - double(b.lo[d]) + 1.0);
      }
      if (!sane || volume > 0x1p62)
        throw InputError(path + ": /levels/" + name + ": patch " + std::to_string(p) + " has an implausible box or offset");
      if (b.empty() || level.offsets[p + 1] - level.offsets[p] != b.cells())
        throw InputError(path + ": /levels/" + name + ": patch " + std::to_string(p) + " has inconsistent offsets");
      level.boxes.push_back(b);
    }
    // Every float64 dataset of the length of the cell count is a field.
    H5G_info_t ginfo;
    check(H5Gget_info(grp, &ginfo), path, "listing a level");
    for (hsize_t m = 0; m < ginfo.nlinks; ++m) {
      char buf[256];
      const ssize_t len = H5Lget_name_by_idx(grp, ".", H5_INDEX_NAME, H5_ITER_INC, m, buf, sizeof buf, H5P_DEFAULT);
      if (len <= 0 || len >= static_cast<ssize_t>(sizeof buf))
        throw InputError(path + ": /levels/" + name + ": unreadable or over-long dataset name");
      const std::string field = buf;
      if (field == "boxes" || field == "offsets") continue;
      auto values = read_dataset<double>(grp, field.c_str(), H5T_NATIVE_DOUBLE, path);
      if (static_cast<std::int64_t>(values.size()) != level.offsets.back())
        throw InputError(path + ": /levels/" + name + "/" + field + " has " + std::to_string(values.size()) +
                         " values, expected " + std::to_string(level.offsets.back()));
      level.fields[field] = std::move(values);
    }
    out.levels.push_back(std::move(level));
  }
  if (H5Lexists(file, "particles", H5P_DEFAULT) > 0) {
    H5Id pg(H5Gopen2(file, "particles", H5P_DEFAULT), H5Gclose);
    out.has_particles = true;
    out.particle_id = read_dataset<std::int64_t>(pg, "id", H5T_NATIVE_INT64, path);
    out.particle_mass = read_dataset<double>(pg, "mass", H5T_NATIVE_DOUBLE, path);
    out.particle_position = read_dataset<double>(pg, "position", H5T_NATIVE_DOUBLE, path);
    out.particle_velocity = read_dataset<double>(pg, "velocity", H5T_NATIVE_DOUBLE, path);
    const std::size_t n = out.particle_id.size();
    if (out.particle_mass.size() != n || out.particle_position.size() != 3 * n || out.particle_velocity.size() != 3 * n)
      throw InputError(path + ": /particles: id, mass, position and velocity disagree in length");
  }
  return out;
}

}  // namespace strata::io
