#pragma once
// SHA-256 of artifact bytes: tandemd publishes it with every chunk, the client checks the reassembled file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace tandem::idl {

/// Lower-case hex SHA-256 of `size` bytes.
std::string sha256_hex(const void* data, std::size_t size);
/// Lower-case hex SHA-256 of a file's bytes; throws std::runtime_error when it cannot be read.
std::string sha256_file(const std::filesystem::path& file);

}  // namespace tandem::idl
