#include "loaders/io/demon_h5_util.h"

#include <algorithm>
#include <cstring>

#include "core/util/check.h"

namespace regnet {
namespace h5 {
namespace {

// Guards against absurd sizes in corrupt files before allocating.
constexpr hsize_t kMaxBytes = hsize_t{1} << 31;

herr_t InnermostError(unsigned n, const H5E_error2_t* err, void* data) {
  // Walking downward, the first entry is the API call and the last the
  // innermost cause; keep the first one with a description and the last one.
  auto* out = static_cast<std::pair<std::string, std::string>*>(data);
  const std::string desc = err->desc ? err->desc : "";
  if (n == 0) out->first = desc;
  out->second = desc;
  return 0;
}

}  // namespace

std::unique_lock<std::mutex> Lock() {
  static std::mutex mutex;
  std::unique_lock<std::mutex> lock(mutex);
  static bool initialised = false;
  if (!initialised) {
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    initialised = true;
  }
  return lock;
}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    Reset();
    id_ = other.id_;
    other.id_ = -1;
  }
  return *this;
}

void Handle::Reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      H5Idec_ref(id_);
      break;
  }
  id_ = -1;
}

std::string LastError() {
  std::pair<std::string, std::string> descs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, InnermostError, &descs);
  H5Eclear2(H5E_DEFAULT);
  if (descs.second.empty() || descs.second == descs.first) return descs.first;
  if (descs.first.empty()) return descs.second;
  return descs.first + ": " + descs.second;
}

Handle Check(hid_t id, const std::string& context, const std::string& what) {
  if (id < 0) {
    const std::string hdf5 = LastError();
    REGNET_THROW() << context << ": " << what
                   << (hdf5.empty() ? "" : " (HDF5: " + hdf5 + ")");
  }
  return Handle(id);
}

void CheckStatus(herr_t status, const std::string& context,
                 const std::string& what) {
  if (status < 0) {
    const std::string hdf5 = LastError();
    REGNET_THROW() << context << ": " << what
                   << (hdf5.empty() ? "" : " (HDF5: " + hdf5 + ")");
  }
}

bool LinkExists(hid_t loc, const std::string& path) {
  size_t start = 0;
  while (start <= path.size()) {
    size_t slash = path.find('/', start);
    if (slash == std::string::npos) slash = path.size();
    const std::string prefix = path.substr(0, slash);
    const htri_t exists = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
    if (exists <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    start = slash + 1;
  }
  return true;
}

H5O_type_t ObjectType(hid_t loc, const std::string& path) {
  if (!LinkExists(loc, path)) return H5O_TYPE_UNKNOWN;
  // H5Oopen + H5Iget_type works the same in HDF5 1.8, 1.10 and 1.12 (the
  // H5Oget_info family changed signature between them).
  const hid_t object = H5Oopen(loc, path.c_str(), H5P_DEFAULT);
  if (object < 0) {
    H5Eclear2(H5E_DEFAULT);
    return H5O_TYPE_UNKNOWN;
  }
  const H5I_type_t type = H5Iget_type(object);
  H5Oclose(object);
  if (type == H5I_GROUP) return H5O_TYPE_GROUP;
  if (type == H5I_DATASET) return H5O_TYPE_DATASET;
  if (type == H5I_DATATYPE) return H5O_TYPE_NAMED_DATATYPE;
  return H5O_TYPE_UNKNOWN;
}

namespace {
herr_t CollectName(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> ListMembers(hid_t group, const std::string& context) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  CheckStatus(
      H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, CollectName, &names),
      context, "cannot list group members");
  std::sort(names.begin(), names.end());
  return names;
}

bool HasAttribute(hid_t object, const char* name) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0) H5Eclear2(H5E_DEFAULT);
  return exists > 0;
}

std::string ReadStringAttribute(hid_t object, const char* name,
                                const std::string& context) {
  const std::string where = context + ": attribute '" + name + "'";
  REGNET_CHECK(HasAttribute(object, name)) << where << " is missing";
  Handle attr = Check(H5Aopen(object, name, H5P_DEFAULT), where, "cannot open");
  Handle type = Check(H5Aget_type(attr.get()), where, "cannot read its type");
  REGNET_CHECK(H5Tget_class(type.get()) == H5T_STRING)
      << where << ": expected a string attribute";
  Handle space =
      Check(H5Aget_space(attr.get()), where, "cannot read its shape");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  REGNET_CHECK(n == 1) << where << ": expected a scalar string, got " << n
                       << " elements";
  std::string value;
  const htri_t is_variable = H5Tis_variable_str(type.get());
  CheckStatus(is_variable < 0 ? -1 : 0, where, "cannot read its string kind");
  if (is_variable) {
    Handle mem = Check(H5Tcopy(H5T_C_S1), where, "cannot create a string type");
    CheckStatus(H5Tset_size(mem.get(), H5T_VARIABLE), where, "bad string type");
    CheckStatus(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), where,
                "bad string character set");
    char* buffer = nullptr;
    CheckStatus(H5Aread(attr.get(), mem.get(), &buffer), where,
                "cannot read the variable-length string");
    if (buffer) {
      value = buffer;
      H5free_memory(buffer);
    }
  } else {
    const size_t size = H5Tget_size(type.get());
    REGNET_CHECK(size > 0 && size < (1u << 20))
        << where << ": bad fixed string length " << size;
    std::vector<char> buffer(size + 1, '\0');
    // Read through the file's own type: no conversion, the raw padded bytes.
    CheckStatus(H5Aread(attr.get(), type.get(), buffer.data()), where,
                "cannot read the fixed-length string");
    value.assign(buffer.data(), strnlen(buffer.data(), size));
    if (H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD) {
      while (!value.empty() && value.back() == ' ') value.pop_back();
    }
  }
  return value;
}

std::vector<int64_t> ReadIntAttribute(hid_t object, const char* name,
                                      const std::string& context) {
  const std::string where = context + ": attribute '" + name + "'";
  REGNET_CHECK(HasAttribute(object, name)) << where << " is missing";
  Handle attr = Check(H5Aopen(object, name, H5P_DEFAULT), where, "cannot open");
  Handle type = Check(H5Aget_type(attr.get()), where, "cannot read its type");
  REGNET_CHECK(H5Tget_class(type.get()) == H5T_INTEGER)
      << where << ": expected an integer attribute";
  Handle space =
      Check(H5Aget_space(attr.get()), where, "cannot read its shape");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  REGNET_CHECK(n >= 1 && n <= (1 << 24))
      << where << ": bad number of elements " << n;
  std::vector<int64_t> values(n);
  CheckStatus(H5Aread(attr.get(), H5T_NATIVE_INT64, values.data()), where,
              "cannot read the integers");
  return values;
}

std::vector<uint8_t> ReadBytes(hid_t dataset, const std::string& context) {
  Handle type =
      Check(H5Dget_type(dataset), context, "cannot read the datatype");
  REGNET_CHECK(H5Tget_class(type.get()) == H5T_INTEGER &&
               H5Tget_size(type.get()) == 1)
      << context << ": expected a 1-D dataset of 8-bit integers (int8)";
  Handle space = Check(H5Dget_space(dataset), context, "cannot read the shape");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  REGNET_CHECK(rank == 1) << context << ": expected a 1-D dataset, got rank "
                          << rank;
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  REGNET_CHECK(n > 0 && n < kMaxBytes)
      << context << ": bad dataset length " << n;
  const hid_t mem = H5Tget_sign(type.get()) == H5T_SGN_NONE ? H5T_NATIVE_UCHAR
                                                            : H5T_NATIVE_SCHAR;
  std::vector<uint8_t> bytes(n);
  CheckStatus(
      H5Dread(dataset, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()),
      context, "cannot read the dataset");
  return bytes;
}

std::vector<double> ReadDoubles(hid_t dataset, size_t count,
                                const std::string& context) {
  Handle type =
      Check(H5Dget_type(dataset), context, "cannot read the datatype");
  REGNET_CHECK(H5Tget_class(type.get()) == H5T_FLOAT)
      << context << ": expected a float64 dataset";
  Handle space = Check(H5Dget_space(dataset), context, "cannot read the shape");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  REGNET_CHECK(n == static_cast<hssize_t>(count))
      << context << ": expected " << count << " values, got " << n;
  std::vector<double> values(count);
  CheckStatus(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                      values.data()),
              context, "cannot read the dataset");
  return values;
}

void WriteFixedStringAttribute(hid_t object, const char* name,
                               const std::string& value, H5T_str_t pad) {
  const std::string where = std::string("attribute '") + name + "'";
  Handle type = Check(H5Tcopy(H5T_C_S1), where, "cannot create a string type");
  CheckStatus(H5Tset_size(type.get(), std::max<size_t>(value.size(), 1)), where,
              "cannot set the string size");
  CheckStatus(H5Tset_strpad(type.get(), pad), where, "cannot set the padding");
  Handle space = Check(H5Screate(H5S_SCALAR), where, "cannot create a space");
  Handle attr = Check(H5Acreate2(object, name, type.get(), space.get(),
                                 H5P_DEFAULT, H5P_DEFAULT),
                      where, "cannot create");
  std::vector<char> buffer(std::max<size_t>(value.size(), 1), '\0');
  std::memcpy(buffer.data(), value.data(), value.size());
  CheckStatus(H5Awrite(attr.get(), type.get(), buffer.data()), where,
              "cannot write");
}

void WriteInt32Attribute(hid_t object, const char* name,
                         const std::vector<int32_t>& values) {
  const std::string where = std::string("attribute '") + name + "'";
  const hsize_t n = values.size();
  Handle space =
      Check(H5Screate_simple(1, &n, nullptr), where, "cannot create a space");
  Handle attr = Check(H5Acreate2(object, name, H5T_STD_I32LE, space.get(),
                                 H5P_DEFAULT, H5P_DEFAULT),
                      where, "cannot create");
  CheckStatus(H5Awrite(attr.get(), H5T_NATIVE_INT32, values.data()), where,
              "cannot write");
}

}  // namespace h5
}  // namespace regnet
