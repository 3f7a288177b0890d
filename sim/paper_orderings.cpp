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

// The figure `what` of case `name`, or NaN when there is no such run or it has none.
double figure(const std::map<std::string, OrderingFigures>& runs, const std::string& name,
              double OrderingFigures::*what) {
    const auto it = runs.find(name);
    return it == runs.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.*what;
}

struct Named {
    const char* label;  // as the verdict names it
    const char* name;   // the case
};

// "label value, label value" over the cases with a figure; `missing` collects the others.
std::string listing(const std::map<std::string, OrderingFigures>& runs,
                    const std::vector<Named>& cases, double OrderingFigures::*what,
                    const char* unit, std::vector<std::string>& missing) {
    std::string s;
    for (const Named& c : cases) {
        const double v = figure(runs, c.name, what);
        if (!std::isfinite(v)) {
            missing.push_back(c.name);
            continue;
        }
        s += (s.empty() ? "" : ", ") + std::string(c.label) + " " + fmt(v, unit);
    }
    return s;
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
        std::vector<std::string> missing;
        v.ours = listing(runs,
                         {{"80 bodies", "debris_surge"},
                          {"20 bodies", "debris_20"},
                          {"100 bodies", "debris_100"}},
                         peak, "N", missing);
        v.judged = missing.empty();
        if (v.judged) {
            const double p80 = figure(runs, "debris_surge", peak);
            const double p20 = figure(runs, "debris_20", peak);
            const double p100 = figure(runs, "debris_100", peak);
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
            v.ours += ": " + o;
        } else {
            v.ours = missing_text(missing);
        }
        out.push_back(v);
    }
    {  // the rise with floor friction against without
        OrderingVerdict v;
        v.claim =
            "the load's rise is far shorter with floor friction than without "
            "(Sec. 4.4-4.5 against 4.2-4.3)";
        std::vector<std::string> m_with, m_without;
        const std::string with =
            listing(runs, {{"both", "debris_surge"}, {"f_fric", "debris_floor_friction"}}, rise,
                    "s", m_with);
        const std::string without =
            listing(runs, {{"none", "debris_original"}, {"f_col", "debris_collision"}}, rise, "s",
                    m_without);
        v.judged = !with.empty() && !without.empty();
        if (v.judged) {
            double longest_with = 0, shortest_without = std::numeric_limits<double>::infinity();
            for (const char* c : {"debris_surge", "debris_floor_friction"})
                if (const double r = figure(runs, c, rise); std::isfinite(r))
                    longest_with = std::max(longest_with, r);
            for (const char* c : {"debris_original", "debris_collision"})
                if (const double r = figure(runs, c, rise); std::isfinite(r))
                    shortest_without = std::min(shortest_without, r);
            v.holds = longest_with < shortest_without;
            v.ours = "with floor friction: " + with + "; without: " + without;
        } else {
            std::vector<std::string> missing = with.empty() ? m_with : m_without;
            v.ours = missing_text(missing);
        }
        out.push_back(v);
    }
    {  // the front share, highest with both contact models
        OrderingVerdict v;
        v.claim =
            "the front concentration of bodies is highest with both contact models "
            "(Sec. 4.5)";
        std::vector<std::string> m_both, m_others;
        const std::string both = listing(runs, {{"both", "debris_surge"}}, share, "", m_both);
        const std::string others = listing(runs,
                                           {{"none", "debris_original"},
                                            {"f_col", "debris_collision"},
                                            {"f_fric", "debris_floor_friction"}},
                                           share, "", m_others);
        v.judged = !both.empty() && !others.empty();
        if (v.judged) {
            double highest_other = -1;
            for (const char* c : {"debris_original", "debris_collision", "debris_floor_friction"})
                if (const double s = figure(runs, c, share); std::isfinite(s))
                    highest_other = std::max(highest_other, s);
            v.holds = figure(runs, "debris_surge", share) > highest_other;
            v.ours = "share of the bodies in the leading 0.3 m at impact: " + both + "; " + others;
        } else {
            v.ours = missing_text(both.empty() ? m_both : m_others);
        }
        out.push_back(v);
    }
    {  // the original model near 20 N
        OrderingVerdict v;
        v.claim = "the original model's peak load is about 20 N (Sec. 4.2; taken as within 30 %)";
        std::vector<std::string> missing;
        v.ours = listing(runs, {{"none", "debris_original"}}, peak, "N", missing);
        v.judged = missing.empty();
        if (v.judged)
            v.holds = std::abs(figure(runs, "debris_original", peak) - 20.0) <= 0.3 * 20.0;
        else
            v.ours = missing_text(missing);
        out.push_back(v);
    }
    return out;
}

}  // namespace surge::sim
