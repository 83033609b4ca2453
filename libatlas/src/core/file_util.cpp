#include "atlas/core/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "atlas/core/error.h"

namespace atlas {

namespace {
std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "is a directory, not a file";
  if (S_ISFIFO(m)) return "is a pipe (FIFO), not a regular file";
  if (S_ISCHR(m) || S_ISBLK(m)) return "is a device, not a regular file";
  if (S_ISSOCK(m)) return "is a socket, not a regular file";
  return "is not a regular file";
}
}  // namespace

void check_regular_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) throw IoError(path, "no such file");
    throw IoError(path, std::string("cannot access: ") + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) throw IoError(path, kind_of(st.st_mode));
}

std::string read_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the fstat below rejects it
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) throw IoError(path, "no such file");
    if (errno == EISDIR) throw IoError(path, "is a directory, not a file");
    throw IoError(path, std::string("cannot open for reading: ") + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    throw IoError(path, "cannot stat: " + err);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw IoError(path, kind_of(st.st_mode));
  }
  if (static_cast<unsigned long long>(st.st_size) > kMaxInputBytes) {
    ::close(fd);
    throw IoError(path, "file too large (" + std::to_string(st.st_size) + " bytes; inputs are limited to " +
                            std::to_string(kMaxInputBytes >> 30) + " GiB)");
  }
  std::string out;
  out.resize(static_cast<size_t>(st.st_size));
  size_t done = 0;
  while (true) {
    if (done == out.size()) out.resize(out.size() + 65536);  // the file may have grown
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      throw IoError(path, "read error: " + err);
    }
    if (n == 0) break;
    done += static_cast<size_t>(n);
    if (done > kMaxInputBytes) {
      ::close(fd);
      throw IoError(path, "file too large (grew past the input limit while being read)");
    }
  }
  ::close(fd);
  out.resize(done);
  return out;
}

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (std::error_code ec; !fs::is_directory(dir, ec)) {  // an output's missing folders are made (check_outputs checked the rest)
    fs::create_directories(dir, ec);
    if (ec) throw IoError(path, "cannot create its folder " + dir.string() + ": " + ec.message());
  }
  std::string tmp = (dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()))).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw IoError(path, std::string("cannot create file: ") + std::strerror(errno));
  size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw IoError(path, "write failed: " + err);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw IoError(path, "write failed: " + err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw IoError(path, "cannot rename temporary file into place: " + err);
  }
}

bool is_hdf5_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st {};
  bool hdf5 = false;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode))
    for (off_t at : {0, 512, 1024, 2048}) {
      char sig[8];
      if (::pread(fd, sig, 8, at) == 8 && std::memcmp(sig, "\x89HDF\r\n\x1a\n", 8) == 0) {
        hdf5 = true;
        break;
      }
    }
  ::close(fd);
  return hdf5;
}

void check_outputs(const std::vector<std::string>& paths, bool overwrite) {
  // two outputs of one command on one file: the second would replace the first, --force or not
  std::map<std::string, std::string> seen;  // normalised absolute path -> the path as given
  for (const auto& path : paths) {
    if (path.empty()) continue;
    std::error_code ec;
    std::filesystem::path key = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
    if (ec) key = std::filesystem::absolute(path).lexically_normal();
    const auto [it, fresh] = seen.emplace(key.string(), path);
    if (!fresh)
      throw IoError(path, "is given for two outputs of this command" +
                              (it->second == path ? std::string() : " (also as " + it->second + ")") +
                              "; the second would replace the first: give each output its own file");
  }
  for (const auto& path : paths) {
    if (path.empty()) continue;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {  // a new file: its folder, or the part of it that exists, must take it
      std::filesystem::path up = std::filesystem::absolute(path).lexically_normal().parent_path();
      while (!up.empty() && ::stat(up.c_str(), &st) != 0 && up != up.parent_path()) up = up.parent_path();
      if (!S_ISDIR(st.st_mode)) throw IoError(up.string(), "is not a folder, so " + path + " cannot be written");
      if (::access(up.c_str(), W_OK) != 0)
        throw IoError(up.string(), std::string("cannot be written to (") + std::strerror(errno) + "), so " + path + " cannot be written");
      continue;
    }
    if (S_ISDIR(st.st_mode)) throw IoError(path, "is a directory; give a file name for this output");
    if (!S_ISREG(st.st_mode)) throw IoError(path, "exists and is not a regular file; refusing to write over it");
    if (is_hdf5_file(path))
      throw IoError(path, "is an atlas (HDF5 file); refusing to overwrite it with another kind of output (delete it first)");
    if (!overwrite) throw IoError(path, "exists (use --force to replace it)");
  }
}

void make_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir, "cannot create the folder: " + ec.message());
}

std::string file_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace atlas
