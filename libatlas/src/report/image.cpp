// RGB images and their PNG writer (see image.h).
#include "atlas/report/image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "atlas/core/error.h"

namespace atlas::report {
namespace {

std::uint32_t crc32(const std::vector<std::uint8_t>& d) {
  std::uint32_t c = 0xffffffffu;
  for (std::uint8_t x : d) {
    c ^= x;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

void be32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  for (int s = 24; s >= 0; s -= 8) v.push_back(static_cast<std::uint8_t>(x >> s));
}

void chunk(std::vector<std::uint8_t>& out, const char* type, const std::vector<std::uint8_t>& data) {
  be32(out, static_cast<std::uint32_t>(data.size()));
  std::vector<std::uint8_t> td(type, type + 4);
  td.insert(td.end(), data.begin(), data.end());
  out.insert(out.end(), td.begin(), td.end());
  be32(out, crc32(td));
}

}  // namespace

Image::Image(int w, int h, Rgb background) : w_(w), h_(h) {
  ATLAS_REQUIRE(w >= 1 && h >= 1 && w <= 1 << 15 && h <= 1 << 15, "Image: size out of range");
  px_.resize(static_cast<size_t>(w) * h * 3);
  for (size_t i = 0; i < px_.size(); i += 3) std::copy(background.begin(), background.end(), px_.begin() + static_cast<std::ptrdiff_t>(i));
}

void Image::pixel(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
  const size_t i = (static_cast<size_t>(y) * w_ + x) * 3;
  px_[i] = c[0];
  px_[i + 1] = c[1];
  px_[i + 2] = c[2];
}

Rgb Image::at(int x, int y) const {
  const size_t i = (static_cast<size_t>(y) * w_ + x) * 3;
  return {px_[i], px_[i + 1], px_[i + 2]};
}

void Image::line(double x0, double y0, double x1, double y1, Rgb c, int width) {
  const int n = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0))), y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    for (int dx = -(width / 2); dx <= width / 2; ++dx)
      for (int dy = -(width / 2); dy <= width / 2; ++dy) pixel(x + dx, y + dy, c);
  }
}

void Image::fill_rect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::max(0, y0); y < std::min(h_, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(w_, x1); ++x) pixel(x, y, c);
}

void Image::paste(const Image& o, int x, int y) {
  for (int j = 0; j < o.h_; ++j)
    for (int i = 0; i < o.w_; ++i) pixel(x + i, y + j, o.at(i, j));
}

int Image::colours() const {
  std::set<std::uint32_t> seen;
  for (size_t i = 0; i < px_.size() && seen.size() < 1000; i += 3)
    seen.insert((static_cast<std::uint32_t>(px_[i]) << 16) | (static_cast<std::uint32_t>(px_[i + 1]) << 8) | px_[i + 2]);
  return static_cast<int>(seen.size());
}

void Image::write_png(const std::string& path) const {
  std::vector<std::uint8_t> raw;
  raw.reserve(static_cast<size_t>(h_) * (w_ * 3 + 1));
  for (int y = 0; y < h_; ++y) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), px_.begin() + static_cast<std::ptrdiff_t>(y) * w_ * 3, px_.begin() + static_cast<std::ptrdiff_t>(y + 1) * w_ * 3);
  }
  std::vector<std::uint8_t> z = {0x78, 0x01};  // zlib stream of stored blocks
  for (size_t off = 0;;) {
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
  be32(z, (b << 16) | a);
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
  std::vector<std::uint8_t> ihdr;
  be32(ihdr, static_cast<std::uint32_t>(w_));
  be32(ihdr, static_cast<std::uint32_t>(h_));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filters, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", {});
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw IoError(path, "cannot create the image file");
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  if (std::fclose(f) != 0 || !ok) throw IoError(path, "cannot write the image file");
}

Rgb colour_map(double t) {
  // piecewise-linear through five viridis samples
  static const double stops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4;
  const int i = std::min(3, static_cast<int>(t));
  const double u = t - i;
  Rgb c;
  for (int k = 0; k < 3; ++k) c[k] = static_cast<std::uint8_t>(std::lround(stops[i][k] * (1 - u) + stops[i + 1][k] * u));
  return c;
}

Rgb class_colour(int k) {
  static const Rgb tab[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
                              {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return tab[((k % 10) + 10) % 10];
}

}  // namespace atlas::report
