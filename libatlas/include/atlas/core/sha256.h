#pragma once
/// SHA-256 (FIPS 180-4) of bytes or of a file, as 64 lower-case hex digits.
#include <string>
#include <string_view>

namespace atlas {

std::string sha256_hex(std::string_view bytes);
/// @throws IoError when the file cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace atlas
