#pragma once
// Private RAII and typed read/write helpers over the HDF5 C API. Every failure throws
// atlas::IoError naming the file and the object path.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "atlas/core/error.h"

namespace atlas::io::h5 {

// Owns one HDF5 identifier and closes it with the right function.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Id() { reset(); }
  void reset();
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
};

// Silences HDF5's automatic error printing for the whole process (errors become exceptions).
void quiet();

struct Ctx {
  std::string file;  // for messages
};

bool exists(hid_t loc, const std::string& path);
Id open_group(const Ctx& c, hid_t loc, const std::string& path);
Id create_group(const Ctx& c, hid_t loc, const std::string& path);  // creates intermediate groups
void remove(const Ctx& c, hid_t loc, const std::string& path);
std::vector<std::string> children(const Ctx& c, hid_t group, const std::string& where);  // in creation order

// attributes
void set_attr(const Ctx& c, hid_t obj, const std::string& name, const std::string& value);
void set_attr(const Ctx& c, hid_t obj, const std::string& name, long long value);
void set_attr(const Ctx& c, hid_t obj, const std::string& name, double value);
void set_attr(const Ctx& c, hid_t obj, const std::string& name, const std::vector<double>& values);
bool has_attr(hid_t obj, const std::string& name);
std::string attr_string(const Ctx& c, hid_t obj, const std::string& name, const std::string& where);
long long attr_int(const Ctx& c, hid_t obj, const std::string& name, const std::string& where);
double attr_double(const Ctx& c, hid_t obj, const std::string& name, const std::string& where);
std::vector<double> attr_doubles(const Ctx& c, hid_t obj, const std::string& name, const std::string& where);
std::vector<std::string> attr_names(hid_t obj);

// datasets: row-major arrays with their dims; `axes` is stored as the attribute axis_order
void write_f64(const Ctx& c, hid_t loc, const std::string& name, const double* data, const std::vector<hsize_t>& dims,
               const std::string& axes, const std::string& units = "");
void write_i32(const Ctx& c, hid_t loc, const std::string& name, const int* data, const std::vector<hsize_t>& dims,
               const std::string& axes);
void write_u8(const Ctx& c, hid_t loc, const std::string& name, const std::uint8_t* data,
              const std::vector<hsize_t>& dims, const std::string& axes);
void write_strings(const Ctx& c, hid_t loc, const std::string& name, const std::vector<std::string>& v);

// The creation properties of every dataset written: chunked with a Fletcher-32 checksum (and
// compressed from 4096 values on); the default layout for empty or scalar datasets.
Id dataset_create_plist(const std::vector<hsize_t>& dims);
// True when the dataset carries a Fletcher-32 checksum (every dataset written since format 1.1).
bool has_checksum(hid_t ds);
// The message for a failed read of a dataset (names a checksum failure as damage).
std::string read_failure(hid_t ds, const std::string& full);
// @throws IoError when reading `bytes` from the dataset is more than its storage can hold.
void check_size(const Ctx& c, hid_t ds, const std::string& full, unsigned long long bytes);

// Reads check class (float/integer), rank and every dim given as >= 0 (-1 = any).
std::vector<double> read_f64(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                             std::vector<long long> expect, std::vector<hsize_t>& dims);
std::vector<int> read_i32(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                          std::vector<long long> expect, std::vector<hsize_t>& dims);
std::vector<std::uint8_t> read_u8(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                                  std::vector<long long> expect, std::vector<hsize_t>& dims);
std::vector<std::string> read_strings(const Ctx& c, hid_t loc, const std::string& name, const std::string& where);

}  // namespace atlas::io::h5
