// Shared by the fuzz targets: a per-process scratch file for readers that take a path.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace pelletcal::fuzz {

// Writes `size` bytes to a scratch file of this process and returns its path. `suffix`
// gives the reader the extension it expects.
inline std::string WriteScratch(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  const std::string path = "/tmp/pelletcal-fuzz-" + std::to_string(getpid()) + suffix;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return path;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

}  // namespace pelletcal::fuzz
