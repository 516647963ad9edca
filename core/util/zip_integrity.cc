#include "core/util/zip_integrity.h"

#include <array>
#include <cstdint>
#include <cstring>

#include "core/util/check.h"

namespace regnet {
namespace {

constexpr uint32_t kEndOfCentralDirectory = 0x06054b50;
constexpr uint32_t kCentralEntry = 0x02014b50;
constexpr uint32_t kLocalEntry = 0x04034b50;
constexpr uint32_t kZip64Marker = 0xffffffff;
constexpr size_t kEndRecordSize = 22;
constexpr size_t kCentralEntrySize = 46;
constexpr size_t kLocalEntrySize = 30;
// The MS-DOS "directory" bit of an entry's external attributes.
constexpr uint32_t kDosDirectoryAttribute = 0x10;

const std::array<uint32_t, 256>& CrcTable() {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

// Little-endian reads at `offset`, bounds checked by the caller.
uint32_t U16(const std::string& b, size_t offset) {
  return static_cast<uint8_t>(b[offset]) |
         (static_cast<uint32_t>(static_cast<uint8_t>(b[offset + 1])) << 8);
}
uint32_t U32(const std::string& b, size_t offset) {
  return U16(b, offset) | (U16(b, offset + 2) << 16);
}
uint64_t U64(const std::string& b, size_t offset) {
  return U32(b, offset) | (static_cast<uint64_t>(U32(b, offset + 4)) << 32);
}

// Offset of the end-of-central-directory record: the last signature within
// the final 64 KiB + 22 bytes (the comment may be up to 65535 bytes).
size_t FindEndRecord(const std::string& b, const std::string& path) {
  REGNET_CHECK(b.size() >= kEndRecordSize)
      << path << ": not a zip archive (" << b.size() << " bytes)";
  const size_t lowest = b.size() > kEndRecordSize + 0xffff
                            ? b.size() - kEndRecordSize - 0xffff
                            : 0;
  for (size_t at = b.size() - kEndRecordSize + 1; at-- > lowest;) {
    if (U32(b, at) == kEndOfCentralDirectory) return at;
  }
  REGNET_THROW() << path
                 << ": not a zip archive (no end of central directory record)";
}

// The 64-bit sizes and offset of an entry from its zip64 extra field, for the
// fields whose 32-bit value is the zip64 marker.
void ReadZip64Extra(const std::string& b, size_t extra, size_t extra_len,
                    uint64_t* size, uint64_t* compressed, uint64_t* offset,
                    const std::string& where) {
  for (size_t at = extra; at + 4 <= extra + extra_len;) {
    const uint32_t id = U16(b, at), len = U16(b, at + 2);
    REGNET_CHECK(at + 4 + len <= extra + extra_len)
        << where << ": extra field runs past its entry";
    if (id == 1) {
      size_t field = at + 4;
      for (uint64_t* v : {size, compressed, offset}) {
        if (*v != kZip64Marker) continue;
        REGNET_CHECK(field + 8 <= at + 4 + len)
            << where << ": truncated zip64 extra field";
        *v = U64(b, field);
        field += 8;
      }
      return;
    }
    at += 4 + len;
  }
}

// Checks one central-directory entry at `at`; returns the next entry's offset.
size_t VerifyEntry(const std::string& b, size_t at, const std::string& path) {
  REGNET_CHECK(at + kCentralEntrySize <= b.size() &&
               U32(b, at) == kCentralEntry)
      << path << ": damaged zip central directory at byte " << at;
  const uint32_t method = U16(b, at + 10);
  const uint32_t crc = U32(b, at + 16);
  uint64_t compressed = U32(b, at + 20), size = U32(b, at + 24);
  const size_t name_len = U16(b, at + 28), extra_len = U16(b, at + 30),
               comment_len = U16(b, at + 32);
  uint64_t local = U32(b, at + 42);
  const size_t next =
      at + kCentralEntrySize + name_len + extra_len + comment_len;
  REGNET_CHECK(next <= b.size())
      << path << ": damaged zip central directory at byte " << at;
  const std::string name = b.substr(at + kCentralEntrySize, name_len);
  const std::string where = path + ": entry '" + name + "'";
  ReadZip64Extra(b, at + kCentralEntrySize + name_len, extra_len, &size,
                 &compressed, &local, where);
  REGNET_CHECK(local + kLocalEntrySize <= b.size() &&
               U32(b, local) == kLocalEntry)
      << where << ": damaged local header";
  const uint64_t data =
      local + kLocalEntrySize + U16(b, local + 26) + U16(b, local + 28);
  REGNET_CHECK(data <= b.size() && compressed <= b.size() - data)
      << where << ": data runs past the end of the file (truncated?)";
  // miniz (LibTorch's reader) extracts nothing from an entry it takes for a
  // directory, leaving the tensor's memory as it was.
  REGNET_CHECK((U32(b, at + 38) & kDosDirectoryAttribute) == 0 &&
               (name.empty() || name.back() != '/'))
      << where << ": marked as a directory (the file is corrupted)";
  if (method == 0) {
    REGNET_CHECK(compressed == size)
        << where << ": stored entry with different sizes";
    const unsigned actual = Crc32(b.data() + data, size);
    REGNET_CHECK(actual == crc)
        << where << ": checksum mismatch (CRC-32 " << std::hex << actual
        << ", recorded " << crc << "): the file is corrupted";
  }
  return next;
}

}  // namespace

unsigned Crc32(const void* data, size_t size) {
  const auto& table = CrcTable();
  const auto* p = static_cast<const uint8_t*>(data);
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

void VerifyZipIntegrity(const std::string& b, const std::string& path) {
  const size_t end = FindEndRecord(b, path);
  uint64_t entries = U16(b, end + 10);
  uint64_t offset = U32(b, end + 16);
  // A zip64 archive keeps the real counts in the zip64 end record, located
  // by the locator just before the classic one.
  if ((entries == 0xffff || offset == kZip64Marker) && end >= 20 &&
      U32(b, end - 20) == 0x07064b50) {
    const uint64_t record = U64(b, end - 12);
    REGNET_CHECK(record + 56 <= b.size() && U32(b, record) == 0x06064b50)
        << path << ": damaged zip64 end of central directory";
    entries = U64(b, record + 32);
    offset = U64(b, record + 48);
  }
  REGNET_CHECK(offset <= b.size())
      << path << ": zip central directory lies past the end of the file";
  size_t at = offset;
  for (uint64_t i = 0; i < entries; ++i) at = VerifyEntry(b, at, path);
}

}  // namespace regnet
