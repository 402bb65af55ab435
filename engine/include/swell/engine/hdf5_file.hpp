#pragma once
// A thin RAII layer over the HDF5 C library: files, groups, attributes, and extendible 1-D or
// n x (3 x 3) datasets. Errors become exceptions (Hdf5Error) instead of printed stacks.
#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace swell::h5 {

class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owns one hid_t and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t), const std::string& what);
  Handle(Handle&& o) noexcept;
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void close();

 private:
  hid_t id_ = -1;
  herr_t (*closer_)(hid_t) = nullptr;
};

void silence_errors();  // turn off HDF5's automatic error printing (once per process)

Handle create_file(const std::string& path);  // truncates
Handle open_file(const std::string& path);    // read-only
Handle open_file_rw(const std::string& path);  // read-write, the file must exist
// A file whose metadata carries checksums (HDF5 1.10 format: superblock v3, object headers v2, single-chunk
// and fixed-array chunk indices; the 1.8 format still indexes chunks with unchecked v1 B-trees),
// so that a corrupted header or attribute fails to read instead of reading wrong values.
Handle create_checksummed_file(const std::string& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& path);

void write_attribute(hid_t object, const std::string& name, double value);
void write_attribute(hid_t object, const std::string& name, std::int64_t value);
void write_attribute(hid_t object, const std::string& name, const std::string& value);
// A fixed-length string, stored in the object header itself: with create_checksummed_file the
// header's checksum covers it (a variable-length string lives in the unchecked global heap).
void write_attribute_fixed(hid_t object, const std::string& name, const std::string& value);
bool has_attribute(hid_t object, const std::string& name);
double read_attribute_double(hid_t object, const std::string& name);
std::int64_t read_attribute_int(hid_t object, const std::string& name);
std::string read_attribute_string(hid_t object, const std::string& name);
std::vector<std::string> attribute_names(hid_t object);
std::vector<std::string> member_names(hid_t group);

// Fixed-size datasets: shape rows x cols (cols == 0: 1-D).
void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& data, std::size_t rows,
                   std::size_t cols = 0);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data, std::size_t rows,
                   std::size_t cols = 0);
// The same, chunked with HDF5's Fletcher-32 filter: a corrupted byte of the data fails the read.
void write_checksummed(hid_t parent, const std::string& name, const std::vector<double>& data);
void write_checksummed(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data);
// Text of any length as a checksummed 1-D byte dataset.
void write_checksummed_text(hid_t parent, const std::string& name, const std::string& text);
std::string read_text(hid_t parent, const std::string& name);
std::vector<double> read_dataset_double(hid_t parent, const std::string& name);
std::vector<std::int64_t> read_dataset_int(hid_t parent, const std::string& name);
std::vector<hsize_t> dataset_shape(hid_t parent, const std::string& name);

// A dataset that grows by one row per append: shape (n,) or (n, 3, 3). Chunked, unlimited.
class Series {
 public:
  Series(hid_t parent, const std::string& name, bool integer, bool matrix3x3);
  // An existing series dataset (to continue a run's file); its current length is kept.
  static Series open(hid_t parent, const std::string& name);
  hsize_t rows() const { return rows_; }
  void truncate(hsize_t rows);  // drop the rows from `rows` on (rows <= rows())
  void append(const double* values);  // 1 or 9 values
  void append_int(std::int64_t value);
  hid_t id() const { return dataset_.get(); }

 private:
  Series() = default;
  Handle dataset_;
  bool integer_ = false, matrix_ = false;
  hsize_t rows_ = 0;
};

}  // namespace swell::h5
