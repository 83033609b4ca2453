#pragma once
// Private: the commit journal appended to an atlas file after its HDF5 image (docs/atlas-format.md,
// "Commits and the journal").
//
// The file is [HDF5 image][record][record]...; HDF5 ignores bytes after its end of file. A record:
//   header (64 bytes): magic "SAJRNL01", sequence, index length, image length, distance length,
//                      index hash, data hash, header hash (64-bit little-endian fields)
//   index:     text lines: "@time=ISO", then "+PATH\tkey=value..." per top-level entry it holds
//   image:     an HDF5 file image holding those entries at their atlas paths (may be empty)
//   distances: text lines with the changes to /distances (may be empty)
// A record is committed once all its bytes are on disk (a writer appends it with one write and
// fsyncs). Only the last record can be incomplete (a writer killed while appending leaves a
// prefix of it, see scan()); readers ignore it and the next writer truncates it. Damage (a
// record whose bytes are all there but fail a hash) is reported, never dropped. Payload hashes
// are verified when a record's data is read.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace atlas::io::journal {

inline constexpr std::uint64_t kHeaderBytes = 64;

/// One top-level atlas entry held by a record ("shapes/s000003", "registrations/A__B",
/// "stats/pca", ...) with the attributes listings need without opening the image.
struct Entry {
  std::string path;
  std::map<std::string, std::string> attrs;
};

struct Record {
  std::uint64_t offset = 0;  ///< of the header in the file
  std::uint64_t seq = 0;
  std::uint64_t index_len = 0, image_len = 0, dist_len = 0;
  std::uint64_t data_hash = 0;
  std::string time;           ///< commit time (ISO-8601 UTC)
  std::vector<Entry> entries;
  std::uint64_t end() const { return offset + kHeaderBytes + index_len + image_len + dist_len; }
  std::uint64_t image_offset() const { return offset + kHeaderBytes + index_len; }
};

struct Scan {
  std::uint64_t base_end = 0;   ///< end of the HDF5 image
  std::uint64_t valid_end = 0;  ///< end of the last complete record (base_end when none)
  std::uint64_t file_size = 0;  ///< > valid_end when an incomplete (or damaged) record follows
  std::vector<Record> records;
  std::string damage;           ///< non-empty: a record after valid_end is damaged (not torn)
};

/// Reads the record headers and indexes after base_end (the HDF5 end of file) of the open file.
/// @throws std::runtime_error only on a read error.
Scan scan(int fd, std::uint64_t base_end);

/// The record's image and distance text; false when they fail the data hash (damage).
/// @throws std::runtime_error on a read error or when the file ends early.
bool read_data(int fd, const Record& r, std::vector<char>& image, std::string& distances);

/// The bytes of a record.
std::vector<char> encode(std::uint64_t seq, const std::string& time, const std::vector<Entry>& entries,
                         const std::vector<char>& image, const std::string& distances);

/// 64-bit hash of bytes (not cryptographic: it detects torn and damaged records).
std::uint64_t hash64(const char* data, std::size_t n);

/// Escaping for index and distance fields (tab, newline, CR and % become %XX).
std::string escape(const std::string& s);
std::string unescape(const std::string& s);

/// The changes one record makes to the distance matrix, applied in record order.
struct DistanceDelta {
  bool reset = false;                  ///< set every entry to (0, not computed) first
  bool has_ids = false;
  std::vector<std::string> ids;        ///< the new row/column order (when has_ids)
  bool has_stamp = false;
  std::string options, version, created;
  struct Cell {
    std::string row, col;
    double d = 0;
    bool computed = false;
  };
  std::vector<Cell> entries;  ///< cells set to these values (ids not in the matrix are ignored)
};
std::string encode_distances(const DistanceDelta& d);
/// @throws std::runtime_error on a malformed text.
DistanceDelta decode_distances(const std::string& text);

}  // namespace atlas::io::journal
