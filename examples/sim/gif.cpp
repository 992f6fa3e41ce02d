#include "gif.hpp"

#include <algorithm>
#include <cmath>

namespace capstep_sim {

void Canvas::line(double x0, double y0, double x1, double y1, std::uint8_t colour, int thickness) {
  const double length = std::max(std::fabs(x1 - x0), std::fabs(y1 - y0));
  const int n = std::max(1, static_cast<int>(std::ceil(length)));
  const int lo = -(thickness - 1) / 2, hi = thickness / 2;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    for (int dy = lo; dy <= hi; ++dy)
      for (int dx = lo; dx <= hi; ++dx) set(x + dx, y + dy, colour);
  }
}

void Canvas::disc(double x, double y, double radius, std::uint8_t colour) {
  const int r = static_cast<int>(std::ceil(radius));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx * dx + dy * dy <= radius * radius)
        set(static_cast<int>(std::lround(x)) + dx, static_cast<int>(std::lround(y)) + dy, colour);
}

namespace {

/// Packs variable-width codes least significant bit first, as GIF wants.
class BitPacker {
 public:
  void put(unsigned code, int bits) {
    buffer_ |= static_cast<std::uint32_t>(code) << filled_;
    filled_ += bits;
    while (filled_ >= 8) {
      bytes.push_back(static_cast<std::uint8_t>(buffer_ & 0xFF));
      buffer_ >>= 8;
      filled_ -= 8;
    }
  }
  void flush() {
    if (filled_ > 0) bytes.push_back(static_cast<std::uint8_t>(buffer_ & 0xFF));
    buffer_ = 0;
    filled_ = 0;
  }
  std::vector<std::uint8_t> bytes;

 private:
  std::uint32_t buffer_ = 0;
  int filled_ = 0;
};

}  // namespace

// Codes: 0..2^m-1 the colours, 2^m clear, 2^m+1 end; new strings from 2^m+2 up to 4095. The code
// width starts at m+1 bits and grows by one once the entry 2^width has been added: the decoder
// adds each entry one code later than the encoder and widens when its next free code reaches
// 2^width, so both switch at the same code. A full table is reset with a clear code.
std::vector<std::uint8_t> gif_lzw_encode(const std::vector<std::uint8_t>& indices, int min_code_size) {
  const int alphabet = 1 << min_code_size;
  const unsigned clear = static_cast<unsigned>(alphabet), end = clear + 1;
  std::vector<int> child(static_cast<std::size_t>(4096) * alphabet, -1);
  BitPacker out;
  int width = min_code_size + 1;
  unsigned next = end + 1;
  out.put(clear, width);
  if (!indices.empty()) {
    unsigned current = indices[0];
    for (std::size_t i = 1; i < indices.size(); ++i) {
      const unsigned k = indices[i];
      int& slot = child[static_cast<std::size_t>(current) * alphabet + k];
      if (slot >= 0) {
        current = static_cast<unsigned>(slot);
        continue;
      }
      out.put(current, width);
      const unsigned added = next++;
      slot = static_cast<int>(added);
      if (added >= (1u << width) && width < 12) ++width;
      if (added == 4095) {
        out.put(clear, width);
        std::fill(child.begin(), child.end(), -1);
        width = min_code_size + 1;
        next = end + 1;
      }
      current = k;
    }
    out.put(current, width);
  }
  out.put(end, width);
  out.flush();
  return out.bytes;
}

bool GifWriter::open(const std::string& path, int width, int height, const std::vector<Colour>& palette) {
  close();
  int bits = 1;
  while ((1u << bits) < palette.size()) ++bits;
  if (palette.size() != (1u << bits) || bits > 8 || width <= 0 || height <= 0 || width > 65535 ||
      height > 65535)
    return false;
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) return false;
  width_ = width;
  height_ = height;
  min_code_size_ = std::max(2, bits);
  std::fputs("GIF89a", file_);
  put16(static_cast<unsigned>(width));
  put16(static_cast<unsigned>(height));
  std::fputc(0x80 | ((bits - 1) << 4) | (bits - 1), file_);  // global colour table of 2^bits
  std::fputc(0, file_);                                      // background colour
  std::fputc(0, file_);                                      // pixel aspect ratio
  for (const Colour& c : palette) std::fwrite(c.data(), 1, 3, file_);
  const unsigned char loop[] = {0x21, 0xFF, 0x0B, 'N', 'E',  'T',  'S',  'C',  'A', 'P',
                                'E',  '2',  '.',  '0', 0x03, 0x01, 0x00, 0x00, 0x00};
  std::fwrite(loop, 1, sizeof loop, file_);
  ok_ = true;
  return true;
}

bool GifWriter::add_frame(const Canvas& frame, int delay_cs) {
  if (file_ == nullptr || frame.width != width_ || frame.height != height_) return false;
  const unsigned char control[] = {0x21,
                                   0xF9,
                                   0x04,
                                   0x00,
                                   static_cast<unsigned char>(delay_cs & 0xFF),
                                   static_cast<unsigned char>((delay_cs >> 8) & 0xFF),
                                   0x00,
                                   0x00};
  std::fwrite(control, 1, sizeof control, file_);
  std::fputc(0x2C, file_);  // image descriptor: full frame, no local colour table
  put16(0);
  put16(0);
  put16(static_cast<unsigned>(width_));
  put16(static_cast<unsigned>(height_));
  std::fputc(0, file_);
  std::fputc(min_code_size_, file_);
  const std::vector<std::uint8_t> code = gif_lzw_encode(frame.pixels, min_code_size_);
  for (std::size_t at = 0; at < code.size(); at += 255) {
    const std::size_t n = std::min<std::size_t>(255, code.size() - at);
    std::fputc(static_cast<int>(n), file_);
    std::fwrite(code.data() + at, 1, n, file_);
  }
  std::fputc(0, file_);
  return ok_ = ok_ && std::ferror(file_) == 0;
}

bool GifWriter::close() {
  if (file_ == nullptr) return ok_;
  std::fputc(0x3B, file_);
  const bool good = ok_ && std::ferror(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  ok_ = good && closed;
  return ok_;
}

void GifWriter::put16(unsigned v) {
  std::fputc(static_cast<int>(v & 0xFF), file_);
  std::fputc(static_cast<int>((v >> 8) & 0xFF), file_);
}

}  // namespace capstep_sim
