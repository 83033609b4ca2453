#pragma once
/// Small file helpers shared by the I/O modules.
#include <string>
#include <vector>

namespace atlas {

/// Largest input file read_file accepts (bytes).
inline constexpr unsigned long long kMaxInputBytes = 4ull << 30;

/// Whole content of a regular file (symbolic links followed). Never blocks on a FIFO and never
/// reads a device: anything but a regular file is refused, as is a file over kMaxInputBytes.
/// @throws IoError (missing, unreadable, a directory, a FIFO/device/socket, too large).
std::string read_file(const std::string& path);

/// @throws IoError unless `path` names a regular file (after following symbolic links).
void check_regular_file(const std::string& path);

/// Write `content` atomically: into a temporary file in the same folder, flushed to disk, then
/// renamed over `path`. Readers see either the old file or the complete new one. Missing folders
/// of `path` are created first. @throws IoError.
void write_file_atomic(const std::string& path, const std::string& content);

/// True when the file starts with the HDF5 signature (at offset 0, 512, 1024 or 2048).
bool is_hdf5_file(const std::string& path);

/// Checks output files before any work is done: each may be written when it does not exist, or
/// when `overwrite` is set and it is a regular file that is not an HDF5 file (an atlas is never
/// replaced by another kind of output). @throws IoError naming the first file that may not be
/// written ("exists (use --force to replace it)", "is an atlas (HDF5 file) ...", "is a directory"),
/// or the second of two paths that name the same file ("is given for two outputs of this command").
/// A new file's folder need not exist yet (the command may create it), but the part of it that
/// exists must be a folder that can be written to ("is not a folder", "cannot be written to").
void check_outputs(const std::vector<std::string>& paths, bool overwrite);

/// Creates the folder `dir` and its parents when missing. @throws IoError naming it.
void make_output_dir(const std::string& dir);

/// Lower-case extension including the dot (".off"), or "" when there is none.
std::string file_extension(const std::string& path);

}  // namespace atlas
