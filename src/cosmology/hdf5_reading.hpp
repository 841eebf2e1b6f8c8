// What the initial-condition readers (GADGET, ENZO) share to read HDF5 files: HDF5's own error
// printing silenced while a file is read (their one-line messages replace it), an owning handle, and
// the test of HDF5's file signature.
#pragma once

#include <hdf5.h>

#include <cstring>
#include <fstream>
#include <string>

namespace strata::cosmology::hdf5 {

class Quiet {
 public:
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id >= 0 && close) close(id);
  }
  explicit operator bool() const { return id >= 0; }
};

// The file starts with HDF5's 8-byte signature (at offset 0, where every file these readers take has it).
inline bool is_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char sig[8] = {0};
  in.read(reinterpret_cast<char*>(sig), 8);
  static const unsigned char kSig[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  return in.gcount() == 8 && std::memcmp(sig, kSig, 8) == 0;
}

}  // namespace strata::cosmology::hdf5
