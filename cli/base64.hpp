#pragma once
// Base64 (RFC 4648, standard alphabet, '=' padding) for the data: URIs that make the report's
// index.html self-contained. Twenty lines do not justify a dependency.
#include <string>
#include <string_view>

namespace surge::cli {

std::string base64_encode(std::string_view bytes);

}  // namespace surge::cli
