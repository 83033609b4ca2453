#include "h5_util.h"

#include <algorithm>
#include <cstring>
#include <mutex>

namespace atlas::io::h5 {

void Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = -1;
}

void quiet() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

namespace {

[[noreturn]] void fail(const Ctx& c, const std::string& what) { throw IoError(c.file, what); }

Id check(const Ctx& c, hid_t id, const std::string& what) {
  if (id < 0) fail(c, what);
  return Id(id);
}

std::string join(const std::string& where, const std::string& name) {
  if (where.empty() || where == "/") return "/" + name;
  return where + "/" + name;
}

std::string dims_text(const std::vector<hsize_t>& d) {
  std::string s = "(";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + ")";
}

// Strings are written fixed-length (padded with NULs, UTF-8): they are then stored in the object
// header or the dataset's chunks, both checksummed, instead of HDF5's global heap, which has no
// checksum (a damaged heap entry could crash HDF5's reader: found by the fuzzer). Variable-length
// strings of older files are still read.
Id fixed_string_type(size_t width) {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, std::max<size_t>(1, width));
  H5Tset_strpad(t, H5T_STR_NULLPAD);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}

Id vlen_string_type() {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}

// Every non-empty dataset is chunked with a Fletcher-32 checksum (verified by HDF5 on every read),
// and from 4096 values on also shuffled and deflated.
Id make_dcpl(const std::vector<hsize_t>& dims) {
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  hsize_t total = 1;
  for (auto d : dims) total *= d;
  if (total == 0 || dims.empty()) return dcpl;  // chunks need non-zero dims; nothing to check
  std::vector<hsize_t> chunk = dims;
  hsize_t row = 1;
  for (size_t i = 1; i < dims.size(); ++i) row *= dims[i];
  chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], (1u << 16) / std::max<hsize_t>(row, 1)));
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  if (total >= 4096) {
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 4);
  }
  H5Pset_fletcher32(dcpl);
  return dcpl;
}

void write_raw(const Ctx& c, hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
               const std::vector<hsize_t>& dims, const std::string& axes, const std::string& units) {
  Id space = check(c, H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                   "cannot create dataspace for " + name);
  Id dcpl = make_dcpl(dims);
  Id ds = check(c, H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                "cannot create dataset " + name);
  hsize_t total = 1;
  for (auto d : dims) total *= d;
  if (total > 0 && H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(c, "cannot write dataset " + name);
  if (!axes.empty()) set_attr(c, ds, "axis_order", axes);
  if (!units.empty()) set_attr(c, ds, "units", units);
}

// Opens a dataset and checks its type class and dims.
Id open_checked(const Ctx& c, hid_t loc, const std::string& name, const std::string& where, H5T_class_t cls,
                const char* cls_name, const std::vector<long long>& expect, std::vector<hsize_t>& dims) {
  const std::string full = join(where, name);
  if (!exists(loc, name)) fail(c, "missing dataset " + full);
  Id ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!ds.valid()) fail(c, "cannot open dataset " + full + " (file truncated or corrupt?)");
  Id type(H5Dget_type(ds));
  if (H5Tget_class(type) != cls) fail(c, "dataset " + full + " has the wrong type (expected " + cls_name + ")");
  Id space(H5Dget_space(ds));
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank != static_cast<int>(expect.size()))
    fail(c, "dataset " + full + " has rank " + std::to_string(rank) + ", expected " + std::to_string(expect.size()));
  dims.assign(rank, 0);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  for (int i = 0; i < rank; ++i)
    if (expect[i] >= 0 && dims[i] != static_cast<hsize_t>(expect[i])) {
      std::vector<hsize_t> want;
      for (auto e : expect) want.push_back(e < 0 ? 0 : static_cast<hsize_t>(e));
      fail(c, "dataset " + full + " has shape " + dims_text(dims) + ", expected dimension " + std::to_string(i) +
                  " to be " + std::to_string(expect[i]));
    }
  return ds;
}

}  // namespace

Id dataset_create_plist(const std::vector<hsize_t>& dims) { return make_dcpl(dims); }

bool has_checksum(hid_t ds) {
  Id dcpl(H5Dget_create_plist(ds));
  if (!dcpl.valid()) return false;
  unsigned flags = 0;
  size_t n = 0;
  char name[32];
  unsigned config = 0;
  return H5Pget_filter_by_id2(dcpl, H5Z_FILTER_FLETCHER32, &flags, &n, nullptr, sizeof name, name, &config) >= 0;
}

std::string read_failure(hid_t ds, const std::string& full) {
  if (has_checksum(ds))
    return "dataset " + full + " fails its checksum or cannot be decoded (the file is damaged)";
  return "cannot read dataset " + full + " (file truncated or corrupt?)";
}

// A dataset's declared size is untrusted: it must fit in what the file stores for it (deflate
// expands at most ~1032 : 1), so a damaged header cannot make a reader allocate without bound.
void check_size(const Ctx& c, hid_t ds, const std::string& full, unsigned long long bytes) {
  const unsigned long long stored = H5Dget_storage_size(ds);
  if (bytes > 1100ull * stored + (1u << 20))
    fail(c, "dataset " + full + " declares " + std::to_string(bytes) + " bytes but stores " + std::to_string(stored) +
                " (the file is damaged)");
}

namespace {

template <class T>
std::vector<T> read_as(const Ctx& c, hid_t loc, const std::string& name, const std::string& where, H5T_class_t cls,
                       const char* cls_name, hid_t mem_type, const std::vector<long long>& expect,
                       std::vector<hsize_t>& dims) {
  Id ds = open_checked(c, loc, name, where, cls, cls_name, expect, dims);
  hsize_t total = 1;
  for (auto d : dims) total *= d;
  check_size(c, ds, join(where, name), total * sizeof(T));
  std::vector<T> out(total);
  if (total > 0 && H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(c, read_failure(ds, join(where, name)));
  return out;
}

}  // namespace

bool exists(hid_t loc, const std::string& path) {
  // check each component, as H5Lexists requires the parents to exist
  std::string acc;
  size_t pos = 0;
  while (pos <= path.size()) {
    size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    const std::string part = path.substr(pos, next - pos);
    if (!part.empty()) {
      acc += (acc.empty() ? "" : "/") + part;
      if (H5Lexists(loc, acc.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    pos = next + 1;
  }
  return true;
}

Id open_group(const Ctx& c, hid_t loc, const std::string& path) {
  if (!exists(loc, path)) fail(c, "missing group " + path);
  return check(c, H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open group " + path);
}

Id create_group(const Ctx& c, hid_t loc, const std::string& path) {
  if (exists(loc, path)) return open_group(c, loc, path);
  Id lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl, 1);
  Id gcpl(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  return check(c, H5Gcreate2(loc, path.c_str(), lcpl, gcpl, H5P_DEFAULT), "cannot create group " + path);
}

void remove(const Ctx& c, hid_t loc, const std::string& path) {
  if (exists(loc, path) && H5Ldelete(loc, path.c_str(), H5P_DEFAULT) < 0) fail(c, "cannot delete " + path);
}

std::vector<std::string> children(const Ctx& c, hid_t group, const std::string& where) {
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) fail(c, "cannot list group " + where);
  std::vector<std::string> names;
  // creation order when tracked, else name order
  H5_index_t idx = H5_INDEX_CRT_ORDER;
  {
    Id gcpl(H5Gget_create_plist(group));
    unsigned flags = 0;
    if (gcpl.valid()) H5Pget_link_creation_order(gcpl, &flags);
    if (!(flags & H5P_CRT_ORDER_INDEXED)) idx = H5_INDEX_NAME;
  }
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(group, ".", idx, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) fail(c, "cannot list group " + where);
    std::string name(static_cast<size_t>(n), '\0');
    H5Lget_name_by_idx(group, ".", idx, H5_ITER_INC, i, name.data(), static_cast<size_t>(n) + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

void set_attr(const Ctx& c, hid_t obj, const std::string& name, const std::string& value) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id type = fixed_string_type(value.size());
  Id space(H5Screate(H5S_SCALAR));
  Id a = check(c, H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "cannot create attribute " + name);
  std::string buf = value;
  buf.resize(std::max<size_t>(1, value.size()), '\0');
  if (H5Awrite(a, type, buf.data()) < 0) fail(c, "cannot write attribute " + name);
}

void set_attr(const Ctx& c, hid_t obj, const std::string& name, long long value) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id space(H5Screate(H5S_SCALAR));
  Id a = check(c, H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT),
               "cannot create attribute " + name);
  if (H5Awrite(a, H5T_NATIVE_LLONG, &value) < 0) fail(c, "cannot write attribute " + name);
}

void set_attr(const Ctx& c, hid_t obj, const std::string& name, double value) {
  set_attr(c, obj, name, std::vector<double>{value});
}

void set_attr(const Ctx& c, hid_t obj, const std::string& name, const std::vector<double>& values) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hsize_t n = values.size();
  Id space(values.size() == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  Id a = check(c, H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT),
               "cannot create attribute " + name);
  if (H5Awrite(a, H5T_NATIVE_DOUBLE, values.data()) < 0) fail(c, "cannot write attribute " + name);
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::vector<std::string> attr_names(hid_t obj) {
  std::vector<std::string> out;
  H5O_info_t info;
  if (H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS) < 0) return out;
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    const ssize_t n = H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) continue;
    std::string s(static_cast<size_t>(n), '\0');
    H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), static_cast<size_t>(n) + 1, H5P_DEFAULT);
    out.push_back(s);
  }
  return out;
}

namespace {
Id open_attr(const Ctx& c, hid_t obj, const std::string& name, const std::string& where) {
  if (H5Aexists(obj, name.c_str()) <= 0) fail(c, "missing attribute '" + name + "' on " + where);
  return check(c, H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute '" + name + "' on " + where);
}
}  // namespace

std::string attr_string(const Ctx& c, hid_t obj, const std::string& name, const std::string& where) {
  Id a = open_attr(c, obj, name, where);
  Id type(H5Aget_type(a));
  if (H5Tget_class(type) != H5T_STRING) fail(c, "attribute '" + name + "' on " + where + " is not a string");
  if (H5Tis_variable_str(type) > 0) {
    Id mt = vlen_string_type();
    char* p = nullptr;
    if (H5Aread(a, mt, &p) < 0) fail(c, "cannot read attribute '" + name + "' on " + where);
    std::string s = p ? p : "";
    if (p) H5free_memory(p);
    return s;
  }
  const size_t n = H5Tget_size(type);
  std::string s(n, '\0');
  Id mt(H5Tcopy(type));  // the file's own size, padding and character set: no conversion
  if (H5Aread(a, mt, s.data()) < 0) fail(c, "cannot read attribute '" + name + "' on " + where);
  s.resize(std::strlen(s.c_str()));
  return s;
}

long long attr_int(const Ctx& c, hid_t obj, const std::string& name, const std::string& where) {
  Id a = open_attr(c, obj, name, where);
  Id type(H5Aget_type(a));
  if (H5Tget_class(type) != H5T_INTEGER) fail(c, "attribute '" + name + "' on " + where + " is not an integer");
  long long v = 0;
  if (H5Aread(a, H5T_NATIVE_LLONG, &v) < 0) fail(c, "cannot read attribute '" + name + "' on " + where);
  return v;
}

std::vector<double> attr_doubles(const Ctx& c, hid_t obj, const std::string& name, const std::string& where) {
  Id a = open_attr(c, obj, name, where);
  Id type(H5Aget_type(a));
  if (H5Tget_class(type) != H5T_FLOAT) fail(c, "attribute '" + name + "' on " + where + " is not a float");
  Id space(H5Aget_space(a));
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<double> v(static_cast<size_t>(std::max<hssize_t>(n, 0)));
  if (n > 0 && H5Aread(a, H5T_NATIVE_DOUBLE, v.data()) < 0) fail(c, "cannot read attribute '" + name + "' on " + where);
  return v;
}

double attr_double(const Ctx& c, hid_t obj, const std::string& name, const std::string& where) {
  const auto v = attr_doubles(c, obj, name, where);
  if (v.size() != 1) fail(c, "attribute '" + name + "' on " + where + " is not a scalar");
  return v[0];
}

void write_f64(const Ctx& c, hid_t loc, const std::string& name, const double* data, const std::vector<hsize_t>& dims,
               const std::string& axes, const std::string& units) {
  write_raw(c, loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, dims, axes, units);
}
void write_i32(const Ctx& c, hid_t loc, const std::string& name, const int* data, const std::vector<hsize_t>& dims,
               const std::string& axes) {
  write_raw(c, loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, data, dims, axes, "");
}
void write_u8(const Ctx& c, hid_t loc, const std::string& name, const std::uint8_t* data,
              const std::vector<hsize_t>& dims, const std::string& axes) {
  write_raw(c, loc, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, data, dims, axes, "");
}

void write_strings(const Ctx& c, hid_t loc, const std::string& name, const std::vector<std::string>& v) {
  const hsize_t n = v.size();
  size_t width = 1;
  for (const auto& x : v) width = std::max(width, x.size());
  Id type = fixed_string_type(width);
  Id space = check(c, H5Screate_simple(1, &n, nullptr), "cannot create dataspace for " + name);
  Id dcpl = make_dcpl({n});
  Id ds = check(c, H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                "cannot create dataset " + name);
  std::string buf(width * n, '\0');
  for (size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * width, v[i].data(), v[i].size());
  if (n > 0 && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) fail(c, "cannot write dataset " + name);
}

std::vector<double> read_f64(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                             std::vector<long long> expect, std::vector<hsize_t>& dims) {
  return read_as<double>(c, loc, name, where, H5T_FLOAT, "float64", H5T_NATIVE_DOUBLE, expect, dims);
}
std::vector<int> read_i32(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                          std::vector<long long> expect, std::vector<hsize_t>& dims) {
  return read_as<int>(c, loc, name, where, H5T_INTEGER, "integer", H5T_NATIVE_INT, expect, dims);
}
std::vector<std::uint8_t> read_u8(const Ctx& c, hid_t loc, const std::string& name, const std::string& where,
                                  std::vector<long long> expect, std::vector<hsize_t>& dims) {
  return read_as<std::uint8_t>(c, loc, name, where, H5T_INTEGER, "integer", H5T_NATIVE_UINT8, expect, dims);
}

std::vector<std::string> read_strings(const Ctx& c, hid_t loc, const std::string& name, const std::string& where) {
  std::vector<hsize_t> dims;
  Id ds = open_checked(c, loc, name, where, H5T_STRING, "string", {-1}, dims);
  Id ftype(H5Dget_type(ds));
  std::vector<std::string> out;
  if (dims[0] == 0) return out;
  check_size(c, ds, join(where, name), dims[0] * std::max<size_t>(H5Tget_size(ftype), 1));
  if (H5Tis_variable_str(ftype) > 0) {
    Id mt = vlen_string_type();
    std::vector<char*> p(dims[0], nullptr);
    if (H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0) fail(c, read_failure(ds, join(where, name)));
    for (char* s : p) out.emplace_back(s ? s : "");
    Id space(H5Dget_space(ds));
    H5Dvlen_reclaim(mt, space, H5P_DEFAULT, p.data());
  } else {
    const size_t n = H5Tget_size(ftype);
    std::vector<char> buf(n * dims[0] + 1, '\0');
    Id mt(H5Tcopy(ftype));
    if (H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) fail(c, read_failure(ds, join(where, name)));
    for (hsize_t i = 0; i < dims[0]; ++i) out.emplace_back(std::string(buf.data() + i * n, strnlen(buf.data() + i * n, n)));
  }
  return out;
}

}  // namespace atlas::io::h5
