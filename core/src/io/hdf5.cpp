// RAII wrapper over the HDF5 C API for results files and checkpoints (see granframe/hdf5.hpp).
#include <granframe/hdf5.hpp>

#include "io/hdf5_journal.hpp"

#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <type_traits>

namespace granframe::h5 {

// The header keeps <hdf5.h> out of every translation unit by spelling hid_t as std::int64_t.
static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t must be 64-bit (HDF5 >= 1.10)");

namespace {

using T = Handle::Type;

// The innermost entry of this thread's error stack is the one that says what actually went
// wrong ("truncated file: eof = ...", "object 'x' doesn't exist"); the outer ones only repeat
// which API call failed.  Must run before any other H5 call, since API calls clear the stack.
std::string library_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e != nullptr && e->desc != nullptr)
          *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

std::string object_name(hid_t id) {
  const ssize_t n = H5Iget_name(id, nullptr, 0);
  if (n <= 0) return "?";
  std::vector<char> buf(static_cast<std::size_t>(n) + 1, '\0');
  H5Iget_name(id, buf.data(), buf.size());
  return buf.data();
}

std::string file_name(hid_t id) {
  const ssize_t n = H5Fget_name(id, nullptr, 0);
  if (n <= 0) return "?";
  std::vector<char> buf(static_cast<std::size_t>(n) + 1, '\0');
  H5Fget_name(id, buf.data(), buf.size());
  return buf.data();
}

std::string with_reason(std::string msg, const std::string& reason) {
  if (!reason.empty()) msg += ": " + reason;
  return msg;
}

// `where` is the object the operation was applied to; it supplies path and file for the message.
[[noreturn]] void fail(const std::string& what, hid_t where) {
  const std::string reason = library_reason();
  std::string msg = "HDF5: " + what;
  if (where >= 0 && H5Iis_valid(where) > 0)
    msg += " in " + object_name(where) + " of " + file_name(where);
  throw std::runtime_error(with_reason(std::move(msg), reason));
}

[[noreturn]] void fail_file(const std::string& what, const std::string& path) {
  const std::string reason = library_reason();
  throw std::runtime_error(with_reason("HDF5: " + what + " " + path, reason));
}

Handle own(hid_t id, T type, hid_t where, const std::string& what) {
  if (id < 0) fail(what, where);
  return Handle(id, type);
}

void ok(herr_t r, hid_t where, const std::string& what) {
  if (r < 0) fail(what, where);
}

std::string q(const std::string& name) { return "'" + name + "'"; }

// Lets "a/b/x" be created in one call, as h5py does.
Handle intermediate_lcpl(hid_t where) {
  Handle lcpl = own(H5Pcreate(H5P_LINK_CREATE), T::plist, where, "cannot create link plist");
  ok(H5Pset_create_intermediate_group(lcpl.id(), 1), where, "cannot set intermediate groups");
  return lcpl;
}

Handle make_space(const Dims& dims, hid_t where, const std::string& name) {
  if (dims.empty())
    return own(H5Screate(H5S_SCALAR), T::dataspace, where, "cannot create dataspace for " + q(name));
  const std::vector<hsize_t> h(dims.begin(), dims.end());
  return own(H5Screate_simple(static_cast<int>(h.size()), h.data(), nullptr), T::dataspace, where,
             "cannot create dataspace for " + q(name));
}

Handle scalar_space(hid_t where, const std::string& name) { return make_space({}, where, name); }

// Fixed length sized to the string: h5py reads it as bytes (.asstr() gives str), and tools that
// do not handle variable-length strings (older ParaView readers) still can.
Handle utf8_type(std::size_t length, hid_t where, const std::string& name) {
  Handle t = own(H5Tcopy(H5T_C_S1), T::datatype, where, "cannot copy string type for " + q(name));
  ok(H5Tset_size(t.id(), length + 1), where, "cannot size string type for " + q(name));
  ok(H5Tset_strpad(t.id(), H5T_STR_NULLTERM), where, "cannot set string padding for " + q(name));
  ok(H5Tset_cset(t.id(), H5T_CSET_UTF8), where, "cannot set string charset for " + q(name));
  return t;
}

// Shared by datasets and attributes, which differ only in how the bytes are fetched; reads
// both our fixed-length strings and the variable-length ones h5py writes by default.
template <class Read>
std::string read_string_value(hid_t file_type, hid_t space, Read&& read, hid_t where,
                              const std::string& what) {
  if (H5Tget_class(file_type) != H5T_STRING)
    throw std::runtime_error("HDF5: " + what + " is not a string in " + object_name(where) +
                             " of " + file_name(where));
  if (H5Sget_simple_extent_npoints(space) != 1)
    throw std::runtime_error("HDF5: " + what + " is not a single string in " +
                             object_name(where) + " of " + file_name(where));
  const htri_t variable = H5Tis_variable_str(file_type);
  ok(variable < 0 ? -1 : 0, where, "cannot inspect string type of " + what);
  const H5T_cset_t cset = H5Tget_cset(file_type);
  Handle mem = own(H5Tcopy(H5T_C_S1), T::datatype, where, "cannot copy string type");
  if (cset >= 0) ok(H5Tset_cset(mem.id(), cset), where, "cannot set string charset");
  if (variable > 0) {
    ok(H5Tset_size(mem.id(), H5T_VARIABLE), where, "cannot make variable string type");
    char* p = nullptr;
    ok(read(mem.id(), static_cast<void*>(&p)), where, "cannot read " + what);
    std::string s = p != nullptr ? p : "";
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.id(), space, H5P_DEFAULT, &p);
#else  // bookworm's 1.10.8 declares H5Treclaim but does not export it
    H5Dvlen_reclaim(mem.id(), space, H5P_DEFAULT, &p);
#endif
    return s;
  }
  const std::size_t size = H5Tget_size(file_type);
  const H5T_str_t pad = H5Tget_strpad(file_type);
  ok(size == 0 ? -1 : H5Tset_size(mem.id(), size), where, "cannot size string type");
  if (pad >= 0) ok(H5Tset_strpad(mem.id(), pad), where, "cannot set string padding");
  std::vector<char> buf(size, '\0');
  ok(read(mem.id(), static_cast<void*>(buf.data())), where, "cannot read " + what);
  std::string s(buf.begin(), buf.end());
  if (pad == H5T_STR_SPACEPAD) {
    s.erase(s.find_last_not_of(' ') + 1);
  } else if (pad == H5T_STR_NULLPAD) {
    s.erase(s.find_last_not_of('\0') + 1);
  } else if (const auto nul = s.find('\0'); nul != std::string::npos) {
    s.erase(nul);
  }
  return s;
}

void require_numeric(hid_t file_type, hid_t where, const std::string& what) {
  const H5T_class_t c = H5Tget_class(file_type);
  if (c != H5T_INTEGER && c != H5T_FLOAT)
    throw std::runtime_error("HDF5: " + what + " is not numeric in " + object_name(where) +
                             " of " + file_name(where));
}

// The existing dataset `name` if it has exactly these dims and this file type, else none.
Handle open_same_shape(const Group& g, hid_t loc, const std::string& name, const Dims& dims,
                       hid_t file_type) {
  if (!g.exists(name)) return {};
  Handle ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), T::dataset);  // fails on a group: fine
  if (!ds.valid()) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  Handle type(H5Dget_type(ds.id()), T::datatype);
  Handle space(H5Dget_space(ds.id()), T::dataspace);
  if (!type.valid() || !space.valid() || H5Tequal(type.id(), file_type) <= 0) return {};
  const H5S_class_t cls = H5Sget_simple_extent_type(space.id());
  if (dims.empty()) return cls == H5S_SCALAR ? std::move(ds) : Handle();
  if (cls != H5S_SIMPLE || H5Sget_simple_extent_ndims(space.id()) != static_cast<int>(dims.size())) return {};
  std::vector<hsize_t> have(dims.size());
  H5Sget_simple_extent_dims(space.id(), have.data(), nullptr);
  for (std::size_t k = 0; k < dims.size(); ++k)
    if (have[k] != dims[k]) return {};
  return ds;
}

template <class V>
void write_array(hid_t loc, Group& g, const std::string& name, std::span<const V> data,
                 const Dims& dims, hid_t mem_type, hid_t file_type) {
  std::size_t n = 1;
  for (auto d : dims) n *= d;
  if (n != data.size())
    throw std::invalid_argument("HDF5: dataset " + q(name) + ": dims hold " + std::to_string(n) +
                                " elements but " + std::to_string(data.size()) + " were given");
  // Same shape and type: overwrite in place. Unlinking would free the old blocks, and HDF5 may
  // hand them to new raw data before the next flush while the file on disk still points at
  // them: after a SIGKILL the last flushed state would then read garbage (or not open).
  if (Handle same = open_same_shape(g, loc, name, dims, file_type); same.valid()) {
    if (n > 0)
      ok(H5Dwrite(same.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), loc,
         "cannot write dataset " + q(name));
    return;
  }
  g.remove(name);
  Handle space = make_space(dims, loc, name);
  Handle lcpl = intermediate_lcpl(loc);
  // Default creation plist = contiguous layout: no chunk index, and empty dims are fine.
  Handle ds = own(H5Dcreate2(loc, name.c_str(), file_type, space.id(), lcpl.id(), H5P_DEFAULT,
                             H5P_DEFAULT),
                  T::dataset, loc, "cannot create dataset " + q(name));
  if (n > 0)
    ok(H5Dwrite(ds.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), loc,
       "cannot write dataset " + q(name));
}

template <class V>
std::vector<V> read_array(hid_t loc, const std::string& name, hid_t mem_type, Dims* dims) {
  Handle ds = own(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), T::dataset, loc,
                  "cannot open dataset " + q(name));
  Handle type = own(H5Dget_type(ds.id()), T::datatype, loc, "cannot get type of " + q(name));
  require_numeric(type.id(), loc, "dataset " + q(name));
  Handle space = own(H5Dget_space(ds.id()), T::dataspace, loc, "cannot get space of " + q(name));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  ok(rank, loc, "cannot get rank of " + q(name));
  std::vector<hsize_t> h(static_cast<std::size_t>(rank));
  ok(H5Sget_simple_extent_dims(space.id(), h.data(), nullptr), loc,
     "cannot get dims of " + q(name));
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  ok(n < 0 ? -1 : 0, loc, "cannot get size of " + q(name));
  std::vector<V> out(static_cast<std::size_t>(n));
  // Passing the native memory type makes HDF5 convert whatever numeric type is stored.
  if (n > 0)
    ok(H5Dread(ds.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), loc,
       "cannot read dataset " + q(name));
  if (dims != nullptr) dims->assign(h.begin(), h.end());
  return out;
}

void set_attr_value(hid_t obj, hid_t where, const std::string& owner, const std::string& name,
                    hid_t file_type, hid_t mem_type, const void* value) {
  const std::string what = "attribute " + q(name) + owner;
  const htri_t present = H5Aexists(obj, name.c_str());
  ok(present < 0 ? -1 : 0, where, "cannot look up " + what);
  if (present > 0) ok(H5Adelete(obj, name.c_str()), where, "cannot replace " + what);
  Handle space = scalar_space(where, name);
  Handle a = own(H5Acreate2(obj, name.c_str(), file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                 T::attribute, where, "cannot create " + what);
  ok(H5Awrite(a.id(), mem_type, value), where, "cannot write " + what);
}

void set_attr_string(hid_t obj, hid_t where, const std::string& owner, const std::string& name,
                     const std::string& value) {
  Handle type = utf8_type(value.size(), where, name);
  set_attr_value(obj, where, owner, name, type.id(), type.id(), value.c_str());
}

Handle open_attr(hid_t obj, hid_t where, const std::string& what, const std::string& name) {
  return own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), T::attribute, where, "cannot open " + what);
}

std::string get_attr_string(hid_t obj, hid_t where, const std::string& owner,
                            const std::string& name) {
  const std::string what = "attribute " + q(name) + owner;
  Handle a = open_attr(obj, where, what, name);
  Handle type = own(H5Aget_type(a.id()), T::datatype, where, "cannot get type of " + what);
  Handle space = own(H5Aget_space(a.id()), T::dataspace, where, "cannot get space of " + what);
  return read_string_value(
      type.id(), space.id(), [&](hid_t mem, void* buf) { return H5Aread(a.id(), mem, buf); },
      where, what);
}

template <class V>
V get_attr_number(hid_t obj, hid_t where, const std::string& name, hid_t mem_type) {
  const std::string what = "attribute " + q(name);
  Handle a = open_attr(obj, where, what, name);
  Handle type = own(H5Aget_type(a.id()), T::datatype, where, "cannot get type of " + what);
  require_numeric(type.id(), where, what);
  Handle space = own(H5Aget_space(a.id()), T::dataspace, where, "cannot get space of " + what);
  if (H5Sget_simple_extent_npoints(space.id()) != 1)
    throw std::runtime_error("HDF5: " + what + " is not a single value in " + object_name(where) +
                             " of " + file_name(where));
  V v{};
  ok(H5Aread(a.id(), mem_type, &v), where, "cannot read " + what);
  return v;
}

// One 'a/b/c' split into its non-empty components.
std::vector<std::string> components(const std::string& path) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t j = std::min(path.find('/', i), path.size());
    if (j > i) out.push_back(path.substr(i, j - i));
    i = j + 1;
  }
  return out;
}

}  // namespace

void silence_library_errors() {
  // Debian's libhdf5 is built thread-safe, where automatic error printing is a per-thread
  // setting, so the once_flag is per thread: process-wide once would leave other threads noisy.
  thread_local std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// ---- Handle ----

Handle::Handle(Handle&& o) noexcept : id_(o.id_), type_(o.type_) {
  o.id_ = -1;
  o.type_ = Type::none;
}

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    close();
    id_ = std::exchange(o.id_, -1);
    type_ = std::exchange(o.type_, Type::none);
  }
  return *this;
}

Handle::~Handle() { close(); }

void Handle::close() {
  if (id_ >= 0) {
    // Close errors are ignored: this runs in destructors, and a failed close leaves nothing
    // the caller could do; File::close flushes first so that data errors do surface.
    switch (type_) {
      case Type::file: H5Fclose(id_); break;
      case Type::group: H5Gclose(id_); break;
      case Type::dataset: H5Dclose(id_); break;
      case Type::dataspace: H5Sclose(id_); break;
      case Type::attribute: H5Aclose(id_); break;
      case Type::datatype: H5Tclose(id_); break;
      case Type::plist: H5Pclose(id_); break;
      case Type::none: break;
    }
  }
  id_ = -1;
  type_ = Type::none;
}

// ---- Group ----

Group Group::group(const std::string& path) {
  silence_library_errors();
  if (components(path).empty()) throw std::invalid_argument("HDF5: empty group path");
  if (exists(path)) return open_group(path);
  Handle lcpl = intermediate_lcpl(id());
  return Group(own(H5Gcreate2(id(), path.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), T::group,
                   id(), "cannot create group " + q(path)));
}

Group Group::open_group(const std::string& path) const {
  silence_library_errors();
  return Group(own(H5Gopen2(id(), path.c_str(), H5P_DEFAULT), T::group, id(),
                   "cannot open group " + q(path)));
}

bool Group::exists(const std::string& path) const {
  silence_library_errors();
  if (!valid()) return false;
  const auto parts = components(path);
  if (parts.empty()) return false;
  // H5Lexists only looks at the last component and fails when an earlier one is missing.
  std::string prefix = path.front() == '/' ? "/" : "";
  for (std::size_t k = 0; k < parts.size(); ++k) {
    if (!prefix.empty() && prefix.back() != '/') prefix += '/';
    prefix += parts[k];
    if (H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    // A dangling soft link in the middle cannot be traversed.
    if (k + 1 < parts.size() && H5Oexists_by_name(id(), prefix.c_str(), H5P_DEFAULT) <= 0)
      return false;
  }
  return true;
}

std::vector<std::string> Group::children() const {
  silence_library_errors();
  std::vector<std::string> names;
  ok(H5Literate(
         id(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
         [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
           static_cast<std::vector<std::string>*>(out)->emplace_back(name);
           return 0;
         },
         &names),
     id(), "cannot list members");
  std::sort(names.begin(), names.end());
  return names;
}

void Group::remove(const std::string& name) {
  silence_library_errors();
  if (exists(name)) ok(H5Ldelete(id(), name.c_str(), H5P_DEFAULT), id(), "cannot delete " + q(name));
}

void Group::write(const std::string& name, std::span<const double> data, const Dims& dims) {
  silence_library_errors();
  write_array(id(), *this, name, data, dims, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE);
}

void Group::write(const std::string& name, std::span<const std::int64_t> data, const Dims& dims) {
  silence_library_errors();
  write_array(id(), *this, name, data, dims, H5T_NATIVE_INT64, H5T_STD_I64LE);
}

void Group::write(const std::string& name, std::span<const std::int32_t> data, const Dims& dims) {
  silence_library_errors();
  write_array(id(), *this, name, data, dims, H5T_NATIVE_INT32, H5T_STD_I32LE);
}

void Group::write(const std::string& name, std::span<const std::int8_t> data, const Dims& dims) {
  silence_library_errors();
  write_array(id(), *this, name, data, dims, H5T_NATIVE_INT8, H5T_STD_I8LE);
}

void Group::write(const std::string& name, std::span<const std::uint8_t> data, const Dims& dims) {
  silence_library_errors();
  write_array(id(), *this, name, data, dims, H5T_NATIVE_UINT8, H5T_STD_U8LE);
}

void Group::write_string(const std::string& name, const std::string& value) {
  silence_library_errors();
  remove(name);
  Handle type = utf8_type(value.size(), id(), name);
  Handle space = scalar_space(id(), name);
  Handle lcpl = intermediate_lcpl(id());
  Handle ds = own(H5Dcreate2(id(), name.c_str(), type.id(), space.id(), lcpl.id(), H5P_DEFAULT,
                             H5P_DEFAULT),
                  T::dataset, id(), "cannot create dataset " + q(name));
  ok(H5Dwrite(ds.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.c_str()), id(),
     "cannot write dataset " + q(name));
}

std::vector<double> Group::read_double(const std::string& name, Dims* dims) const {
  silence_library_errors();
  return read_array<double>(id(), name, H5T_NATIVE_DOUBLE, dims);
}

std::vector<std::int64_t> Group::read_int64(const std::string& name, Dims* dims) const {
  silence_library_errors();
  return read_array<std::int64_t>(id(), name, H5T_NATIVE_INT64, dims);
}

std::string Group::read_string(const std::string& name) const {
  silence_library_errors();
  const std::string what = "dataset " + q(name);
  Handle ds = own(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), T::dataset, id(), "cannot open " + what);
  Handle type = own(H5Dget_type(ds.id()), T::datatype, id(), "cannot get type of " + what);
  Handle space = own(H5Dget_space(ds.id()), T::dataspace, id(), "cannot get space of " + what);
  return read_string_value(
      type.id(), space.id(),
      [&](hid_t mem, void* buf) { return H5Dread(ds.id(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); },
      id(), what);
}

Dims Group::dims(const std::string& name) const {
  silence_library_errors();
  Handle ds = own(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), T::dataset, id(),
                  "cannot open dataset " + q(name));
  Handle space = own(H5Dget_space(ds.id()), T::dataspace, id(), "cannot get space of " + q(name));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  ok(rank, id(), "cannot get rank of " + q(name));
  std::vector<hsize_t> h(static_cast<std::size_t>(rank));
  ok(H5Sget_simple_extent_dims(space.id(), h.data(), nullptr), id(),
     "cannot get dims of " + q(name));
  return Dims(h.begin(), h.end());
}

void Group::set_attr(const std::string& name, const std::string& value) {
  silence_library_errors();
  set_attr_string(id(), id(), "", name, value);
}

void Group::set_attr(const std::string& name, double value) {
  silence_library_errors();
  set_attr_value(id(), id(), "", name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void Group::set_attr(const std::string& name, std::int64_t value) {
  silence_library_errors();
  set_attr_value(id(), id(), "", name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

bool Group::has_attr(const std::string& name) const {
  silence_library_errors();
  const htri_t r = H5Aexists(id(), name.c_str());
  ok(r < 0 ? -1 : 0, id(), "cannot look up attribute " + q(name));
  return r > 0;
}

std::string Group::attr_string(const std::string& name) const {
  silence_library_errors();
  return get_attr_string(id(), id(), "", name);
}

double Group::attr_double(const std::string& name) const {
  silence_library_errors();
  return get_attr_number<double>(id(), id(), name, H5T_NATIVE_DOUBLE);
}

std::int64_t Group::attr_int64(const std::string& name) const {
  silence_library_errors();
  return get_attr_number<std::int64_t>(id(), id(), name, H5T_NATIVE_INT64);
}

void Group::set_dataset_attr(const std::string& dataset, const std::string& name,
                             const std::string& value) {
  silence_library_errors();
  Handle ds = own(H5Dopen2(id(), dataset.c_str(), H5P_DEFAULT), T::dataset, id(),
                  "cannot open dataset " + q(dataset));
  set_attr_string(ds.id(), id(), " of dataset " + q(dataset), name, value);
}

std::string Group::dataset_attr_string(const std::string& dataset, const std::string& name) const {
  silence_library_errors();
  Handle ds = own(H5Dopen2(id(), dataset.c_str(), H5P_DEFAULT), T::dataset, id(),
                  "cannot open dataset " + q(dataset));
  return get_attr_string(ds.id(), id(), " of dataset " + q(dataset), name);
}

// ---- Series ----

Series::Series(Group& parent, const std::string& name, std::size_t chunk) {
  silence_library_errors();
  if (chunk == 0) throw std::invalid_argument("HDF5: series " + q(name) + " needs chunk > 0");
  const hid_t loc = parent.id();
  if (parent.exists(name)) {
    ds_ = own(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), T::dataset, loc,
              "cannot open series " + q(name));
    Handle type = own(H5Dget_type(ds_.id()), T::datatype, loc, "cannot get type of " + q(name));
    require_numeric(type.id(), loc, "series " + q(name));
    Handle space = own(H5Dget_space(ds_.id()), T::dataspace, loc,
                       "cannot get space of " + q(name));
    hsize_t cur = 0, max = 0;
    if (H5Sget_simple_extent_ndims(space.id()) != 1 ||
        H5Sget_simple_extent_dims(space.id(), &cur, &max) < 0 || max != H5S_UNLIMITED)
      throw std::runtime_error("HDF5: " + q(name) + " is not an extendible 1-D series in " +
                               object_name(loc) + " of " + file_name(loc));
    written_ = static_cast<std::size_t>(cur);
    return;
  }
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED, c = chunk;
  Handle space = own(H5Screate_simple(1, &zero, &unlimited), T::dataspace, loc,
                     "cannot create dataspace for series " + q(name));
  Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), T::plist, loc, "cannot create dataset plist");
  ok(H5Pset_chunk(dcpl.id(), 1, &c), loc, "cannot set chunk size of series " + q(name));
  Handle lcpl = intermediate_lcpl(loc);
  ds_ = own(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space.id(), lcpl.id(), dcpl.id(),
                       H5P_DEFAULT),
            T::dataset, loc, "cannot create series " + q(name));
}

Series::~Series() {
  if (!buffer_.empty() && ds_.valid() && H5Iis_valid(ds_.id()) > 0) {
    try {
      flush();
    } catch (...) {  // nowhere to report from a destructor; see the header
    }
  }
}

Series::Series(Series&& o) noexcept
    : ds_(std::move(o.ds_)), written_(std::exchange(o.written_, 0)), buffer_(std::move(o.buffer_)) {
  o.buffer_.clear();
}

Series& Series::operator=(Series&& o) noexcept {
  if (this != &o) {
    Series old(std::move(*this));  // flushes our pending values as it goes out of scope
    ds_ = std::move(o.ds_);
    written_ = std::exchange(o.written_, 0);
    buffer_ = std::move(o.buffer_);
    o.buffer_.clear();
  }
  return *this;
}

void Series::append(double value) { buffer_.push_back(value); }

void Series::append(std::span<const double> values) {
  buffer_.insert(buffer_.end(), values.begin(), values.end());
}

void Series::flush() {
  if (buffer_.empty()) return;
  if (!ds_.valid()) throw std::runtime_error("HDF5: flush of a Series that was never opened");
  silence_library_errors();
  const hid_t ds = ds_.id();
  const hsize_t start = written_, count = buffer_.size(), total = start + count;
  ok(H5Dset_extent(ds, &total), ds, "cannot extend series");
  Handle file_space = own(H5Dget_space(ds), T::dataspace, ds, "cannot get space of series");
  ok(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, &start, nullptr, &count, nullptr), ds,
     "cannot select the tail of series");
  Handle mem_space = own(H5Screate_simple(1, &count, nullptr), T::dataspace, ds,
                         "cannot create memory space for series");
  ok(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mem_space.id(), file_space.id(), H5P_DEFAULT, buffer_.data()),
     ds, "cannot write series");
  written_ = static_cast<std::size_t>(total);
  buffer_.clear();
}

void Series::truncate(std::size_t n) {
  flush();
  if (n >= written_) return;
  const hsize_t total = n;
  ok(H5Dset_extent(ds_.id(), &total), ds_.id(), "cannot shrink series");
  written_ = n;
}

// ---- File ----

namespace {

// Locking stays on, but filesystems without lock support (NFS, Lustre on many clusters) would
// otherwise make every open fail; HDF5_USE_FILE_LOCKING still overrides both.
Handle access_plist(const std::string& path, Journal journal) {
  const hid_t id = H5Pcreate(H5P_FILE_ACCESS);
  if (id < 0) fail_file("cannot create file access plist for", path);
  Handle fapl(id, T::plist);
  if (H5Pset_file_locking(fapl.id(), 1, 1) < 0) fail_file("cannot set file locking for", path);
  if (journal == Journal::undo && H5Pset_driver(fapl.id(), journal_driver(), nullptr) < 0)
    fail_file("cannot select the journaling driver for", path);
  return fapl;
}

}  // namespace

File File::create(const std::string& path, Journal journal) {
  silence_library_errors();
  Handle fapl = access_plist(path, journal);
  // Bounds (V18, V18): 1.8 object formats (v2 superblock, compact/dense link storage) but none
  // of the 1.10-only ones (v3 superblock, extensible-array chunk indexes), so any reader on
  // HDF5 >= 1.8 opens the file: h5py 3.7 on bookworm (1.10.8), ParaView's bundled 1.10-1.14,
  // older cluster tools.  EARLIEST would also be readable but gains nothing over 1.8.
  if (H5Pset_libver_bounds(fapl.id(), H5F_LIBVER_V18, H5F_LIBVER_V18) < 0)
    fail_file("cannot set format version bounds for", path);
  File f;
  f.path_ = path;
  if (journal == Journal::none) {
    const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id());
    if (id < 0) fail_file("cannot create file", path);
    f.h_ = Handle(id, T::file);
    return f;
  }
  // Made whole beside and renamed into place, then reopened: a kill while HDF5 writes the first
  // superblock leaves no empty file under PATH. A journal left for an older file of that name
  // would not describe this one.
  const std::string part = path + ".part";
  File::create(part).close();
  std::error_code ec;
  std::filesystem::remove(path + ".journal", ec);
  std::filesystem::rename(part, path);
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id());
  if (id < 0) fail_file("cannot open file for writing", path);
  f.h_ = Handle(id, T::file);
  return f;
}

File File::open(const std::string& path, bool writable, Journal journal) {
  silence_library_errors();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error("HDF5: cannot open file " + path + ": no such file");
  roll_back_interrupted_flush(path);
  // Telling "not HDF5 at all" apart from "damaged HDF5" makes the message useful.
  const htri_t is_h5 = H5Fis_hdf5(path.c_str());
  if (is_h5 == 0) throw std::runtime_error("HDF5: cannot open file " + path + ": not an HDF5 file");
  if (is_h5 < 0) fail_file("cannot open file", path);
  Handle fapl = access_plist(path, writable ? journal : Journal::none);
  // No version bounds here: new objects in an existing file still get the oldest format that
  // can hold them, and a high bound below the file's own version would refuse files written by
  // newer tools.
  const hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl.id());
  if (id < 0) fail_file(writable ? "cannot open file for writing" : "cannot open file", path);
  File f;
  f.h_ = Handle(id, T::file);
  f.path_ = path;
  return f;
}

Group File::root() {
  silence_library_errors();
  const hid_t id = H5Gopen2(h_.id(), "/", H5P_DEFAULT);
  if (id < 0) fail_file("cannot open root group of", path_);
  return Group(Handle(id, T::group));
}

void File::flush() {
  silence_library_errors();
  if (H5Fflush(h_.id(), H5F_SCOPE_GLOBAL) < 0) fail_file("cannot flush", path_);
}

void File::keep_metadata_until_flush() {
  silence_library_errors();
  H5AC_cache_config_t config;
  config.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Fget_mdc_config(h_.id(), &config) < 0) fail_file("cannot read the metadata cache settings of", path_);
  // Adaptive resizing shrinks the cache and writes dirty entries out between flushes (an
  // inconsistent file on disk if the process dies then); a fixed 64 MiB never fills in a run.
  // Evictions stay enabled so that a run with more metadata than that degrades, not fails.
  config.set_initial_size = true;
  config.initial_size = config.max_size = std::size_t{64} << 20;
  config.min_size = std::size_t{1} << 20;
  config.incr_mode = H5C_incr__off;
  config.flash_incr_mode = H5C_flash_incr__off;
  config.decr_mode = H5C_decr__off;
  config.min_clean_fraction = 0.0;
  if (H5Fset_mdc_config(h_.id(), &config) < 0) fail_file("cannot set the metadata cache of", path_);
}

void File::close() {
  if (!h_.valid()) return;
  // Flushing first surfaces write errors that the (non-throwing) close would swallow.
  unsigned intent = 0;
  if (H5Fget_intent(h_.id(), &intent) >= 0 && (intent & H5F_ACC_RDWR) != 0) flush();
  h_.close();
}

}  // namespace granframe::h5
