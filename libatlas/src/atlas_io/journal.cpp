// The commit journal after an atlas file's HDF5 image (see journal.h).
#include "journal.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace atlas::io::journal {
namespace {

constexpr char kMagic[8] = {'S', 'A', 'J', 'R', 'N', 'L', '0', '1'};

std::uint64_t get64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
void put64(char* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<char>((v >> (8 * i)) & 0xff);
}

// pread of exactly n bytes at off; false when the file ends first
bool read_at(int fd, std::uint64_t off, char* buf, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t k = ::pread(fd, buf + done, n - done, static_cast<off_t>(off + done));
    if (k < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("cannot read the journal: ") + std::strerror(errno));
    }
    if (k == 0) return false;
    done += static_cast<std::size_t>(k);
  }
  return true;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

// the index text of a record; false when malformed
bool parse_index(const std::string& text, Record& r) {
  for (const auto& line : split(text, '\n')) {
    if (line.empty()) continue;
    if (line[0] == '@') {
      if (line.rfind("@time=", 0) == 0) r.time = unescape(line.substr(6));
      continue;
    }
    if (line[0] != '+') return false;
    const auto fields = split(line.substr(1), '\t');
    Entry e;
    e.path = unescape(fields[0]);
    if (e.path.empty()) return false;
    for (std::size_t i = 1; i < fields.size(); ++i) {
      const auto eq = fields[i].find('=');
      if (eq == std::string::npos) return false;
      e.attrs[unescape(fields[i].substr(0, eq))] = unescape(fields[i].substr(eq + 1));
    }
    r.entries.push_back(std::move(e));
  }
  return true;
}

}  // namespace

std::uint64_t hash64(const char* data, std::size_t n) {
  // 64-bit multiply-xorshift over 8-byte words, then the tail (splitmix64 finaliser)
  auto mix = [](std::uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
  };
  std::uint64_t h = 0x9e3779b97f4a7c15ULL ^ (n * 0xff51afd7ed558ccdULL);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data + i, 8);
    h = mix(h ^ w) + 0x9e3779b97f4a7c15ULL;
  }
  std::uint64_t tail = 0;
  for (std::size_t j = 0; i + j < n; ++j) tail |= static_cast<std::uint64_t>(static_cast<unsigned char>(data[i + j])) << (8 * j);
  return mix(h ^ tail ^ 0x2545f4914f6cdd1dULL);
}

std::string escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    if (ch == '\t' || ch == '\n' || ch == '\r' || ch == '%' || ch == '=') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(ch));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

std::string unescape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::strtol(s.substr(i + 1, 2).c_str(), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

Scan scan(int fd, std::uint64_t base_end) {
  Scan s;
  s.base_end = s.valid_end = base_end;
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw std::runtime_error(std::string("cannot stat the atlas: ") + std::strerror(errno));
  s.file_size = static_cast<std::uint64_t>(st.st_size);
  // A writer appends a record with one write, so a kill leaves a prefix of it: fewer than 64
  // bytes (a torn header) or a valid header whose record runs past the end of the file. Any
  // other invalid record (a bad header with 64 bytes present, an index or payload that fails
  // its hash while all its bytes are there) is damage, reported rather than dropped.
  std::uint64_t off = base_end;
  auto damaged = [&](const std::string& what) {
    s.damage = "the journal record at byte " + std::to_string(off) + " " + what + " (damaged file)";
  };
  while (off < s.file_size) {
    if (s.file_size - off < kHeaderBytes) break;  // a torn header
    unsigned char h[kHeaderBytes];
    if (!read_at(fd, off, reinterpret_cast<char*>(h), kHeaderBytes)) break;
    if (std::memcmp(h, kMagic, 8) != 0 || hash64(reinterpret_cast<const char*>(h), 56) != get64(h + 56)) {
      damaged("has a bad header");
      break;
    }
    Record r;
    r.offset = off;
    r.seq = get64(h + 8);
    r.index_len = get64(h + 16);
    r.image_len = get64(h + 24);
    r.dist_len = get64(h + 32);
    const std::uint64_t index_hash = get64(h + 40);
    r.data_hash = get64(h + 48);
    const std::uint64_t avail = s.file_size - off - kHeaderBytes;
    if (r.index_len > avail || r.image_len > avail || r.dist_len > avail || r.end() > s.file_size) break;  // torn
    std::string index(static_cast<std::size_t>(r.index_len), '\0');
    if (!read_at(fd, off + kHeaderBytes, index.data(), index.size())) break;
    if (hash64(index.data(), index.size()) != index_hash || !parse_index(index, r)) {
      damaged("has a damaged index");
      break;
    }
    s.records.push_back(std::move(r));
    off = s.records.back().end();
  }
  s.valid_end = s.records.empty() ? base_end : s.records.back().end();
  return s;
}

bool read_data(int fd, const Record& r, std::vector<char>& image, std::string& distances) {
  std::vector<char> buf(static_cast<std::size_t>(r.image_len + r.dist_len));
  if (!read_at(fd, r.image_offset(), buf.data(), buf.size()))
    throw std::runtime_error("journal record " + std::to_string(r.seq) + " ends early (truncated file)");
  image.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.image_len));
  distances.assign(buf.begin() + static_cast<std::ptrdiff_t>(r.image_len), buf.end());
  return hash64(buf.data(), buf.size()) == r.data_hash;
}

std::vector<char> encode(std::uint64_t seq, const std::string& time, const std::vector<Entry>& entries,
                         const std::vector<char>& image, const std::string& distances) {
  std::string index = "@time=" + escape(time) + "\n";
  for (const auto& e : entries) {
    index += "+" + escape(e.path);
    for (const auto& [k, v] : e.attrs) index += "\t" + escape(k) + "=" + escape(v);
    index += "\n";
  }
  std::vector<char> out(kHeaderBytes + index.size() + image.size() + distances.size());
  char* h = out.data();
  std::memcpy(h, kMagic, 8);
  put64(h + 8, seq);
  put64(h + 16, index.size());
  put64(h + 24, image.size());
  put64(h + 32, distances.size());
  put64(h + 40, hash64(index.data(), index.size()));
  char* p = h + kHeaderBytes;
  std::memcpy(p, index.data(), index.size());
  p += index.size();
  if (!image.empty()) std::memcpy(p, image.data(), image.size());
  p += image.size();
  if (!distances.empty()) std::memcpy(p, distances.data(), distances.size());
  put64(h + 48, hash64(h + kHeaderBytes + index.size(), image.size() + distances.size()));
  put64(h + 56, hash64(h, 56));
  return out;
}

std::string encode_distances(const DistanceDelta& d) {
  std::string out;
  if (d.reset) out += "reset\n";
  if (d.has_ids) {
    out += "ids";
    for (const auto& id : d.ids) out += "\t" + escape(id);
    out += "\n";
  }
  if (d.has_stamp) out += "stamp\t" + escape(d.options) + "\t" + escape(d.version) + "\t" + escape(d.created) + "\n";
  char buf[40];
  for (const auto& e : d.entries) {
    std::snprintf(buf, sizeof buf, "%.17g", e.d);
    out += "d\t" + escape(e.row) + "\t" + escape(e.col) + "\t" + buf + (e.computed ? "\t1\n" : "\t0\n");
  }
  return out;
}

DistanceDelta decode_distances(const std::string& text) {
  DistanceDelta d;
  for (const auto& line : split(text, '\n')) {
    if (line.empty()) continue;
    const auto f = split(line, '\t');
    if (f[0] == "reset") {
      d.reset = true;
    } else if (f[0] == "ids") {
      d.has_ids = true;
      for (std::size_t i = 1; i < f.size(); ++i) d.ids.push_back(unescape(f[i]));
    } else if (f[0] == "stamp" && f.size() == 4) {
      d.has_stamp = true;
      d.options = unescape(f[1]);
      d.version = unescape(f[2]);
      d.created = unescape(f[3]);
    } else if (f[0] == "d" && f.size() == 5 && (f[4] == "0" || f[4] == "1")) {
      char* end = nullptr;
      const double v = std::strtod(f[3].c_str(), &end);
      if (end == f[3].c_str() || *end) throw std::runtime_error("a distance entry has a bad value '" + f[3] + "'");
      d.entries.push_back({unescape(f[1]), unescape(f[2]), v, f[4] == "1"});
    } else {
      throw std::runtime_error("a malformed distance line in the journal");
    }
  }
  return d;
}

}  // namespace atlas::io::journal
