// libFuzzer harness: arbitrary bytes written to a file and read as a GADGET snapshot / IC file
// (cosmology/gadget.hpp: format 1 and format 2, detected from the content), then converted to
// code units; only strata::InputError may come out, and every value that comes back must be
// finite, with positions in [0, 1). Valid files of both formats seed the corpus at start-up.
//
// GADGET HDF5 files are not fuzzed: their bytes are parsed by HDF5 itself, and Debian's HDF5
// 1.10.8 has a heap use-after-free in H5Aexists on a corrupted object header (found here within a
// minute; the same defect the snapshot harness found). Strata's own snapshots and checkpoints are
// protected by their checksum header; a GADGET file from another code has none, so a corrupted
// GADGET HDF5 file can still crash inside libhdf5 (docs/running.md). Inputs with the HDF5
// signature are therefore skipped; the HDF5 seed writer stays for running it by hand
// (STRATA_FUZZ_GADGET_HDF5=1).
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
#include "strata/cosmology/gadget.hpp"

namespace fs = std::filesystem;
using namespace strata;

namespace {

std::string scratch;  // the file each input is written to
bool fuzz_hdf5 = false;

// Two gas and three dark-matter particles, float32 blocks, 32-bit ids; a = 1/8 (z = 7).
constexpr int kGas = 2, kDm = 3, kN = kGas + kDm;

struct Header256 {
  std::int32_t npart[6] = {kGas, kDm, 0, 0, 0, 0};
  double mass[6] = {0.0, 0.5, 0, 0, 0, 0};  // gas masses from the MASS block
  double time = 0.125, redshift = 7.0;
  std::int32_t flag_sfr = 0, flag_feedback = 0;
  std::uint32_t npart_total[6] = {kGas, kDm, 0, 0, 0, 0};
  std::int32_t flag_cooling = 0, num_files = 1;
  double box = 50000.0, omega0 = 0.3, omega_lambda = 0.7, h = 0.7;
  std::int32_t flag_stellarage = 0, flag_metals = 0;
  std::uint32_t high[6] = {0, 0, 0, 0, 0, 0};
  std::int32_t flag_entropy = 0;
};

void record(std::ofstream& out, const void* data, std::uint32_t bytes) {
  out.write(reinterpret_cast<const char*>(&bytes), 4);
  out.write(static_cast<const char*>(data), bytes);
  out.write(reinterpret_cast<const char*>(&bytes), 4);
}

void write_binary(const std::string& path, bool format2) {
  std::ofstream out(path, std::ios::binary);
  unsigned char header[256] = {};
  const Header256 h;
  // The packed GADGET-2 layout, field by field (the struct above has padding).
  std::size_t at = 0;
  auto put = [&](const void* p, std::size_t n) {
    std::memcpy(header + at, p, n);
    at += n;
  };
  put(h.npart, 24);
  put(h.mass, 48);
  put(&h.time, 8);
  put(&h.redshift, 8);
  put(&h.flag_sfr, 4);
  put(&h.flag_feedback, 4);
  put(h.npart_total, 24);
  put(&h.flag_cooling, 4);
  put(&h.num_files, 4);
  put(&h.box, 8);
  put(&h.omega0, 8);
  put(&h.omega_lambda, 8);
  put(&h.h, 8);
  put(&h.flag_stellarage, 4);
  put(&h.flag_metals, 4);
  put(h.high, 24);
  put(&h.flag_entropy, 4);
  std::vector<float> pos, vel, mass = {0.1f, 0.1f}, u = {100.0f, 200.0f};
  std::vector<std::uint32_t> ids;
  for (int i = 0; i < kN; ++i) {
    for (int d = 0; d < 3; ++d) {
      pos.push_back(1000.0f * float(1 + i + 7 * d));
      vel.push_back(float(i - d));
    }
    ids.push_back(std::uint32_t(i + 1));
  }
  auto block = [&](const char* label, const void* data, std::uint32_t bytes) {
    if (format2) {
      char l[8] = {' ', ' ', ' ', ' ', 0, 0, 0, 0};
      std::memcpy(l, label, std::strlen(label));
      const std::uint32_t next = bytes + 8;
      std::memcpy(l + 4, &next, 4);
      record(out, l, 8);
    }
    record(out, data, bytes);
  };
  block("HEAD", header, 256);
  block("POS", pos.data(), std::uint32_t(4 * pos.size()));
  block("VEL", vel.data(), std::uint32_t(4 * vel.size()));
  block("ID", ids.data(), std::uint32_t(4 * ids.size()));
  block("MASS", mass.data(), std::uint32_t(4 * mass.size()));
  block("U", u.data(), std::uint32_t(4 * u.size()));
}

void write_hdf5(const std::string& path) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  auto attr = [&](const char* name, hid_t type, const void* v, hsize_t n) {
    const hid_t s = n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(g, name, type, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, v);
    H5Aclose(a);
    H5Sclose(s);
  };
  const std::uint32_t counts[6] = {kGas, kDm, 0, 0, 0, 0};
  const double table[6] = {0.0, 0.5, 0, 0, 0, 0};
  const double time = 0.125, z = 7.0, box = 50000.0, om = 0.3, ol = 0.7, h = 0.7, files = 1;
  attr("NumPart_ThisFile", H5T_NATIVE_UINT32, counts, 6);
  attr("NumPart_Total", H5T_NATIVE_UINT32, counts, 6);
  attr("MassTable", H5T_NATIVE_DOUBLE, table, 6);
  attr("Time", H5T_NATIVE_DOUBLE, &time, 0);
  attr("Redshift", H5T_NATIVE_DOUBLE, &z, 0);
  attr("BoxSize", H5T_NATIVE_DOUBLE, &box, 0);
  attr("Omega0", H5T_NATIVE_DOUBLE, &om, 0);
  attr("OmegaLambda", H5T_NATIVE_DOUBLE, &ol, 0);
  attr("HubbleParam", H5T_NATIVE_DOUBLE, &h, 0);
  attr("NumFilesPerSnapshot", H5T_NATIVE_DOUBLE, &files, 0);
  H5Gclose(g);
  auto dataset = [&](const std::string& name, hid_t type, const void* v, hsize_t rows, hsize_t cols) {
    const hsize_t dims[2] = {rows, cols};
    const hid_t s = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
    const hid_t d = H5Dcreate2(f, name.c_str(), type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Sclose(s);
  };
  for (int t = 0; t < 2; ++t) {
    const int n = t == 0 ? kGas : kDm;
    const std::string p = "PartType" + std::to_string(t);
    H5Gclose(H5Gcreate2(f, p.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    std::vector<double> pos, vel, mass(std::size_t(n), 0.1), u(std::size_t(n), 150.0);
    std::vector<std::int64_t> ids;
    for (int i = 0; i < n; ++i) {
      for (int d = 0; d < 3; ++d) {
        pos.push_back(1000.0 * (1 + i + 7 * d));
        vel.push_back(i - d);
      }
      ids.push_back(t * 100 + i + 1);
    }
    dataset(p + "/Coordinates", H5T_NATIVE_DOUBLE, pos.data(), hsize_t(n), 3);
    dataset(p + "/Velocities", H5T_NATIVE_DOUBLE, vel.data(), hsize_t(n), 3);
    dataset(p + "/ParticleIDs", H5T_NATIVE_INT64, ids.data(), hsize_t(n), 1);
    if (t == 0) {
      dataset(p + "/Masses", H5T_NATIVE_DOUBLE, mass.data(), hsize_t(n), 1);
      dataset(p + "/InternalEnergy", H5T_NATIVE_DOUBLE, u.data(), hsize_t(n), 1);
    }
  }
  H5Fclose(f);
}

void all_finite(const cosmology::GadgetSpecies& s) {
  for (const std::vector<double>* v : {&s.position, &s.velocity, &s.mass, &s.internal_energy})
    for (double x : *v)
      if (!std::isfinite(x)) {
        std::fprintf(stderr, "fuzz_gadget: a non-finite value was read without an error\n");
        std::abort();
      }
  for (std::size_t i = 0; i < s.position.size(); ++i)
    if (!(s.position[i] >= 0.0 && s.position[i] < 1.0)) {
      std::fprintf(stderr, "fuzz_gadget: a position outside [0, 1) after the conversion\n");
      std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  const char* hdf5 = std::getenv("STRATA_FUZZ_GADGET_HDF5");
  fuzz_hdf5 = hdf5 && std::string(hdf5) == "1";
  const fs::path dir = fs::temp_directory_path() / ("strata_fuzz_gadget_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  scratch = (dir / "input").string();
  for (int i = 1; i < *argc; ++i) {
    const char* a = (*argv)[i];
    if (a[0] != '-' && fs::is_directory(a)) {
      write_binary((fs::path(a) / "seed_format1").string(), false);
      write_binary((fs::path(a) / "seed_format2").string(), true);
      if (fuzz_hdf5) write_hdf5((fs::path(a) / "seed_hdf5").string());
      break;
    }
  }
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(fs::path(scratch).parent_path(), ec);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::uint8_t kHdf5[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (!fuzz_hdf5 && size >= 8 && std::memcmp(data, kHdf5, 8) == 0) return 0;
  {
    std::FILE* f = std::fopen(scratch.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
  }
  try {
    cosmology::GadgetSnapshot s = cosmology::read_gadget(scratch);
    cosmology::CodeUnits u = cosmology::code_units(cosmology::Cosmology(0.3, 0.7, 0.04, 0.7), 50.0);
    cosmology::to_code_units(s, u);
    all_finite(s.gas);
    all_finite(s.collisionless);
  } catch (const InputError&) {
  }
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open != 0) {
    std::fprintf(stderr, "fuzz_gadget: %zd HDF5 objects left open after read_gadget\n", open);
    std::abort();
  }
  return 0;
}
