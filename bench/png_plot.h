#pragma once
// A minimal line-plot PNG writer for the benchmarks (no dependency): RGB image, uncompressed
// deflate blocks, CRC-32 and Adler-32 as the PNG specification requires.
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace bench {

class Plot {
 public:
  Plot(int w, int h) : w_(w), h_(h), px_(static_cast<size_t>(w) * h * 3, 255) {}
  void pixel(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    const size_t i = (static_cast<size_t>(y) * w_ + x) * 3;
    px_[i] = c[0];
    px_[i + 1] = c[1];
    px_[i + 2] = c[2];
  }
  void line(double x0, double y0, double x1, double y1, std::array<std::uint8_t, 3> c, int width = 1) {
    const int n = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const int x = static_cast<int>(x0 + t * (x1 - x0) + 0.5), y = static_cast<int>(y0 + t * (y1 - y0) + 0.5);
      for (int dx = -(width / 2); dx <= width / 2; ++dx)
        for (int dy = -(width / 2); dy <= width / 2; ++dy) pixel(x + dx, y + dy, c);
    }
  }
  bool write(const std::string& path) const {
    std::vector<std::uint8_t> raw;
    for (int y = 0; y < h_; ++y) {
      raw.push_back(0);
      raw.insert(raw.end(), px_.begin() + static_cast<std::ptrdiff_t>(y) * w_ * 3, px_.begin() + static_cast<std::ptrdiff_t>(y + 1) * w_ * 3);
    }
    std::vector<std::uint8_t> z = {0x78, 0x01};
    for (size_t off = 0; off < raw.size() || off == 0;) {
      const size_t len = std::min<size_t>(65535, raw.size() - off);
      const bool last = off + len >= raw.size();
      z.push_back(last ? 1 : 0);
      z.push_back(static_cast<std::uint8_t>(len & 0xff));
      z.push_back(static_cast<std::uint8_t>(len >> 8));
      z.push_back(static_cast<std::uint8_t>(~len & 0xff));
      z.push_back(static_cast<std::uint8_t>((~len >> 8) & 0xff));
      z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(off), raw.begin() + static_cast<std::ptrdiff_t>(off + len));
      off += len;
      if (last) break;
    }
    std::uint32_t a = 1, b = 0;
    for (std::uint8_t c : raw) {
      a = (a + c) % 65521;
      b = (b + a) % 65521;
    }
    const std::uint32_t adler = (b << 16) | a;
    for (int s = 24; s >= 0; s -= 8) z.push_back(static_cast<std::uint8_t>(adler >> s));
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return false;
    const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
    std::fwrite(sig, 1, 8, f);
    std::vector<std::uint8_t> ihdr;
    auto be32 = [](std::vector<std::uint8_t>& v, std::uint32_t x) {
      for (int s = 24; s >= 0; s -= 8) v.push_back(static_cast<std::uint8_t>(x >> s));
    };
    be32(ihdr, static_cast<std::uint32_t>(w_));
    be32(ihdr, static_cast<std::uint32_t>(h_));
    ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});
    chunk(f, "IHDR", ihdr);
    chunk(f, "IDAT", z);
    chunk(f, "IEND", {});
    return std::fclose(f) == 0;
  }

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
  static std::uint32_t crc(const std::vector<std::uint8_t>& d) {
    std::uint32_t c = 0xffffffffu;
    for (std::uint8_t x : d) {
      c ^= x;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
  }
  static void chunk(FILE* f, const char* type, const std::vector<std::uint8_t>& data) {
    std::vector<std::uint8_t> td(type, type + 4);
    td.insert(td.end(), data.begin(), data.end());
    const std::uint32_t n = static_cast<std::uint32_t>(data.size()), c = crc(td);
    const std::uint8_t len[4] = {static_cast<std::uint8_t>(n >> 24), static_cast<std::uint8_t>(n >> 16),
                                 static_cast<std::uint8_t>(n >> 8), static_cast<std::uint8_t>(n)};
    std::fwrite(len, 1, 4, f);
    std::fwrite(td.data(), 1, td.size(), f);
    const std::uint8_t cc[4] = {static_cast<std::uint8_t>(c >> 24), static_cast<std::uint8_t>(c >> 16),
                                static_cast<std::uint8_t>(c >> 8), static_cast<std::uint8_t>(c)};
    std::fwrite(cc, 1, 4, f);
  }
};

}  // namespace bench
