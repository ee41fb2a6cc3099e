// Image files (tinyexr + stb, src/io/image_io.cpp) and text drawing for labelled pictures.
#include <pybind11/stl.h>

#include <array>
#include <cstring>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/io/image_io.h"

namespace brdfmix {
namespace python {
namespace {

using FloatImage = py::array_t<float, py::array::c_style | py::array::forcecast>;

Image image_from_numpy(const FloatImage& a) {
  if (a.ndim() != 3 && a.ndim() != 2)
    throw InvalidArgument("an image must have shape (height, width) or (height, width, channels)");
  Image img;
  img.height = int(a.shape(0));
  img.width = int(a.shape(1));
  img.channels = a.ndim() == 3 ? int(a.shape(2)) : 1;
  img.pixels.assign(a.data(), a.data() + a.size());
  return img;
}

}  // namespace

void bind_image(py::module_& m) {
  m.def(
      "write_image",
      [](const std::string& path, const FloatImage& pixels) {
        Image img = image_from_numpy(pixels);
        py::gil_scoped_release release;
        write_image(path, img);
      },
      py::arg("path"), py::arg("pixels"),
      "Write (H, W[, C]) float pixels: .exr keeps floats, .png stores 8 bits of [0, 1] values. Atomic.");
  m.def(
      "read_image",
      [](const std::string& path) {
        Image img = read_image(path);
        const int h = img.height, w = img.width, c = img.channels;
        return to_numpy(std::move(img.pixels), {h, w, c});
      },
      py::arg("path"));
  m.def(
      "draw_text",
      [](py::array_t<float, py::array::c_style> pixels, int x, int y, const std::string& text, int size,
         std::array<float, 3> rgb, const std::string& font) {
        if (pixels.ndim() != 3 || pixels.shape(2) < 3)
          throw InvalidArgument("draw_text needs an (H, W, 3+) float32 array");
        Image img;
        img.height = int(pixels.shape(0));
        img.width = int(pixels.shape(1));
        img.channels = int(pixels.shape(2));
        img.pixels.assign(pixels.data(), pixels.data() + pixels.size());
        draw_text(img, x, y, text, size, rgb.data(), font);
        std::memcpy(pixels.mutable_data(), img.pixels.data(), img.pixels.size() * sizeof(float));
      },
      py::arg("pixels"), py::arg("x"), py::arg("y"), py::arg("text"), py::arg("size") = 14,
      py::arg("rgb") = std::array<float, 3>{1, 1, 1}, py::arg("font") = "",
      "Draw text into an (H, W, C) float32 array in place (baseline-left at x, y).");
}

}  // namespace python
}  // namespace brdfmix
