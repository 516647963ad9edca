#pragma once

// Internal to regnet_loaders: small RAII and attribute helpers over HDF5's C
// API, shared by the DeMoN reader and writer. Not a public header (it includes
// hdf5.h); nothing outside loaders/*.cc may include it.

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace regnet {
namespace h5 {

// Debian's HDF5 is built without thread safety: every HDF5 call in the process
// (reader and writer alike) must hold this lock. Locking it also disables
// HDF5's automatic error printing (errors become regnet::Error messages
// instead).
std::unique_lock<std::mutex> Lock();

// Owns one HDF5 identifier (file, group, dataset, attribute, type, space or
// property list) and closes it. Must be destroyed under Lock().
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { Reset(); }
  Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();
  // Gives up ownership without closing.
  hid_t Release() {
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_ = -1;
};

// The innermost message of HDF5's error stack ("" when empty), then clears it.
std::string LastError();
// Throws regnet::Error "<context>: <what> (HDF5: <LastError()>)" when id < 0.
Handle Check(hid_t id, const std::string& context, const std::string& what);
void CheckStatus(herr_t status, const std::string& context,
                 const std::string& what);

// True when `path` (relative to loc, "a/b/c") exists, checking every component.
bool LinkExists(hid_t loc, const std::string& path);
// The object type at `path` (H5O_TYPE_GROUP, H5O_TYPE_DATASET, ...) or
// H5O_TYPE_UNKNOWN when absent.
H5O_type_t ObjectType(hid_t loc, const std::string& path);
// Names of the members of a group, sorted.
std::vector<std::string> ListMembers(hid_t group, const std::string& context);

bool HasAttribute(hid_t object, const char* name);
// A scalar (or one-element) string attribute of any HDF5 string kind: fixed
// length NULLTERM / NULLPAD / SPACEPAD or variable length.
std::string ReadStringAttribute(hid_t object, const char* name,
                                const std::string& context);
// An integer attribute of any integer type and shape, flattened.
std::vector<int64_t> ReadIntAttribute(hid_t object, const char* name,
                                      const std::string& context);

// A 1-D dataset of 1-byte integers (DeMoN's encoded image / depth bytes).
std::vector<uint8_t> ReadBytes(hid_t dataset, const std::string& context);
// A floating-point dataset of exactly `count` elements, as double.
std::vector<double> ReadDoubles(hid_t dataset, size_t count,
                                const std::string& context);

// Attribute writers with the exact datatypes of DeMoN's files.
void WriteFixedStringAttribute(hid_t object, const char* name,
                               const std::string& value, H5T_str_t pad);
void WriteInt32Attribute(hid_t object, const char* name,
                         const std::vector<int32_t>& values);

}  // namespace h5
}  // namespace regnet
