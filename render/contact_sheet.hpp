#pragma once
// contact_sheet.png: frames at chosen times relative to the impact, in rows of three (two for
// four, one row for three or fewer) read left to right, each labelled with its time, like the
// high-speed sequence of the paper's Fig. 9, with a key to the particles' colours. When the run
// ends before those times (or has no impact) it shows N evenly spaced frames of the run instead.
// peak_sheet.png: the same around the peak load (Anchor::Peak). The peak is known for sure
// only at the end, so the sheet follows the largest load so far: each new maximum picks its
// frames afresh from a history it always keeps. A peak near the run's end shows the frames
// that exist.
//
// Frames stream past once and the impact time is only known when it happens, so the sheet
// keeps small downscaled copies of just the frames that may still be chosen: a short history
// before the impact (for negative times), the nearest frame to each target once the impact is
// known, and a thinned set of frames spread over the run for the fallback.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/image.hpp"

namespace surge::render {

struct ContactSheetOptions {
    enum class Anchor { Impact, Peak };
    Anchor anchor = Anchor::Impact;
    // [s] relative to the impact, ascending; their count is the number of pictures N
    // (render.contact_sheet_times).
    std::vector<double> times = {-0.2, -0.1, 0.0, 0.1, 0.2, 0.4};
    // [px] width of each picture (height keeps the frame's aspect): 0.45 of a 1280 px frame,
    // so the frames' time stamp and scale bar stay legible.
    int thumb_width = 576;
    // What the colours mean, drawn under the pictures ("water", "pumice", "wall" with their
    // colours); empty: no key (a colour scale is in every frame instead).
    struct KeyEntry {
        std::string label;
        double rgb[3];
    };
    std::vector<KeyEntry> key = {};
};

class ContactSheet {
public:
    // Throws std::invalid_argument for no times or a non-positive thumbnail width.
    ContactSheet(const ContactSheetOptions& options, int frame_width, int frame_height);
    ~ContactSheet();
    ContactSheet(const ContactSheet&) = delete;
    ContactSheet& operator=(const ContactSheet&) = delete;

    // Offer every rendered frame, in time order. anchor_time: the impact time (Anchor::Impact)
    // or the peak so far (Anchor::Peak), < 0 while not known.
    void offer(double time, double anchor_time, const Image& frame);

    // Chooses the pictures for the run's anchor time (< 0: none) and composes the labelled
    // sheet (rows bottom-up like every Image). Throws std::runtime_error if no frame was offered.
    Image compose(double anchor_time) const;

    // The times (absolute, [s]) of the frames compose() chose, for tests and summaries.
    std::vector<double> chosen_times(double impact_time) const;

    // How many downscaled copies are held now (bounded; for tests).
    std::size_t held() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace surge::render
