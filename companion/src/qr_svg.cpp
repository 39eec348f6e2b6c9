#include <qrencode.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "proxbase/companion/companion.hpp"

namespace proxbase::companion {

std::string qr_svg(const std::string& text) {
  std::unique_ptr<QRcode, decltype(&QRcode_free)> qr(
      QRcode_encodeString(text.c_str(), 0, QR_ECLEVEL_M, QR_MODE_8, 1), &QRcode_free);
  if (!qr) throw std::runtime_error("QR encoding failed for '" + text + "'");
  const int n = qr->width, quiet = 4, size = n + 2 * quiet;
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " + std::to_string(size) +
                    " " + std::to_string(size) + "\" width=\"" + std::to_string(size * 8) +
                    "\" height=\"" + std::to_string(size * 8) +
                    "\" shape-rendering=\"crispEdges\"><rect width=\"100%\" height=\"100%\" "
                    "fill=\"#fff\"/><path fill=\"#000\" d=\"";
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      if (qr->data[y * n + x] & 1) {
        svg += "M" + std::to_string(x + quiet) + " " + std::to_string(y + quiet) + "h1v1h-1z";
      }
    }
  }
  svg += "\"/></svg>\n";
  return svg;
}

}  // namespace proxbase::companion
