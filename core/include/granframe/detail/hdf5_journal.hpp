// The results file's crash safety, for the kernel and its tests (not for plugins): rolling back
// a flush a killed writer left half done, and the fault injection that tests it.
#pragma once
#include <granframe/hdf5.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace granframe::h5 {

// A file written with Journal::undo whose writer was killed: puts back the bytes its interrupted
// flush overwrote (from PATH.journal), which gives the file of its last complete flush, and
// removes the journal. Nothing to do without a journal. Throws if the writer is still running
// (it holds the journal's lock).
struct RollBack {
  std::size_t records = 0;
  std::uint64_t bytes = 0;
};
RollBack roll_back_interrupted_flush(const std::string& path);

// Fault injection for the crash tests: the process SIGKILLs itself instead of making its
// (n+1)-th write through the journaling driver from now (journal records and file writes alike).
namespace testing {
void kill_after_writes(long n);
long write_count();  // writes the journaling driver has made in this process
// Off: the driver writes as HDF5's own sec2 would, with no journal records (the tests' control).
void save_records(bool on);
}  // namespace testing

}  // namespace granframe::h5
