#include "cli/cli_util.hpp"

#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace surge::cli {

std::string prepare_out_dir(const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return dir.string() + ": cannot create the output directory: " + ec.message();
    const fs::path probe = dir / ".surge-write-test";
    {
        std::ofstream f(probe);
        if (!f) return dir.string() + ": output directory is not writable";
    }
    fs::remove(probe, ec);
    return "";
}

std::string read_file(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open");
    std::ostringstream s;
    s << in.rdbuf();
    if (!in && !in.eof()) throw std::runtime_error(path.string() + ": read failed");
    return s.str();
}

std::string shortest(double v) {
    char buf[64];
    const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return ec == std::errc() ? std::string(buf, ptr) : std::string("nan");
}

std::string sig(double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

std::string relative_link(const fs::path& path, const fs::path& base) {
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
    const fs::path b = fs::weakly_canonical(fs::absolute(base), ec);
    fs::path rel = p.lexically_relative(b);
    if (rel.empty()) rel = p;
    return rel.generic_string();
}

}  // namespace surge::cli
