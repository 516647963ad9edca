#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace regnet {

// FNV-1a 64 (Fowler, Noll, Vo): the content hash of models, data files and
// rendered test images. Not cryptographic.
constexpr uint64_t kFnv1a64Basis = 14695981039346656037ull;

// Continues the hash `state` over `size` bytes, so that data in several pieces
// hashes as their concatenation.
uint64_t Fnv1a64(const void* data, size_t size, uint64_t state = kFnv1a64Basis);

// FNV-1a 64 of `bytes`, as 16 lower-case hex digits.
std::string Fnv1a64Hex(const std::string& bytes);

// Fnv1a64Hex of a file's content, read in pieces; throws regnet::Error naming
// the path when it cannot be read.
std::string HashFileHex(const std::string& path);

}  // namespace regnet
