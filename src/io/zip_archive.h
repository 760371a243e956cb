#pragma once
// A ZIP archive in memory (PKWARE APPNOTE 6.3: local headers, central directory, end
// record; no ZIP64, so each entry and the archive stay under 4 GiB), its entries deflated
// (or stored at level 0). The entries carry a fixed time (1980-01-01 00:00), so the same
// entries give the same bytes. numpy's .npz files are such archives of .npy files.
#include <string>
#include <utility>
#include <vector>

namespace tof {

struct ZipEntry {
  std::string name;  // the path inside the archive
  std::string bytes;
};

// Throws RuntimeError when zlib fails or an entry or the archive would need ZIP64.
std::string zip_archive(const std::vector<ZipEntry>& entries, int deflate_level);

}  // namespace tof
