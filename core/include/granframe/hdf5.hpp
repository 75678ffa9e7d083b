// A thin RAII wrapper over the HDF5 C API: just what results files and checkpoints need.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace granframe::h5 {

// Owns one hid_t and closes it with the right H5*close function.
class Handle {
 public:
  enum class Type { none, file, group, dataset, dataspace, attribute, datatype, plist };
  Handle() = default;
  Handle(std::int64_t id, Type t) : id_(id), type_(t) {}
  Handle(Handle&& o) noexcept;
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();
  std::int64_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void close();

 private:
  std::int64_t id_ = -1;
  Type type_ = Type::none;
};

class Group;

// Dimensions of a stored array (row-major, as in C).
using Dims = std::vector<std::size_t>;

class Group {
 public:
  Group() = default;
  explicit Group(Handle h) : h_(std::move(h)) {}
  bool valid() const { return h_.valid(); }
  std::int64_t id() const { return h_.id(); }

  // Opens a child group, creating it (and intermediate groups, "a/b/c") if missing.
  Group group(const std::string& path);
  Group open_group(const std::string& path) const;  // throws if missing
  bool exists(const std::string& path) const;       // any link, nested paths allowed
  std::vector<std::string> children() const;        // names of direct members, sorted
  void remove(const std::string& name);             // unlink a member if present

  // Writes (replacing any existing member of that name) a contiguous array with dims
  // (dims empty = a scalar; otherwise the product of dims must equal data.size()). A member of
  // the same shape and type is overwritten in place rather than unlinked and re-created.
  void write(const std::string& name, std::span<const double> data, const Dims& dims);
  void write(const std::string& name, std::span<const std::int64_t> data, const Dims& dims);
  void write(const std::string& name, std::span<const std::int32_t> data, const Dims& dims);
  // Small integers (flags, image shifts) written as they are held, without a widened copy.
  void write(const std::string& name, std::span<const std::int8_t> data, const Dims& dims);
  void write(const std::string& name, std::span<const std::uint8_t> data, const Dims& dims);
  void write_string(const std::string& name, const std::string& value);

  std::vector<double> read_double(const std::string& name, Dims* dims = nullptr) const;
  std::vector<std::int64_t> read_int64(const std::string& name, Dims* dims = nullptr) const;
  std::string read_string(const std::string& name) const;
  Dims dims(const std::string& name) const;

  // Attributes on this group (replacing an existing one of the same name).
  void set_attr(const std::string& name, const std::string& value);
  void set_attr(const std::string& name, double value);
  void set_attr(const std::string& name, std::int64_t value);
  bool has_attr(const std::string& name) const;
  std::string attr_string(const std::string& name) const;
  double attr_double(const std::string& name) const;
  std::int64_t attr_int64(const std::string& name) const;

  // Attributes on a member dataset (e.g. "unit", "doc").
  void set_dataset_attr(const std::string& dataset, const std::string& name,
                        const std::string& value);
  std::string dataset_attr_string(const std::string& dataset, const std::string& name) const;

 private:
  Handle h_;
};

// A 1-D double dataset that grows by appending (chunked, unlimited): time series.
class Series {
 public:
  Series() = default;
  // Opens `name` in `parent` if present (appending after its current end), else creates it.
  Series(Group& parent, const std::string& name, std::size_t chunk = 1024);
  // Flushes what is still buffered if the dataset is still open; errors there are swallowed
  // (a destructor cannot throw), so call flush() yourself where a failure must be seen.
  ~Series();
  Series(Series&& o) noexcept;
  Series& operator=(Series&& o) noexcept;
  Series(const Series&) = delete;
  Series& operator=(const Series&) = delete;
  void append(double value);                  // buffered; written by flush()
  void append(std::span<const double> values);
  void flush();                               // writes the buffer to the file
  // Shrinks the series to its first n values (a resumed run drops what followed its checkpoint).
  void truncate(std::size_t n);
  std::size_t size() const { return written_ + buffer_.size(); }

 private:
  Handle ds_;
  std::size_t written_ = 0;
  std::vector<double> buffer_;
};

// What a writable file does against a process killed in the middle of a flush. Journal::undo
// keeps PATH.journal beside it: the bytes of the last flushed file that the writes since then
// overwrote, emptied when the next flush completes. A killed writer's file is then rolled back to
// its last complete flush by the next open (roll_back_interrupted_flush); without it, a kill
// during H5Fflush can leave a file that does not open. Same bytes on disk: any reader opens it.
enum class Journal { none, undo };

class File {
 public:
  File() = default;
  static File create(const std::string& path, Journal journal = Journal::none);  // truncates
  // Rolls back a file a killed writer left first (roll_back_interrupted_flush).
  static File open(const std::string& path, bool writable, Journal journal = Journal::none);
  bool valid() const { return h_.valid(); }
  Group root();
  void flush();   // H5Fflush: what is written so far survives a crash
  // For a file written over a long run: metadata stays in memory (a large fixed cache, no
  // adaptive resizing) until flush(), so between flushes the file on disk is the one of the last
  // flush plus raw data it does not reference yet, and a SIGKILL there leaves it readable.
  void keep_metadata_until_flush();
  // Groups and Series still alive keep the file open until they go too (HDF5's default
  // "weak" close), so a Series outliving close() still writes its buffer when destroyed.
  void close();
  const std::string& path() const { return path_; }

 private:
  Handle h_;
  std::string path_;
};

// Errors from HDF5 are thrown as std::runtime_error naming the file, the object and the call;
// the library's own error stack printing is silenced once, at first use.
void silence_library_errors();

}  // namespace granframe::h5
