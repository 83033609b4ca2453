#pragma once
/// Small file helpers shared by the I/O modules.
#include <string>

namespace atlas {

/// Whole content of a file. @throws IoError (missing, unreadable, a directory).
std::string read_file(const std::string& path);

/// Write `content` atomically: into a temporary file in the same folder, flushed to disk, then
/// renamed over `path`. Readers see either the old file or the complete new one. @throws IoError.
void write_file_atomic(const std::string& path, const std::string& content);

/// Lower-case extension including the dot (".off"), or "" when there is none.
std::string file_extension(const std::string& path);

}  // namespace atlas
