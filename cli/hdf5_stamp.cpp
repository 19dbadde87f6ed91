#include "hdf5_stamp.h"

#include <zlib.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

namespace pelletcal::cli {
namespace {

// "pelletcal-hdf5-stamp 1\ncrc32 <8 hex>\nbytes <decimal>\n", zero-padded to kStampBytes.
constexpr char kMagic[] = "pelletcal-hdf5-stamp 1\n";

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

// CRC-32 and length of everything after the user block; false on a read error.
bool ChecksumAfterBlock(std::FILE* f, std::uint32_t* crc, std::uint64_t* bytes) {
  if (std::fseek(f, static_cast<long>(kStampBytes), SEEK_SET) != 0) return false;
  std::vector<unsigned char> buffer(1u << 20);
  uLong c = crc32(0L, Z_NULL, 0);
  std::uint64_t n = 0;
  for (;;) {
    const std::size_t got = std::fread(buffer.data(), 1, buffer.size(), f);
    c = crc32(c, buffer.data(), static_cast<uInt>(got));
    n += got;
    if (got < buffer.size()) break;
  }
  if (std::ferror(f)) return false;
  *crc = static_cast<std::uint32_t>(c);
  *bytes = n;
  return true;
}

}  // namespace

hid_t StampedFileCreationProperties() {
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  if (fcpl < 0 || H5Pset_userblock(fcpl, kStampBytes) < 0) {
    if (fcpl >= 0) H5Pclose(fcpl);
    throw std::runtime_error("HDF5: cannot reserve the file's stamp block");
  }
  return fcpl;
}

void StampHdf5File(const std::string& path) {
  File f(std::fopen(path.c_str(), "r+b"), &std::fclose);
  if (!f) throw std::runtime_error("cannot open '" + path + "' to stamp it: " + std::strerror(errno));
  std::uint32_t crc = 0;
  std::uint64_t bytes = 0;
  if (!ChecksumAfterBlock(f.get(), &crc, &bytes)) throw std::runtime_error("cannot read '" + path + "' to stamp it");
  char block[kStampBytes] = {};
  std::snprintf(block, sizeof block, "%scrc32 %08" PRIx32 "\nbytes %" PRIu64 "\n", kMagic, crc, bytes);
  if (std::fseek(f.get(), 0, SEEK_SET) != 0 || std::fwrite(block, 1, sizeof block, f.get()) != sizeof block ||
      std::fflush(f.get()) != 0)
    throw std::runtime_error("cannot write the stamp of '" + path + "'");
}

StampState CheckHdf5Stamp(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return StampState::kMissing;
  char block[kStampBytes + 1] = {};
  if (std::fread(block, 1, kStampBytes, f.get()) != kStampBytes) return StampState::kMissing;
  if (std::memcmp(block, kMagic, sizeof kMagic - 1) != 0) return StampState::kMissing;
  std::uint32_t want_crc = 0;
  std::uint64_t want_bytes = 0;
  // The block is NUL-terminated above; anything unparsable after the magic is damage.
  if (std::sscanf(block + sizeof kMagic - 1, "crc32 %8" SCNx32 "\nbytes %" SCNu64, &want_crc, &want_bytes) != 2)
    return StampState::kMismatch;
  std::uint32_t crc = 0;
  std::uint64_t bytes = 0;
  if (!ChecksumAfterBlock(f.get(), &crc, &bytes)) return StampState::kMismatch;
  return crc == want_crc && bytes == want_bytes ? StampState::kValid : StampState::kMismatch;
}

}  // namespace pelletcal::cli
