#pragma once
// Comparison of two RGB images within a tolerance: the image tests' check against
// media/reference/, and `surge compare` for a user's own smoke tests (a rendered frame or sheet
// against one kept from a good run). OSMesa renders deterministically (docs/rendering.md), so
// the default tolerance is tight; it still lets a few edge pixels move, as a different
// llvmpipe SIMD width or FreeType build could.
#include <cstddef>
#include <string>

#include "render/image.hpp"

namespace surge::render {

struct ImageTolerance {
    int per_pixel = 24;           // a pixel differs when a channel is off by more than this
    double max_fraction = 0.002;  // at most this fraction of the pixels may differ
};

struct ImageComparison {
    bool same_size = false;
    std::size_t differing = 0;  // pixels off by more than the per-pixel tolerance
    double fraction = 0;        // differing / pixels
    int max_difference = 0;     // the largest channel difference
    bool match = false;         // same size and fraction <= max_fraction
    // The reference in grey, pixels within the tolerance amber, beyond it red (same size only).
    Image diff;
    std::string summary() const;  // one line: what differs, by how much
};

ImageComparison compare_images(const Image& actual, const Image& reference,
                               const ImageTolerance& tolerance = {});

}  // namespace surge::render
