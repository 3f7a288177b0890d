#include "render/image_compare.hpp"

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace surge::render {

ImageComparison compare_images(const Image& actual, const Image& reference,
                               const ImageTolerance& tol) {
    ImageComparison c;
    c.same_size = actual.width == reference.width && actual.height == reference.height;
    if (!c.same_size) return c;
    c.diff = Image(actual.width, actual.height);
    for (int y = 0; y < actual.height; ++y) {
        for (int x = 0; x < actual.width; ++x) {
            const std::uint8_t* a = actual.pixel(x, y);
            const std::uint8_t* r = reference.pixel(x, y);
            int d = 0;
            for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[k]) - int(r[k])));
            c.max_difference = std::max(c.max_difference, d);
            std::uint8_t* o = c.diff.pixel(x, y);
            if (d > tol.per_pixel) {
                ++c.differing;
                o[0] = 255, o[1] = 0, o[2] = 0;  // red: outside the tolerance
            } else if (d > 0) {
                o[0] = 255, o[1] = 200, o[2] = 0;  // amber: within it
            } else {
                o[0] = o[1] = o[2] = static_cast<std::uint8_t>(r[0] / 4 + r[1] / 4 + r[2] / 4);
            }
        }
    }
    const double pixels = double(actual.width) * actual.height;
    c.fraction = pixels > 0 ? double(c.differing) / pixels : 0.0;
    c.match = c.fraction <= tol.max_fraction;
    return c;
}

std::string ImageComparison::summary() const {
    std::ostringstream m;
    if (!same_size) return "the sizes differ";
    m << differing << " pixels (" << 100.0 * fraction << " %) differ by more than the tolerance, "
      << "max difference " << max_difference;
    return m.str();
}

}  // namespace surge::render
