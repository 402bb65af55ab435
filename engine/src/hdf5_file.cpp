#include "swell/engine/hdf5_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <mutex>

namespace swell::h5 {
namespace {
hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Hdf5Error("HDF5: cannot " + what);
  return id;
}
void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Hdf5Error("HDF5: cannot " + what);
}
Handle string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check_status(H5Tset_size(t.get(), H5T_VARIABLE), "set string size");
  check_status(H5Tset_cset(t.get(), H5T_CSET_UTF8), "set string encoding");
  return t;
}
Handle scalar_space() { return Handle(H5Screate(H5S_SCALAR), H5Sclose, "create scalar dataspace"); }

void write_attribute_raw(hid_t object, const std::string& name, hid_t type, const void* value) {
  if (H5Aexists(object, name.c_str()) > 0) check_status(H5Adelete(object, name.c_str()), "replace attribute " + name);
  Handle space = scalar_space();
  Handle attr(H5Acreate2(object, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              "create attribute " + name);
  check_status(H5Awrite(attr.get(), type, value), "write attribute " + name);
}

template <class T>
void write_dataset_raw(hid_t parent, const std::string& name, hid_t type, const std::vector<T>& data,
                       std::size_t rows, std::size_t cols) {
  hsize_t dims[2] = {rows, cols};
  Handle space(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose, "create dataspace for " + name);
  Handle set(H5Dcreate2(parent, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
             "create dataset " + name);
  if (rows > 0) check_status(H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
}

template <class T>
std::vector<T> read_dataset_raw(hid_t parent, const std::string& name, hid_t type) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + name);
  Handle space(H5Dget_space(set.get()), H5Sclose, "get dataspace of " + name);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw Hdf5Error("HDF5: cannot size dataset " + name);
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0) check_status(H5Dread(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + name);
  return out;
}
}  // namespace

Handle::Handle(hid_t id, herr_t (*closer)(hid_t), const std::string& what) : id_(check(id, what)), closer_(closer) {}
Handle::Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    close();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = -1;
  }
  return *this;
}
Handle::~Handle() { close(); }
void Handle::close() {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = -1;
}

void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

Handle create_file(const std::string& path) {
  silence_errors();
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                fmt::format("create file '{}'", path));
}
Handle open_file(const std::string& path) {
  silence_errors();
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Hdf5Error(fmt::format("'{}' is not a readable HDF5 file", path));
  return Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, fmt::format("open file '{}'", path));
}
Handle open_file_rw(const std::string& path) {
  silence_errors();
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Hdf5Error(fmt::format("'{}' is not a readable HDF5 file", path));
  return Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, fmt::format("open file '{}' for writing", path));
}
Handle create_checksummed_file(const std::string& path) {
  silence_errors();
  Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "create file access properties");
  check_status(H5Pset_libver_bounds(access.get(), H5F_LIBVER_V110, H5F_LIBVER_V110), "set file format");
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()), H5Fclose,
                fmt::format("create file '{}'", path));
}
Handle create_group(hid_t parent, const std::string& name) {
  return Handle(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "create group " + name);
}
Handle open_group(hid_t parent, const std::string& name) {
  return Handle(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "open group " + name);
}
bool exists(hid_t parent, const std::string& path) {
  // Check each level: H5Lexists fails if an intermediate link is missing.
  std::string prefix;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t slash = path.find('/', start);
    prefix = path.substr(0, slash);
    if (H5Lexists(parent, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

void write_attribute(hid_t object, const std::string& name, double value) {
  write_attribute_raw(object, name, H5T_NATIVE_DOUBLE, &value);
}
void write_attribute(hid_t object, const std::string& name, std::int64_t value) {
  write_attribute_raw(object, name, H5T_NATIVE_INT64, &value);
}
void write_attribute(hid_t object, const std::string& name, const std::string& value) {
  Handle type = string_type();
  const char* p = value.c_str();
  write_attribute_raw(object, name, type.get(), &p);
}
void write_attribute_fixed(hid_t object, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check_status(H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1)), "set string size");
  check_status(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "set string padding");
  check_status(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set string encoding");
  std::string padded = value;
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  write_attribute_raw(object, name, type.get(), padded.data());
}
bool has_attribute(hid_t object, const std::string& name) { return H5Aexists(object, name.c_str()) > 0; }

double read_attribute_double(hid_t object, const std::string& name) {
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
  double v = 0;
  check_status(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}
std::int64_t read_attribute_int(hid_t object, const std::string& name) {
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
  std::int64_t v = 0;
  check_status(H5Aread(attr.get(), H5T_NATIVE_INT64, &v), "read attribute " + name);
  return v;
}
std::string read_attribute_string(hid_t object, const std::string& name) {
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
  Handle file_type(H5Aget_type(attr.get()), H5Tclose, "type of attribute " + name);
  if (H5Tget_class(file_type.get()) != H5T_STRING) throw Hdf5Error("HDF5: attribute " + name + " is not a string");
  if (H5Tis_variable_str(file_type.get()) > 0) {
    Handle type = string_type();
    char* p = nullptr;
    check_status(H5Aread(attr.get(), type.get(), &p), "read attribute " + name);
    std::string s = p ? p : "";
    Handle space = scalar_space();
    H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, &p);
    return s;
  }
  const std::size_t size = H5Tget_size(file_type.get());
  std::string s(size, '\0');
  check_status(H5Aread(attr.get(), file_type.get(), s.data()), "read attribute " + name);
  return s.substr(0, s.find('\0'));
}

std::vector<std::string> attribute_names(hid_t object) {
  std::vector<std::string> names;
  H5O_info_t info;
  check_status(H5Oget_info2(object, &info, H5O_INFO_NUM_ATTRS), "list attributes");
  for (hsize_t k = 0; k < info.num_attrs; ++k) {
    const ssize_t len = H5Aget_name_by_idx(object, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    std::string name;
    if (len < 0) {  // creation order not tracked: fall back to name order
      const ssize_t l2 = H5Aget_name_by_idx(object, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
      name.resize(static_cast<std::size_t>(l2));
      H5Aget_name_by_idx(object, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size() + 1, H5P_DEFAULT);
    } else {
      name.resize(static_cast<std::size_t>(len));
      H5Aget_name_by_idx(object, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, k, name.data(), name.size() + 1, H5P_DEFAULT);
    }
    names.push_back(name);
  }
  return names;
}

std::vector<std::string> member_names(hid_t group) {
  std::vector<std::string> names;
  H5G_info_t info;
  check_status(H5Gget_info(group, &info), "list group");
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t len = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size() + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& data, std::size_t rows,
                   std::size_t cols) {
  write_dataset_raw(parent, name, H5T_NATIVE_DOUBLE, data, rows, cols);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data, std::size_t rows,
                   std::size_t cols) {
  write_dataset_raw(parent, name, H5T_NATIVE_INT64, data, rows, cols);
}
namespace {
template <class T>
void write_checksummed_raw(hid_t parent, const std::string& name, hid_t type, const std::vector<T>& data) {
  hsize_t dims[1] = {data.size()};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose, "create dataspace for " + name);
  Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "create properties for " + name);
  if (!data.empty()) {  // an empty dataset cannot be chunked; it has no bytes to check either
    // One chunk per dataset up to 2^22 values (32 MiB), so that a chunk stays below HDF5's limit.
    hsize_t chunk[1] = {std::min<hsize_t>(data.size(), hsize_t{1} << 22)};
    check_status(H5Pset_chunk(props.get(), 1, chunk), "chunk " + name);
    check_status(H5Pset_fletcher32(props.get()), "checksum " + name);
  }
  Handle set(H5Dcreate2(parent, name.c_str(), type, space.get(), H5P_DEFAULT, props.get(), H5P_DEFAULT), H5Dclose,
             "create dataset " + name);
  if (!data.empty())
    check_status(H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
}
}  // namespace

void write_checksummed_text(hid_t parent, const std::string& name, const std::string& text) {
  write_checksummed_raw(parent, name, H5T_NATIVE_UCHAR, std::vector<unsigned char>(text.begin(), text.end()));
}
std::string read_text(hid_t parent, const std::string& name) {
  const auto bytes = read_dataset_raw<unsigned char>(parent, name, H5T_NATIVE_UCHAR);
  return std::string(bytes.begin(), bytes.end());
}
void write_checksummed(hid_t parent, const std::string& name, const std::vector<double>& data) {
  write_checksummed_raw(parent, name, H5T_NATIVE_DOUBLE, data);
}
void write_checksummed(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data) {
  write_checksummed_raw(parent, name, H5T_NATIVE_INT64, data);
}
std::vector<double> read_dataset_double(hid_t parent, const std::string& name) {
  return read_dataset_raw<double>(parent, name, H5T_NATIVE_DOUBLE);
}
std::vector<std::int64_t> read_dataset_int(hid_t parent, const std::string& name) {
  return read_dataset_raw<std::int64_t>(parent, name, H5T_NATIVE_INT64);
}
std::vector<hsize_t> dataset_shape(hid_t parent, const std::string& name) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + name);
  Handle space(H5Dget_space(set.get()), H5Sclose, "get dataspace of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

Series::Series(hid_t parent, const std::string& name, bool integer, bool matrix3x3)
    : integer_(integer), matrix_(matrix3x3) {
  const int rank = matrix_ ? 3 : 1;
  hsize_t dims[3] = {0, 3, 3};
  hsize_t max_dims[3] = {H5S_UNLIMITED, 3, 3};
  hsize_t chunk[3] = {matrix_ ? 64u : 512u, 3, 3};
  Handle space(H5Screate_simple(rank, dims, max_dims), H5Sclose, "create dataspace for " + name);
  Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "create properties for " + name);
  check_status(H5Pset_chunk(props.get(), rank, chunk), "chunk " + name);
  dataset_ = Handle(H5Dcreate2(parent, name.c_str(), integer_ ? H5T_STD_I64LE : H5T_IEEE_F64LE, space.get(),
                               H5P_DEFAULT, props.get(), H5P_DEFAULT),
                    H5Dclose, "create dataset " + name);
}

Series Series::open(hid_t parent, const std::string& name) {
  Series s;
  s.dataset_ = Handle(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open series " + name);
  Handle type(H5Dget_type(s.dataset_.get()), H5Tclose, "type of series " + name);
  s.integer_ = H5Tget_class(type.get()) == H5T_INTEGER;
  Handle space(H5Dget_space(s.dataset_.get()), H5Sclose, "get dataspace of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 && rank != 3) throw Hdf5Error("HDF5: series " + name + " has rank " + std::to_string(rank));
  s.matrix_ = rank == 3;
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  s.rows_ = dims[0];
  return s;
}

void Series::truncate(hsize_t rows) {
  if (rows > rows_) throw Hdf5Error("HDF5: cannot truncate a series to more rows than it has");
  hsize_t dims[3] = {rows, 3, 3};
  check_status(H5Dset_extent(dataset_.get(), dims), "truncate series");
  rows_ = rows;
}

void Series::append(const double* values) {
  const int rank = matrix_ ? 3 : 1;
  hsize_t new_dims[3] = {rows_ + 1, 3, 3};
  check_status(H5Dset_extent(dataset_.get(), new_dims), "extend series");
  Handle file_space(H5Dget_space(dataset_.get()), H5Sclose, "get series dataspace");
  hsize_t start[3] = {rows_, 0, 0};
  hsize_t count[3] = {1, 3, 3};
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), "select row");
  Handle mem_space(H5Screate_simple(rank, count, nullptr), H5Sclose, "create row dataspace");
  check_status(H5Dwrite(dataset_.get(), integer_ ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, mem_space.get(),
                        file_space.get(), H5P_DEFAULT, values),
               "write series row");
  ++rows_;
}

void Series::append_int(std::int64_t value) { append(reinterpret_cast<const double*>(&value)); }

}  // namespace swell::h5
