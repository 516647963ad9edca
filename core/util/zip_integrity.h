#pragma once

#include <string>

namespace regnet {

// Checks a zip archive held in memory (LibTorch's serialize archives, hence
// model files, are zips of stored entries): the end-of-central-directory
// record, every central-directory entry, its local header, that its data lies
// inside the file, that it is not marked as a directory (LibTorch's reader
// would skip it) and that the CRC-32 of every stored entry's bytes equals the
// one its headers record. A single flipped bit anywhere in a stored entry's
// data is caught. Throws regnet::Error naming `path` (used only in messages)
// and the entry on the first problem. Compressed entries (LibTorch compresses
// its code files, never tensors) are not inflated; only their extents are
// checked.
void VerifyZipIntegrity(const std::string& bytes, const std::string& path);

// The CRC-32 (ISO-HDLC, as zip and zlib compute it) of `size` bytes.
unsigned Crc32(const void* data, size_t size);

}  // namespace regnet
