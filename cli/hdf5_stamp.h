// Integrity stamp of the HDF5 files the program writes (simulate -o, the campaign journal,
// the campaign archive).
//
// libhdf5 trusts the bytes it reads: fuzzing found heap overflows and use-after-free inside
// the library on corrupt files (fuzz/README.md). So no file reaches the library unchecked.
// Every file the program writes reserves a user block of kStampBytes at its start, which
// HDF5 leaves alone, and once the file is closed the block gets a stamp: a magic line, the
// CRC-32 (zlib) of every byte after the block, and the number of those bytes. A reader checks
// the stamp first and opens only a file whose stamp matches. A file without a stamp (another
// program's, or one written by pelletcal before 0.2) is never parsed beyond HDF5's signature.
#pragma once

#include <hdf5.h>

#include <string>

namespace pelletcal::cli {

inline constexpr hsize_t kStampBytes = 512;  // the smallest user block HDF5 allows

// File-creation properties with the stamp's user block (pass to H5Fcreate; the caller closes
// them with H5Pclose).
hid_t StampedFileCreationProperties();

// Writes the stamp of a closed file that was created with those properties. Throws on an I/O
// error.
void StampHdf5File(const std::string& path);

enum class StampState {
  kValid,     // the stamp matches the bytes after it
  kMissing,   // no stamp (or no file): not written by this program
  kMismatch,  // a stamp whose checksum or length does not match: corrupt or truncated
};
StampState CheckHdf5Stamp(const std::string& path);

}  // namespace pelletcal::cli
