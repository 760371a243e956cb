#include "zip_archive.h"

#include <zlib.h>

#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {
namespace {

void put16(std::string& out, uint32_t v) {
  out += char(v & 0xff);
  out += char((v >> 8) & 0xff);
}
void put32(std::string& out, uint32_t v) {
  put16(out, v & 0xffff);
  put16(out, v >> 16);
}

constexpr uint32_t kDosDate_1980_01_01 = (0u << 9) | (1u << 5) | 1u;  // years since 1980, month, day
constexpr uint32_t kVersion = 20;                                     // 2.0: deflate

// Raw deflate (no zlib header), as ZIP's method 8 wants it.
std::string deflated(const std::string& bytes, int level) {
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw RuntimeError("zlib: cannot start deflate");
  std::string out(deflateBound(&z, uLong(bytes.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = uInt(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw RuntimeError("zlib: deflate did not finish");
  return out;
}

}  // namespace

std::string zip_archive(const std::vector<ZipEntry>& entries, int deflate_level) {
  constexpr uint64_t kLimit = std::numeric_limits<uint32_t>::max();
  std::string archive, directory;
  for (const ZipEntry& e : entries) {
    if (e.bytes.size() >= kLimit)
      throw RuntimeError(
          fmt::format("{}: {} bytes, more than a ZIP entry without ZIP64 holds", e.name, e.bytes.size()));
    const uint32_t crc = uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(e.bytes.data()), uInt(e.bytes.size())));
    const bool stored = deflate_level == 0;
    const std::string data = stored ? e.bytes : deflated(e.bytes, deflate_level);
    const uint64_t offset = archive.size();
    if (offset + data.size() >= kLimit) throw RuntimeError("the archive would exceed 4 GiB (no ZIP64)");
    auto common = [&](std::string& out) {  // from "version needed" to the name's length
      put16(out, kVersion);
      put16(out, 0);  // flags
      put16(out, stored ? 0 : 8);
      put16(out, 0);  // time 00:00
      put16(out, kDosDate_1980_01_01);
      put32(out, crc);
      put32(out, uint32_t(data.size()));
      put32(out, uint32_t(e.bytes.size()));
      put16(out, uint32_t(e.name.size()));
      put16(out, 0);  // extra field length
    };
    put32(archive, 0x04034b50);
    common(archive);
    archive += e.name;
    archive += data;
    put32(directory, 0x02014b50);
    put16(directory, kVersion);  // made by: MS-DOS, 2.0
    common(directory);
    put16(directory, 0);  // comment length
    put16(directory, 0);  // disk number
    put16(directory, 0);  // internal attributes
    put32(directory, 0);  // external attributes
    put32(directory, uint32_t(offset));
    directory += e.name;
  }
  const uint64_t directory_offset = archive.size();
  if (directory_offset + directory.size() >= kLimit || entries.size() > 0xffff)
    throw RuntimeError("the archive would need ZIP64");
  archive += directory;
  put32(archive, 0x06054b50);
  put16(archive, 0);  // this disk
  put16(archive, 0);  // the directory's disk
  put16(archive, uint32_t(entries.size()));
  put16(archive, uint32_t(entries.size()));
  put32(archive, uint32_t(directory.size()));
  put32(archive, uint32_t(directory_offset));
  put16(archive, 0);  // comment length
  return archive;
}

}  // namespace tof
