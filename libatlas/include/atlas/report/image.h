#pragma once
/// An RGB image for figures (plots, heat maps, renders) and its PNG writer, with no dependency:
/// 8-bit RGB, stored deflate blocks (uncompressed), CRC-32 and Adler-32 as the PNG specification
/// requires. Pixel (0, 0) is the top left. Cost: write_png is linear in the pixels.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace atlas::report {

using Rgb = std::array<std::uint8_t, 3>;

class Image {
 public:
  /// @param w, h  size in pixels (>= 1); every pixel starts as `background`.
  Image(int w, int h, Rgb background = {255, 255, 255});
  int width() const { return w_; }
  int height() const { return h_; }
  /// Set one pixel; outside the image: ignored.
  void pixel(int x, int y, Rgb c);
  Rgb at(int x, int y) const;
  /// A line of `width` pixels between two points (pixel coordinates, clipped).
  void line(double x0, double y0, double x1, double y1, Rgb c, int width = 1);
  /// Fill the rectangle [x0, x1) x [y0, y1) (clipped).
  void fill_rect(int x0, int y0, int x1, int y1, Rgb c);
  /// Paste `other` with its top left at (x, y) (clipped).
  void paste(const Image& other, int x, int y);
  /// Number of distinct colours (a blank image has 1).
  int colours() const;
  /// @throws IoError naming the file when it cannot be written.
  void write_png(const std::string& path) const;

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
};

/// A perceptually ordered colour for t in [0, 1] (dark blue - green - yellow, viridis-like).
Rgb colour_map(double t);
/// A distinct colour per class index (10 colours, then repeating).
Rgb class_colour(int k);

}  // namespace atlas::report
