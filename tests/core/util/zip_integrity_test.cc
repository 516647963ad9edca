#include "core/util/zip_integrity.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/util/check.h"

namespace regnet {
namespace {

void Put16(std::string* s, uint32_t v) {
  s->push_back(static_cast<char>(v & 0xff));
  s->push_back(static_cast<char>((v >> 8) & 0xff));
}
void Put32(std::string* s, uint32_t v) {
  Put16(s, v & 0xffff);
  Put16(s, v >> 16);
}

// A zip of stored entries, as LibTorch writes its archives.
std::string StoredZip(
    const std::vector<std::pair<std::string, std::string>>& entries) {
  std::string zip, central;
  for (const auto& [name, data] : entries) {
    const uint32_t offset = static_cast<uint32_t>(zip.size());
    const uint32_t crc = Crc32(data.data(), data.size());
    const uint32_t size = static_cast<uint32_t>(data.size());
    Put32(&zip, 0x04034b50);
    for (uint32_t v : {20u, 0u, 0u, 0u, 0u}) Put16(&zip, v);
    Put32(&zip, crc);
    Put32(&zip, size);
    Put32(&zip, size);
    Put16(&zip, static_cast<uint32_t>(name.size()));
    Put16(&zip, 0);
    zip += name + data;
    Put32(&central, 0x02014b50);
    for (uint32_t v : {20u, 20u, 0u, 0u, 0u, 0u}) Put16(&central, v);
    Put32(&central, crc);
    Put32(&central, size);
    Put32(&central, size);
    Put16(&central, static_cast<uint32_t>(name.size()));
    for (uint32_t v : {0u, 0u, 0u, 0u}) Put16(&central, v);
    Put32(&central, 0);
    Put32(&central, offset);
    central += name;
  }
  const uint32_t central_offset = static_cast<uint32_t>(zip.size());
  zip += central;
  Put32(&zip, 0x06054b50);
  Put16(&zip, 0);
  Put16(&zip, 0);
  Put16(&zip, static_cast<uint32_t>(entries.size()));
  Put16(&zip, static_cast<uint32_t>(entries.size()));
  Put32(&zip, static_cast<uint32_t>(central.size()));
  Put32(&zip, central_offset);
  Put16(&zip, 0);
  return zip;
}

std::string ErrorOf(const std::string& bytes) {
  try {
    VerifyZipIntegrity(bytes, "m.pt");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  EXPECT_EQ(Crc32("123456789", 9), 0xcbf43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
}

TEST(ZipIntegrity, AcceptsAnIntactArchive) {
  EXPECT_EQ(ErrorOf(StoredZip(
                {{"a/data/0", std::string(100, 'x')}, {"a/version", "3\n"}})),
            "");
}

TEST(ZipIntegrity, EveryFlippedDataByteIsCaught) {
  const std::string payload = "0123456789abcdefghij";
  const std::string zip = StoredZip({{"archive/data/0", payload}});
  const size_t data = zip.find(payload);
  ASSERT_NE(data, std::string::npos);
  for (size_t i = 0; i < payload.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = zip;
      bad[data + i] = static_cast<char>(bad[data + i] ^ (1 << bit));
      const std::string e = ErrorOf(bad);
      EXPECT_NE(e.find("m.pt: entry 'archive/data/0': checksum mismatch"),
                std::string::npos)
          << "byte " << i << " bit " << bit << ": " << e;
    }
  }
}

TEST(ZipIntegrity, TruncatedAndGarbageFilesAreRefused) {
  const std::string zip = StoredZip({{"archive/data/0", std::string(64, 'q')}});
  for (size_t n : {size_t{0}, size_t{10}, zip.size() / 2, zip.size() - 1}) {
    EXPECT_NE(ErrorOf(zip.substr(0, n)), "") << n << " bytes";
  }
  EXPECT_NE(ErrorOf(std::string(5000, '\x50')).find("m.pt: not a zip"),
            std::string::npos);
}

TEST(ZipIntegrity, CentralDirectoryPointingPastTheFileIsRefused) {
  std::string zip = StoredZip({{"x", "yz"}});
  // The central directory offset is the end record's bytes 16-19.
  zip[zip.size() - 6] = '\x7f';
  EXPECT_NE(ErrorOf(zip), "");
}

// An entry marked as a directory is refused: LibTorch's reader would skip it
// and leave the tensor's memory unfilled.
TEST(ZipIntegrity, EntriesMarkedAsDirectoriesAreRefused) {
  const std::string zip = StoredZip({{"archive/data/0", "0123456789"}});
  const size_t central = zip.find("PK\x01\x02");
  ASSERT_NE(central, std::string::npos);
  std::string directory = zip;
  directory[central + 38] = '\x10';  // external attributes: MS-DOS directory
  EXPECT_NE(ErrorOf(directory).find("m.pt: entry 'archive/data/0': marked as "
                                    "a directory"),
            std::string::npos);
  EXPECT_NE(ErrorOf(StoredZip({{"archive/data/", ""}})).find("directory"),
            std::string::npos);
}

}  // namespace
}  // namespace regnet
