// GADGET snapshot / IC reader (format 1, format 2, HDF5): see include/strata/cosmology/gadget.hpp.
#include "strata/cosmology/gadget.hpp"

#include <hdf5.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "cosmology/hdf5_reading.hpp"
#include "strata/core/error.hpp"

namespace strata::cosmology {
namespace fs = std::filesystem;

const char* to_string(GadgetFormat f) {
  switch (f) {
    case GadgetFormat::Format1: return "GADGET format 1";
    case GadgetFormat::Format2: return "GADGET format 2";
    case GadgetFormat::Hdf5: return "GADGET HDF5";
  }
  return "?";
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

// ---------------------------------------------------------------------------------------------
// Per-file content, before the files of a set are merged.
struct FileData {
  GadgetHeader header;
  std::array<std::uint64_t, 6> this_file{};
  std::array<GadgetSpecies, 6> type;
};

std::uint64_t total_of(const std::array<std::uint64_t, 6>& n) {
  std::uint64_t s = 0;
  for (auto v : n) s += v;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Binary formats 1 and 2.

template <class T>
T byteswap_value(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::reverse(b, b + sizeof(T));
  std::memcpy(&v, b, sizeof(T));
  return v;
}

class BinaryFile {
 public:
  BinaryFile(std::string path, bool swap) : path_(std::move(path)), swap_(swap), in_(path_, std::ios::binary) {
    if (!in_) fail(path_, "cannot open the file");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
  }
  std::uint64_t size() const { return size_; }
  const std::string& path() const { return path_; }
  bool swap() const { return swap_; }

  void read_bytes(std::uint64_t offset, void* out, std::uint64_t n) {
    if (offset + n > size_)
      fail(path_, "truncated: needs bytes up to " + std::to_string(offset + n) + " but the file has " + std::to_string(size_));
    in_.seekg(static_cast<std::streamoff>(offset));
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in_) fail(path_, "read error at byte " + std::to_string(offset));
  }
  template <class T>
  T value(const unsigned char* p) const {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return swap_ ? byteswap_value(v) : v;
  }
  std::uint32_t u32_at(std::uint64_t offset) {
    unsigned char b[4];
    read_bytes(offset, b, 4);
    return value<std::uint32_t>(b);
  }

 private:
  std::string path_;
  bool swap_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
};

struct Record {
  std::string label;
  std::uint64_t offset = 0;  // of the data (after the leading marker)
  std::uint64_t length = 0;
};

// The Fortran record at `offset`: leading and trailing markers must agree.
Record read_record(BinaryFile& f, std::uint64_t offset) {
  if (offset + 4 > f.size()) fail(f.path(), "truncated record marker at byte " + std::to_string(offset));
  const std::uint32_t n = f.u32_at(offset);
  if (offset + 8 + std::uint64_t(n) > f.size())
    fail(f.path(), "truncated record at byte " + std::to_string(offset) + ": the marker announces " + std::to_string(n) +
                       " bytes, the file ends " + std::to_string(f.size() - offset - 4) + " bytes later");
  const std::uint32_t m = f.u32_at(offset + 4 + n);
  if (m != n)
    fail(f.path(), "inconsistent record markers at byte " + std::to_string(offset) + ": leading " + std::to_string(n) +
                       ", trailing " + std::to_string(m));
  return {"", offset + 4, n};
}

std::string trim_label(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// Every record of the file, labelled: by the format-2 label records, or for format 1 by position.
std::vector<Record> scan_records(BinaryFile& f, GadgetFormat format) {
  std::vector<Record> records;
  std::uint64_t at = 0;
  while (at < f.size()) {
    if (format == GadgetFormat::Format2) {
      Record l = read_record(f, at);
      if (l.length != 8)
        fail(f.path(), "format 2: expected an 8-byte block-label record at byte " + std::to_string(at) + ", found " +
                           std::to_string(l.length) + " bytes");
      char label[5] = {0, 0, 0, 0, 0};
      f.read_bytes(l.offset, label, 4);
      at = l.offset + l.length + 4;
      if (at >= f.size()) fail(f.path(), "truncated: block label \"" + trim_label(label) + "\" at the end of the file");
      Record r = read_record(f, at);
      r.label = trim_label(label);
      records.push_back(r);
      at = r.offset + r.length + 4;
    } else {
      Record r = read_record(f, at);
      records.push_back(r);
      at = r.offset + r.length + 4;
    }
  }
  return records;
}

void parse_header(BinaryFile& f, const Record& r, FileData& d) {
  if (r.length != 256) fail(f.path(), "the header record has " + std::to_string(r.length) + " bytes, not 256");
  unsigned char b[256];
  f.read_bytes(r.offset, b, 256);
  GadgetHeader& h = d.header;
  std::array<std::uint64_t, 6> low{}, high{};
  for (int t = 0; t < 6; ++t) {
    const std::int32_t n = f.value<std::int32_t>(b + 4 * t);
    if (n < 0) fail(f.path(), "header: negative particle count " + std::to_string(n) + " of type " + std::to_string(t));
    d.this_file[t] = std::uint64_t(n);
    h.mass_table[t] = f.value<double>(b + 24 + 8 * t);
    low[t] = f.value<std::uint32_t>(b + 96 + 4 * t);
    high[t] = f.value<std::uint32_t>(b + 168 + 4 * t);
    h.count[t] = low[t] + (high[t] << 32);
  }
  h.time = f.value<double>(b + 72);
  h.redshift = f.value<double>(b + 80);
  h.num_files = f.value<std::int32_t>(b + 124);
  h.box_size = f.value<double>(b + 128);
  h.omega0 = f.value<double>(b + 136);
  h.omega_lambda = f.value<double>(b + 144);
  h.hubble_param = f.value<double>(b + 152);
  h.entropy_instead_of_u = f.value<std::int32_t>(b + 192) != 0;
  if (h.num_files < 1) fail(f.path(), "header: num_files = " + std::to_string(h.num_files));
}

// Detect the binary format and byte order from the first record marker; nullopt if not binary.
std::optional<std::pair<GadgetFormat, bool>> detect_binary(const unsigned char first[4]) {
  std::uint32_t v;
  std::memcpy(&v, first, 4);
  const std::uint32_t s = byteswap_value(v);
  if (v == 256) return std::make_pair(GadgetFormat::Format1, false);
  if (v == 8) return std::make_pair(GadgetFormat::Format2, false);
  if (s == 256) return std::make_pair(GadgetFormat::Format1, true);
  if (s == 8) return std::make_pair(GadgetFormat::Format2, true);
  return std::nullopt;
}

// Element size (4 or 8) of a block of `n` values in a record of `length` bytes.
int element_size(BinaryFile& f, const Record& r, std::uint64_t n, const char* what) {
  if (n == 0) {
    if (r.length != 0) fail(f.path(), std::string(what) + " block has " + std::to_string(r.length) + " bytes for no particles");
    return 4;
  }
  if (r.length == 4 * n) return 4;
  if (r.length == 8 * n) return 8;
  fail(f.path(), std::string(what) + " block has " + std::to_string(r.length) + " bytes, which is neither 4 nor 8 bytes times " +
                     std::to_string(n) + " values");
}

std::vector<double> read_reals(BinaryFile& f, const Record& r, std::uint64_t n, const char* what) {
  const int size = element_size(f, r, n, what);
  std::vector<unsigned char> raw(r.length);
  if (r.length) f.read_bytes(r.offset, raw.data(), r.length);
  std::vector<double> out(n);
  for (std::uint64_t i = 0; i < n; ++i)
    out[i] = size == 4 ? double(f.value<float>(raw.data() + 4 * i)) : f.value<double>(raw.data() + 8 * i);
  return out;
}

std::vector<std::int64_t> read_ids(BinaryFile& f, const Record& r, std::uint64_t n) {
  const int size = element_size(f, r, n, "ID");
  std::vector<unsigned char> raw(r.length);
  if (r.length) f.read_bytes(r.offset, raw.data(), r.length);
  std::vector<std::int64_t> out(n);
  for (std::uint64_t i = 0; i < n; ++i)
    out[i] = size == 4 ? std::int64_t(f.value<std::uint32_t>(raw.data() + 4 * i))
                       : std::int64_t(f.value<std::uint64_t>(raw.data() + 8 * i));
  return out;
}

FileData read_binary_file(const std::string& path, GadgetFormat format, bool swap, bool header_only) {
  BinaryFile f(path, swap);
  FileData d;
  d.header.format = format;
  d.header.big_endian = (std::endian::native == std::endian::little) == swap;
  std::vector<Record> records;
  if (header_only) {
    std::uint64_t at = 0;
    if (format == GadgetFormat::Format2) {
      Record l = read_record(f, 0);
      at = l.offset + l.length + 4;
    }
    records.push_back(read_record(f, at));
    records.back().label = "HEAD";
  } else {
    records = scan_records(f, format);
  }
  if (records.empty()) fail(path, "empty file");
  if (format == GadgetFormat::Format2 && records[0].label != "HEAD")
    fail(path, "format 2: the first block is \"" + records[0].label + "\", not \"HEAD\"");
  parse_header(f, records[0], d);
  if (header_only) return d;

  const std::uint64_t n = total_of(d.this_file);
  std::uint64_t n_mass = 0;
  for (int t = 0; t < 6; ++t)
    if (d.this_file[t] > 0 && d.header.mass_table[t] == 0.0) n_mass += d.this_file[t];
  const std::uint64_t n_gas = d.this_file[0];

  // The records by label: format 2 names them; format 1 has them in the fixed order.
  std::map<std::string, Record> block;
  if (format == GadgetFormat::Format2) {
    for (std::size_t i = 1; i < records.size(); ++i) block.emplace(records[i].label, records[i]);
  } else {
    std::vector<std::string> order = {"POS", "VEL", "ID"};
    if (n_mass > 0) order.push_back("MASS");
    if (n_gas > 0) order.push_back("U");
    for (std::size_t i = 0; i < order.size() && i + 1 < records.size(); ++i) {
      block.emplace(order[i], records[i + 1]);
      block[order[i]].label = order[i];
    }
  }
  auto need = [&](const std::string& label) -> const Record& {
    auto it = block.find(label);
    if (it == block.end())
      fail(path, "no " + label + " block (" + std::string(to_string(format)) + ", " + std::to_string(n) + " particles)");
    return it->second;
  };
  const std::vector<double> pos = read_reals(f, need("POS"), 3 * n, "POS");
  const std::vector<double> vel = read_reals(f, need("VEL"), 3 * n, "VEL");
  const std::vector<std::int64_t> ids = read_ids(f, need("ID"), n);
  std::vector<double> masses;
  if (n_mass > 0) masses = read_reals(f, need("MASS"), n_mass, "MASS");
  std::vector<double> u;
  if (n_gas > 0 && block.count("U")) u = read_reals(f, block.at("U"), n_gas, "U");

  std::uint64_t first = 0, first_mass = 0;
  for (int t = 0; t < 6; ++t) {
    const std::uint64_t m = d.this_file[t];
    GadgetSpecies& s = d.type[t];
    s.position.assign(pos.begin() + std::ptrdiff_t(3 * first), pos.begin() + std::ptrdiff_t(3 * (first + m)));
    s.velocity.assign(vel.begin() + std::ptrdiff_t(3 * first), vel.begin() + std::ptrdiff_t(3 * (first + m)));
    s.id.assign(ids.begin() + std::ptrdiff_t(first), ids.begin() + std::ptrdiff_t(first + m));
    if (m > 0 && d.header.mass_table[t] == 0.0) {
      s.mass.assign(masses.begin() + std::ptrdiff_t(first_mass), masses.begin() + std::ptrdiff_t(first_mass + m));
      first_mass += m;
    } else {
      s.mass.assign(m, d.header.mass_table[t]);
    }
    if (t == 0) s.internal_energy = u;
    first += m;
  }
  return d;
}

// ---------------------------------------------------------------------------------------------
// HDF5.

using hdf5::Handle;
using Hdf5Quiet = hdf5::Quiet;

bool has_link(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

// An attribute as n values of `type` (all its elements; fewer than wanted is the caller's matter).
template <class T>
std::optional<std::vector<T>> attribute(hid_t loc, const char* name, hid_t type) {
  if (loc < 0 || H5Aexists(loc, name) <= 0) return std::nullopt;
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  if (!a) return std::nullopt;
  Handle space(H5Aget_space(a.id), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  if (n <= 0) return std::nullopt;
  std::vector<T> v(static_cast<std::size_t>(n));
  if (H5Aread(a.id, type, v.data()) < 0) return std::nullopt;
  return v;
}

double scalar_attribute(const std::string& path, hid_t header, hid_t parameters, const char* name, bool required,
                        double fallback) {
  auto v = attribute<double>(header, name, H5T_NATIVE_DOUBLE);
  if (!v) v = attribute<double>(parameters, name, H5T_NATIVE_DOUBLE);
  if (!v) {
    if (required) fail(path, std::string("no attribute ") + name + " in Header (nor in Parameters)");
    return fallback;
  }
  return (*v)[0];
}

template <class T>
std::vector<T> read_dataset(const std::string& path, hid_t file, const std::string& name, std::uint64_t n, int columns,
                            hid_t type) {
  if (!has_link(file, name.c_str())) fail(path, "missing dataset " + name + " (" + std::to_string(n) + " particles)");
  Handle ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(path, "cannot open dataset " + name);
  Handle space(H5Dget_space(ds.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  hsize_t dims[2] = {0, 0};
  if (rank < 1 || rank > 2) fail(path, name + ": expected a 1D or 2D dataset, has rank " + std::to_string(rank));
  H5Sget_simple_extent_dims(space.id, dims, nullptr);
  const hsize_t cols = rank == 2 ? dims[1] : 1;
  if (dims[0] != n || cols != hsize_t(columns))
    fail(path, name + ": has shape [" + std::to_string(dims[0]) + (rank == 2 ? ", " + std::to_string(dims[1]) : "") +
                   "], expected [" + std::to_string(n) + (columns > 1 ? ", " + std::to_string(columns) : "") + "]");
  // A corrupted count (the header's, which the shape matched) must not become an allocation of
  // terabytes: unfiltered data cannot be larger than the file that holds it.
  {
    Handle type(H5Dget_type(ds.id), H5Tclose);
    Handle dcpl(H5Dget_create_plist(ds.id), H5Pclose);
    hsize_t file_size = 0;
    H5Fget_filesize(file, &file_size);
    const double claimed = double(n) * double(columns) * double(type ? H5Tget_size(type.id) : 1);
    if (dcpl && H5Pget_nfilters(dcpl.id) == 0 && claimed > double(file_size))
      fail(path, name + ": claims " + std::to_string(n) + " particles, more than the file's " + std::to_string(file_size) +
                     " bytes can hold (truncated or corrupted)");
  }
  std::vector<T> v(static_cast<std::size_t>(n) * static_cast<std::size_t>(columns));
  if (n > 0 && H5Dread(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) fail(path, name + ": read error");
  return v;
}

FileData read_hdf5_file(const std::string& path, bool header_only) {
  Hdf5Quiet quiet;
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file) fail(path, "cannot open as HDF5");
  if (!has_link(file.id, "Header")) fail(path, "no Header group (not a GADGET HDF5 file)");
  Handle header(H5Gopen2(file.id, "Header", H5P_DEFAULT), H5Gclose);
  Handle parameters(has_link(file.id, "Parameters") ? H5Gopen2(file.id, "Parameters", H5P_DEFAULT) : hid_t(-1), H5Gclose);

  FileData d;
  GadgetHeader& h = d.header;
  h.format = GadgetFormat::Hdf5;
  auto counts = [&](const char* name, bool required) {
    std::array<std::uint64_t, 6> out{};
    auto v = attribute<std::uint64_t>(header.id, name, H5T_NATIVE_UINT64);
    if (!v) {
      if (required) fail(path, std::string("no attribute Header/") + name);
      return out;
    }
    if (v->size() > 6) fail(path, std::string("Header/") + name + " has " + std::to_string(v->size()) + " entries (at most 6)");
    std::copy(v->begin(), v->end(), out.begin());
    return out;
  };
  d.this_file = counts("NumPart_ThisFile", true);
  const auto low = counts("NumPart_Total", true);
  const auto high = counts("NumPart_Total_HighWord", false);
  for (int t = 0; t < 6; ++t) h.count[t] = low[t] + (high[t] << 32);
  auto table = attribute<double>(header.id, "MassTable", H5T_NATIVE_DOUBLE);
  if (!table) fail(path, "no attribute Header/MassTable");
  if (table->size() > 6) fail(path, "Header/MassTable has " + std::to_string(table->size()) + " entries (at most 6)");
  std::copy(table->begin(), table->end(), h.mass_table.begin());
  h.time = scalar_attribute(path, header.id, -1, "Time", true, 0);
  h.redshift = scalar_attribute(path, header.id, -1, "Redshift", true, 0);
  h.box_size = scalar_attribute(path, header.id, parameters.id, "BoxSize", true, 0);
  h.omega0 = scalar_attribute(path, header.id, parameters.id, "Omega0", true, 0);
  h.omega_lambda = scalar_attribute(path, header.id, parameters.id, "OmegaLambda", true, 0);
  h.hubble_param = scalar_attribute(path, header.id, parameters.id, "HubbleParam", true, 0);
  h.omega_baryon = scalar_attribute(path, header.id, parameters.id, "OmegaBaryon", false, -1.0);
  // Checked as a double: a hostile value (NaN, 1e308) has no int (the conversion is undefined).
  const double files = scalar_attribute(path, header.id, parameters.id, "NumFilesPerSnapshot", false, 1.0);
  if (!(files >= 1.0 && files <= 1e6) || files != std::floor(files))
    fail(path, "Header/NumFilesPerSnapshot = " + std::to_string(files) + " is not a whole number from 1 to 1e6");
  h.num_files = int(files);
  auto unit = [&](const char* name, double& out) {
    auto v = attribute<double>(parameters.id, name, H5T_NATIVE_DOUBLE);
    if (!v) v = attribute<double>(header.id, name, H5T_NATIVE_DOUBLE);
    if (v) {
      out = (*v)[0];
      h.units_from_file = true;
    }
  };
  unit("UnitLength_in_cm", h.unit_length_cm);
  unit("UnitMass_in_g", h.unit_mass_g);
  unit("UnitVelocity_in_cm_per_s", h.unit_velocity_cm_s);
  if (header_only) return d;

  for (int t = 0; t < 6; ++t) {
    const std::uint64_t n = d.this_file[t];
    if (n == 0) continue;
    const std::string g = "PartType" + std::to_string(t);
    if (!has_link(file.id, g.c_str())) fail(path, "no group " + g + " for " + std::to_string(n) + " particles of type " + std::to_string(t));
    GadgetSpecies& s = d.type[t];
    s.position = read_dataset<double>(path, file.id, g + "/Coordinates", n, 3, H5T_NATIVE_DOUBLE);
    s.velocity = read_dataset<double>(path, file.id, g + "/Velocities", n, 3, H5T_NATIVE_DOUBLE);
    s.id = read_dataset<std::int64_t>(path, file.id, g + "/ParticleIDs", n, 1, H5T_NATIVE_INT64);
    if (h.mass_table[t] == 0.0)
      s.mass = read_dataset<double>(path, file.id, g + "/Masses", n, 1, H5T_NATIVE_DOUBLE);
    else
      s.mass.assign(n, h.mass_table[t]);
    if (t == 0 && has_link(file.id, (g + "/InternalEnergy").c_str()))
      s.internal_energy = read_dataset<double>(path, file.id, g + "/InternalEnergy", n, 1, H5T_NATIVE_DOUBLE);
  }
  return d;
}

// ---------------------------------------------------------------------------------------------
// Values: a corrupted block can hold NaN, infinities or absurd magnitudes (which overflow in the
// conversion to code units), or masses and energies of the wrong sign. Each would reach the
// deposit as an invalid cell index or as a silently wrong state, so every value is checked here.
constexpr double kLargest = 1e30;  // far beyond any GADGET length, velocity, mass or energy

void check_values(const std::string& path, int type, const GadgetSpecies& s) {
  auto where = [&](std::size_t i) {
    return "type " + std::to_string(type) + " particle " + std::to_string(i) + " (id " + std::to_string(s.id[i]) + ")";
  };
  auto bad = [](double v) { return !(std::fabs(v) <= kLargest); };
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (int d = 0; d < 3; ++d) {
      if (bad(s.position[3 * i + std::size_t(d)]))
        fail(path, where(i) + ": position " + std::to_string(s.position[3 * i + std::size_t(d)]) + " is not finite or beyond 1e30");
      if (bad(s.velocity[3 * i + std::size_t(d)]))
        fail(path, where(i) + ": velocity " + std::to_string(s.velocity[3 * i + std::size_t(d)]) + " is not finite or beyond 1e30");
    }
    if (!(s.mass[i] > 0.0) || bad(s.mass[i])) fail(path, where(i) + ": mass " + std::to_string(s.mass[i]) + " is not positive and finite");
    if (i < s.internal_energy.size() && (!(s.internal_energy[i] >= 0.0) || bad(s.internal_energy[i])))
      fail(path, where(i) + ": internal energy " + std::to_string(s.internal_energy[i]) + " is not non-negative and finite");
  }
}

// ---------------------------------------------------------------------------------------------
// Files of a set, format detection.

using hdf5::is_hdf5;

FileData read_file_unchecked(const std::string& path, bool header_only);

// The header values the conversion to code units uses (a corrupted header must not give NaN
// velocities or positions); whether they match the run's [cosmology] is the caller's check.
void check_header(const std::string& path, const GadgetHeader& h) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(h.time) || h.time < 0.0) fail(path, "header: Time " + std::to_string(h.time) + " is negative or not finite");
  if (!finite(h.redshift) || h.redshift <= -1.0) fail(path, "header: Redshift " + std::to_string(h.redshift) + " is not above -1");
  // A comoving file's Time is its scale factor 1/(1 + z) (a static run's has z = 0, any time).
  if (h.redshift != 0.0 && std::fabs(h.time * (1.0 + h.redshift) - 1.0) > 1e-4)
    fail(path, "header: Time " + std::to_string(h.time) + " is not the scale factor 1/(1 + z) of Redshift " +
                   std::to_string(h.redshift));
  if (!finite(h.box_size) || h.box_size < 0.0) fail(path, "header: BoxSize " + std::to_string(h.box_size) + " is negative or not finite");
  if (!finite(h.hubble_param) || !(h.hubble_param > 0.0))
    fail(path, "header: HubbleParam " + std::to_string(h.hubble_param) + " is not positive");
  for (int t = 0; t < 6; ++t)
    if (!finite(h.mass_table[t]) || h.mass_table[t] < 0.0)
      fail(path, "header: MassTable[" + std::to_string(t) + "] " + std::to_string(h.mass_table[t]) + " is negative or not finite");
  for (double u : {h.unit_length_cm, h.unit_mass_g, h.unit_velocity_cm_s})
    if (!finite(u) || !(u > 0.0)) fail(path, "the unit system is not positive and finite (UnitLength/Mass/Velocity)");
}

FileData read_file(const std::string& path, bool header_only) {
  FileData d = read_file_unchecked(path, header_only);
  d.header.file = path;
  check_header(path, d.header);
  return d;
}

FileData read_file_unchecked(const std::string& path, bool header_only) {
  if (!fs::exists(path)) fail(path, "no such file");
  if (!fs::is_regular_file(path)) fail(path, "not a regular file");
  if (is_hdf5(path)) return read_hdf5_file(path, header_only);
  unsigned char first[4] = {0, 0, 0, 0};
  {
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(first), 4);
    if (in.gcount() < 4) fail(path, "too short to be a GADGET file (" + std::to_string(in.gcount()) + " bytes)");
  }
  const auto kind = detect_binary(first);
  if (!kind)
    fail(path, "unknown format: neither HDF5 nor a GADGET binary file (the first record marker is neither 256 nor 8 in "
               "either byte order)");
  return read_binary_file(path, kind->first, kind->second, header_only);
}

// The files of the set named by `path`: (first file, pattern to make file i from i).
struct FileSet {
  std::string first;
  std::string prefix, suffix;  // file i = prefix + i + suffix (multi-file sets)
  bool numbered = false;
};

FileSet locate(const std::string& path) {
  FileSet s;
  // name.0, name.0.hdf5 or name.0.h5: the first file of a numbered set. (Plain string tests:
  // GCC 12's std::regex trips -Wmaybe-uninitialized in the sanitizer build.)
  auto numbered = [](const std::string& p, std::string& prefix, std::string& suffix) {
    for (const char* ending : {".0", ".0.hdf5", ".0.h5"}) {
      const std::string e = ending;
      if (p.size() > e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0) {
        prefix = p.substr(0, p.size() - e.size()) + ".";
        suffix = e.substr(2);
        return true;
      }
    }
    return false;
  };
  if (fs::exists(path)) {
    s.first = path;
    s.numbered = numbered(path, s.prefix, s.suffix);
    return s;
  }
  for (const char* suffix : {"", ".hdf5", ".h5"}) {
    const std::string candidate = path + ".0" + suffix;
    if (fs::exists(candidate)) {
      s.first = candidate;
      s.prefix = path + ".";
      s.suffix = suffix;
      s.numbered = true;
      return s;
    }
  }
  fail(path, "no such file (nor " + path + ".0 of a multi-file set)");
}

}  // namespace

GadgetHeader read_gadget_header(const std::string& path) {
  const FileSet set = locate(path);
  FileData d = read_file(set.first, true);
  if (d.header.num_files > 1 && !set.numbered)
    fail(set.first, "NumFilesPerSnapshot = " + std::to_string(d.header.num_files) +
                        " but the name is not the first file of a set (name.0)");
  return d.header;
}

GadgetSnapshot read_gadget(const std::string& path) {
  const FileSet set = locate(path);
  FileData first = read_file(set.first, false);
  const int files = first.header.num_files;
  if (files > 1 && !set.numbered)
    fail(set.first, "NumFilesPerSnapshot = " + std::to_string(files) + " but the name is not the first file of a set (name.0)");

  GadgetSnapshot out;
  out.header = first.header;
  std::array<GadgetSpecies, 6> types;
  std::array<std::uint64_t, 6> seen{};
  bool u_complete = true;
  for (int i = 0; i < files; ++i) {
    const std::string name = i == 0 ? set.first : set.prefix + std::to_string(i) + set.suffix;
    FileData d = i == 0 ? std::move(first) : read_file(name, false);
    for (int t = 0; t < 6; ++t) check_values(name, t, d.type[t]);
    if (d.header.format != out.header.format)
      fail(name, std::string("is ") + to_string(d.header.format) + ", the first file of the set " + to_string(out.header.format));
    if (d.header.num_files != files)
      fail(name, "NumFilesPerSnapshot = " + std::to_string(d.header.num_files) + ", the first file says " + std::to_string(files));
    if (d.header.count != out.header.count) fail(name, "NumPart_Total differs from the first file's");
    for (int t = 0; t < 6; ++t) {
      seen[t] += d.this_file[t];
      GadgetSpecies& s = types[t];
      GadgetSpecies& f = d.type[t];
      s.position.insert(s.position.end(), f.position.begin(), f.position.end());
      s.velocity.insert(s.velocity.end(), f.velocity.begin(), f.velocity.end());
      s.mass.insert(s.mass.end(), f.mass.begin(), f.mass.end());
      s.id.insert(s.id.end(), f.id.begin(), f.id.end());
      if (t == 0) {
        if (f.internal_energy.size() != f.id.size()) u_complete = false;
        s.internal_energy.insert(s.internal_energy.end(), f.internal_energy.begin(), f.internal_energy.end());
      }
    }
  }
  // Gas in some file without a U block: the set has no usable internal energies.
  if (!u_complete) types[0].internal_energy.clear();
  for (int t = 0; t < 6; ++t)
    if (seen[t] != out.header.count[t])
      fail(set.first, "type " + std::to_string(t) + ": the files hold " + std::to_string(seen[t]) +
                          " particles but NumPart_Total says " + std::to_string(out.header.count[t]));
  out.gas = std::move(types[0]);
  for (int t = 1; t < 6; ++t) {
    GadgetSpecies& s = out.collisionless;
    GadgetSpecies& f = types[t];
    s.position.insert(s.position.end(), f.position.begin(), f.position.end());
    s.velocity.insert(s.velocity.end(), f.velocity.begin(), f.velocity.end());
    s.mass.insert(s.mass.end(), f.mass.begin(), f.mass.end());
    s.id.insert(s.id.end(), f.id.begin(), f.id.end());
  }
  return out;
}

double box_size_mpc_h(const GadgetHeader& h) { return h.box_size * h.unit_length_cm / kMpcCm; }

GadgetConversion code_conversion(const GadgetHeader& h, const CodeUnits& u) {
  GadgetConversion c;
  c.position = 1.0 / h.box_size;
  c.velocity = std::sqrt(h.time) * h.unit_velocity_cm_s / u.velocity;
  c.mass = h.unit_mass_g / h.hubble_param / u.mass;
  c.energy = h.unit_velocity_cm_s * h.unit_velocity_cm_s / u.energy;
  return c;
}

void to_code_units(GadgetSnapshot& snapshot, const CodeUnits& u) {
  const GadgetConversion c = code_conversion(snapshot.header, u);
  const std::string& file = snapshot.header.file;
  auto finite = [&](double v, const char* what) {
    if (!std::isfinite(v))
      fail(file, std::string(what) + " is not finite in code units (BoxSize " + std::to_string(snapshot.header.box_size) +
                     ", Time " + std::to_string(snapshot.header.time) + ", HubbleParam " +
                     std::to_string(snapshot.header.hubble_param) + ")");
    return v;
  };
  for (GadgetSpecies* s : {&snapshot.gas, &snapshot.collisionless}) {
    for (double& x : s->position) {
      x = finite(x * c.position, "a position");
      x -= std::floor(x);
      if (x >= 1.0) x = 0.0;  // −tiny wraps to 1 in double
    }
    for (double& v : s->velocity) v = finite(v * c.velocity, "a velocity");
    for (double& m : s->mass) m = finite(m * c.mass, "a mass");
    for (double& e : s->internal_energy) e = finite(e * c.energy, "an internal energy");
  }
}

}  // namespace strata::cosmology
