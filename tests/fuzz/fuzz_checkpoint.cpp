// libFuzzer harness: hand-made checkpoints restarted. fuzz_snapshot mutates a file's bytes, which
// the checksum header refuses almost always; here the input is a list of edits to a valid
// checkpoint, made through HDF5 (so the file stays well-formed HDF5), then the file is sealed
// again and restarted: what is tested is Strata's own checking of the file's contents (the
// reader's and Simulation::restart's). Only strata::InputError may come out.
//
// Two base checkpoints, written at start-up: a 2D hydro run with a refined level (pulse2d_amr,
// smaller), and a gravity + particles run (two_body, smaller). The first input byte chooses one;
// then each edit picks an attribute or dataset of that file and overwrites one of its values,
// deletes it, or replaces it with one of another length.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <mpi.h>
#include <sanitizer/lsan_interface.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/io/snapshot.hpp"

namespace fs = std::filesystem;
using namespace strata;

namespace {

// What an edit can aim at: an attribute (`attr` set) of the object at `object`, or a dataset.
struct Target {
  std::string object, attr;
};

struct Base {
  Params params;
  std::string bytes;            // the checkpoint file
  std::vector<Target> targets;  // every attribute and dataset in it
};

std::vector<Base> bases;
std::string scratch;  // the file each input is written to

herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* op) {
  auto* t = static_cast<std::pair<std::string, std::vector<Target>*>*>(op);
  t->second->push_back({t->first, name});
  return 0;
}

herr_t collect_object(hid_t root, const char* name, const H5O_info_t* info, void* op) {
  auto* targets = static_cast<std::vector<Target>*>(op);
  const std::string path = std::string("/") + (std::string(name) == "." ? "" : name);
  if (info->type == H5O_TYPE_DATASET) targets->push_back({path, ""});
  hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  std::pair<std::string, std::vector<Target>*> into{path, targets};
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attr, &into);
  H5Oclose(obj);
  return 0;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void make_base(const fs::path& dir, const std::string& problem, const std::vector<std::string>& sets, int steps) {
  const std::string out = (dir / ("base" + std::to_string(bases.size()))).string();
  std::vector<std::string> all = sets;
  all.push_back("output.dir=\"" + out + "\"");
  Params params = load_parameters(std::string(STRATA_SOURCE_DIR) + "/problems/" + problem, all);
  Simulation sim(params, Comm::world());
  for (int s = 0; s < steps; ++s) sim.step();
  sim.write_checkpoint();
  Base b{params, read_file(sim.last_checkpoint()), {}};
  hid_t f = H5Fopen(sim.last_checkpoint().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, collect_object, &b.targets, H5O_INFO_BASIC | H5O_INFO_NUM_ATTRS);
  H5Fclose(f);
  bases.push_back(std::move(b));
}

// Values that sit on the edges of what a reader must check, or any double.
double value(FuzzedDataProvider& in) {
  static const double special[] = {0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 3.0, 1e300, -1e300, 5e-324, 2147483648.0,
                                   9007199254740993.0, std::numeric_limits<double>::quiet_NaN(),
                                   std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  if (in.ConsumeBool()) return in.PickValueInArray(special);
  return in.ConsumeFloatingPoint<double>();
}
std::int64_t integer(FuzzedDataProvider& in) {
  static const std::int64_t special[] = {0, 1, -1, 2, 3, 4, 7, 8, 15, 16, 31, 32, 63, 64, 1 << 20, INT64_MAX, INT64_MIN};
  if (in.ConsumeBool()) return in.PickValueInArray(special);
  return in.ConsumeIntegral<std::int64_t>();
}

// Overwrite one value of an attribute or dataset (all of it when small) with fuzzed ones.
void overwrite(hid_t obj, bool is_attr, FuzzedDataProvider& in) {
  const hid_t space = is_attr ? H5Aget_space(obj) : H5Dget_space(obj);
  const hid_t type = is_attr ? H5Aget_type(obj) : H5Dget_type(obj);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const H5T_class_t cls = H5Tget_class(type);
  if (n > 0 && n <= (1 << 20)) {
    const std::size_t count = static_cast<std::size_t>(n);
    if (cls == H5T_STRING && H5Tis_variable_str(type) <= 0) {
      std::string s = in.ConsumeBytesAsString(H5Tget_size(type) * count);
      s.resize(H5Tget_size(type) * count, '\0');
      if (is_attr) H5Awrite(obj, type, s.data());
    } else if (cls == H5T_INTEGER) {
      std::vector<std::int64_t> v(count);
      if (is_attr) H5Aread(obj, H5T_NATIVE_INT64, v.data());
      else H5Dread(obj, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      const int edits = in.ConsumeIntegralInRange(1, 4);
      for (int e = 0; e < edits; ++e) v[in.ConsumeIntegralInRange<std::size_t>(0, count - 1)] = integer(in);
      if (is_attr) H5Awrite(obj, H5T_NATIVE_INT64, v.data());
      else H5Dwrite(obj, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    } else if (cls == H5T_FLOAT) {
      std::vector<double> v(count);
      if (is_attr) H5Aread(obj, H5T_NATIVE_DOUBLE, v.data());
      else H5Dread(obj, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      const int edits = in.ConsumeIntegralInRange(1, 4);
      for (int e = 0; e < edits; ++e) v[in.ConsumeIntegralInRange<std::size_t>(0, count - 1)] = value(in);
      if (is_attr) H5Awrite(obj, H5T_NATIVE_DOUBLE, v.data());
      else H5Dwrite(obj, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    }
  }
  H5Tclose(type);
  H5Sclose(space);
}

// Replace an attribute or dataset by a 1D one of the same class with `n` fuzzed values.
void replace(hid_t file, const Target& t, FuzzedDataProvider& in) {
  const hid_t parent = H5Oopen(file, t.attr.empty() ? fs::path(t.object).parent_path().c_str() : t.object.c_str(),
                               H5P_DEFAULT);
  if (parent < 0) return;
  const std::string name = t.attr.empty() ? fs::path(t.object).filename().string() : t.attr;
  const hid_t old = t.attr.empty() ? H5Dopen2(parent, name.c_str(), H5P_DEFAULT) : H5Aopen(parent, name.c_str(), H5P_DEFAULT);
  bool integer_class = false;
  if (old >= 0) {
    const hid_t type = t.attr.empty() ? H5Dget_type(old) : H5Aget_type(old);
    integer_class = H5Tget_class(type) == H5T_INTEGER;
    H5Tclose(type);
    if (t.attr.empty()) H5Dclose(old);
    else H5Aclose(old);
  }
  if (t.attr.empty()) H5Ldelete(parent, name.c_str(), H5P_DEFAULT);
  else H5Adelete(parent, name.c_str());
  const hsize_t n = in.ConsumeIntegralInRange<hsize_t>(0, 40);
  const hid_t space = n == 1 && in.ConsumeBool() ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t type = integer_class ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  std::vector<std::int64_t> ints(n);
  std::vector<double> reals(n);
  for (hsize_t i = 0; i < n; ++i) {
    if (integer_class) ints[i] = integer(in);
    else reals[i] = value(in);
  }
  const void* data = integer_class ? static_cast<const void*>(ints.data()) : static_cast<const void*>(reals.data());
  if (t.attr.empty()) {
    const hid_t d = H5Dcreate2(parent, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0 && n > 0) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    if (d >= 0) H5Dclose(d);
  } else {
    const hid_t a = H5Acreate2(parent, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0 && n > 0) H5Awrite(a, type, data);
    if (a >= 0) H5Aclose(a);
  }
  H5Sclose(space);
  H5Oclose(parent);
}

void edit(hid_t file, const Target& t, FuzzedDataProvider& in) {
  const int op = in.ConsumeIntegralInRange(0, 4);
  if (op == 3) {  // delete
    if (t.attr.empty()) H5Ldelete(file, t.object.c_str(), H5P_DEFAULT);
    else H5Adelete_by_name(file, t.object.c_str(), t.attr.c_str(), H5P_DEFAULT);
    return;
  }
  if (op == 4) return replace(file, t, in);
  if (t.attr.empty()) {
    const hid_t set = H5Dopen2(file, t.object.c_str(), H5P_DEFAULT);
    if (set < 0) return;  // deleted by an earlier edit
    overwrite(set, false, in);
    H5Dclose(set);
    return;
  }
  // Through the object that holds it (HDF5 1.10 cannot write an attribute opened by name from the
  // file: "can't locate open attribute").
  const hid_t holder = H5Oopen(file, t.object.c_str(), H5P_DEFAULT);
  if (holder < 0) return;
  const hid_t attr = H5Aopen(holder, t.attr.c_str(), H5P_DEFAULT);
  if (attr >= 0) {
    overwrite(attr, true, in);
    H5Aclose(attr);
  }
  H5Oclose(holder);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  // What MPI (uninstrumented) allocates for good at start-up is not a leak of an input.
  __lsan_disable();
  MPI_Init(argc, argv);
  log::set_quiet(true);
  const fs::path dir = fs::temp_directory_path() / ("strata_fuzz_checkpoint_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  scratch = (dir / "input.h5").string();
  make_base(dir, "hydro/pulse2d_amr.toml",
            {"domain.root_dims=[16,16,1]", "mesh.max_patch_size=8", "amr.max_level=1", "amr.regrid_interval=1"}, 2);
  make_base(dir, "gravity/two_body.toml", {"domain.root_dims=[8,8,8]", "mesh.max_patch_size=8"}, 2);
  __lsan_enable();
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(fs::path(scratch).parent_path(), ec);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const Base& base = bases[in.ConsumeIntegralInRange<std::size_t>(0, bases.size() - 1)];
  {
    std::ofstream out(scratch, std::ios::binary | std::ios::trunc);
    out.write(base.bytes.data(), static_cast<std::streamsize>(base.bytes.size()));
    if (!out) std::abort();
  }
  H5E_BEGIN_TRY {
    const hid_t file = H5Fopen(scratch.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (file < 0) std::abort();
    const int edits = in.ConsumeIntegralInRange(1, 6);
    for (int e = 0; e < edits && in.remaining_bytes() > 0; ++e)
      edit(file, base.targets[in.ConsumeIntegralInRange<std::size_t>(0, base.targets.size() - 1)], in);
    H5Fclose(file);
  }
  H5E_END_TRY;
  if (!io::seal_snapshot(scratch)) std::abort();
  try {
    Simulation sim(base.params, Comm::world());
    sim.restart(scratch);
  } catch (const InputError&) {
  }
  // The reader must leave no HDF5 object open (a leaked file id would also pin the file).
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open != 0) {
    std::fprintf(stderr, "fuzz_checkpoint: %zd HDF5 objects left open after the restart\n", open);
    std::abort();
  }
  return 0;
}
