// An HDF5 file driver that makes a flushed file survive a kill in the middle of the next flush.
//
// H5Fflush rewrites metadata in place (B-tree nodes, object headers, heaps, the superblock) one
// entry at a time, so a process killed during a flush leaves a mix of old and new metadata: the
// file then fails to open, reads "addr overflow", or crashes its reader. This driver is POSIX I/O
// like HDF5's sec2, plus an undo journal beside the file (PATH.journal): before the first write
// since the last flush to any byte the last flushed state may reference (below its end of
// allocation), the old bytes are appended to the journal. The driver's flush callback, the last
// step of H5Fflush, empties the journal: that is the commit. After a kill, replaying the journal
// puts back exactly the file of the last complete flush (roll_back_interrupted_flush).
//
// It guards against the process dying (SIGKILL, the OOM killer, a batch system's kill), whose
// writes the kernel still completes in order; not against power loss, since nothing is fsync'ed.
// The bytes on disk are a plain HDF5 file: any reader opens it with the default driver.
#include "io/hdf5_journal.hpp"

#include <hdf5.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace granframe::h5 {

namespace {

constexpr std::uint64_t kRecordMagic = 0x31444e5546524724ULL;  // "$GRFUND1"
constexpr std::size_t kMaxRecordBytes = std::size_t{1} << 20;
// sec2's limit: offsets are signed 64-bit.
constexpr haddr_t kMaxAddr = (haddr_t{1} << 63) - 1;

// A journal record: the header, then `size` old bytes of the file at `addr`. The checksum covers
// the header fields and the bytes, so a record torn by the kill is recognised and ignored (its
// overwrite had not started: the record is written first).
struct RecordHeader {
  std::uint64_t magic;
  std::uint64_t addr;
  std::uint64_t size;
  std::uint64_t checksum;
};

std::uint64_t checksum(std::uint64_t addr, std::uint64_t size, const unsigned char* bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a
  auto mix = [&h](unsigned char c) {
    h ^= c;
    h *= 0x100000001b3ULL;
  };
  for (int k = 0; k < 8; ++k) mix(static_cast<unsigned char>(addr >> (8 * k)));
  for (int k = 0; k < 8; ++k) mix(static_cast<unsigned char>(size >> (8 * k)));
  for (std::uint64_t k = 0; k < size; ++k) mix(bytes[k]);
  return h;
}

// Fault injection for the crash tests (h5::testing): every pwrite this driver makes counts.
std::atomic<long> g_writes{0};
std::atomic<long> g_writes_until_kill{-1};
std::atomic<bool> g_save_records{true};

void maybe_die() {
  g_writes.fetch_add(1, std::memory_order_relaxed);
  if (g_writes_until_kill.load(std::memory_order_relaxed) < 0) return;
  if (g_writes_until_kill.fetch_sub(1) == 0) raise(SIGKILL);
}

// Pushes a message naming the file and errno onto HDF5's error stack: granframe's error text
// reports the innermost entry, so this is what the user reads.
void push_error(const char* func, H5E_major_t major, H5E_minor_t minor, const std::string& msg) {
  H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, major, minor, "%s", msg.c_str());
}

std::string errno_text(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

// flock, where a filesystem without lock support (ENOSYS, ENOTSUP) counts as locked: the same
// leniency as HDF5's own file locking with ignore_when_disabled.
bool lock(int fd, int op) { return flock(fd, op) == 0 || errno == ENOSYS || errno == ENOTSUP; }

bool read_all(int fd, void* buf, std::size_t size, std::uint64_t offset, bool zero_fill) {
  auto* p = static_cast<unsigned char*>(buf);
  while (size > 0) {
    const ssize_t n = pread(fd, p, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) {  // past the end of the file: HDF5 expects zeros there
      if (!zero_fill) return false;
      std::memset(p, 0, size);
      return true;
    }
    p += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
  return true;
}

bool write_all(int fd, const void* buf, std::size_t size, std::uint64_t offset) {
  const auto* p = static_cast<const unsigned char*>(buf);
  while (size > 0) {
    maybe_die();
    const ssize_t n = pwrite(fd, p, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
  return true;
}

// Writes the records' old bytes back; a trailing record that is short or fails its checksum is
// where the kill struck, and it is ignored. Records never overlap (each committed byte is saved
// at most once per flush interval), so their order does not matter.
RollBack replay(int fd, int journal_fd, const std::string& path) {
  struct stat st{};
  if (fstat(journal_fd, &st) != 0) throw std::runtime_error(errno_text("HDF5: cannot stat", path + ".journal"));
  RollBack done;
  std::vector<unsigned char> bytes;
  std::uint64_t at = 0;
  const auto end = static_cast<std::uint64_t>(st.st_size);
  while (at + sizeof(RecordHeader) <= end) {
    RecordHeader h{};
    if (!read_all(journal_fd, &h, sizeof h, at, false) || h.magic != kRecordMagic ||
        h.size > kMaxRecordBytes || at + sizeof h + h.size > end)
      break;
    bytes.resize(h.size);
    if (!read_all(journal_fd, bytes.data(), h.size, at + sizeof h, false) ||
        checksum(h.addr, h.size, bytes.data()) != h.checksum)
      break;
    if (!write_all(fd, bytes.data(), h.size, h.addr))
      throw std::runtime_error(errno_text("HDF5: cannot roll back", path));
    ++done.records;
    done.bytes += h.size;
    at += sizeof h + h.size;
  }
  if (ftruncate(journal_fd, 0) != 0) throw std::runtime_error(errno_text("HDF5: cannot empty", path + ".journal"));
  return done;
}

// ---- the driver ----

struct JournaledFile {
  H5FD_t pub;  // first member: HDF5 hands us H5FD_t* pointers to this struct
  int fd = -1;
  int journal_fd = -1;  // -1 for a read-only open: nothing to protect
  std::string path;
  haddr_t eoa = 0;
  haddr_t eof = 0;
  // Bytes [0, committed) are the file as of the last flush; the only ones worth saving.
  haddr_t committed = 0;
  std::uint64_t journal_end = 0;
  bool failed = false;  // a write or a commit went wrong since the last commit
  std::map<haddr_t, haddr_t> saved;  // start -> end of committed ranges already in the journal
  std::vector<unsigned char> record;
  dev_t device = 0;
  ino_t inode = 0;
};

JournaledFile* as_file(H5FD_t* f) { return reinterpret_cast<JournaledFile*>(f); }
const JournaledFile* as_file(const H5FD_t* f) { return reinterpret_cast<const JournaledFile*>(f); }

bool save_range(JournaledFile& f, haddr_t begin, haddr_t end) {
  for (haddr_t a = begin; a < end;) {
    const std::size_t n = static_cast<std::size_t>(std::min<haddr_t>(end - a, kMaxRecordBytes));
    f.record.resize(sizeof(RecordHeader) + n);
    unsigned char* bytes = f.record.data() + sizeof(RecordHeader);
    if (!read_all(f.fd, bytes, n, a, true)) return false;
    const RecordHeader h{kRecordMagic, a, n, checksum(a, n, bytes)};
    std::memcpy(f.record.data(), &h, sizeof h);
    if (!write_all(f.journal_fd, f.record.data(), f.record.size(), f.journal_end)) return false;
    f.journal_end += f.record.size();
    a += n;
  }
  f.saved.emplace(begin, end);
  return true;
}

// Saves the parts of [addr, addr + size) below `committed` that are not in the journal yet.
bool save_before_overwrite(JournaledFile& f, haddr_t addr, haddr_t size) {
  const haddr_t end = std::min(addr + size, f.committed);
  for (haddr_t a = addr; a < end;) {
    auto next = f.saved.upper_bound(a);
    if (next != f.saved.begin()) {
      const auto prev = std::prev(next);
      if (prev->second > a) {
        a = prev->second;
        continue;
      }
    }
    const haddr_t gap_end = next == f.saved.end() ? end : std::min(end, next->first);
    if (!save_range(f, a, gap_end)) return false;
    a = gap_end;
  }
  return true;
}

H5FD_t* open_cb(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
  if (name == nullptr || maxaddr == 0 || maxaddr == HADDR_UNDEF || maxaddr > kMaxAddr) {
    push_error(__func__, H5E_ARGS, H5E_BADVALUE, "invalid file name or address range");
    return nullptr;
  }
  const bool writable = (flags & H5F_ACC_RDWR) != 0;
  int o = writable ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  auto f = std::make_unique<JournaledFile>();
  f->path = name;
  if (writable) {
    // Held for the file's lifetime: a reader that can take it knows the writer is gone.
    const std::string journal = f->path + ".journal";
    f->journal_fd = ::open(journal.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (f->journal_fd < 0) {
      push_error(__func__, H5E_FILE, H5E_CANTOPENFILE, errno_text("cannot open", journal));
      return nullptr;
    }
    if (!lock(f->journal_fd, LOCK_EX | LOCK_NB)) {
      push_error(__func__, H5E_FILE, H5E_CANTLOCKFILE, journal + " is locked: another process is writing " + f->path);
      ::close(f->journal_fd);
      return nullptr;
    }
  }
  f->fd = ::open(name, o | O_CLOEXEC, 0644);
  if (f->fd < 0) {
    push_error(__func__, H5E_FILE, H5E_CANTOPENFILE, errno_text("cannot open", f->path));
    if (f->journal_fd >= 0) {
      struct stat js{};
      if (fstat(f->journal_fd, &js) == 0 && js.st_size == 0) unlink((f->path + ".journal").c_str());
      ::close(f->journal_fd);
    }
    return nullptr;
  }
  try {
    // A journal a killed writer left: the file starts from its last flush (a new file needs none).
    if (f->journal_fd >= 0 && (flags & H5F_ACC_TRUNC) == 0) replay(f->fd, f->journal_fd, f->path);
    if (f->journal_fd >= 0 && (flags & H5F_ACC_TRUNC) != 0 && ftruncate(f->journal_fd, 0) != 0)
      throw std::runtime_error(errno_text("cannot empty", f->path + ".journal"));
  } catch (const std::exception& e) {
    push_error(__func__, H5E_FILE, H5E_CANTOPENFILE, e.what());
    ::close(f->fd);
    ::close(f->journal_fd);
    return nullptr;
  }
  struct stat st{};
  if (fstat(f->fd, &st) != 0) {
    push_error(__func__, H5E_FILE, H5E_BADFILE, errno_text("cannot stat", f->path));
    ::close(f->fd);
    if (f->journal_fd >= 0) ::close(f->journal_fd);
    return nullptr;
  }
  f->eof = static_cast<haddr_t>(st.st_size);
  f->committed = f->eof;  // an existing file is a flushed one; a new file has nothing to save
  f->device = st.st_dev;
  f->inode = st.st_ino;
  return &f.release()->pub;
}

herr_t close_cb(H5FD_t* file) {
  std::unique_ptr<JournaledFile> f(as_file(file));
  herr_t r = 0;
  if (f->journal_fd >= 0) {
    // HDF5 closes the driver last, after the close's own flush and the writes that follow it: a
    // complete file, unless a write failed on the way, in which case the journal stays for recovery.
    if (!f->failed) unlink((f->path + ".journal").c_str());
    ::close(f->journal_fd);
  }
  if (::close(f->fd) != 0) {
    push_error(__func__, H5E_IO, H5E_CANTCLOSEFILE, errno_text("cannot close", f->path));
    r = -1;
  }
  return r;
}

int cmp_cb(const H5FD_t* a, const H5FD_t* b) {
  const auto *f = as_file(a), *g = as_file(b);
  if (f->device != g->device) return f->device < g->device ? -1 : 1;
  if (f->inode != g->inode) return f->inode < g->inode ? -1 : 1;
  return 0;
}

herr_t query_cb(const H5FD_t*, unsigned long* flags) {
  if (flags != nullptr)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_POSIX_COMPAT_HANDLE | H5FD_FEAT_DEFAULT_VFD_COMPATIBLE;
  return 0;
}

haddr_t get_eoa_cb(const H5FD_t* file, H5FD_mem_t) { return as_file(file)->eoa; }

herr_t set_eoa_cb(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
  as_file(file)->eoa = addr;
  return 0;
}

haddr_t get_eof_cb(const H5FD_t* file, H5FD_mem_t) { return as_file(file)->eof; }

herr_t get_handle_cb(H5FD_t* file, hid_t, void** handle) {
  if (handle == nullptr) return -1;
  *handle = &as_file(file)->fd;
  return 0;
}

herr_t read_cb(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  JournaledFile& f = *as_file(file);
  if (addr == HADDR_UNDEF || addr > kMaxAddr || size > kMaxAddr - addr) {
    push_error(__func__, H5E_ARGS, H5E_OVERFLOW, "read past the largest address in " + f.path);
    return -1;
  }
  if (!read_all(f.fd, buf, size, addr, true)) {
    push_error(__func__, H5E_IO, H5E_READERROR, errno_text("cannot read", f.path));
    return -1;
  }
  return 0;
}

herr_t write_cb(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  JournaledFile& f = *as_file(file);
  if (addr == HADDR_UNDEF || addr > kMaxAddr || size > kMaxAddr - addr) {
    push_error(__func__, H5E_ARGS, H5E_OVERFLOW, "write past the largest address in " + f.path);
    return -1;
  }
  if (f.journal_fd >= 0 && addr < f.committed && g_save_records.load(std::memory_order_relaxed) &&
      !save_before_overwrite(f, addr, size)) {
    f.failed = true;
    push_error(__func__, H5E_IO, H5E_WRITEERROR, errno_text("cannot write", f.path + ".journal"));
    return -1;
  }
  if (!write_all(f.fd, buf, size, addr)) {
    f.failed = true;
    push_error(__func__, H5E_IO, H5E_WRITEERROR, errno_text("cannot write", f.path));
    return -1;
  }
  f.eof = std::max(f.eof, addr + size);
  return 0;
}

// The last step of H5Fflush (and of the close): everything HDF5 meant to write for a
// consistent file is written, so the journal is emptied and the new state becomes the one to keep.
herr_t flush_cb(H5FD_t* file, hid_t, hbool_t) {
  JournaledFile& f = *as_file(file);
  if (f.journal_fd < 0 || f.failed) return 0;  // a failed write: keep what can undo it
  if (ftruncate(f.journal_fd, 0) != 0) {
    f.failed = true;
    push_error(__func__, H5E_IO, H5E_WRITEERROR, errno_text("cannot empty", f.path + ".journal"));
    return -1;
  }
  f.journal_end = 0;
  f.saved.clear();
  f.committed = f.eoa;
  return 0;
}

// As sec2: the file ends at the end of allocation. H5Fflush calls this after it has written the
// superblock that records that end, so the last flushed state never points past it.
herr_t truncate_cb(H5FD_t* file, hid_t, hbool_t) {
  JournaledFile& f = *as_file(file);
  if (f.eof == f.eoa) return 0;
  if (ftruncate(f.fd, static_cast<off_t>(f.eoa)) != 0) {
    f.failed = true;
    push_error(__func__, H5E_IO, H5E_SEEKERROR, errno_text("cannot truncate", f.path));
    return -1;
  }
  f.eof = f.eoa;
  return 0;
}

herr_t lock_cb(H5FD_t* file, hbool_t rw) {
  JournaledFile& f = *as_file(file);
  if (!lock(f.fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB)) {
    push_error(__func__, H5E_FILE, H5E_CANTLOCKFILE, errno_text("cannot lock", f.path));
    return -1;
  }
  return 0;
}

herr_t unlock_cb(H5FD_t* file) {
  JournaledFile& f = *as_file(file);
  if (!lock(f.fd, LOCK_UN)) {
    push_error(__func__, H5E_FILE, H5E_CANTUNLOCKFILE, errno_text("cannot unlock", f.path));
    return -1;
  }
  return 0;
}

H5FD_class_t make_class() {
  H5FD_class_t c{};
  c.name = "granframe_undo_journal";
  c.maxaddr = kMaxAddr;
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = open_cb;
  c.close = close_cb;
  c.cmp = cmp_cb;
  c.query = query_cb;
  c.get_eoa = get_eoa_cb;
  c.set_eoa = set_eoa_cb;
  c.get_eof = get_eof_cb;
  c.get_handle = get_handle_cb;
  c.read = read_cb;
  c.write = write_cb;
  c.flush = flush_cb;
  c.truncate = truncate_cb;
  c.lock = lock_cb;
  c.unlock = unlock_cb;
  const H5FD_mem_t map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;
  std::copy(std::begin(map), std::end(map), std::begin(c.fl_map));
  return c;
}

}  // namespace

hid_t journal_driver() {
  static const H5FD_class_t cls = make_class();
  static const hid_t id = H5FDregister(&cls);
  return id;
}

RollBack roll_back_interrupted_flush(const std::string& path) {
  const std::string journal = path + ".journal";
  struct stat st{};
  if (stat(journal.c_str(), &st) != 0) return {};
  const int journal_fd = ::open(journal.c_str(), O_RDWR | O_CLOEXEC);
  if (journal_fd < 0) throw std::runtime_error(errno_text("HDF5: cannot open", journal));
  if (!lock(journal_fd, LOCK_EX | LOCK_NB)) {
    ::close(journal_fd);
    throw std::runtime_error("HDF5: " + path + " is being written by a running process (" + journal +
                             " is locked); it can be read once that run ends");
  }
  RollBack done;
  if (st.st_size > 0) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) {
      ::close(journal_fd);
      throw std::runtime_error(errno_text("HDF5: cannot open", path));
    }
    try {
      done = replay(fd, journal_fd, path);
    } catch (...) {
      ::close(fd);
      ::close(journal_fd);
      throw;
    }
    ::close(fd);
  }
  // Unlinked while locked: a writer opening the file now creates a fresh journal.
  unlink(journal.c_str());
  ::close(journal_fd);
  return done;
}

namespace testing {
void kill_after_writes(long n) { g_writes_until_kill.store(n); }
long write_count() { return g_writes.load(); }
void save_records(bool on) { g_save_records.store(on); }
}  // namespace testing

}  // namespace granframe::h5
