// The undo-journal file driver behind File::create / File::open with Journal::undo.
#pragma once
#include <granframe/detail/hdf5_journal.hpp>

#include <hdf5.h>

namespace granframe::h5 {

// Registered with HDF5 on first use; pass to H5Pset_driver.
hid_t journal_driver();

}  // namespace granframe::h5
