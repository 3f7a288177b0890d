#include "sim/paper_orderings.hpp"

#include <algorithm>
#include <cstdio>

namespace surge::sim {

namespace {

std::string fmt(double v, const char* unit) {
    char b[48];
    std::snprintf(b, sizeof b, *unit ? "%.3g %s" : "%.3g", v, unit);
    return b;
}

struct Named {
    const char* label;  // as the verdict names it
    const char* name;   // the case
};

// The figure `what` of each of `cases` that has one (a run there, the figure finite).
struct Found {
    std::string text;                  // "label value, label value"
    std::vector<double> values;        // those figures, in the cases' order
    std::vector<std::string> missing;  // the cases without one
};

Found find(const std::map<std::string, OrderingFigures>& runs, const std::vector<Named>& cases,
           double OrderingFigures::*what, const char* unit) {
    Found f;
    for (const Named& c : cases) {
        const auto it = runs.find(c.name);
        const double v =
            it == runs.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.*what;
        if (!std::isfinite(v)) {
            f.missing.push_back(c.name);
            continue;
        }
        f.text += (f.text.empty() ? "" : ", ") + std::string(c.label) + " " + fmt(v, unit);
        f.values.push_back(v);
    }
    return f;
}

std::string missing_text(const std::vector<std::string>& missing) {
    std::string s = "no figure from ";
    for (std::size_t k = 0; k < missing.size(); ++k)
        s += (k == 0 ? "" : k + 1 == missing.size() ? " or " : ", ") + missing[k];
    return s;
}

}  // namespace

OrderingFigures ordering_figures(double impact_s, double peak_N, double rise_s,
                                 double front_share) {
    OrderingFigures f;
    if (!(impact_s >= 0)) return f;
    f.peak_N = peak_N;
    if (rise_s >= 0) f.rise_s = rise_s;
    f.front_share = front_share;
    return f;
}

bool is_paper_debris_case(const std::string& name) {
    for (const char* c : {"debris_surge", "debris_original", "debris_collision",
                          "debris_floor_friction", "debris_20", "debris_100"})
        if (name == c) return true;
    return false;
}

std::vector<OrderingVerdict> paper_orderings(const std::map<std::string, OrderingFigures>& runs) {
    std::vector<OrderingVerdict> out;
    const auto peak = &OrderingFigures::peak_N;
    const auto rise = &OrderingFigures::rise_s;
    const auto share = &OrderingFigures::front_share;

    {  // 80 > 20 > 100
        OrderingVerdict v;
        v.claim = "80 bodies give the largest peak load, then 20, then 100 (Sec. 4.6)";
        const Found f = find(runs,
                             {{"80 bodies", "debris_surge"},
                              {"20 bodies", "debris_20"},
                              {"100 bodies", "debris_100"}},
                             peak, "N");
        v.judged = f.missing.empty();
        if (v.judged) {
            const double p80 = f.values[0], p20 = f.values[1], p100 = f.values[2];
            v.holds = p80 > p20 && p20 > p100;
            // The order found, largest first (ties as '='), e.g. "80 > 100 > 20".
            std::vector<std::pair<double, const char*>> order = {
                {p80, "80"}, {p20, "20"}, {p100, "100"}};
            std::stable_sort(order.begin(), order.end(),
                             [](const auto& a, const auto& b) { return a.first > b.first; });
            std::string o = order[0].second;
            for (std::size_t k = 1; k < order.size(); ++k)
                o += std::string(order[k].first == order[k - 1].first ? " = " : " > ") +
                     order[k].second;
            v.ours = f.text + ": " + o;
        } else {
            v.ours = missing_text(f.missing);
        }
        out.push_back(v);
    }
    {  // the rise with floor friction against without
        OrderingVerdict v;
        v.claim =
            "the load's rise is far shorter with floor friction than without "
            "(Sec. 4.4-4.5 against 4.2-4.3)";
        const Found with =
            find(runs, {{"both", "debris_surge"}, {"f_fric", "debris_floor_friction"}}, rise, "s");
        const Found without =
            find(runs, {{"none", "debris_original"}, {"f_col", "debris_collision"}}, rise, "s");
        v.judged = !with.values.empty() && !without.values.empty();
        if (v.judged) {
            v.holds = *std::max_element(with.values.begin(), with.values.end()) <
                      *std::min_element(without.values.begin(), without.values.end());
            v.ours = "with floor friction: " + with.text + "; without: " + without.text;
        } else {
            v.ours = missing_text(with.values.empty() ? with.missing : without.missing);
        }
        out.push_back(v);
    }
    {  // the front share, highest with both contact models
        OrderingVerdict v;
        v.claim =
            "the front concentration of bodies is highest with both contact models "
            "(Sec. 4.5)";
        const Found both = find(runs, {{"both", "debris_surge"}}, share, "");
        const Found others = find(runs,
                                  {{"none", "debris_original"},
                                   {"f_col", "debris_collision"},
                                   {"f_fric", "debris_floor_friction"}},
                                  share, "");
        v.judged = !both.values.empty() && !others.values.empty();
        if (v.judged) {
            v.holds =
                both.values[0] > *std::max_element(others.values.begin(), others.values.end());
            v.ours = "share of the bodies in the leading 0.3 m at impact: " + both.text + "; " +
                     others.text;
        } else {
            v.ours = missing_text(both.values.empty() ? both.missing : others.missing);
        }
        out.push_back(v);
    }
    {  // the original model near 20 N
        OrderingVerdict v;
        v.claim = "the original model's peak load is about 20 N (Sec. 4.2; taken as within 30 %)";
        const Found f = find(runs, {{"none", "debris_original"}}, peak, "N");
        v.judged = f.missing.empty();
        if (v.judged) {
            v.ours = f.text;
            v.holds = std::abs(f.values[0] - 20.0) <= 0.3 * 20.0;
        } else {
            v.ours = missing_text(f.missing);
        }
        out.push_back(v);
    }
    return out;
}

}  // namespace surge::sim
